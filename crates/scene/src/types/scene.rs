//! The scene itself: what runs, for how long, with what; its clock and the rules that read several sections at once.

use std::path::PathBuf;

use super::camera::Camera;
use super::controller::{ControllerSettings, ObstacleUse};
use super::expect::Expectation;
use super::objects::Obstacle;
use super::perception::PerceptionConfig;
use super::record::RecordSettings;
use super::robot::RobotSetup;
use super::ssm::SsmSettings;
use crate::person::Person;
use crate::reader::shown;

/// A complete scene: what runs, for how long, with what robot, sensors, obstacles, people,
/// controller, recording and outcome checks.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file the scene was read from.
    pub source: PathBuf,
    pub name: String,
    /// One line on what the scene shows (may be empty).
    pub description: String,
    /// Physics and control step in seconds (default 1 ms).
    pub step: f64,
    /// Run length in steps; `ticks · step` is the duration in seconds.
    pub ticks: u64,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// A fixed floor (the plane z = 0) that the robot can hit and the cameras see.
    pub floor: bool,
    pub robot: RobotSetup,
    pub cameras: Vec<Camera>,
    pub obstacles: Vec<Obstacle>,
    pub people: Vec<Person>,
    pub controller: ControllerSettings,
    pub perception: PerceptionConfig,
    pub record: RecordSettings,
    /// Speed and separation monitoring (`[ssm]`; docs/safety.md).
    pub ssm: SsmSettings,
    pub expectations: Vec<Expectation>,
}

impl Scene {
    /// The step when `[scene]` gives none (s).
    pub const DEFAULT_STEP: f64 = 0.001;
    /// The seed when `[scene]` gives none.
    pub const DEFAULT_SEED: u64 = 0;
    /// Whether a scene has a floor when `[scene]` does not say.
    pub const DEFAULT_FLOOR: bool = true;
    /// The largest scene file read (bytes).
    pub const MAX_FILE_BYTES: u64 = 8 << 20;
    /// The most steps a run may have.
    pub const MAX_TICKS: u64 = 1_000_000_000_000;

    /// The number of steps of `step` seconds a run of `duration` seconds takes: a whole
    /// number from 1 to [`Scene::MAX_TICKS`], or why there is none.
    pub fn ticks_for(duration: f64, step: f64) -> Result<u64, String> {
        let ticks = (duration / step).round();
        if !(ticks >= 1.0 && ticks <= Self::MAX_TICKS as f64) {
            Err(format!(
                "duration {} s is {} steps of {} s; a run takes 1 to {} steps",
                shown(duration),
                shown(ticks),
                shown(step),
                Self::MAX_TICKS
            ))
        } else if (ticks * step - duration).abs() > 1e-9 * duration.max(step) {
            Err(format!(
                "duration {} s is not a whole number of {} s steps",
                shown(duration),
                shown(step)
            ))
        } else {
            Ok(ticks as u64)
        }
    }

    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        self.ticks as f64 * self.step
    }

    /// Simulated time of tick `tick`, computed from the integer count.
    pub fn time_of(&self, tick: u64) -> f64 {
        tick as f64 * self.step
    }
}

impl Scene {
    /// The largest age (s) of an obstacle estimate before a safe stop: `setting`, else the
    /// limit of the camera perception reads, else [`Camera::MIN_STALE_LIMIT`].
    pub fn stale_after(&self, setting: Option<f64>) -> f64 {
        setting.unwrap_or_else(|| {
            // With several cameras, the slowest one's.
            self.perception
                .cameras
                .iter()
                .filter_map(|&c| self.cameras.get(c))
                .map(|c| c.stale_limit(self.step))
                .reduce(f64::max)
                .unwrap_or(Camera::MIN_STALE_LIMIT)
        })
    }
}

impl Scene {
    /// Where the controller's obstacle estimates come from ([`ControllerSettings::obstacle_use`]).
    pub fn obstacle_use(&self) -> ObstacleUse {
        self.controller.obstacle_use()
    }
}
