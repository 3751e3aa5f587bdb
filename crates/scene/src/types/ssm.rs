//! `[ssm]`: speed and separation monitoring (docs/safety.md).

/// `[ssm]`: speed and separation monitoring over the controller (docs/safety.md). The
/// run's `ssm` metrics are measured with these parameters whether or not the supervisor is
/// enabled, so that a run without it shows what it would have flagged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsmSettings {
    /// The supervisor slows and stops the robot.
    pub enabled: bool,
    /// The person's speeds S_h assumes (m/s): walking, and reaching within `reach_range`
    /// (m); with `measured_speed` the estimate's speed towards the robot when larger.
    pub walking_speed: f64,
    pub reaching_speed: f64,
    pub reach_range: f64,
    pub measured_speed: bool,
    /// T_r (s); `None`: the controller period, plus the camera's frame interval and latency
    /// when the estimate comes from a camera.
    pub reaction_time: Option<f64>,
    /// T_s (s) and S_s (m); `None`: the stop test's figures at the scene's posture. A given
    /// T_s without S_s means a linear deceleration, S_s = v_r T_s / 2.
    pub stopping_time: Option<f64>,
    pub stopping_distance: Option<f64>,
    /// C (m); `None`: ISO 13855's 8 (d − 14) mm from the camera's detection capability d,
    /// 0 for ground truth.
    pub intrusion: Option<f64>,
    /// Z_d (m); `None`: [`SsmSettings::CAMERA_SENSING_UNCERTAINTY`] with a camera, 0 for
    /// ground truth.
    pub sensing_uncertainty: Option<f64>,
    /// Z_r (m).
    pub robot_uncertainty: f64,
    /// The margin S − S_p (m) below which the reference slows down.
    pub slow_band: f64,
    /// The largest change of the reference's rate per second (1/s).
    pub rate_change: f64,
    /// The protective stop releases after the margin has stayed above `hysteresis` (m) for
    /// `hold` (s).
    pub hysteresis: f64,
    pub hold: f64,
    /// A robot point moving towards a person faster than this (m/s) while S < S_p is a
    /// violation.
    pub violation_speed: f64,
    /// Where the supervisor's separations come from with cameras.
    pub source: SsmSource,
}

/// `[ssm] source`: what the supervisor measures S from when perception reads cameras
/// (docs/safety.md, "The supervisor").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SsmSource {
    /// The controller's zones: the nearest point each control point's zone holds.
    #[default]
    Zones,
    /// The whole cell: per robot capsule, the nearest voxel of the cell's occupancy where a
    /// person may be (occupied, or unknown and reachable).
    Cell,
}

impl SsmSettings {
    /// Z_d with a camera when the scene gives none (m): about the largest perception error
    /// measured in the example scenes (occlusion handling included).
    pub const CAMERA_SENSING_UNCERTAINTY: f64 = 0.05;
}

impl Default for SsmSettings {
    fn default() -> Self {
        SsmSettings {
            enabled: false,
            walking_speed: 1.6,
            reaching_speed: 2.0,
            reach_range: 0.5,
            measured_speed: false,
            reaction_time: None,
            stopping_time: None,
            stopping_distance: None,
            intrusion: None,
            sensing_uncertainty: None,
            robot_uncertainty: 0.001,
            slow_band: 0.15,
            rate_change: 4.0,
            hysteresis: 0.05,
            hold: 0.5,
            violation_speed: 0.01,
            source: SsmSource::Zones,
        }
    }
}
