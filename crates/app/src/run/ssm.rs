//! Speed and separation monitoring in the run loop (docs/safety.md, "The supervisor"): the
//! plan built from the scene once, the supervisor that slows and stops the robot from the
//! obstacle estimate the controller sees, and the ground-truth tally of the metrics.

use nalgebra::{DVector, Vector3};
use workcell_control::{
    ControlOutput, ObstacleEstimate, ObstacleKind, ProtectiveBrake, ReferencePhase,
};
use workcell_model::{Data, Model};
use workcell_safety::{
    HumanSpeed, Separation, SsmParameters, Stopping, Supervisor, SupervisorSettings, Verdict,
};
use workcell_scene::{ObjectId, Scene, SsmSettings};
use workcell_sim::Simulation;

use crate::metrics::SsmMetrics;
use crate::stopping::{stop_test, stopping_table};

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
                let table = stop_test(scene).and_then(|rows| {
                    stopping_table(&rows).ok_or_else(|| "it gave no figures".to_string())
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
        }))
    }

    /// One line for summaries.
    pub fn describe(&self) -> String {
        let p = &self.settings.parameters;
        format!(
            "{}: T_r {:.3} s, T_s and S_s from the {}, C {:.3} m, Z_d {:.3} m, Z_r {:.3} m, \
             person at {} / {} m/s{}",
            if self.enabled {
                "slows and stops the robot"
            } else {
                "measured only"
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

/// The speed of a point moving at `velocity` along `direction` (towards the other point),
/// or its whole speed when the direction is undefined (the points coincide).
fn speed_towards(velocity: &Vector3<f64>, direction: &Vector3<f64>) -> f64 {
    let length = direction.norm();
    if length > 1e-9 {
        velocity.dot(direction) / length
    } else {
        velocity.norm()
    }
}

/// The supervisor acting on the run: the reference's phase for the controller, and the
/// protective stop's brake in place of the controller's torques.
pub(crate) struct Supervision {
    supervisor: Supervisor,
    stale_after: Option<f64>,
    brake: ProtectiveBrake,
    data: Data,
    separations: Vec<Separation>,
}

impl Supervision {
    pub fn new(model: &Model, step: f64, plan: &SsmPlan) -> Self {
        Supervision {
            supervisor: Supervisor::new(plan.settings.clone()),
            stale_after: plan.stale_after,
            brake: ProtectiveBrake::new(model, step),
            data: Data::new(model),
            separations: Vec::new(),
        }
    }

    /// The verdict at `time` for the estimate seen from the measured joints: every control
    /// point's separation from an obstacle point that may be a person, its speed and its
    /// speed towards that point and, when measured, the obstacle's speed towards it. A
    /// camera's estimate that has not arrived yet or is stale leaves the supervisor blind,
    /// and the robot stops.
    pub fn supervise(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        estimate: Option<&ObstacleEstimate>,
        time: f64,
    ) -> Verdict {
        self.separations.clear();
        let measured = self.supervisor.settings.parameters.human_speed.measured;
        let blind = self.stale_after.is_some_and(|limit| {
            estimate.is_none_or(|e| {
                // An age that is not a number is stale too.
                let age = time - e.frame_time;
                age.is_nan() || age > limit
            })
        });
        if blind {
            self.separations.push(Separation::BLIND);
        } else if let Some(estimate) = estimate {
            model.forward_kinematics(&mut self.data, q);
            for p in estimate
                .points
                .iter()
                .filter(|p| p.kind != ObstacleKind::Object)
            {
                let point = self.data.body_pose(p.body) * p.offset;
                let v = model.point_velocity(&self.data, p.body, &point, qd);
                let towards = p.obstacle - point;
                self.separations.push(Separation {
                    distance: p.distance,
                    robot_speed: v.norm(),
                    robot_speed_towards: speed_towards(&v, &towards),
                    human_speed: measured.then(|| speed_towards(&p.obstacle_velocity, &-towards)),
                });
            }
        }
        self.supervisor.update(time, &self.separations)
    }

    /// Acts on the controller's `output` for `verdict`: while the protective stop holds,
    /// the brake's torques replace the controller's (no force of its own is applied).
    pub fn act(
        &mut self,
        verdict: &Verdict,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        output: &mut ControlOutput,
    ) {
        if verdict.stopped {
            self.brake.torques(q, qd, &mut output.torques);
            output.applied_forces.clear();
        } else {
            self.brake.release();
        }
    }

    pub fn stops(&self) -> u64 {
        self.supervisor.stops()
    }
}

/// The phase for the controller from a verdict.
pub(crate) fn phase_of(verdict: &Verdict) -> ReferencePhase {
    ReferencePhase {
        time: verdict.phase,
        rate: verdict.rate,
    }
}

/// One person's separation at a tick from the ground truth: S and S_p of the pair with the
/// smallest margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PersonSeparation {
    pub separation: f64,
    pub protective: f64,
}

/// What the `ssm` metrics count, from the ground truth at every tick.
pub(crate) struct SsmTally {
    plan: SsmPlan,
    data: Data,
    /// Per person, this tick's S and S_p (none when not measured).
    pub people: Vec<Option<PersonSeparation>>,
    /// Per person, whether the robot touches them at this tick.
    in_contact: Vec<bool>,
    violation_ticks: u64,
    min_margin: Option<(f64, f64)>,
    min_moving_margin: Option<f64>,
    stopped_ticks: u64,
    rate_sum: f64,
    ticks: u64,
    task_completed: Option<f64>,
    /// When the protective stop in force began (s), and the T_s its braking may take (at
    /// the fastest person-facing robot point's speed when it began).
    stopped_since: Option<f64>,
    braking_allowance: Option<f64>,
    /// The supervisor's last verdict, for the recording, and the time the last judgement
    /// was made at.
    pub verdict: Option<Verdict>,
    pub judged_at: f64,
}

impl SsmTally {
    pub fn new(model: &Model, people: usize, plan: SsmPlan) -> Self {
        SsmTally {
            plan,
            data: Data::new(model),
            people: vec![None; people],
            in_contact: vec![false; people],
            violation_ticks: 0,
            min_margin: None,
            min_moving_margin: None,
            stopped_ticks: 0,
            rate_sum: 0.0,
            ticks: 0,
            task_completed: None,
            stopped_since: None,
            braking_allowance: None,
            verdict: None,
            judged_at: 0.0,
        }
    }

    /// Takes in the supervisor's verdict of the tick that started at `time` (`None` when
    /// the supervisor is off); the task is done once the reference's phase at the end of
    /// the tick's step has reached its end.
    pub fn verdict(&mut self, time: f64, step: f64, verdict: Option<Verdict>) {
        self.ticks += 1;
        let (phase, rate, stopped) =
            verdict.map_or((time, 1.0, false), |v| (v.phase, v.rate, v.stopped));
        self.rate_sum += rate;
        self.stopped_ticks += u64::from(stopped);
        self.stopped_since = match (stopped, self.stopped_since) {
            (true, None) => Some(time),
            (true, since) => since,
            (false, _) => None,
        };
        if self.stopped_since.is_none() {
            self.braking_allowance = None;
        }
        // A tolerance for the sum of many steps against a waypoint's time.
        if let Some(end) = self.plan.task_end
            && self.task_completed.is_none()
            && phase + rate * step >= end - 1e-9
        {
            self.task_completed = Some(time + step);
        }
        self.verdict = verdict;
    }

    /// Judges the state of `sim` at the start of a tick, after the tick's
    /// [`SsmTally::verdict`]: per robot point and person part, the true separation against
    /// S_p for the robot point's speed towards the part. A robot point that still moves
    /// towards a person within T_s of a protective stop's start is braking, as S_p allows
    /// for (its S_s), and is no violation. A person the robot touches at this tick is left
    /// out: a contact is judged by power and force limiting, and the speeds the engine gives
    /// an arm in contact say nothing of what S_p stands for.
    pub fn judge(&mut self, model: &Model, sim: &Simulation) {
        let now = sim.time();
        self.judged_at = now;
        let stop_begins = self.stopped_since.is_some() && self.braking_allowance.is_none();
        let mut allowance: f64 = 0.0;
        self.people.fill(None);
        self.in_contact.fill(false);
        for contact in sim.contacts() {
            if let ObjectId::Person { person, .. } = contact.other {
                self.in_contact[person] = true;
            }
        }
        let mut violated = false;
        let mut posed = false;
        for pair in &sim.distances().pairs {
            let ObjectId::Person { person, .. } = pair.object else {
                continue;
            };
            if self.in_contact[person] {
                continue;
            }
            if !posed {
                model.forward_kinematics(&mut self.data, sim.q());
                posed = true;
            }
            let v = model.point_velocity(&self.data, pair.body, &pair.on_robot, sim.qd());
            // Overlapping shapes have their closest points the other way round.
            let mut towards = pair.on_object - pair.on_robot;
            if pair.distance < 0.0 {
                towards = -towards;
            }
            let robot_speed = speed_towards(&v, &towards);
            // No measured speed of the person: the standard's.
            let terms = self.plan.settings.terms(&Separation {
                distance: pair.distance,
                robot_speed: v.norm(),
                robot_speed_towards: robot_speed,
                human_speed: None,
            });
            if stop_begins {
                allowance = allowance.max(self.plan.settings.stopping_time(v.norm()));
            }
            let margin = pair.distance - terms.total;
            let braking = match (self.stopped_since, self.braking_allowance) {
                (Some(since), Some(allowance)) => now - since <= allowance,
                // The stop begins at this tick: its allowance is being measured.
                (Some(_), None) => true,
                (None, _) => false,
            };
            if robot_speed > self.plan.violation_speed && !braking {
                violated |= margin < 0.0;
                if self.min_moving_margin.is_none_or(|m| margin < m) {
                    self.min_moving_margin = Some(margin);
                }
            }
            if self.min_margin.is_none_or(|(m, _)| margin < m) {
                self.min_margin = Some((margin, now));
            }
            let entry = &mut self.people[person];
            if entry.is_none_or(|e| margin < e.separation - e.protective) {
                *entry = Some(PersonSeparation {
                    separation: pair.distance,
                    protective: terms.total,
                });
            }
        }
        self.violation_ticks += u64::from(violated);
        if stop_begins {
            self.braking_allowance = Some(allowance);
        }
    }

    /// The `ssm` metrics, with the protective stops the supervisor engaged.
    pub fn metrics(&self, step: f64, stops: u64) -> SsmMetrics {
        let p = &self.plan.settings.parameters;
        SsmMetrics {
            enabled: self.plan.enabled,
            reaction_time_s: p.reaction_time,
            stopping_from: self.plan.stopping_from.as_str().to_string(),
            intrusion_m: p.intrusion,
            sensing_uncertainty_m: p.sensing_uncertainty,
            robot_uncertainty_m: p.robot_uncertainty,
            violation_s: self.violation_ticks as f64 * step,
            min_margin_m: self.min_margin.map(|m| m.0),
            min_margin_time_s: self.min_margin.map(|m| m.1),
            min_moving_margin_m: self.min_moving_margin,
            stops,
            stopped_s: self.stopped_ticks as f64 * step,
            mean_speed_scale: if self.ticks > 0 {
                self.rate_sum / self.ticks as f64
            } else {
                1.0
            },
            task_end_s: self.plan.task_end,
            task_completed_s: self.task_completed,
        }
    }
}
