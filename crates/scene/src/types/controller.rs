//! `[controller]`: the controller by kind with its sub-tables, and where its obstacle estimates come from.

use workcell_model::Model;

use crate::motion::MotionScript;
use crate::reader::rounded;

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

impl ControllerSettings {
    /// One line on the controller: its kind and the settings that matter most;
    /// `stale_after` is the age (s) at which its estimates go stale.
    pub fn describe(&self, stale_after: f64) -> String {
        match self {
            ControllerSettings::RedundancyResolution(r) => {
                let strategy = match &r.strategy {
                    RedundancyStrategy::Tracking => "tracking".to_string(),
                    RedundancyStrategy::GradientProjection { gain } => {
                        format!("gradient_projection (K0 {gain})")
                    }
                    RedundancyStrategy::MaciejewskiKlein(t) => format!(
                        "maciejewski_klein (d_m {} m, inner {} m, v_o {} m/s)",
                        t.threshold, t.inner, t.speed
                    ),
                    RedundancyStrategy::TaskTransition(t) => format!(
                        "task_transition (d_m {} m, inner {} m, v_o {} m/s)",
                        t.threshold, t.inner, t.speed
                    ),
                    RedundancyStrategy::ParallelSystem(p) => format!(
                        "parallel_system (elbow {}, d_o {} m, d_c {} m, v_max {} m/s)",
                        p.elbow_joint, p.influence, p.close, p.max_speed
                    ),
                };
                let inner = match &r.inner_loop {
                    InnerLoop::ComputedTorque { .. } => "computed torque",
                    InnerLoop::JointImpedance { .. } => "joint impedance",
                };
                let task = match r.task {
                    TaskSpace::Position => "position",
                    TaskSpace::Planar => "planar",
                    TaskSpace::Pose => "pose",
                };
                format!(
                    "redundancy_resolution: {strategy}; {task} task, K {} 1/s; {inner}",
                    r.task_gain,
                )
            }
            ControllerSettings::CartesianImpedance(c) => {
                let avoidance = &c.avoidance;
                let repulsion = if avoidance.enabled {
                    format!(
                        "repulsion {:?} up to {} N ({}), stop after {} s without perception",
                        avoidance.strategy,
                        avoidance.max_force,
                        if avoidance.whole_arm {
                            "whole arm"
                        } else {
                            "EE only"
                        },
                        rounded(stale_after)
                    )
                } else {
                    "no avoidance".to_string()
                };
                format!(
                    "cartesian_impedance: K {:?} N/m, {:?} N·m/rad, damping ratio {}; {repulsion}",
                    c.stiffness, c.rotational_stiffness, c.damping_ratio
                )
            }
            ControllerSettings::JointImpedance {
                stiffness, damping, ..
            } => format!(
                "joint_impedance: K {stiffness:?} N·m/rad, {}",
                if damping.is_some() {
                    "damping as given"
                } else {
                    "critically damped"
                }
            ),
            ControllerSettings::None => "none (no torque)".to_string(),
            ControllerSettings::GravityCompensation => "gravity_compensation".to_string(),
        }
    }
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
