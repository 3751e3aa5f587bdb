//! workcell-safety: the pure parts of a safety layer after ISO/TS 15066 (docs/safety.md).
//!
//! - [`protective_distance`]: the protective separation distance S_p of speed and separation
//!   monitoring, term by term;
//! - [`speed_scale`] and [`TimeScaling`]: how fast a reference trajectory may advance for a
//!   given separation margin, and its phase, which never runs backwards;
//! - [`ProtectiveStop`]: the protective stop (category 2) with hysteresis and a hold time;
//! - [`BodyRegion`] and [`transient_contact`]: the body regions with their force limits,
//!   effective masses and spring constants, and the score of a contact against them;
//! - [`effective_mass`]: the robot's mass felt at a point along a direction;
//! - [`StoppingTable`]: the stopping time and distance at any speed, from stop-test figures;
//! - [`Supervisor`]: speed and separation monitoring of one tick's separations, giving the
//!   reference trajectory's rate and the protective stop.
//!
//! No I/O, no engine and no robot model: the callers hand in speeds, distances, Jacobians
//! and mass matrices.

mod pfl;
mod regions;
mod ssm;
mod stopping;
mod supervisor;

pub use pfl::{ContactScore, effective_mass, quasi_static_contact, transient_contact};
pub use regions::{BodyRegion, RegionLimits, region_of_part};
pub use ssm::{
    HumanSpeed, ProtectiveStop, SeparationTerms, SsmParameters, StopState, TimeScaling,
    protective_distance, speed_scale,
};
pub use stopping::{MeasuredStop, StoppingTable};
pub use supervisor::{
    BrakeEstimate, Separation, Stopping, Supervisor, SupervisorSettings, Verdict,
};
