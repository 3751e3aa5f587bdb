//! The speed and separation plan of a scene, resolved once: the terms of S_p (T_r from the
//! cameras, T_s and S_s from the stop test or the scene, C from the camera's detection
//! capability, Z_d and Z_r) and what the supervisor does with them.

use nalgebra::DVector;
use workcell_control::StopProfile;
use workcell_model::Data;
use workcell_safety::{BrakeEstimate, HumanSpeed, SsmParameters, Stopping, SupervisorSettings};
use workcell_scene::{Scene, SsmSettings, SsmSource};

use crate::stopping::{longest_controlled_stop, stop_profile, stop_test, stopping_table};

/// Where the supervisor's T_s and S_s come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoppingSource {
    /// The stop test at the scene's posture.
    StopTest,
    /// `[ssm] stopping_time` (and `stopping_distance`).
    Scene,
}

impl StoppingSource {
    /// As the metrics name it.
    pub fn as_str(self) -> &'static str {
        match self {
            StoppingSource::StopTest => "stop_test",
            StoppingSource::Scene => "scene",
        }
    }
}

/// What speed and separation monitoring is made of in one scene, resolved once.
#[derive(Debug, Clone)]
pub struct SsmPlan {
    pub settings: SupervisorSettings,
    /// The supervisor acts on the robot (else only the metrics are measured).
    pub enabled: bool,
    pub violation_speed: f64,
    /// Where T_s and S_s come from.
    pub stopping_from: StoppingSource,
    /// With a camera: the age (s) beyond which an estimate is stale, and none at all means
    /// the supervisor is blind (the robot stops). `None` for the ground truth.
    pub stale_after: Option<f64>,
    /// When the reference trajectory ends (s of its own time), if there is one.
    pub task_end: Option<f64>,
    /// Where the separations come from: the controller's zones or the whole cell.
    pub source: SsmSource,
    /// How the protective stop brakes, and each joint's speed limit.
    pub profile: StopProfile,
    velocity_limits: Vec<f64>,
}

impl SsmPlan {
    /// The plan of `scene` whose obstacle estimates come from the cameras `cameras` (none:
    /// the ground truth; several: the slowest sets the reaction time), stale after `stale_after` seconds, with a reference trajectory that
    /// ends at `task_end` (s), if any. `Ok(None)` when there is nothing to monitor (SSM off
    /// and no person); an error when T_s and S_s are needed from a stop test that cannot run.
    pub fn new(
        scene: &Scene,
        cameras: &[usize],
        stale_after: f64,
        task_end: Option<f64>,
    ) -> Result<Option<SsmPlan>, String> {
        let s: &SsmSettings = &scene.ssm;
        if !s.enabled && scene.people.is_empty() {
            return Ok(None);
        }
        if s.source == SsmSource::Cell && cameras.is_empty() {
            return Err(
                "[ssm] source = \"cell\" needs cameras read by perception (a controller \
                 that avoids what perception sees, and [perception] cameras)"
                    .to_string(),
            );
        }
        let reaction_time = s.reaction_time.unwrap_or_else(|| {
            scene.step
                + cameras
                    .iter()
                    .map(|&c| {
                        let c = &scene.cameras[c];
                        1.0 / c.rate_hz + c.latency_ticks as f64 * scene.step
                    })
                    .fold(0.0, f64::max)
        });
        let (stopping, stopping_from) = match s.stopping_time {
            Some(time) => (
                Stopping::Given {
                    time,
                    distance: s.stopping_distance,
                },
                StoppingSource::Scene,
            ),
            None => {
                let longest = longest_controlled_stop(&scene.robot.model, &scene.robot.braking);
                let table = stop_test(scene).and_then(|rows| {
                    stopping_table(&rows, longest).ok_or_else(|| "it gave no figures".to_string())
                });
                match table {
                    Ok(table) => (Stopping::Measured(table), StoppingSource::StopTest),
                    // Only measuring, a scene whose robot cannot be stop-tested goes without.
                    Err(_) if !s.enabled => return Ok(None),
                    Err(e) => {
                        return Err(format!(
                            "[ssm]: the stop test for T_s and S_s cannot run ({e}); give \
                             `stopping_time` (and `stopping_distance`)"
                        ));
                    }
                }
            }
        };
        let intrusion = s.intrusion.unwrap_or_else(|| {
            // With several cameras, the coarsest one's.
            cameras
                .iter()
                .map(|&c| intrusion_distance(scene, &scene.cameras[c]))
                .fold(0.0, f64::max)
        });
        let sensing_uncertainty = s.sensing_uncertainty.unwrap_or(if !cameras.is_empty() {
            SsmSettings::CAMERA_SENSING_UNCERTAINTY
        } else {
            0.0
        });
        Ok(Some(SsmPlan {
            settings: SupervisorSettings {
                parameters: SsmParameters {
                    human_speed: HumanSpeed {
                        walking: s.walking_speed,
                        reaching: s.reaching_speed,
                        reach_range: s.reach_range,
                        measured: s.measured_speed,
                    },
                    reaction_time,
                    stopping_time: 0.0,
                    stopping_distance: None,
                    intrusion,
                    sensing_uncertainty,
                    robot_uncertainty: s.robot_uncertainty,
                },
                stopping,
                slow_band: s.slow_band,
                rate_change: s.rate_change,
                hysteresis: s.hysteresis,
                hold: s.hold,
            },
            enabled: s.enabled,
            violation_speed: s.violation_speed,
            stopping_from,
            stale_after: (!cameras.is_empty()).then_some(stale_after),
            task_end,
            source: s.source,
            profile: stop_profile(&scene.robot.braking),
            velocity_limits: scene
                .robot
                .model
                .joints()
                .map(|j| j.velocity_limit)
                .collect(),
        }))
    }

    /// What the protective stop takes from joint speeds `qd`: its reaction, and the ramp of
    /// the slowest joint (each speed taken at most at its limit).
    pub fn brake_estimate(&self, qd: &DVector<f64>) -> BrakeEstimate {
        BrakeEstimate {
            reaction_time: self.profile.reaction_time,
            ramp_time: (self.profile).ramp_time_within(qd, self.velocity_limits.iter().copied()),
        }
    }

    /// One line for summaries.
    pub fn describe(&self) -> String {
        let p = &self.settings.parameters;
        format!(
            "{}{}: T_r {:.3} s, T_s and S_s from the {}, C {:.3} m, Z_d {:.3} m, Z_r {:.3} m, \
             person at {} / {} m/s{}",
            if self.enabled {
                "slows and stops the robot"
            } else {
                "measured only"
            },
            match (self.source, self.stale_after) {
                (SsmSource::Cell, _) => ", S from the whole cell's occupancy",
                (SsmSource::Zones, Some(_)) => ", S from the controller's zones",
                (SsmSource::Zones, None) => "",
            },
            p.reaction_time,
            match self.stopping_from {
                StoppingSource::Scene => "scene",
                StoppingSource::StopTest => "stop test",
            },
            p.intrusion,
            p.sensing_uncertainty,
            p.robot_uncertainty,
            p.human_speed.walking,
            p.human_speed.reaching,
            if p.human_speed.measured {
                " or as measured"
            } else {
                ""
            }
        )
    }
}

/// C after ISO 13855 from the camera's detection capability d at the range of the EE at
/// the start: an object must cover `cluster_min` sampled pixels to be seen, so
/// d = footprint · √cluster_min, with the footprint of one sampled pixel (range / f_x times
/// the stride); C = 8 (d − 14) mm up to d = 40 mm, 850 mm beyond (only a body is detected).
fn intrusion_distance(scene: &Scene, camera: &workcell_scene::Camera) -> f64 {
    let model = &scene.robot.model;
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let ee = model.ee_pose(&data).translation.vector;
    let range = (ee - camera.pose.translation.vector).norm();
    let p = &scene.perception;
    let footprint = range / camera.intrinsics.fx * p.stride as f64;
    let d_mm = footprint * (p.cluster_min as f64).sqrt() * 1000.0;
    if d_mm <= 40.0 {
        (8.0 * (d_mm - 14.0)).max(0.0) / 1000.0
    } else {
        0.85
    }
}
