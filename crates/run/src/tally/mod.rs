//! What a run counts as it goes: distances, contacts, tracking errors, torques, the
//! controller's forces, stops and signals; at the end, the metrics with the scene's
//! `[[expect]]` checks.

mod distances;
pub(crate) mod pfl;

use std::collections::BTreeMap;

use nalgebra::{DVector, Vector3};
use workcell_control::ControlOutput;
use workcell_model::{Data, Model};
use workcell_scene::Scene;
use workcell_sim::{Contact, Simulation};

use crate::assembly::EeReference;
use crate::expect;
use crate::metrics::{EeError, Metrics, PairName, PflEvent, SignalStats, Timing};
use crate::ssm::{SsmPlan, SsmTally};
use crate::stats::FrameStats;
use crate::stats::LoopTimes;
use distances::{Contacts, PairMinima, pair_name};
use pfl::{JointState, PflAssessment};

pub(crate) use distances::{BodyPair, Counterpart};

/// Everything the run has counted so far.
pub(crate) struct Tally<'s> {
    scene: &'s Scene,
    /// The posture the joint error is measured against.
    posture: DVector<f64>,
    ee_reference: EeReference,
    data: Data,
    pair_minima: PairMinima,
    contacts: Contacts,
    /// The contacts that began at the current step, and their PFL scores.
    onsets: Vec<Contact>,
    /// The robot's joint state at the start of the current step.
    before_step: JointState,
    pfl: PflAssessment,
    /// PFL scores made before the current step.
    pfl_scored_before: usize,
    ee_max: f64,
    ee_sum_sq: f64,
    ee_last: f64,
    ee_offset: Vector3<f64>,
    joint_error_max: f64,
    /// The largest |τ| / limit and its joint and time.
    max_torque: (f64, Option<(usize, f64)>),
    max_repulsive_force: f64,
    safe_stop_ticks: u64,
    safe_stops: BTreeMap<&'static str, u64>,
    signals: BTreeMap<&'static str, SignalStats>,
    /// Speed and separation monitoring on the ground truth, when there is a plan.
    pub ssm: Option<SsmTally>,
}

impl<'s> Tally<'s> {
    pub fn new(
        scene: &'s Scene,
        posture: DVector<f64>,
        ee_reference: EeReference,
        ssm: Option<SsmPlan>,
    ) -> Self {
        let before_step = JointState {
            q: posture.clone(),
            qd: DVector::zeros(posture.len()),
        };
        Tally {
            scene,
            posture,
            ee_reference,
            data: Data::new(&scene.robot.model),
            pair_minima: PairMinima::new(),
            contacts: Contacts::default(),
            onsets: Vec::new(),
            before_step,
            pfl: PflAssessment::new(&scene.robot.model),
            pfl_scored_before: 0,
            ee_max: 0.0,
            ee_sum_sq: 0.0,
            ee_last: 0.0,
            ee_offset: Vector3::zeros(),
            joint_error_max: 0.0,
            max_torque: (0.0, None),
            max_repulsive_force: 0.0,
            safe_stop_ticks: 0,
            safe_stops: BTreeMap::new(),
            signals: BTreeMap::new(),
            ssm: ssm.map(|plan| SsmTally::new(&scene.robot.model, scene.people.len(), plan)),
        }
    }

    /// Takes in the controller's output: its forces, safe stop and signals.
    pub fn control(&mut self, output: &ControlOutput) {
        for applied in &output.applied_forces {
            self.max_repulsive_force = self.max_repulsive_force.max(applied.force.norm());
        }
        if let Some(reason) = output.safe_stop {
            self.safe_stop_ticks += 1;
            *self.safe_stops.entry(reason.as_str()).or_insert(0) += 1;
        }
        for s in &output.signals {
            let stats = self.signals.entry(s.name).or_insert(SignalStats {
                min: s.value,
                max: s.value,
                last: s.value,
            });
            stats.min = stats.min.min(s.value);
            stats.max = stats.max.max(s.value);
            stats.last = s.value;
        }
    }

    /// Takes in the saturation of the torques at `time`: the largest |τ| / limit and its
    /// joint.
    pub fn saturation(&mut self, (ratio, joint): (f64, Option<usize>), time: f64) {
        if ratio > self.max_torque.0 {
            self.max_torque = (ratio, joint.map(|j| (j, time)));
        }
    }

    /// Takes in the robot's state before a physics step ([`Tally::step`] scores the
    /// contacts that step begins with it).
    pub fn before_step(&mut self, sim: &Simulation) {
        self.before_step.copy_from(sim);
    }

    /// Takes in the state after a physics step: distances, contacts, joint and EE errors.
    pub fn step(&mut self, sim: &Simulation) {
        let model: &Model = &self.scene.robot.model;
        let now = sim.time();
        self.pair_minima.observe(&sim.distances().pairs, now);
        self.onsets.clear();
        self.pfl_scored_before = self.pfl.events.len();
        self.contacts
            .observe(sim, self.scene, now, &mut self.onsets);
        for contact in &self.onsets {
            self.pfl
                .onset(self.scene, sim, contact, now, &self.before_step);
        }
        self.pfl.forces(self.scene, sim, now);
        self.joint_error_max = self.joint_error_max.max((sim.q() - &self.posture).amax());
        model.forward_kinematics(&mut self.data, sim.q());
        // A supervised reference is where its phase has got to, not where the clock is.
        let reference_time = match self.ssm.as_ref().and_then(|s| s.verdict) {
            Some(v) => v.phase + v.rate * self.scene.step,
            None => now,
        };
        self.ee_offset = model.ee_pose(&self.data).translation.vector
            - self.ee_reference.position_at(reference_time);
        self.ee_last = self.ee_offset.norm();
        self.ee_max = self.ee_max.max(self.ee_last);
        self.ee_sum_sq += self.ee_last * self.ee_last;
    }

    /// The PFL scores of the contacts that began at the last step.
    pub fn pfl_onsets(&self) -> &[PflEvent] {
        &self.pfl.events[self.pfl_scored_before..]
    }

    /// The EE position error after the last step (m).
    pub fn ee_error(&self) -> f64 {
        self.ee_last
    }

    /// The metrics of a run that did `ticks` ticks in `wall_time_s` seconds, with the
    /// protective stops the supervisor engaged.
    pub fn metrics(
        self,
        ticks: u64,
        wall_time_s: f64,
        frames: &FrameStats,
        times: &LoopTimes,
        protective_stops: u64,
    ) -> Metrics {
        let scene = self.scene;
        let model = &scene.robot.model;
        let min_by_pair = self.pair_minima.by_pair();
        let overall = self.pair_minima.overall();
        let ee_error = EeError {
            max: self.ee_max,
            rms: (self.ee_sum_sq / ticks.max(1) as f64).sqrt(),
            last: self.ee_last,
            last_offset: self.ee_offset.into(),
        };
        let ssm = self
            .ssm
            .as_ref()
            .map(|s| s.metrics(scene.step, protective_stops));
        // Without the supervisor's tally a trajectory runs on the clock.
        let task_completed = match &ssm {
            Some(s) => s.task_completed_s,
            None => self
                .ee_reference
                .end_time()
                .filter(|end| *end <= ticks as f64 * scene.step),
        };
        let expectations = expect::evaluate(
            scene,
            &expect::Counted {
                min_by_pair: &min_by_pair,
                contacts: &self.contacts.keys,
                ee_error: &ee_error,
                max_torque_ratio: self.max_torque.0,
                max_repulsive_force: self.max_repulsive_force,
                pfl: &self.pfl.events,
                ssm: ssm.as_ref(),
                task_completed,
                safe_stop_ticks: &self.safe_stops,
                step: scene.step,
            },
        );
        let mut min_distance: BTreeMap<PairName, f64> = BTreeMap::new();
        for (pair, d) in &min_by_pair {
            let entry = min_distance
                .entry(pair_name(scene, *pair))
                .or_insert(f64::INFINITY);
            *entry = f64::min(*entry, *d);
        }
        let sim_time_s = ticks as f64 * scene.step;
        let (sensor_health, sensor_health_by_camera) = frames.health_of(scene);
        Metrics {
            scene: scene.name.clone(),
            seed: scene.seed,
            robot_collision: scene.robot.collision.name(),
            completed: ticks == scene.ticks,
            sim_time_s,
            wall_time_s,
            real_time_factor: sim_time_s / wall_time_s,
            ticks,
            camera_frames: frames.captured,
            min_distance_overall_m: overall.0.is_finite().then_some(overall.0),
            min_distance_m: min_distance,
            min_distance_time_s: overall.0.is_finite().then_some(overall.1),
            contacts: self.contacts.events,
            pfl: self.pfl.events,
            ssm,
            ee_error_m: ee_error,
            joint_error_max_rad: self.joint_error_max,
            max_torque_ratio: self.max_torque.0,
            perception_error_m: frames.error.summary(),
            max_repulsive_force_n: self.max_repulsive_force,
            signals: self
                .signals
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            safe_stop_s: self.safe_stop_ticks as f64 * scene.step,
            safe_stop_reasons: self.safe_stops.keys().map(|k| k.to_string()).collect(),
            safe_stop_by_reason_s: self
                .safe_stops
                .iter()
                .map(|(k, ticks)| (k.to_string(), *ticks as f64 * scene.step))
                .collect(),
            sensor_health,
            sensor_health_by_camera,
            max_torque_at: self
                .max_torque
                .1
                .map(|(j, t)| (model.joint(j).name.clone(), t)),
            timing_us: Timing {
                physics_step: times.physics.mean_us(),
                controller: times.control.mean_us(),
                sensor_frame: frames.sensing.mean_us(),
                perception_frame: frames.reading.mean_us(),
                fusion: frames.fusing.mean_us(),
                recording: times.observers.mean_us(),
            },
            expectations,
        }
    }
}
