//! What a run counts as it goes: distances, contacts, tracking errors, torques, the
//! controller's forces, stops and signals, and the time each part of the loop takes; at the
//! end, the metrics.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{DVector, Vector3};
use workcell_control::ControlOutput;
use workcell_model::{BodyId, Data, Model};
use workcell_scene::{ObjectId, Scene};
use workcell_sim::{Contact, PairDistance, Simulation};

use super::assemble::EeReference;
use super::expect;
use super::frames::FrameStats;
use super::pfl::{JointState, PflAssessment};
use super::ssm::{SsmPlan, SsmTally};
use crate::metrics::{
    ContactEvent, EeError, Metrics, PerceptionError, PflEvent, SensorHealth, SignalStats, Timing,
};

/// An obstacle, a person, the floor or a robot body: the unit distances and contacts are
/// reported for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Thing {
    Obstacle(usize),
    Person(usize),
    Floor,
    Robot(BodyId),
}

impl Thing {
    pub fn of(object: ObjectId) -> Thing {
        match object {
            ObjectId::Obstacle(i) => Thing::Obstacle(i),
            ObjectId::Person { person, .. } => Thing::Person(person),
            ObjectId::Floor => Thing::Floor,
            ObjectId::Robot(b) => Thing::Robot(b),
        }
    }

    /// The obstacle or person called `name` (names are unique across both).
    pub fn named(scene: &Scene, name: &str) -> Option<Thing> {
        let obstacle = scene.obstacles.iter().position(|o| o.name == name);
        let person = || scene.people.iter().position(|p| p.name == name);
        obstacle
            .map(Thing::Obstacle)
            .or_else(|| person().map(Thing::Person))
    }

    pub fn name(self, scene: &Scene) -> String {
        match self {
            Thing::Obstacle(i) => scene.obstacles[i].name.clone(),
            Thing::Person(i) => scene.people[i].name.clone(),
            Thing::Floor => "floor".to_string(),
            Thing::Robot(b) => scene.robot.model.bodies()[b.0].name.clone(),
        }
    }
}

/// Running sums of a timed part of the loop.
#[derive(Default)]
pub(crate) struct Stopwatch {
    total_s: f64,
    calls: u64,
}

impl Stopwatch {
    pub fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.total_s += start.elapsed().as_secs_f64();
        self.calls += 1;
        out
    }

    pub fn add(&mut self, seconds: f64) {
        self.total_s += seconds;
        self.calls += 1;
    }

    pub fn mean_us(&self) -> Option<f64> {
        (self.calls > 0).then(|| self.total_s / self.calls as f64 * 1e6)
    }
}

/// Sum and largest of a series of absolute errors.
#[derive(Default)]
pub(crate) struct ErrorStats {
    sum: f64,
    max: f64,
    count: u64,
}

impl ErrorStats {
    pub fn add(&mut self, error: f64) {
        self.sum += error;
        self.max = self.max.max(error);
        self.count += 1;
    }

    fn summary(&self) -> Option<PerceptionError> {
        (self.count > 0).then(|| PerceptionError {
            mean: self.sum / self.count as f64,
            max: self.max,
            frames: self.count,
        })
    }
}

/// One frame's health, as the camera's reader judged it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HealthSample {
    pub valid_fraction: f64,
    pub background_mismatch: f64,
    /// The fault found in this frame (`blinded`, `frozen`), if any.
    pub fault: Option<&'static str>,
    /// The largest unknown fraction over the control points (0 when not measured).
    pub unknown_max: f64,
    /// The calibration residual and the image offset (m) this frame measured.
    pub calibration: Option<(f64, f64)>,
    pub calibration_fault: bool,
}

/// A camera's health over the run.
#[derive(Debug, Default)]
pub(crate) struct HealthStats {
    frames: u64,
    /// Exposures the sensor dropped.
    pub dropped: u64,
    valid_min: f64,
    valid_sum: f64,
    mismatch_max: f64,
    unknown_max: f64,
    faults: BTreeMap<&'static str, u64>,
    residuals: Vec<f64>,
    /// The newest offset of the robot's image (m).
    offset: Option<f64>,
    calibration_fault: bool,
    /// The previous frame's exposure time and the longest gap between two frames (s).
    last_time: Option<f64>,
    longest_gap: f64,
}

impl HealthStats {
    pub fn add(&mut self, time: f64, sample: &HealthSample) {
        self.valid_min = if self.frames == 0 {
            sample.valid_fraction
        } else {
            self.valid_min.min(sample.valid_fraction)
        };
        self.frames += 1;
        self.valid_sum += sample.valid_fraction;
        self.mismatch_max = self.mismatch_max.max(sample.background_mismatch);
        self.unknown_max = self.unknown_max.max(sample.unknown_max);
        if let Some(fault) = sample.fault {
            *self.faults.entry(fault).or_insert(0) += 1;
        }
        if let Some((residual, offset)) = sample.calibration {
            self.residuals.push(residual);
            self.offset = Some(offset);
        }
        self.calibration_fault |= sample.calibration_fault;
        if let Some(last) = self.last_time {
            self.longest_gap = self.longest_gap.max(time - last);
        }
        self.last_time = Some(time);
    }

    fn summary(&self, camera: &str) -> Option<SensorHealth> {
        (self.frames > 0).then(|| {
            let mut residuals = self.residuals.clone();
            residuals.sort_by(f64::total_cmp);
            SensorHealth {
                camera: camera.to_string(),
                frames: self.frames,
                frames_dropped: self.dropped,
                longest_frame_gap_s: self.longest_gap,
                valid_fraction_min: self.valid_min,
                valid_fraction_mean: self.valid_sum / self.frames as f64,
                background_mismatch_max: self.mismatch_max,
                unknown_fraction_max: self.unknown_max,
                fault_frames: self
                    .faults
                    .iter()
                    .map(|(k, v)| (k.to_string(), *v))
                    .collect(),
                calibration_residual_m: residuals.get(residuals.len() / 2).copied(),
                calibration_offset_m: self.offset,
                calibration_fault: self.calibration_fault,
            }
        })
    }
}

/// The smallest distance seen per robot body and object, kept per entry of the tick's
/// distance list (whose order does not change from tick to tick) and merged at the end;
/// and the smallest of all, with when it was seen.
struct PairMinima {
    /// Per entry: its (body, object) and the smallest distance so far.
    entries: Vec<((BodyId, Thing), f64)>,
    /// Entries whose place in the list was taken by another pair.
    displaced: Vec<((BodyId, Thing), f64)>,
    /// The smallest distance (+∞ before any) and its time (s).
    overall: (f64, f64),
}

impl PairMinima {
    fn new() -> Self {
        PairMinima {
            entries: Vec::new(),
            displaced: Vec::new(),
            overall: (f64::INFINITY, 0.0),
        }
    }

    /// Takes in the distances of the tick at `time`.
    fn observe(&mut self, pairs: &[PairDistance], time: f64) {
        for (i, pair) in pairs.iter().enumerate() {
            if pair.distance < self.overall.0 {
                self.overall = (pair.distance, time);
            }
            let key = (pair.body, Thing::of(pair.object));
            match self.entries.get_mut(i) {
                Some((k, d)) if *k == key => *d = d.min(pair.distance),
                Some(entry) => {
                    self.displaced.push(*entry);
                    *entry = (key, pair.distance);
                }
                None => self.entries.push((key, pair.distance)),
            }
        }
    }

    /// The smallest distance per (body, object) over everything observed.
    fn by_pair(&self) -> BTreeMap<(BodyId, Thing), f64> {
        let mut minima = BTreeMap::new();
        for (key, d) in self.entries.iter().chain(&self.displaced) {
            let entry = minima.entry(*key).or_insert(f64::INFINITY);
            *entry = f64::min(*entry, *d);
        }
        minima
    }
}

/// Contact episodes: a robot body touching a thing from one tick until it lets go.
#[derive(Default)]
struct Contacts {
    events: Vec<ContactEvent>,
    /// (robot body, thing) of each event.
    keys: Vec<(BodyId, Thing)>,
    /// The pairs touching at the last tick, with their event.
    touching: BTreeMap<(BodyId, Thing), usize>,
}

impl Contacts {
    /// Takes in the step's contacts; `onsets` gets those that began at this step.
    fn observe(&mut self, sim: &Simulation, scene: &Scene, now: f64, onsets: &mut Vec<Contact>) {
        let model = &scene.robot.model;
        let mut still: BTreeMap<(BodyId, Thing), usize> = BTreeMap::new();
        for contact in sim.contacts() {
            let key = (contact.body, Thing::of(contact.other));
            if let Some(&event) = self.touching.get(&key).or(still.get(&key)) {
                self.events[event].depth_m = self.events[event].depth_m.max(contact.depth);
                still.insert(key, event);
            } else {
                onsets.push(*contact);
                self.events.push(ContactEvent {
                    time_s: now,
                    robot_link: model.bodies()[contact.body.0].name.clone(),
                    object: key.1.name(scene),
                    depth_m: contact.depth,
                });
                self.keys.push(key);
                still.insert(key, self.events.len() - 1);
            }
        }
        self.touching = still;
    }
}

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

    /// Takes in the state after a physics step: distances, contacts, joint and EE errors.
    /// Takes in the robot's state before a physics step ([`Tally::step`] scores the
    /// contacts that step begins with it).
    pub fn before_step(&mut self, sim: &Simulation) {
        self.before_step.copy_from(sim);
    }

    /// Takes in the state after a physics step.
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
        timing: (&Stopwatch, &Stopwatch, &Stopwatch),
        protective_stops: u64,
    ) -> Metrics {
        let scene = self.scene;
        let model = &scene.robot.model;
        let min_by_pair = self.pair_minima.by_pair();
        let overall = self.pair_minima.overall;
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
            &expect::Outcome {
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
        let mut min_distance = BTreeMap::new();
        for ((body, thing), d) in &min_by_pair {
            let key = format!("{}|{}", model.bodies()[body.0].name, thing.name(scene));
            let entry = min_distance.entry(key).or_insert(f64::INFINITY);
            *entry = f64::min(*entry, *d);
        }
        let sim_time_s = ticks as f64 * scene.step;
        let (physics, control, recording) = timing;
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
            sensor_health: frames
                .health
                .iter()
                .next()
                .and_then(|(&c, health)| health.summary(&scene.cameras[c].name)),
            sensor_health_by_camera: if frames.health.len() > 1 {
                frames
                    .health
                    .iter()
                    .filter_map(|(&c, health)| health.summary(&scene.cameras[c].name))
                    .collect()
            } else {
                Vec::new()
            },
            max_torque_at: self
                .max_torque
                .1
                .map(|(j, t)| (model.joint(j).name.clone(), t)),
            timing_us: Timing {
                physics_step: physics.mean_us(),
                controller: control.mean_us(),
                sensor_frame: frames.sensing.mean_us(),
                perception_frame: frames.reading.mean_us(),
                fusion: frames.fusing.mean_us(),
                recording: recording.mean_us(),
            },
            expectations,
        }
    }
}
