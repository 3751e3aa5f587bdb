//! `[[expect]]`: the outcome checks of a run.

/// A part of the robot that a check looks at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotPart {
    /// Every link.
    Robot,
    /// The end-effector link.
    EndEffector,
    /// One link by URDF name.
    Link(String),
}

/// An object that a check looks at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ObjectRef {
    Any,
    /// An obstacle or person by name.
    Named(String),
}

/// An outcome check evaluated at the end of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// The smallest distance between `part` and `object` over the run is within bounds.
    MinDistance {
        part: RobotPart,
        object: ObjectRef,
        at_least: Option<f64>,
        at_most: Option<f64>,
    },
    /// `part` never touches `object`.
    NoContact { part: RobotPart, object: ObjectRef },
    /// The end-effector position error at the end of the run is at most this (m).
    FinalEeError { at_most: f64 },
    /// The end-effector position error over the whole run is at most this (m).
    MaxEeError { at_most: f64 },
    /// The largest |τ| / effort limit over the run is at most this.
    MaxTorqueRatio { at_most: f64 },
    /// The largest repulsive force applied at one point over the run is at most this (N).
    MaxRepulsiveForce { at_most: f64 },
    /// Every contact with a person stays under its body region's transient force limit
    /// (power and force limiting, docs/safety.md).
    PflOk,
    /// The robot never moved towards a person faster than `[ssm] violation_speed` while
    /// closer than S_p for more than `at_most` seconds (speed and separation monitoring,
    /// docs/safety.md).
    SsmOk { at_most: f64 },
    /// The reference trajectory reached its end, by `at_most` seconds of the run if given
    /// (with the supervisor, its phase, which may lag the clock).
    TaskCompleted { at_most: Option<f64> },
    /// The time (s) spent in a safe stop for `reason` (any reason when `None`; one of
    /// [`SAFE_STOP_REASONS`]) is within bounds.
    SafeStopTime {
        reason: Option<String>,
        at_least: Option<f64>,
        at_most: Option<f64>,
    },
}

/// The reasons a controller gives for a safe stop, as the metrics name them.
pub const SAFE_STOP_REASONS: [&str; 6] = [
    "stale_perception",
    "invalid_estimate",
    "non_finite_torque",
    "sensor_fault",
    "unknown_zone",
    "calibration",
];

/// A named outcome check.
#[derive(Debug, Clone, PartialEq)]
pub struct Expectation {
    pub name: String,
    pub check: Check,
}
