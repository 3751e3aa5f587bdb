//! Speed and separation monitoring in the run loop (docs/safety.md, "The supervisor"): the
//! plan built from the scene once, the supervisor that slows and stops the robot from the
//! obstacle estimate the controller sees, and the ground-truth tally of the metrics.

mod plan;
mod supervision;
mod tally;

pub use plan::{SsmPlan, StoppingSource};
pub(crate) use supervision::{Supervision, phase_of};
pub(crate) use tally::SsmTally;
