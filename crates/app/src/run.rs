//! The run loop (DESIGN.md, "one tick"): measured state, camera frames when due, controller,
//! physics step, metrics; then the scene's `[[expect]]` checks. Camera frames develop on a
//! worker thread while the physics steps on (see `frames`).

use std::collections::{BTreeMap, VecDeque};
use std::time::Instant;

use nalgebra::{DVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use workcell_control::{
    CartesianImpedance, ControlInput, ControlPointEstimate, Controller, EeTask, FuzzyBlend,
    GravityCompensation, ImpedanceGains, JointImpedance, JointTracking, KinematicControl,
    KinematicSettings, Method, ObstacleEstimate, ParallelSystem, Repulsion, SafeStop, Signal,
    Strategy, Transition, ZeroTorque, saturate,
};
use workcell_model::linalg::Damping;
use workcell_model::{BodyId, Data, Model};
use workcell_perception::{
    Bone, ContourRadius, ControlPoint, DistanceMode, HsvBand, KalmanSettings, Perception,
    PerceptionOutput, PerceptionSettings, SelfFilter, Stick, StickDetector, SupervisedZone,
    closest_on_segment, skeleton_into, stick_to_bones,
};
use workcell_scene::{
    AvoidanceStrategy, Check, ControllerSettings, InnerLoop, MotionScript, ObjectId, ObjectRef,
    ObstacleSource, RedundancySettings, RedundancyStrategy, RobotPart, Scene, TaskSpace,
    TransitionSettings,
};
use workcell_sensor::{CameraModel, DepthSensor};
use workcell_sim::Simulation;

use crate::frames::{Darkroom, Developed, Exposure, Reader, Seen};
use crate::metrics::{
    ContactEvent, EeError, ExpectationResult, Metrics, PerceptionError, SignalStats, Timing,
};
use crate::record::Recorder;

/// The controller a scene asks for, and the posture it holds.
pub fn controller_for(scene: &Scene) -> (Box<dyn Controller>, DVector<f64>) {
    let model = &scene.robot.model;
    let initial = scene.robot.initial_q.clone();
    match &scene.controller {
        ControllerSettings::None => (Box::new(ZeroTorque), initial),
        ControllerSettings::GravityCompensation => {
            (Box::new(GravityCompensation::new(model)), initial)
        }
        ControllerSettings::JointImpedance {
            stiffness,
            damping,
            target,
        } => {
            let target = target
                .as_ref()
                .map_or(initial, |t| DVector::from_row_slice(t));
            let controller = JointImpedance::new(
                model,
                target.clone(),
                DVector::from_row_slice(stiffness),
                damping.as_ref().map(|d| DVector::from_row_slice(d)),
            );
            (Box::new(controller), target)
        }
        ControllerSettings::CartesianImpedance {
            stiffness,
            rotational_stiffness,
            damping_ratio,
            null_stiffness,
            avoidance,
            stale_after,
            stop_stiffness,
            trajectory,
        } => {
            let gains = ImpedanceGains {
                stiffness: (*stiffness).into(),
                rotational_stiffness: (*rotational_stiffness).into(),
                damping_ratio: *damping_ratio,
                null_stiffness: *null_stiffness,
            };
            let repulsion = avoidance.enabled.then_some(Repulsion {
                max_force: avoidance.max_force,
                alpha: avoidance.alpha,
                rho: avoidance.rho,
                strategy: match avoidance.strategy {
                    AvoidanceStrategy::Distancing => Strategy::Distancing,
                    AvoidanceStrategy::Dodging => Strategy::Dodging,
                    AvoidanceStrategy::Combined { beta1, beta2 } => {
                        Strategy::Combined { beta1, beta2 }
                    }
                },
            });
            let safe_stop = SafeStop {
                stale_after: *stale_after,
                stiffness: *stop_stiffness,
            };
            let mut controller = CartesianImpedance::with_safe_stop(
                model,
                initial.clone(),
                gains,
                repulsion,
                safe_stop,
            );
            if let Some(script) = trajectory {
                controller = controller.with_reference(reference_of(script));
            }
            (Box::new(controller), initial)
        }
        ControllerSettings::RedundancyResolution(settings) => {
            let controller = kinematic_control(model, &initial, settings);
            (Box::new(controller), initial)
        }
    }
}

/// The EE reference a script gives: pose, linear and angular velocity at a time.
fn reference_of(script: &MotionScript) -> workcell_control::Reference {
    let script = script.clone();
    Box::new(move |t| {
        let v = script.velocity_at(t);
        (script.pose_at(t), v.linear, v.angular)
    })
}

fn transition_of(t: &TransitionSettings) -> Transition {
    Transition {
        threshold: t.threshold,
        inner: t.inner,
        speed: t.speed,
        max_gain: t.max_gain,
    }
}

/// A [`KinematicControl`] from `kind = "redundancy_resolution"` settings.
fn kinematic_control(
    model: &Model,
    initial: &DVector<f64>,
    settings: &RedundancySettings,
) -> KinematicControl {
    let n = model.dof();
    let method = match &settings.strategy {
        RedundancyStrategy::Tracking => Method::Tracking,
        RedundancyStrategy::GradientProjection { gain } => {
            Method::GradientProjection { gain: *gain }
        }
        RedundancyStrategy::MaciejewskiKlein(t) => Method::MaciejewskiKlein(transition_of(t)),
        RedundancyStrategy::TaskTransition(t) => Method::TaskTransition(transition_of(t)),
        RedundancyStrategy::ParallelSystem(p) => Method::ParallelSystem(ParallelSystem {
            influence: p.influence,
            close: p.close,
            max_speed: p.max_speed,
            restore_gain: p.restore_gain,
            elbow: model.joint_body(
                model
                    .joint_index(&p.elbow_joint)
                    .expect("checked by the loader"),
            ),
            blend: FuzzyBlend {
                near: p.near,
                far: p.far,
                rate: p.rate,
                near_receding: p.near_receding,
                far_approaching: p.far_approaching,
            },
            rate_filter: p.rate_filter,
        }),
    };
    let tracking = match &settings.inner_loop {
        InnerLoop::ComputedTorque { kp, kd } => JointTracking::ComputedTorque {
            kp: DVector::from_row_slice(kp),
            kd: DVector::from_row_slice(kd),
        },
        InnerLoop::JointImpedance { stiffness, damping } => {
            let damping = match damping {
                Some(d) => DVector::from_row_slice(d),
                None => {
                    let mut data = Data::new(model);
                    let mut mass = nalgebra::DMatrix::zeros(n, n);
                    model.mass_matrix(&mut data, initial, &mut mass);
                    DVector::from_fn(n, |i, _| 2.0 * (stiffness[i] * mass[(i, i)]).sqrt())
                }
            };
            JointTracking::Impedance {
                stiffness: DVector::from_row_slice(stiffness),
                damping,
            }
        }
    };
    let kinematic = KinematicSettings {
        task: match settings.task {
            TaskSpace::Position => EeTask::Position,
            TaskSpace::Planar => {
                // The plane of motion: normal to the first joint's axis at the start.
                let mut data = Data::new(model);
                model.forward_kinematics(&mut data, initial);
                let normal = model.joint_axis_world(&data, 0).0.normalize();
                let seed = if normal.x.abs() < 0.9 {
                    Vector3::x()
                } else {
                    Vector3::y()
                };
                let first = (seed - normal * normal.dot(&seed)).normalize();
                EeTask::Plane([first, normal.cross(&first)])
            }
            TaskSpace::Pose => EeTask::Pose,
        },
        task_gain: settings.task_gain,
        method,
        tracking,
        damping: Damping {
            threshold: settings.singular_threshold,
            max_damping: settings.max_damping,
        },
        limit_margin: settings.limit_margin,
        max_acceleration: settings.max_acceleration,
        soft_min: settings.soft_min,
        stale_after: (settings.obstacles != ObstacleSource::GroundTruth)
            .then_some(settings.stale_after),
    };
    KinematicControl::new(
        model,
        initial.clone(),
        kinematic,
        settings.trajectory.as_ref().map(reference_of),
    )
}

/// The perception pipeline a scene's controller needs (Cartesian impedance watches the
/// scene's perception camera), or `None`.
pub fn perception_for(scene: &Scene) -> Option<Perception> {
    let whole_arm = match &scene.controller {
        ControllerSettings::CartesianImpedance { avoidance, .. } => avoidance.whole_arm,
        ControllerSettings::RedundancyResolution(r)
            if r.obstacles == ObstacleSource::Perception =>
        {
            true
        }
        _ => return None,
    };
    let p = &scene.perception;
    let camera = scene.cameras.get(p.camera)?;
    let settings = PerceptionSettings {
        stride: p.stride,
        self_filter: SelfFilter {
            margin: p.self_filter_margin,
        },
        zone: SupervisedZone {
            diameter: p.zone_diameter,
            cluster_radius: p.cluster_radius,
            cluster_min: p.cluster_min,
        },
        kalman: KalmanSettings {
            acceleration_density: p.acceleration_density,
            measurement_std: p.measurement_std,
            ..KalmanSettings::default()
        },
        contour: if p.adaptive_contour {
            ContourRadius::Adaptive {
                base: p.contour_radius,
                horizon: p.contour_horizon,
                max: p.contour_max,
            }
        } else {
            ContourRadius::Fixed(p.contour_radius)
        },
        whole_arm,
        mode: if p.gray_area {
            DistanceMode::GrayArea
        } else {
            DistanceMode::OcclusionCases
        },
    };
    let believed = CameraModel::from_scene(camera).with_pose(camera.believed_pose);
    Some(Perception::new(&scene.robot.model, believed, settings))
}

/// Seed 000's stick detector and the camera model it believes, when the scene's controller
/// takes its obstacles from it.
pub fn stick_detector_for(scene: &Scene) -> Option<(StickDetector, CameraModel, f64)> {
    let ControllerSettings::RedundancyResolution(r) = &scene.controller else {
        return None;
    };
    if r.obstacles != ObstacleSource::Stick {
        return None;
    }
    let camera = scene.cameras.get(scene.perception.camera)?;
    let s = &scene.perception.stick;
    let detector = StickDetector {
        band: HsvBand {
            hue: (s.hue[0], s.hue[1]),
            min_saturation: s.min_saturation,
            min_value: s.min_value,
        },
        endpoint_radius: s.support_radius,
        endpoint_min_points: s.min_support,
        radius: s.radius,
        ..StickDetector::default()
    };
    let believed = CameraModel::from_scene(camera).with_pose(camera.believed_pose);
    Some((detector, believed, s.hold))
}

/// The true axis of the scene's first stick at time `t`, for the detector's accuracy.
fn true_stick(scene: &Scene, t: f64) -> Option<Stick> {
    let obstacle = scene.obstacles.iter().find(|o| o.kind == "stick")?;
    let part = obstacle.parts.first()?;
    let workcell_scene::Shape::Capsule { a, b, .. } = &part.shape else {
        return None;
    };
    let pose = obstacle.motion.pose_at(t) * part.offset;
    Some(Stick {
        a: pose * a,
        b: pose * b,
        points: 0,
    })
}

/// The controller's estimate from a stick seen at `frame_time`: its nearest point to the
/// skeleton `bones` of the measured joints `data`, or nothing when no stick was seen.
fn stick_estimate(
    data: &Data,
    bones: &[Bone],
    frame_time: f64,
    stick: Option<&Stick>,
    estimate: &mut ObstacleEstimate,
) {
    estimate.frame_time = frame_time;
    estimate.points.clear();
    if let Some((body, on_robot, on_stick, distance)) = stick.and_then(|s| stick_to_bones(bones, s))
    {
        estimate.points.push(ControlPointEstimate {
            body,
            offset: data.body_pose(body).inverse() * on_robot,
            obstacle: on_stick,
            distance,
        });
    }
}

/// The ground truth as an obstacle estimate: for every obstacle part and person part, the
/// nearest robot point (on its capsule's core segment) and the nearest point of the part.
fn ground_truth_estimate(sim: &Simulation, time: f64, estimate: &mut ObstacleEstimate) {
    let capsules = sim.model().capsules();
    estimate.frame_time = time;
    estimate.points.clear();
    let mut nearest: BTreeMap<(ObjectId, usize), &workcell_sim::PairDistance> = BTreeMap::new();
    for pair in &sim.distances().pairs {
        let entry = nearest.entry((pair.object, pair.part)).or_insert(pair);
        if pair.distance < entry.distance {
            *entry = pair;
        }
    }
    for pair in nearest.values() {
        let capsule = &capsules[pair.capsule];
        let local = sim.link_pose(pair.body).inverse() * pair.on_robot;
        estimate.points.push(ControlPointEstimate {
            body: pair.body,
            offset: closest_on_segment(&local, &capsule.a, &capsule.b),
            obstacle: pair.on_object,
            distance: pair.distance,
        });
    }
}

/// The controller's view of a perception output.
fn estimate_of(output: &PerceptionOutput) -> ObstacleEstimate {
    ObstacleEstimate {
        frame_time: output.frame_time,
        points: output
            .points
            .iter()
            .map(|p| ControlPointEstimate {
                body: p.control_point.body,
                offset: p.control_point.offset,
                obstacle: p.obstacle,
                distance: p.distance.distance,
            })
            .collect(),
    }
}

/// An obstacle or a person (the unit distances and contacts are reported for).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Thing {
    Obstacle(usize),
    Person(usize),
    Floor,
    Robot(BodyId),
}

impl Thing {
    fn of(object: ObjectId) -> Thing {
        match object {
            ObjectId::Obstacle(i) => Thing::Obstacle(i),
            ObjectId::Person { person, .. } => Thing::Person(person),
            ObjectId::Floor => Thing::Floor,
            ObjectId::Robot(b) => Thing::Robot(b),
        }
    }

    fn name(self, scene: &Scene) -> String {
        match self {
            Thing::Obstacle(i) => scene.obstacles[i].name.clone(),
            Thing::Person(i) => scene.people[i].name.clone(),
            Thing::Floor => "floor".to_string(),
            Thing::Robot(b) => scene.robot.model.bodies()[b.0].name.clone(),
        }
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

impl Default for PairMinima {
    fn default() -> Self {
        PairMinima {
            entries: Vec::new(),
            displaced: Vec::new(),
            overall: (f64::INFINITY, 0.0),
        }
    }
}

impl PairMinima {
    /// Takes in the distances of the tick at `time`.
    fn observe(&mut self, pairs: &[workcell_sim::PairDistance], time: f64) {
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

/// A stream seed derived from the scene seed and a consumer's name (SplitMix64 of both).
fn stream_seed(seed: u64, consumer: &str) -> u64 {
    let mut x = consumer.bytes().fold(seed ^ 0x9e37_79b9_7f4a_7c15, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    });
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Running sums of a timed part of the loop.
#[derive(Default)]
struct Stopwatch {
    total_s: f64,
    calls: u64,
}

impl Stopwatch {
    fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.total_s += start.elapsed().as_secs_f64();
        self.calls += 1;
        out
    }

    fn add(&mut self, seconds: f64) {
        self.total_s += seconds;
        self.calls += 1;
    }

    fn mean_us(&self) -> Option<f64> {
        (self.calls > 0).then(|| self.total_s / self.calls as f64 * 1e6)
    }
}

/// What the loop keeps of developed frames: counts, timings, accuracy figures, and the
/// readers' outputs on their way to the controller.
struct FrameOutputs<'s> {
    scene: &'s Scene,
    recorder: Option<&'s Recorder>,
    /// Record depth images no more often than every this many ticks.
    depth_every: Option<u64>,
    next_depth: Vec<u64>,
    /// Perception's EE control point, whose estimate is compared with the ground truth.
    ee_point: Option<ControlPoint>,
    /// How long a missed stick keeps its last detection (s).
    stick_hold: f64,
    camera_frames: u64,
    sensing: Stopwatch,
    perceiving: Stopwatch,
    /// Sum and largest absolute error of the EE distance estimate, and frames compared.
    perception_error: (f64, f64, u64),
    /// Perception estimates with the tick they are due at.
    in_flight: VecDeque<(u64, ObstacleEstimate)>,
    /// Detected sticks with their due tick and exposure time.
    sticks_in_flight: VecDeque<(u64, f64, Option<Stick>)>,
    last_stick_seen: Option<(f64, Stick)>,
}

impl FrameOutputs<'_> {
    /// Takes in the frame `darkroom` develops, if it is due at `tick` (any frame with
    /// `force`), and makes the darkroom idle again. A recording error names the tick of the
    /// frame's exposure.
    fn collect<'scope, 'a: 'scope>(
        &mut self,
        darkroom: &mut Darkroom<'scope, 'a>,
        tick: u64,
        force: bool,
        recording: &mut Stopwatch,
    ) -> Result<(), RunError> {
        if let Some(mut done) = darkroom.collect(tick, force) {
            let exposed = done.exposure.tick;
            self.take(&mut done, recording)
                .map_err(|message| RunError::Failed {
                    tick: exposed,
                    message,
                })?;
            darkroom.give_back(done.frame, done.reader);
        }
        Ok(())
    }

    /// Takes in a developed frame: counts and records it, scores its reader's output and
    /// queues that for the controller.
    fn take(&mut self, developed: &mut Developed, recording: &mut Stopwatch) -> Result<(), String> {
        let exposure = &developed.exposure;
        let (c, time) = (exposure.camera, exposure.time);
        self.sensing.add(developed.sensor_s);
        if let Some(seconds) = developed.reader_s {
            self.perceiving.add(seconds);
        }
        if !developed.captured {
            return Ok(());
        }
        self.camera_frames += 1;
        match &developed.seen {
            Seen::Nothing => {}
            Seen::Perception(output) => {
                // Accuracy: the EE's estimated distance (the direct one, before any safety
                // contour) against the ground truth from the same EE point at exposure.
                if let Some(ee) = output
                    .points
                    .iter()
                    .find(|p| Some(p.control_point) == self.ee_point)
                    && let Some(truth) = exposure.ee_truth
                {
                    let error = (ee.distance.direct - truth).abs();
                    self.perception_error.0 += error;
                    self.perception_error.1 = self.perception_error.1.max(error);
                    self.perception_error.2 += 1;
                }
                if let Some(recorder) = self.recorder {
                    recording.time(|| recorder.log_perception(time, output))?;
                }
                self.in_flight
                    .push_back((exposure.due, estimate_of(output)));
            }
            Seen::Stick(detected) => {
                // Accuracy: the skeleton distance of the detected stick against the true
                // stick's, both at the joints measured at exposure.
                let bones = &exposure.bones;
                if let (Some(seen), Some(truth)) = (detected, true_stick(self.scene, time))
                    && let (Some(a), Some(b)) =
                        (stick_to_bones(bones, seen), stick_to_bones(bones, &truth))
                {
                    let error = (a.3 - b.3).abs();
                    self.perception_error.0 += error;
                    self.perception_error.1 = self.perception_error.1.max(error);
                    self.perception_error.2 += 1;
                }
                // A missed frame reuses the last detection for `stick_hold` seconds.
                let stick = match detected {
                    Some(s) => {
                        self.last_stick_seen = Some((time, *s));
                        Some(*s)
                    }
                    None => self
                        .last_stick_seen
                        .filter(|(seen, _)| time - seen <= self.stick_hold)
                        .map(|(_, s)| s),
                };
                if let Some(recorder) = self.recorder {
                    recording.time(|| recorder.log_stick(time, stick.as_ref()))?;
                }
                self.sticks_in_flight.push_back((exposure.due, time, stick));
            }
        }
        if let (Some(recorder), Some(interval), Some(png)) =
            (self.recorder, self.depth_every, developed.depth_png.take())
        {
            let png = png?;
            recording.time(|| recorder.log_encoded_frame(c, time, &developed.frame, png))?;
            self.next_depth[c] = exposure.tick + interval;
        }
        Ok(())
    }

    /// Whether camera `c`'s frame exposed at `tick` goes into the recording.
    fn records_depth(&self, c: usize, tick: u64) -> bool {
        self.recorder.is_some() && self.depth_every.is_some() && tick >= self.next_depth[c]
    }
}

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("tick {tick}: {message}")]
    Failed { tick: u64, message: String },
}

/// Watches a run from outside: progress reports and requests to stop early.
pub trait Observer {
    /// Called after every tick with the ticks done so far.
    fn after_tick(&mut self, _ticks_done: u64) {}
    /// Called after every tick with the controller's signals and the simulated time they
    /// were computed at (the tick's start).
    fn signals(&mut self, _time: f64, _signals: &[Signal]) {}
    /// True when the run should end after the current tick (e.g. on Ctrl-C).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct Unobserved;

impl Observer for Unobserved {}

/// Runs `scene` to its end and returns its metrics (with the `[[expect]]` results),
/// logging to `recorder` at the scene's `[record]` rates when there is one.
pub fn run_scene(scene: &Scene, recorder: Option<&Recorder>) -> Result<Metrics, RunError> {
    run_scene_observed(scene, recorder, &mut Unobserved)
}

/// [`run_scene`], reporting to `observer` after every tick and ending early when it asks;
/// the metrics of an early end cover the ticks that ran and say `completed: false`.
pub fn run_scene_observed(
    scene: &Scene,
    recorder: Option<&Recorder>,
    observer: &mut dyn Observer,
) -> Result<Metrics, RunError> {
    let wall = Instant::now();
    let model: &Model = &scene.robot.model;
    let n = model.dof();
    let mut sim = Simulation::new(scene);
    let (mut controller, target) = controller_for(scene);
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &target);
    let target_ee: Vector3<f64> = model.ee_pose(&data).translation.vector;
    // A scripted EE reference moves the target the EE error is measured against.
    let ee_trajectory = match &scene.controller {
        ControllerSettings::CartesianImpedance {
            trajectory: Some(script),
            ..
        } => Some(script),
        ControllerSettings::RedundancyResolution(r) => r.trajectory.as_ref(),
        _ => None,
    };
    let ground_truth = matches!(
        &scene.controller,
        ControllerSettings::RedundancyResolution(r) if r.obstacles == ObstacleSource::GroundTruth
    );
    let ee_body = model.frame(model.ee_frame()).body;

    let noise = scene.robot.encoder_noise;
    let mut encoder = ChaCha8Rng::seed_from_u64(stream_seed(scene.seed, "encoder"));
    let position_noise = Normal::new(0.0, noise.position_std).expect("checked by the loader");
    let velocity_noise = Normal::new(0.0, noise.velocity_std).expect("checked by the loader");

    let sensors: Vec<DepthSensor> = scene
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| DepthSensor::from_scene(c, scene.seed, i))
        .collect();
    // Frame k of a camera is exposed at tick ⌊k / (rate · step)⌋.
    let frame_tick = |camera: usize, k: u64| {
        (k as f64 / (scene.cameras[camera].rate_hz * scene.step)).floor() as u64
    };
    let mut next_frame = vec![0u64; sensors.len()];
    // Perception runs on a frame when it is exposed (with the joint angles measured then);
    // its output reaches the controller `latency_ticks` later.
    let mut perception = perception_for(scene);
    let stick_detector = stick_detector_for(scene);
    let mut stick_data = Data::new(model);
    let mut bones: Vec<Bone> = Vec::new();
    let perception_camera = scene.perception.camera;
    let mut latest_stick: Option<(f64, Option<Stick>)> = None;
    let mut latest: Option<ObstacleEstimate> = None;

    let (mut physics, mut control, mut recording) = (
        Stopwatch::default(),
        Stopwatch::default(),
        Stopwatch::default(),
    );
    // Record every `record_every` ticks; depth images no more often than `depth_every`.
    let every =
        |rate: f64| (rate > 0.0).then(|| ((1.0 / (rate * scene.step)).round() as u64).max(1));
    let record_every = every(scene.record.rate_hz);
    let mut frames = FrameOutputs {
        scene,
        recorder,
        depth_every: every(scene.record.depth_rate_hz),
        next_depth: vec![0; sensors.len()],
        ee_point: perception.as_ref().map(|p| p.control_points()[0]),
        stick_hold: stick_detector.as_ref().map_or(0.0, |s| s.2),
        camera_frames: 0,
        sensing: Stopwatch::default(),
        perceiving: Stopwatch::default(),
        perception_error: (0.0, 0.0, 0),
        in_flight: VecDeque::new(),
        sticks_in_flight: VecDeque::new(),
        last_stick_seen: None,
    };
    let failed = |tick: u64| move |message: String| RunError::Failed { tick, message };
    let mut q_measured = DVector::zeros(n);
    let mut qd_measured = DVector::zeros(n);
    let mut tau = DVector::zeros(n);
    let mut max_torque = (0.0, None);
    let mut pair_minima = PairMinima::default();
    let mut contacts: Vec<ContactEvent> = Vec::new();
    // (robot body, object) of each contact event.
    let mut contact_keys: Vec<(BodyId, Thing)> = Vec::new();
    let mut touching: BTreeMap<(BodyId, Thing), usize> = BTreeMap::new();
    let (mut ee_max, mut ee_sum_sq, mut ee_last) = (0.0f64, 0.0f64, 0.0f64);
    let mut ee_offset = Vector3::zeros();
    let mut joint_error_max: f64 = 0.0;
    let mut ticks_done = 0;
    let mut safe_stop_ticks = 0u64;
    let mut max_repulsive_force: f64 = 0.0;
    let mut signal_stats: BTreeMap<&'static str, SignalStats> = BTreeMap::new();
    let mut safe_stops: BTreeMap<&'static str, u64> = BTreeMap::new();

    // Frames develop on worker threads of this scope while the loop steps on.
    std::thread::scope(|scope| -> Result<(), RunError> {
        let mut darkrooms: Vec<Darkroom> = (0..sensors.len())
            .map(|c| {
                let reader = match (&stick_detector, c == perception_camera) {
                    (_, false) => Reader::Nobody,
                    (Some((detector, camera, _)), true) => Reader::Stick(detector, camera),
                    (None, true) => perception
                        .take()
                        .map_or(Reader::Nobody, |p| Reader::Perception(Box::new(p))),
                };
                Darkroom::new(reader)
            })
            .collect();
        for tick in 0..scene.ticks {
            let time = scene.time_of(tick);
            for i in 0..n {
                q_measured[i] = sim.q()[i] + position_noise.sample(&mut encoder);
                qd_measured[i] = sim.qd()[i] + velocity_noise.sample(&mut encoder);
            }
            // The skeleton at the measured joints, for the stick detector's distances.
            if stick_detector.is_some() {
                model.forward_kinematics(&mut stick_data, &q_measured);
                skeleton_into(model, &stick_data, &mut bones);
            }
            for (c, sensor) in sensors.iter().enumerate() {
                if frame_tick(c, next_frame[c]) != tick {
                    continue;
                }
                // The camera's previous frame is finished first: its buffers are reused.
                frames.collect(&mut darkrooms[c], tick, true, &mut recording)?;
                let read = darkrooms[c].has_reader();
                // The ground truth perception's EE estimate is scored against, taken now.
                let ee_truth = frames.ee_point.filter(|_| read).and_then(|p| {
                    let point = sim.link_pose(p.body) * p.offset;
                    sim.obstacle_distance(&point).map(|(d, _)| d)
                });
                let exposure = Exposure {
                    camera: c,
                    tick,
                    time,
                    due: if read {
                        tick + scene.cameras[c].latency_ticks
                    } else {
                        u64::MAX
                    },
                    ee_truth,
                    record_depth: frames.records_depth(c, tick),
                    bones: if stick_detector.is_some() {
                        bones.clone()
                    } else {
                        Vec::new()
                    },
                };
                darkrooms[c].expose(
                    scope,
                    sensor,
                    sim.snapshot(),
                    next_frame[c],
                    &q_measured,
                    exposure,
                );
                next_frame[c] += 1;
            }
            // Outputs due now (with no latency, the frame just exposed).
            for darkroom in &mut darkrooms {
                frames.collect(darkroom, tick, false, &mut recording)?;
            }
            while frames
                .in_flight
                .front()
                .is_some_and(|(due, _)| *due <= tick)
            {
                latest = frames.in_flight.pop_front().map(|(_, estimate)| estimate);
            }
            if ground_truth {
                ground_truth_estimate(&sim, time, latest.get_or_insert_with(Default::default));
            }
            while frames
                .sticks_in_flight
                .front()
                .is_some_and(|(due, _, _)| *due <= tick)
            {
                latest_stick = frames
                    .sticks_in_flight
                    .pop_front()
                    .map(|(_, t, stick)| (t, stick));
            }
            if let Some((frame_time, stick)) = &latest_stick {
                stick_estimate(
                    &stick_data,
                    &bones,
                    *frame_time,
                    stick.as_ref(),
                    latest.get_or_insert_with(Default::default),
                );
            }
            let input = ControlInput {
                tick,
                time,
                q: &q_measured,
                qd: &qd_measured,
                obstacles: latest.as_ref(),
            };
            control
                .time(|| controller.torques(&input, &mut tau))
                .map_err(|e| RunError::Failed {
                    tick,
                    message: format!("controller {}: {e}", controller.name()),
                })?;
            for applied in controller.applied_forces() {
                max_repulsive_force = max_repulsive_force.max(applied.force.norm());
            }
            if let Some(reason) = controller.safe_stop() {
                safe_stop_ticks += 1;
                *safe_stops.entry(reason.as_str()).or_insert(0) += 1;
            }
            let saturation = saturate(model, &mut tau);
            if saturation.0 > max_torque.0 {
                max_torque = (saturation.0, saturation.1.map(|j| (j, time)));
            }
            physics
                .time(|| sim.step(&tau))
                .map_err(|e| RunError::Failed {
                    tick,
                    message: e.to_string(),
                })?;

            // Metrics at the new tick.
            let now = sim.time();
            pair_minima.observe(&sim.distances().pairs, now);
            let mut still: BTreeMap<(BodyId, Thing), usize> = BTreeMap::new();
            for contact in sim.contacts() {
                let key = (contact.body, Thing::of(contact.other));
                if let Some(&event) = touching.get(&key).or(still.get(&key)) {
                    contacts[event].depth_m = contacts[event].depth_m.max(contact.depth);
                    still.insert(key, event);
                } else {
                    contacts.push(ContactEvent {
                        time_s: now,
                        robot_link: model.bodies()[contact.body.0].name.clone(),
                        object: key.1.name(scene),
                        depth_m: contact.depth,
                    });
                    contact_keys.push(key);
                    still.insert(key, contacts.len() - 1);
                }
            }
            touching = still;
            joint_error_max = joint_error_max.max((sim.q() - &target).amax());
            model.forward_kinematics(&mut data, sim.q());
            let reference = ee_trajectory.map_or(target_ee, |s| s.pose_at(now).translation.vector);
            ee_offset = model.ee_pose(&data).translation.vector - reference;
            ee_last = ee_offset.norm();
            ee_max = ee_max.max(ee_last);
            ee_sum_sq += ee_last * ee_last;
            if let (Some(recorder), Some(interval)) = (recorder, record_every)
                && sim.tick().is_multiple_of(interval)
            {
                recording
                    .time(|| recorder.log_state(&sim, &tau, ee_last, controller.as_ref()))
                    .map_err(failed(tick))?;
            }
            for s in controller.signals() {
                let stats = signal_stats.entry(s.name).or_insert(SignalStats {
                    min: s.value,
                    max: s.value,
                    last: s.value,
                });
                stats.min = stats.min.min(s.value);
                stats.max = stats.max.max(s.value);
                stats.last = s.value;
            }
            ticks_done = tick + 1;
            observer.signals(time, controller.signals());
            observer.after_tick(ticks_done);
            if observer.stop_requested() {
                break;
            }
        }
        // Frames still developing when the run ends are counted and recorded too.
        for darkroom in &mut darkrooms {
            frames.collect(darkroom, ticks_done, true, &mut recording)?;
        }
        Ok(())
    })?;

    let min_by_pair = pair_minima.by_pair();
    let overall = pair_minima.overall;
    let wall_time_s = wall.elapsed().as_secs_f64();
    let max_torque_ratio = max_torque.0;
    let sim_time_s = ticks_done as f64 * scene.step;
    let part_matches = |part: &RobotPart, body: BodyId| match part {
        RobotPart::Robot => true,
        RobotPart::EndEffector => body == ee_body,
        RobotPart::Link(link) => model.body_of_link(link) == Some(body),
    };
    // `any` means any obstacle or person for distances, and anything at all for contacts.
    let object_matches = |object: &ObjectRef, thing: Thing| match object {
        ObjectRef::Any => true,
        ObjectRef::Named(name) => thing_named(scene, name) == Some(thing),
    };
    let expectations = scene
        .expectations
        .iter()
        .map(|e| {
            let (passed, value, bound) = match &e.check {
                Check::MinDistance {
                    part,
                    object,
                    at_least,
                    at_most,
                } => {
                    let value = min_by_pair
                        .iter()
                        .filter(|((b, t), _)| part_matches(part, *b) && object_matches(object, *t))
                        .map(|(_, d)| *d)
                        .fold(f64::INFINITY, f64::min);
                    let ok =
                        at_least.is_none_or(|l| value >= l) && at_most.is_none_or(|m| value <= m);
                    (ok, value, at_least.or(*at_most).unwrap_or(f64::NAN))
                }
                Check::NoContact { part, object } => {
                    let count = contact_keys
                        .iter()
                        .filter(|(b, t)| part_matches(part, *b) && object_matches(object, *t))
                        .count();
                    (count == 0, count as f64, 0.0)
                }
                Check::FinalEeError { at_most } => (ee_last <= *at_most, ee_last, *at_most),
                Check::MaxEeError { at_most } => (ee_max <= *at_most, ee_max, *at_most),
                Check::MaxTorqueRatio { at_most } => {
                    (max_torque_ratio <= *at_most, max_torque_ratio, *at_most)
                }
            };
            ExpectationResult {
                name: e.name.clone(),
                passed,
                value,
                bound,
            }
        })
        .collect();

    let mut min_distance = BTreeMap::new();
    for ((body, thing), d) in &min_by_pair {
        let key = format!("{}|{}", model.bodies()[body.0].name, thing.name(scene));
        let entry = min_distance.entry(key).or_insert(f64::INFINITY);
        *entry = f64::min(*entry, *d);
    }
    Ok(Metrics {
        scene: scene.name.clone(),
        seed: scene.seed,
        completed: ticks_done == scene.ticks,
        sim_time_s,
        wall_time_s,
        real_time_factor: sim_time_s / wall_time_s,
        ticks: ticks_done,
        camera_frames: frames.camera_frames,
        min_distance_overall_m: overall.0.is_finite().then_some(overall.0),
        min_distance_m: min_distance,
        min_distance_time_s: overall.0.is_finite().then_some(overall.1),
        contacts,
        ee_error_m: EeError {
            max: ee_max,
            rms: (ee_sum_sq / ticks_done.max(1) as f64).sqrt(),
            last: ee_last,
            last_offset: ee_offset.into(),
        },
        joint_error_max_rad: joint_error_max,
        max_torque_ratio,
        perception_error_m: (frames.perception_error.2 > 0).then(|| PerceptionError {
            mean: frames.perception_error.0 / frames.perception_error.2 as f64,
            max: frames.perception_error.1,
            frames: frames.perception_error.2,
        }),
        max_repulsive_force_n: max_repulsive_force,
        signals: signal_stats
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        safe_stop_s: safe_stop_ticks as f64 * scene.step,
        safe_stop_reasons: safe_stops.keys().map(|k| k.to_string()).collect(),
        max_torque_at: max_torque.1.map(|(j, t)| (model.joint(j).name.clone(), t)),
        timing_us: Timing {
            physics_step: physics.mean_us(),
            controller: control.mean_us(),
            sensor_frame: frames.sensing.mean_us(),
            perception_frame: frames.perceiving.mean_us(),
            recording: recording.mean_us(),
        },
        expectations,
    })
}

/// The obstacle or person called `name` (names are unique across both).
fn thing_named(scene: &Scene, name: &str) -> Option<Thing> {
    scene
        .obstacles
        .iter()
        .position(|o| o.name == name)
        .map(Thing::Obstacle)
        .or_else(|| {
            scene
                .people
                .iter()
                .position(|p| p.name == name)
                .map(Thing::Person)
        })
}
