//! workcell-app: the run loop, its metrics, and the `workcell` command-line program.
//!
//! [`run::run_scene`] runs a scene as `workcell run` does, so tests can run scenes through
//! the same code path and check the [`metrics::Metrics`].

pub mod coverage;
pub mod falsify;
pub mod metrics;
pub mod output;
pub mod record;
pub mod report;
pub mod run;
pub mod stopping;
pub mod sweep;
