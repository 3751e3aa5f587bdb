//! Why a controller stops the arm instead of doing its task.

/// Why a controller stopped the arm instead of doing its task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafeStopReason {
    /// No obstacle estimate newer than the allowed age.
    StalePerception,
    /// The obstacle estimate holds a non-finite value.
    InvalidEstimate,
    /// The task torques came out non-finite (numerical trouble).
    NonFiniteTorque,
    /// Perception found its camera blinded or frozen.
    SensorFault,
    /// Perception cannot see enough of a supervised zone.
    UnknownZone,
    /// The robot's image does not fit the camera pose perception believes.
    Calibration,
}

impl SafeStopReason {
    pub fn as_str(self) -> &'static str {
        match self {
            SafeStopReason::StalePerception => "stale_perception",
            SafeStopReason::InvalidEstimate => "invalid_estimate",
            SafeStopReason::NonFiniteTorque => "non_finite_torque",
            SafeStopReason::SensorFault => "sensor_fault",
            SafeStopReason::UnknownZone => "unknown_zone",
            SafeStopReason::Calibration => "calibration",
        }
    }
}
