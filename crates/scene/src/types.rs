//! The validated, typed scene.

use std::path::PathBuf;

use nalgebra::{DVector, Point3, UnitQuaternion, Vector3};
use workcell_model::{Data, Model, Pose};

use crate::motion::MotionScript;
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

/// The robot: its model mounted at the base pose, initial state and encoder noise.
#[derive(Debug, Clone)]
pub struct RobotSetup {
    /// The `model` key as written (a robot name or a path).
    pub model_ref: String,
    /// The loaded model, mounted at the scene's base pose.
    pub model: Model,
    pub initial_q: DVector<f64>,
    pub initial_qd: DVector<f64>,
    /// Passive joint effects simulated by the physics engine.
    pub joint_dynamics: JointDynamics,
    pub encoder_noise: EncoderNoise,
    /// What stands for the links' collision geometry in the physics engine and the
    /// ground-truth distances.
    pub collision: RobotCollision,
    /// What the depth cameras see of the links.
    pub seen_as: RobotSurface,
    /// The model's visual meshes, read once when the scene loads: the recording shows them,
    /// and the depth cameras see them with `seen_as = "meshes"`.
    pub visual_meshes: Vec<VisualMesh>,
}

/// A visual mesh of the robot, read from its file.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualMesh {
    /// Its index in `Model::visuals`.
    pub visual: usize,
    pub body: workcell_model::BodyId,
    /// Vertices in the body frame.
    pub mesh: std::sync::Arc<workcell_model::TriangleMesh>,
    /// RGBA in 0..1, when the URDF gives one.
    pub rgba: Option<[f64; 4]>,
}

/// `[robot] seen_as`: the surface of the links the depth cameras render.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RobotSurface {
    /// The collision capsules (the default).
    #[default]
    Capsules,
    /// The links' visual meshes (a link without one is seen as its capsules).
    Meshes,
}

/// `[robot] collision`: the shapes the physics engine and the ground-truth distances use for
/// the links (perception, the controllers and the camera always use the capsules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RobotCollision {
    /// The covering capsules of every collision element (the default).
    #[default]
    Capsules,
    /// The convex hull of each collision box, cylinder and mesh; capsules and spheres as
    /// they are.
    Convex,
}

impl RobotCollision {
    /// The scene file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            RobotCollision::Capsules => "capsules",
            RobotCollision::Convex => "convex",
        }
    }
}

/// Passive per-joint effects the simulated robot has and the controller's model does not
/// (one entry per joint; all zero means an ideal arm).
#[derive(Debug, Clone, PartialEq)]
pub struct JointDynamics {
    /// Viscous damping (N·m·s/rad or N·s/m).
    pub damping: DVector<f64>,
    /// Coulomb friction: the largest torque (N·m or N) friction can exert.
    pub friction: DVector<f64>,
    /// Reflected rotor inertia added to the joint's diagonal of the mass matrix (kg·m²).
    pub rotor_inertia: DVector<f64>,
}

impl RobotSetup {
    /// The EE position and orientation at the initial posture (where a scripted EE
    /// trajectory starts from).
    pub fn ee_start(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let mut data = Data::new(&self.model);
        self.model.forward_kinematics(&mut data, &self.initial_q);
        let ee = self.model.ee_pose(&data);
        (
            ee.translation.vector,
            UnitQuaternion::from_rotation_matrix(&ee.rotation),
        )
    }
}

impl JointDynamics {
    /// Reflected rotor inertia when the scene gives none (the URDF has no such value).
    pub const DEFAULT_ROTOR_INERTIA: f64 = 0.0;

    /// No damping, friction or rotor inertia on any of `n` joints.
    pub fn ideal(n: usize) -> Self {
        JointDynamics {
            damping: DVector::zeros(n),
            friction: DVector::zeros(n),
            rotor_inertia: DVector::zeros(n),
        }
    }
}

/// Gaussian noise on the measured joint state (standard deviations; 0 = exact).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EncoderNoise {
    pub position_std: f64,
    pub velocity_std: f64,
}

/// Pinhole intrinsics and optional radial distortion k₁, k₂, k₃.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub distortion: [f64; 3],
}

impl Intrinsics {
    /// The most pixels a camera may have (2048 × 2048; the Kinect V2 has 217 088).
    pub const MAX_PIXELS: u64 = 2048 * 2048;

    /// The Kinect V2 depth camera: 512 × 424, f = 365.456, c = (254.878, 205.395).
    pub const KINECT_V2: Intrinsics = Intrinsics {
        width: 512,
        height: 424,
        fx: 365.456,
        fy: 365.456,
        cx: 254.878,
        cy: 205.395,
        distortion: [0.0; 3],
    };
}

/// Which sensor effects a camera simulates, and their parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSettings {
    /// Axial (depth) Gaussian noise σ_z(z, θ).
    pub axial: bool,
    /// Lateral jitter of the ray, standard deviation in mm.
    pub lateral_mm: f64,
    /// Mixed depths at discontinuities.
    pub flying_pixels: bool,
    /// Drop pixels whose 3×3 neighbourhood jumps by more than `edge_threshold_m`.
    pub edge_filter: bool,
    pub edge_threshold_m: f64,
    /// Constant depth offset in metres.
    pub offset_m: f64,
    /// Probability that a pixel has no reading.
    pub pixel_dropout: f64,
    /// Probability that a whole frame is lost.
    pub frame_drop: f64,
    /// No reading beyond this incidence angle (degrees).
    pub grazing_limit_deg: f64,
    /// No reading on surfaces less reflective than this.
    pub min_reflectivity: f64,
    /// Round depths to whole millimetres.
    pub quantize: bool,
}

impl NoiseSettings {
    /// These settings with every effect that varies or biases a reading off (no noise,
    /// jitter, flying pixels, edge filter, offset, dropout, frame drops or millimetre
    /// steps); the cut-offs (range, grazing, reflectivity) stay.
    pub fn without_noise(self) -> NoiseSettings {
        NoiseSettings {
            axial: false,
            lateral_mm: 0.0,
            flying_pixels: false,
            edge_filter: false,
            offset_m: 0.0,
            pixel_dropout: 0.0,
            frame_drop: 0.0,
            quantize: false,
            ..self
        }
    }
}

impl Default for NoiseSettings {
    fn default() -> Self {
        NoiseSettings {
            axial: true,
            lateral_mm: 1.6,
            flying_pixels: true,
            edge_filter: false,
            edge_threshold_m: 0.05,
            offset_m: 0.0,
            pixel_dropout: 0.0,
            frame_drop: 0.0,
            grazing_limit_deg: 80.0,
            min_reflectivity: 0.05,
            quantize: true,
        }
    }
}

/// A depth camera in the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub name: String,
    pub intrinsics: Intrinsics,
    /// Pose of the optical frame (x right, y down, z forward) in the world.
    pub pose: Pose,
    /// Pose the perception believes (differs from `pose` by the calibration error).
    pub believed_pose: Pose,
    pub rate_hz: f64,
    /// Delay between exposure and delivery, in ticks.
    pub latency_ticks: u64,
    /// Valid depth range (m).
    pub range: (f64, f64),
    pub noise: NoiseSettings,
    /// Faults scheduled during the run (`[[camera.fault]]`).
    pub faults: Vec<CameraFault>,
}

/// A camera fault over an interval of simulated time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFault {
    pub kind: CameraFaultKind,
    /// Start and end (s); frames exposed in [start, end) are affected.
    pub start: f64,
    pub end: f64,
}

/// What a camera fault does to the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFaultKind {
    /// The lens is covered: no pixel gives a reading.
    Covered,
    /// The camera keeps sending the last frame it took before the fault.
    Frozen,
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

impl Camera {
    /// The fault affecting a frame exposed at `time`, if any.
    pub fn fault_at(&self, time: f64) -> Option<CameraFaultKind> {
        self.faults
            .iter()
            .find(|f| f.start <= time && time < f.end)
            .map(|f| f.kind)
    }

    /// The longest age (s) of a camera's newest frame in normal operation: two frame
    /// intervals (one frame may be lost) plus the latency, at least 0.2 s. The default of
    /// the controllers' `stale_after`.
    pub fn stale_limit(&self, step: f64) -> f64 {
        (2.0 / self.rate_hz + self.latency_ticks as f64 * step).max(Self::MIN_STALE_LIMIT)
    }

    /// The least [`Camera::stale_limit`] (s).
    pub const MIN_STALE_LIMIT: f64 = 0.2;

    /// Frames per second (the Kinect V2's depth stream).
    pub const DEFAULT_RATE_HZ: f64 = 30.0;
    /// Exposure to delivery, in ticks.
    pub const DEFAULT_LATENCY_TICKS: u64 = 0;
    /// Valid depth range (m): the Kinect V2's.
    pub const DEFAULT_RANGE: (f64, f64) = (0.5, 4.5);
    /// The world direction `look_at` keeps up in the image.
    pub const DEFAULT_UP: [f64; 3] = [0.0, 0.0, 1.0];
}

/// A primitive shape in its own frame. Capsules and cylinders are given by their axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Box {
        half_extents: Vector3<f64>,
    },
    Sphere {
        radius: f64,
    },
    /// A sphere-swept segment from `a` to `b`.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    /// A cylinder along the local z axis, centred on the origin.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
}

impl Shape {
    /// The radius of a `stick` when none is given (m): the sticks of Wang et al. (seed 000).
    pub const DEFAULT_STICK_RADIUS: f64 = 0.015;
}

/// One part of an obstacle, posed in the obstacle's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapePart {
    pub offset: Pose,
    pub shape: Shape,
}

impl ShapePart {
    /// The wall thickness of a `container` when none is given (m).
    pub const DEFAULT_CONTAINER_WALL: f64 = 0.01;

    /// A shape in the obstacle's frame.
    pub fn at_origin(shape: Shape) -> Self {
        ShapePart {
            offset: Pose::identity(),
            shape,
        }
    }

    /// An open box: a floor and four walls of thickness `wall` around an inner space of
    /// `inner` (x, y, z), open at +z. The frame's origin is the centre of the outer bottom
    /// face.
    pub fn container(inner: Vector3<f64>, wall: f64) -> Vec<ShapePart> {
        let part = |x: f64, y: f64, z: f64, hx: f64, hy: f64, hz: f64| ShapePart {
            offset: Pose::translation(x, y, z),
            shape: Shape::Box {
                half_extents: Vector3::new(hx, hy, hz),
            },
        };
        let (hx, hy, h) = (inner.x / 2.0, inner.y / 2.0, inner.z);
        let w = wall;
        let wall_z = w + h / 2.0;
        vec![
            part(0.0, 0.0, w / 2.0, hx + w, hy + w, w / 2.0),
            part(hx + w / 2.0, 0.0, wall_z, w / 2.0, hy + w, h / 2.0),
            part(-hx - w / 2.0, 0.0, wall_z, w / 2.0, hy + w, h / 2.0),
            part(0.0, hy + w / 2.0, wall_z, hx, w / 2.0, h / 2.0),
            part(0.0, -hy - w / 2.0, wall_z, hx, w / 2.0, h / 2.0),
        ]
    }
}

/// The `shape` of an obstacle, as the file names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeKind {
    Box,
    Sphere,
    Capsule,
    /// A capsule with a default radius, which the stick detector looks for.
    Stick,
    Cylinder,
    /// An open box: a floor and four walls.
    Container,
    /// Parts of the other kinds (but containers).
    Compound,
}

impl ShapeKind {
    /// Every kind, in the order the format lists them.
    pub const ALL: [ShapeKind; 7] = [
        ShapeKind::Box,
        ShapeKind::Sphere,
        ShapeKind::Capsule,
        ShapeKind::Stick,
        ShapeKind::Cylinder,
        ShapeKind::Container,
        ShapeKind::Compound,
    ];

    /// The scene file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Box => "box",
            ShapeKind::Sphere => "sphere",
            ShapeKind::Capsule => "capsule",
            ShapeKind::Stick => "stick",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Container => "container",
            ShapeKind::Compound => "compound",
        }
    }
}

/// A rigid object that moves as scripted (or stands still).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    pub name: String,
    /// What the `shape` key said.
    pub kind: ShapeKind,
    pub parts: Vec<ShapePart>,
    pub colour: [f64; 3],
    /// Fraction of infrared light returned, 0..1 (low values give no depth reading).
    pub reflectivity: f64,
    pub motion: MotionScript,
    /// Part of the static cell (`static = true`): perception's declared background.
    pub is_static: bool,
}

impl Obstacle {
    /// A neutral grey.
    pub const DEFAULT_COLOUR: [f64; 3] = [0.6, 0.6, 0.6];
    pub const DEFAULT_REFLECTIVITY: f64 = 0.5;
}

/// Controller settings by kind. Later kinds add variants.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSettings {
    /// No torque at all: the arm falls under gravity.
    None,
    /// Torques that cancel gravity and nothing else.
    GravityCompensation,
    /// Joint-space impedance around a target posture with gravity compensation.
    JointImpedance {
        /// N·m/rad per joint.
        stiffness: Vec<f64>,
        /// N·m·s/rad per joint; `None` means critically damped from the mass matrix.
        damping: Option<Vec<f64>>,
        /// Target posture; `None` means the initial posture.
        target: Option<Vec<f64>>,
    },
    /// Cartesian impedance holding the initial EE pose, with optional repulsion (the
    /// controller of Nascimento et al., seed 002).
    CartesianImpedance(CartesianSettings),
    /// A velocity-level redundancy-resolution strategy over a joint-level inner loop (the
    /// methods of Wang et al., Meharikebede and Shen et al.; seeds 000, 003, 004).
    RedundancyResolution(RedundancySettings),
}

/// Where a controller's obstacle estimates come from (docs/scenes.md, "[controller]").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimateSource {
    /// No estimate.
    None,
    /// The simulation's exact geometry, at every tick.
    GroundTruth,
    /// The depth pipeline of `[perception]` on its cameras; control points along every
    /// link with `whole_arm`, else at the EE only.
    Perception { whole_arm: bool },
    /// The stick detector of `[perception.stick]` on the first `[perception]` camera.
    Stick,
}

impl EstimateSource {
    /// Whether the estimates come from a camera's frames.
    pub fn from_camera(self) -> bool {
        matches!(
            self,
            EstimateSource::Perception { .. } | EstimateSource::Stick
        )
    }
}

/// How a scene's controller uses obstacle estimates: the one rule the loader (a camera is
/// needed), the run's assembly (what to build) and `workcell check` (what to warn about)
/// all read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleUse {
    pub source: EstimateSource,
    /// The controller acts on the estimates (else they are only measured: perception
    /// watches a Cartesian impedance controller without avoidance, to report how well the
    /// obstacle was seen).
    pub acted_on: bool,
    /// The controller's `stale_after` (s), when it sets one.
    pub stale_after: Option<f64>,
}

impl ControllerSettings {
    /// Where this controller's obstacle estimates come from and whether it acts on them.
    pub fn obstacle_use(&self) -> ObstacleUse {
        let none = ObstacleUse {
            source: EstimateSource::None,
            acted_on: false,
            stale_after: None,
        };
        match self {
            ControllerSettings::None
            | ControllerSettings::GravityCompensation
            | ControllerSettings::JointImpedance { .. } => none,
            ControllerSettings::CartesianImpedance(c) => ObstacleUse {
                source: EstimateSource::Perception {
                    whole_arm: c.avoidance.whole_arm,
                },
                acted_on: c.avoidance.enabled,
                stale_after: c.stale_after,
            },
            ControllerSettings::RedundancyResolution(r) => ObstacleUse {
                source: match r.obstacles {
                    ObstacleSetting::GroundTruth => EstimateSource::GroundTruth,
                    ObstacleSetting::Perception => EstimateSource::Perception { whole_arm: true },
                    ObstacleSetting::Stick => EstimateSource::Stick,
                },
                acted_on: true,
                stale_after: r.stale_after,
            },
        }
    }
}

impl Scene {
    /// Where the controller's obstacle estimates come from ([`ControllerSettings::obstacle_use`]).
    pub fn obstacle_use(&self) -> ObstacleUse {
        self.controller.obstacle_use()
    }
}

/// `kind = "cartesian_impedance"`.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianSettings {
    /// N/m per world axis.
    pub stiffness: [f64; 3],
    /// N·m/rad per world axis.
    pub rotational_stiffness: [f64; 3],
    pub damping_ratio: f64,
    /// N·m/rad per joint towards the initial posture, in the task's null space.
    pub null_stiffness: f64,
    pub avoidance: AvoidanceSettings,
    /// Safe stop: largest age (s) of perception's estimate (`None`: the camera's
    /// [`Camera::stale_limit`]), and the joint stiffness (N·m/rad) that holds the arm while
    /// stopped.
    pub stale_after: Option<f64>,
    pub stop_stiffness: f64,
    /// A scripted EE reference (world); `None` holds the initial EE pose. Waypoints
    /// without `rpy_deg` keep the initial EE orientation.
    pub trajectory: Option<MotionScript>,
}

impl Default for CartesianSettings {
    /// The gains of Nascimento et al. (seed 002): 300 N/m, damping ratio 1.
    fn default() -> Self {
        CartesianSettings {
            stiffness: [300.0; 3],
            rotational_stiffness: [30.0; 3],
            damping_ratio: 1.0,
            null_stiffness: 10.0,
            avoidance: AvoidanceSettings::default(),
            stale_after: None,
            stop_stiffness: 200.0,
            trajectory: None,
        }
    }
}

/// `kind = "redundancy_resolution"`: the strategy, its EE task, where obstacles come from,
/// and the joint controller that tracks the integrated q_d.
#[derive(Debug, Clone, PartialEq)]
pub struct RedundancySettings {
    pub strategy: RedundancyStrategy,
    pub task: TaskSpace,
    /// K (1/s) on the EE error.
    pub task_gain: f64,
    pub obstacles: ObstacleSetting,
    pub inner_loop: InnerLoop,
    /// q_d stays this far inside the joint limits (rad or m).
    pub limit_margin: f64,
    /// Largest |q̈_d| (rad/s²).
    pub max_acceleration: f64,
    /// Temperature (m) of the soft minimum over several obstacles (0: the nearest).
    pub soft_min: f64,
    /// Damped pseudo-inverses: smallest singular value without damping, and λ at a
    /// singularity.
    pub singular_threshold: f64,
    pub max_damping: f64,
    /// With perception as the source: the largest age (s) of an estimate before a safe stop
    /// (`None`: the camera's [`Camera::stale_limit`]).
    pub stale_after: Option<f64>,
    /// The EE reference (world); `None` holds the initial EE pose.
    pub trajectory: Option<MotionScript>,
}

impl RedundancySettings {
    /// `strategy` on an arm of `dof` joints, with every other key at its default: the
    /// position task at K = 10 1/s, ground-truth obstacles, computed torque.
    pub fn new(strategy: RedundancyStrategy, dof: usize) -> Self {
        RedundancySettings {
            strategy,
            task: TaskSpace::Position,
            task_gain: 10.0,
            obstacles: ObstacleSetting::GroundTruth,
            inner_loop: InnerLoop::computed_torque(dof),
            limit_margin: 0.05,
            max_acceleration: 20.0,
            soft_min: 0.01,
            singular_threshold: 0.05,
            max_damping: 0.05,
            stale_after: None,
            trajectory: None,
        }
    }
}

/// The redundancy-resolution strategy and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum RedundancyStrategy {
    /// Pure EE tracking, obstacles ignored.
    Tracking,
    /// The gradient projection of Meharikebede (seed 003): K₀ (`[controller.gradient] gain`).
    GradientProjection { gain: f64 },
    /// Maciejewski–Klein, the baseline of Shen et al. (seed 004; `[controller.transition]`).
    MaciejewskiKlein(TransitionSettings),
    /// The task transition of Shen et al. (seed 004; `[controller.transition]`).
    TaskTransition(TransitionSettings),
    /// The parallel system of Wang et al. (seed 000; `[controller.parallel]`).
    ParallelSystem(ParallelSettings),
}

impl RedundancyStrategy {
    /// K₀ of gradient projection when `[controller.gradient]` gives none.
    pub const DEFAULT_GRADIENT_GAIN: f64 = 1.0;
}

/// `[controller.transition]`: d_m, the full-priority distance, v_o and the cap on α_n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitionSettings {
    pub threshold: f64,
    pub inner: f64,
    pub speed: f64,
    pub max_gain: f64,
}

impl Default for TransitionSettings {
    fn default() -> Self {
        TransitionSettings {
            threshold: 0.15,
            inner: 0.075,
            speed: 0.1,
            max_gain: 10.0,
        }
    }
}

/// `[controller.parallel]`: the avoidance speed law, the elbow, and the fuzzy blend.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelSettings {
    /// d_o, d_c (m) and v_max (m/s) of the avoidance speed.
    pub influence: f64,
    pub close: f64,
    pub max_speed: f64,
    /// K_r (1/s).
    pub restore_gain: f64,
    /// The joint whose origin is the elbow.
    pub elbow_joint: String,
    /// Fuzzy blend: fully near below `near`, fully far beyond `far` (m), fully approaching at
    /// ḋ ≤ −`rate` (m/s); the two mixed rules' consequents.
    pub near: f64,
    pub far: f64,
    pub rate: f64,
    pub near_receding: f64,
    pub far_approaching: f64,
    /// Time constant (s) of the filter on ḋ.
    pub rate_filter: f64,
}

impl ParallelSettings {
    /// The settings of Wang et al. (seed 000) on `model`: d_o = 0.5 m, d_c = 0.1 m,
    /// v_max = 3 m/s, the fuzzy blend's breakpoints, and the elbow at the middle joint (`None`
    /// for an arm without joints).
    pub fn defaults_for(model: &Model) -> Option<Self> {
        let n = model.dof();
        (n > 0).then(|| ParallelSettings {
            influence: 0.5,
            close: 0.1,
            max_speed: 3.0,
            restore_gain: 5.0,
            elbow_joint: model.joint(n / 2).name.clone(),
            near: 0.3,
            far: 0.5,
            rate: 0.1,
            near_receding: 0.75,
            far_approaching: 0.0,
            rate_filter: 0.05,
        })
    }
}

/// What the EE task controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskSpace {
    /// The EE position (3-D).
    Position,
    /// The EE position in the plane normal to the first joint's axis (2-D, planar arms).
    Planar,
    /// EE position and orientation (6-D).
    Pose,
}

/// Where the controller's obstacle estimate comes from (`obstacles =`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleSetting {
    /// The simulation's exact geometry: per obstacle and person the nearest robot point.
    GroundTruth,
    /// The depth-image pipeline of `[perception]` (nearest points per control point).
    Perception,
    /// The stick detector of Wang et al. (seed 000) on the colour image of the
    /// `[perception]` camera; the distance is from the stick to the robot's skeleton (joint
    /// centres).
    Stick,
}

/// The joint controller that tracks q_d.
#[derive(Debug, Clone, PartialEq)]
pub enum InnerLoop {
    /// M(q)(q̈_d + K_d ė + K_p e) + C q̇ + g: `kp` (1/s²) and `kd` (1/s) per joint.
    ComputedTorque { kp: Vec<f64>, kd: Vec<f64> },
    /// K e + D ė + g: `stiffness` (N·m/rad) per joint, `damping` (N·m·s/rad; `None`:
    /// critically damped from the mass matrix at the initial posture).
    JointImpedance {
        stiffness: Vec<f64>,
        damping: Option<Vec<f64>>,
    },
}

impl InnerLoop {
    /// K_p (1/s²) and K_d (1/s) of every joint when the scene gives none.
    pub const DEFAULT_KP: f64 = 400.0;
    pub const DEFAULT_KD: f64 = 40.0;
    /// Joint impedance stiffness (N·m/rad) of every joint when the scene gives none.
    pub const DEFAULT_STIFFNESS: f64 = 300.0;

    /// Computed torque with the default gains on `dof` joints.
    pub fn computed_torque(dof: usize) -> Self {
        InnerLoop::ComputedTorque {
            kp: vec![Self::DEFAULT_KP; dof],
            kd: vec![Self::DEFAULT_KD; dof],
        }
    }
}

/// How repulsion combines its two directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AvoidanceStrategy {
    Distancing,
    Dodging,
    Combined { beta1: f64, beta2: f64 },
}

impl AvoidanceStrategy {
    /// The `combined` weights of Nascimento et al. (seed 002): β₁ = 1.8 on distancing,
    /// β₂ = 1.0 on dodging.
    pub const DEFAULT_BETAS: (f64, f64) = (1.8, 1.0);
}

/// Repulsive forces from perception's estimate (`[controller.avoidance]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidanceSettings {
    pub enabled: bool,
    pub strategy: AvoidanceStrategy,
    /// V_max (N), α and ρ (m) of the inverted sigmoid.
    pub max_force: f64,
    pub alpha: f64,
    pub rho: f64,
    /// Repulsion at control points along every link, not only the EE.
    pub whole_arm: bool,
}

impl Default for AvoidanceSettings {
    fn default() -> Self {
        AvoidanceSettings {
            enabled: true,
            strategy: AvoidanceStrategy::Distancing,
            max_force: 45.0,
            alpha: 5.0,
            rho: 0.425,
            whole_arm: false,
        }
    }
}

/// Perception settings (`[perception]`).
#[derive(Debug, Clone, PartialEq)]
pub struct PerceptionConfig {
    /// The cameras perception reads (indices into the scene's cameras, in the order given;
    /// every camera of the scene unless `camera` or `cameras` names some). With more than
    /// one, their estimates are fused (docs/perception.md, "Several cameras").
    pub cameras: Vec<usize>,
    pub stride: usize,
    pub self_filter_margin: f64,
    pub zone_diameter: f64,
    pub cluster_radius: f64,
    pub cluster_min: usize,
    pub acceleration_density: f64,
    pub measurement_std: f64,
    /// The safety contour R (m), and its speed-adaptive form when `adaptive_contour`.
    pub contour_radius: f64,
    pub adaptive_contour: bool,
    pub contour_horizon: f64,
    pub contour_max: f64,
    /// The gray-area baseline instead of the occlusion cases.
    pub gray_area: bool,
    /// The background model: where it comes from, the seconds learned at the start when it
    /// is learned, and the tolerance (m, plus a multiple of the sensor's σ_z) in front of it
    /// within which a reading is background.
    pub background: BackgroundSource,
    pub background_learn_s: f64,
    pub background_tolerance: f64,
    pub background_sigma_factor: f64,
    /// What unseen parts of a zone mean, and the unknown fraction that stops the arm.
    pub unknown: UnknownSetting,
    pub unknown_stop_fraction: f64,
    /// Sensor health: whether a fault stops the arm, the background mismatch that makes a
    /// camera blinded, and the identical frames in a row that make it frozen (0: unchecked).
    pub sensor_fault_stop: bool,
    pub mismatch_limit: f64,
    pub frozen_frames: usize,
    /// The calibration check and the residual (m) above which it fails.
    pub calibration_check: CalibrationSetting,
    pub calibration_threshold: f64,
    /// The stick detector of Wang et al. (seed 000; `[perception.stick]`).
    pub stick: StickConfig,
}

/// `[perception.stick]`: the colour band (OpenCV HSV scales) and the endpoint search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StickConfig {
    /// Exclusive hue band, h ∈ [0, 180).
    pub hue: [f64; 2],
    pub min_saturation: f64,
    pub min_value: f64,
    /// N_TH: a candidate endpoint needs more points than this within `support_radius` (m).
    pub min_support: usize,
    pub support_radius: f64,
    /// The stick's radius (m), for the correction from its visible surface to its axis.
    pub radius: f64,
    /// A frame without a detection reuses the last one seen up to this long before (s), so
    /// one missed frame (the arm hiding the stick) does not drop the obstacle.
    pub hold: f64,
}

impl Default for StickConfig {
    fn default() -> Self {
        StickConfig {
            hue: [50.0, 75.0],
            min_saturation: 90.0,
            min_value: 50.0,
            min_support: 5,
            support_radius: 0.02,
            radius: 0.015,
            hold: 0.1,
        }
    }
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            cameras: Vec::new(),
            stride: 2,
            self_filter_margin: 0.03,
            zone_diameter: 1.1,
            cluster_radius: 0.03,
            cluster_min: 5,
            acceleration_density: 4.0,
            measurement_std: 0.01,
            contour_radius: 0.15,
            adaptive_contour: false,
            contour_horizon: 0.1,
            contour_max: 0.4,
            gray_area: false,
            background: BackgroundSource::Declared,
            background_learn_s: 1.0,
            background_tolerance: 0.02,
            background_sigma_factor: 4.0,
            unknown: UnknownSetting::Conservative,
            unknown_stop_fraction: 0.5,
            sensor_fault_stop: true,
            mismatch_limit: 0.5,
            frozen_frames: 2,
            calibration_check: CalibrationSetting::Start,
            calibration_threshold: 0.01,
            stick: StickConfig::default(),
        }
    }
}

/// `[perception] background`: what perception takes for the static cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackgroundSource {
    /// No background: every reading off the robot is an obstacle point (the papers' method).
    Off,
    /// The floor and the `static` obstacles, as the scene declares them.
    Declared,
    /// What the camera sees in the first `background_learn_s` seconds (everything standing
    /// in view then becomes background, also what moves later).
    Learned,
    /// The declared background, refined by learning.
    Both,
}

impl BackgroundSource {
    pub fn declared(self) -> bool {
        matches!(self, BackgroundSource::Declared | BackgroundSource::Both)
    }

    pub fn learned(self) -> bool {
        matches!(self, BackgroundSource::Learned | BackgroundSource::Both)
    }
}

/// `[perception] unknown`: what the parts of a zone the camera cannot see count as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnknownSetting {
    /// Free space (the papers' method).
    Off,
    /// Obstacle points where the unseen rays enter the zone.
    Conservative,
    /// A safe stop above `unknown_stop_fraction`.
    Stop,
}

/// `[perception] calibration_check`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationSetting {
    Off,
    /// Over the first frames; the verdict holds for the run.
    Start,
    /// On every frame.
    Continuous,
}

/// What the recorder logs and how often.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSettings {
    /// Geometry and scalar plots, per second of simulated time.
    pub rate_hz: f64,
    /// Depth images, per second of simulated time (0 = none).
    pub depth_rate_hz: f64,
    /// With each depth image, a point cloud coloured by ground-truth label from every
    /// `cloud_stride`-th pixel of every `cloud_stride`-th row (1 = full resolution, 0 = none).
    pub cloud_stride: u64,
}

impl Default for RecordSettings {
    fn default() -> Self {
        RecordSettings {
            rate_hz: 30.0,
            depth_rate_hz: 5.0,
            cloud_stride: 4,
        }
    }
}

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
        }
    }
}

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
