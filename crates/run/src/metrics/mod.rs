//! The metrics of a run, written as JSON by `workcell run --metrics` (see docs/metrics.md).

mod text;

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

/// A robot link and what it was measured against (an obstacle, a person, the floor or
/// another link), by name: the key of the per-pair figures, written `<link>|<object>`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PairName {
    pub link: String,
    pub object: String,
}

impl fmt::Display for PairName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}|{}", self.link, self.object)
    }
}

/// One contact episode: a robot link touching an object from `time_s` on, as deep as
/// `depth_m` at most.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactEvent {
    pub time_s: f64,
    pub robot_link: String,
    pub object: String,
    pub depth_m: f64,
}

/// One contact of the robot with a person, scored at its onset against the body region it
/// hits after ISO/TS 15066 (docs/safety.md, "Power and force limiting").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PflEvent {
    pub time_s: f64,
    /// Where the contact began (world, on the robot; m).
    pub point_m: [f64; 3],
    pub robot_link: String,
    pub person: String,
    /// The figure's part and the body region it stands for.
    pub part: String,
    pub region: String,
    /// Approach speed along the contact normal (m/s), the robot's effective mass along it
    /// (kg; `null` when the robot cannot move that way), the energy transferred (J) and the
    /// estimated peak force (N) against the transient limit (N), and whether it is within.
    pub relative_speed_m_s: f64,
    /// The two shares of that speed (their sum): the robot's motion towards the part, and the
    /// part's towards the robot (m/s). A contact the person walks or reaches into has the
    /// larger share on the person's side.
    pub robot_approach_m_s: f64,
    pub person_approach_m_s: f64,
    pub robot_mass_kg: f64,
    pub energy_j: f64,
    pub force_n: f64,
    pub limit_n: f64,
    pub transient_passed: bool,
    /// The robot did not move into the part (at most 0.01 m/s along the normal): the person
    /// ran into it. Such a touch does not fail on its transient score, which no limit on the
    /// robot's motion could have kept down.
    pub person_initiated: bool,
    /// The largest contact force the engine reported, averaged over 20 ms, once the touch
    /// lasted that long (`null` for a shorter touch), against the quasi-static limit (N).
    pub sustained_force_n: Option<f64>,
    pub quasi_static_limit_n: f64,
    /// Both scores passed.
    pub passed: bool,
}

impl PflEvent {
    /// The larger of the contact's two forces as a fraction of its limit: the transient one
    /// (0 for a contact the person made) and the sustained one (0 for a short touch). A
    /// force over a limit of 0, or one that is not a number, is infinitely over.
    pub fn force_ratio(&self) -> f64 {
        let ratio = |force: f64, limit: f64, passed: bool| {
            if limit > 0.0 {
                force / limit
            } else if passed {
                0.0
            } else {
                f64::INFINITY
            }
        };
        let sustained = self.sustained_force_n.map_or(0.0, |f| {
            ratio(f, self.quasi_static_limit_n, f <= self.quasi_static_limit_n)
        });
        let transient = if self.person_initiated {
            0.0
        } else {
            ratio(self.force_n, self.limit_n, self.transient_passed)
        };
        transient.max(sustained)
    }
}

/// Speed and separation monitoring over a run, judged on the ground truth
/// (docs/metrics.md, "ssm").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SsmMetrics {
    /// The supervisor acted on the robot (else the figures say what it would have flagged).
    pub enabled: bool,
    /// The terms of S_p used: T_r (s), where T_s and S_s came from (`stop_test` or
    /// `scene`), C, Z_d and Z_r (m).
    pub reaction_time_s: f64,
    pub stopping_from: String,
    pub intrusion_m: f64,
    pub sensing_uncertainty_m: f64,
    pub robot_uncertainty_m: f64,
    /// Time a robot point moved towards a person faster than the violation speed while
    /// closer than S_p (s).
    pub violation_s: f64,
    /// Time the robot was left out of the judgement because it was pushed: touching
    /// anything, or less than 0.1 s after (s).
    pub pushed_s: f64,
    /// The smallest S − S_p over robot points and person parts, and when (`null` without a
    /// person).
    pub min_margin_m: Option<f64>,
    pub min_margin_time_s: Option<f64>,
    /// The smallest S − S_p at a robot point moving towards a person faster than the
    /// violation speed, outside a protective stop's braking (`null` when none did): negative
    /// exactly when `violation_s` is not 0.
    pub min_moving_margin_m: Option<f64>,
    /// Protective stops engaged, and the time spent in them (s).
    pub stops: u64,
    pub stopped_s: f64,
    /// Of that, the time the margin came from space no camera sees (the cell's occupancy:
    /// a person may be there).
    pub stopped_unseen_s: f64,
    /// The mean rate of the reference trajectory (1 without the supervisor).
    pub mean_speed_scale: f64,
    /// When the reference trajectory ends (its own time, s) and when the run got there
    /// (`null` when it did not, or without a trajectory).
    pub task_end_s: Option<f64>,
    pub task_completed_s: Option<f64>,
}

/// End-effector position error against the posture the controller holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EeError {
    pub max: f64,
    pub rms: f64,
    /// At the end of the run.
    pub last: f64,
    /// The EE position at the end minus the held one (world x, y, z).
    pub last_offset: [f64; 3],
}

/// Mean microseconds per call of each part of the loop (`null` if it never ran).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub physics_step: Option<f64>,
    pub controller: Option<f64>,
    pub sensor_frame: Option<f64>,
    pub perception_frame: Option<f64>,
    /// Fusing several cameras' newest readings (on the loop's thread), per fusion.
    pub fusion: Option<f64>,
    pub recording: Option<f64>,
}

/// How far perception's EE distance estimate was from the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerceptionError {
    pub mean: f64,
    pub max: f64,
    /// Frames in which both existed.
    pub frames: u64,
}

/// Range and final value of one controller signal over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignalStats {
    pub min: f64,
    pub max: f64,
    pub last: f64,
}

/// How the camera perception reads fared (docs/metrics.md, "sensor_health").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorHealth {
    pub camera: String,
    /// Frames perception read, and exposures the sensor dropped.
    pub frames: u64,
    pub frames_dropped: u64,
    /// The longest time between two frames perception read (s).
    pub longest_frame_gap_s: f64,
    /// Sampled pixels with a reading: the least and the mean over the frames.
    pub valid_fraction_min: f64,
    pub valid_fraction_mean: f64,
    /// The largest fraction of background pixels without a reading or reading behind it.
    pub background_mismatch_max: f64,
    /// The largest unknown fraction of a zone's footprint (0 when not measured).
    pub unknown_fraction_max: f64,
    /// Frames per fault found (`blinded`, `frozen`).
    pub fault_frames: BTreeMap<String, u64>,
    /// The calibration check: the median residual (m) over the frames it measured, the
    /// newest offset of the robot's image against the model (m), and whether it failed.
    pub calibration_residual_m: Option<f64>,
    pub calibration_offset_m: Option<f64>,
    pub calibration_fault: bool,
}

/// The outcome of one `[[expect]]` check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExpectationResult {
    pub name: String,
    pub passed: bool,
    /// The measured value (metres, a count of contacts, or a ratio).
    pub value: f64,
    /// The bound it was held to.
    pub bound: f64,
}

/// Everything a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    pub scene: String,
    pub seed: u64,
    /// What stood for the robot's links in the engine and the distances: `capsules` or
    /// `convex` (`[robot] collision`).
    pub robot_collision: &'static str,
    /// False when the run was stopped before its end (e.g. Ctrl-C); the figures then cover
    /// the ticks that ran.
    pub completed: bool,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    pub ticks: u64,
    pub camera_frames: u64,
    /// Smallest robot–object distance of the run (none without obstacles or people).
    pub min_distance_overall_m: Option<f64>,
    /// Smallest distance per robot link and object.
    pub min_distance_m: BTreeMap<PairName, f64>,
    pub min_distance_time_s: Option<f64>,
    pub contacts: Vec<ContactEvent>,
    /// The contacts with people, scored for power and force limiting.
    pub pfl: Vec<PflEvent>,
    /// Speed and separation monitoring (`None` without the supervisor and without people).
    pub ssm: Option<SsmMetrics>,
    pub ee_error_m: EeError,
    /// Largest |q − q_held| over the joints and the run (rad or m).
    pub joint_error_max_rad: f64,
    pub max_torque_ratio: f64,
    /// Perception's EE distance error against the ground truth (`None` without perception).
    pub perception_error_m: Option<PerceptionError>,
    /// The largest repulsive force a controller applied at one point (N; 0 without).
    pub max_repulsive_force_n: f64,
    /// The controller's signals (e.g. `elbow_error_m`), by name.
    pub signals: BTreeMap<String, SignalStats>,
    /// Simulated time the controller spent in a safe stop, and why it stopped.
    pub safe_stop_s: f64,
    pub safe_stop_reasons: Vec<String>,
    /// Simulated time (s) in a safe stop per reason.
    pub safe_stop_by_reason_s: BTreeMap<String, f64>,
    /// The perception camera's health (`None` without perception frames).
    pub sensor_health: Option<SensorHealth>,
    /// With several cameras read, each one's health (the first is `sensor_health`); empty
    /// otherwise, and then left out of the JSON.
    pub sensor_health_by_camera: Vec<SensorHealth>,
    /// The joint and time of that largest ratio.
    pub max_torque_at: Option<(String, f64)>,
    pub timing_us: Timing,
    pub expectations: Vec<ExpectationResult>,
}
