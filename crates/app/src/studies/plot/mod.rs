//! Every PNG the project draws (plotters, the bundled font registered once): a sweep's
//! distance distributions and its distances against each parameter, a search's progress,
//! and the top view of what no camera sees. Each plot is data in, one file out, on the
//! scaffolding of `frame.rs`.

mod frame;
mod sweep;
mod views;

pub use sweep::{Series, sweep_plots};
pub use views::{coverage_top_view, search_progress};
