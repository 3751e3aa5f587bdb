//! workcell-control: joint torques from the robot's measured state.
//!
//! Every controller implements [`Controller`]: the measured state and the time in, joint
//! torques out. [`saturate`] clamps torques to the robot's effort limits and
//! [`Controller`] implementations refuse to hand out non-finite torques. The kinds: posture
//! holders ([`ZeroTorque`], [`GravityCompensation`], [`JointImpedance`]), the
//! [`CartesianImpedance`] with repulsive forces of Nascimento et al. (seed 002), and
//! [`KinematicControl`], the velocity-level strategies of Wang et al., Meharikebede and Shen
//! et al. (seeds 000, 003 and 004; [`redundancy`]) over a joint-level inner loop. The crate
//! does no I/O and knows neither the physics engine nor the recorder.

mod brake;
mod cartesian;
mod fuzzy;
mod kinematic;
pub mod redundancy;

pub use brake::ProtectiveBrake;

pub use cartesian::{
    CartesianImpedance, ControlPointEstimate, ImpedanceGains, ObstacleEstimate, ObstacleKind,
    Reference, Repulsion, RepulsiveForce, SafeStop, Strategy,
};
pub use fuzzy::FuzzyBlend;
pub use kinematic::{
    EeTask, JointTracking, KinematicControl, KinematicSettings, ParallelSystem, RedundancyMethod,
};
pub use redundancy::Transition;

use nalgebra::{DMatrix, DVector, Point3, Rotation3, UnitQuaternion, Vector3};
use workcell_model::{BodyId, Data, Model};

/// What a controller sees at one tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    pub tick: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Measured joint positions and velocities.
    pub q: &'a DVector<f64>,
    pub qd: &'a DVector<f64>,
    /// Perception's latest obstacle estimate, if any has arrived.
    pub obstacles: Option<&'a ObstacleEstimate>,
    /// Where along its reference trajectory the controller is (a safety supervisor may run
    /// it slower than real time).
    pub reference: ReferencePhase,
}

/// The point of a reference trajectory to follow: the trajectory's own time, and the rate
/// at which that time advances per second of real time (its velocities scale with it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePhase {
    /// The trajectory's time (s).
    pub time: f64,
    /// d(time)/dt, in [0, 1].
    pub rate: f64,
}

impl ReferencePhase {
    /// The reference followed in real time: its time is the simulated time, its rate 1.
    pub fn real_time(time: f64) -> Self {
        ReferencePhase { time, rate: 1.0 }
    }

    /// The pose and velocities of `reference` at this phase, velocities scaled by the rate.
    pub fn sample(
        &self,
        reference: &Reference,
    ) -> (workcell_model::Pose, Vector3<f64>, Vector3<f64>) {
        let (pose, linear, angular) = reference(self.time);
        (pose, linear * self.rate, angular * self.rate)
    }
}

/// Why a controller produced no torques.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("the measured state has a non-finite value on joint {joint}")]
    NonFiniteState { joint: usize },
    #[error("the controller computed a non-finite torque on joint {joint}")]
    NonFiniteTorque { joint: usize },
    #[error("numerical trouble: {0}")]
    Numerical(String),
}

/// A controller: the torques for the next step from the measured state.
pub trait Controller: Send {
    /// A short name for reports (`joint_impedance`, …).
    fn name(&self) -> &'static str;

    /// The output for `input`, after checking that the measured state is finite: every
    /// field of `out` is written (torques one per joint, before saturation; forces, signals
    /// and the safe stop of this call only), so the answer never depends on what an
    /// earlier call left there.
    fn step(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        out.applied_forces.clear();
        out.signals.clear();
        out.safe_stop = None;
        check_state(input)?;
        self.compute(input, out)
    }

    /// The arm is held at the measured `q` by something outside the controller (a
    /// supervisor's protective stop) and the controller's torques were not applied: a
    /// controller with a commanded state of its own takes it from there, so that it resumes
    /// from where the arm stands. Nothing by default.
    fn hold(&mut self, _q: &DVector<f64>) {}

    /// [`Controller::step`]'s work, on a finite state and an output whose forces, signals
    /// and safe stop are cleared.
    fn compute(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError>;
}

/// What a controller hands back at one tick.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ControlOutput {
    /// Joint torques (N·m or N), one per joint, before saturation.
    pub torques: DVector<f64>,
    /// The Cartesian forces superposed on the arm (repulsion), if any.
    pub applied_forces: Vec<AppliedForce>,
    /// Named values computed (distances, blend weights, …), for plots and checks.
    pub signals: Vec<Signal>,
    /// Why the arm is held in a safe stop instead of doing its task, if it is.
    pub safe_stop: Option<SafeStopReason>,
}

impl ControlOutput {
    /// An output for an arm of `dof` joints.
    pub fn new(dof: usize) -> Self {
        ControlOutput {
            torques: DVector::zeros(dof),
            ..ControlOutput::default()
        }
    }
}

/// A named scalar a controller reports at every call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    /// snake_case with its unit, e.g. `elbow_error_m`.
    pub name: &'static str,
    pub value: f64,
}

/// A force a controller applied at a point of the arm through that point's Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AppliedForce {
    pub body: BodyId,
    /// Where it acts (world frame).
    pub point: Point3<f64>,
    /// The force (N, world frame).
    pub force: Vector3<f64>,
}

/// Why a controller stopped the arm instead of doing its task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafeStopReason {
    /// No obstacle estimate newer than the allowed age.
    StalePerception,
    /// The obstacle estimate holds a non-finite value.
    InvalidEstimate,
    /// The task torques came out non-finite (numerical trouble).
    NonFiniteTorque,
    /// Perception found its camera blinded or frozen.
    SensorFault,
    /// Perception cannot see enough of a supervised zone.
    UnknownZone,
    /// The robot's image does not fit the camera pose perception believes.
    Calibration,
}

impl SafeStopReason {
    pub fn as_str(self) -> &'static str {
        match self {
            SafeStopReason::StalePerception => "stale_perception",
            SafeStopReason::InvalidEstimate => "invalid_estimate",
            SafeStopReason::NonFiniteTorque => "non_finite_torque",
            SafeStopReason::SensorFault => "sensor_fault",
            SafeStopReason::UnknownZone => "unknown_zone",
            SafeStopReason::Calibration => "calibration",
        }
    }
}

/// Checks that a state is finite before a controller uses it.
fn check_state(input: &ControlInput<'_>) -> Result<(), ControlError> {
    match (0..input.q.len()).find(|&i| !input.q[i].is_finite() || !input.qd[i].is_finite()) {
        Some(joint) => Err(ControlError::NonFiniteState { joint }),
        None => Ok(()),
    }
}

/// τᵢ += kᵢ (targetᵢ − qᵢ) − dᵢ q̇ᵢ: a spring-damper on every joint.
fn add_joint_spring(
    tau: &mut DVector<f64>,
    target: &DVector<f64>,
    input: &ControlInput<'_>,
    stiffness: impl Fn(usize) -> f64,
    damping: impl Fn(usize) -> f64,
) {
    for i in 0..tau.len() {
        tau[i] += stiffness(i) * (target[i] - input.q[i]) - damping(i) * input.qd[i];
    }
}

/// The rotation vector (world frame) that turns `current` into `target`: axis × angle of
/// target · currentᵀ, angle in [0, π]. Computed through a quaternion: the rotation matrix's
/// own angle takes acos of its trace, which rounding can push past 1 (a NaN) near identity.
fn orientation_error(target: &Rotation3<f64>, current: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(&(target * current.inverse())).scaled_axis()
}

fn check_torques(tau: &DVector<f64>) -> Result<(), ControlError> {
    match tau.iter().position(|t| !t.is_finite()) {
        Some(joint) => Err(ControlError::NonFiniteTorque { joint }),
        None => Ok(()),
    }
}

/// Zeroes the columns of a gripper's fingers (`Model::finger_coordinates`) in a control
/// point's Jacobian: the fingers are the gripper's to move, and avoidance moves the arm.
pub(crate) fn leave_out_fingers(jacobian: &mut nalgebra::Matrix6xX<f64>, fingers: &[usize]) {
    for &c in fingers {
        jacobian.column_mut(c).fill(0.0);
    }
}

/// Clamps each torque to ±its joint's effort limit; returns the largest |τ| / limit before
/// clamping and the joint it was on (0 and `None` when no joint has a finite limit).
pub fn saturate(model: &Model, tau: &mut DVector<f64>) -> (f64, Option<usize>) {
    let mut worst = (0.0, None);
    for (i, joint) in model.joints().enumerate() {
        let limit = joint.effort_limit;
        if limit.is_finite() && limit > 0.0 {
            let ratio = tau[i].abs() / limit;
            if ratio > worst.0 {
                worst = (ratio, Some(i));
            }
            tau[i] = tau[i].clamp(-limit, limit);
        }
    }
    worst
}

/// Damping 2ζ√(k m) that gives a spring of stiffness `stiffness` on the inertia `inertia`
/// the damping ratio `ratio` (1: critically damped).
pub fn damping_for_ratio(ratio: f64, stiffness: f64, inertia: f64) -> f64 {
    2.0 * ratio * (stiffness * inertia).sqrt()
}

/// Per-joint critical damping at posture `q`: dᵢ = 2√(kᵢ Mᵢᵢ(q)) for the stiffness `kᵢ`
/// of each joint, from the mass matrix's diagonal (each joint's own inertia there).
pub fn critical_joint_damping(
    model: &Model,
    q: &DVector<f64>,
    stiffness: impl Fn(usize) -> f64,
) -> DVector<f64> {
    let n = model.dof();
    let mut mass = DMatrix::zeros(n, n);
    model.mass_matrix(&mut Data::new(model), q, &mut mass);
    DVector::from_fn(n, |i, _| damping_for_ratio(1.0, stiffness(i), mass[(i, i)]))
}

/// No torque at all: the arm falls under gravity.
pub struct ZeroTorque;

impl Controller for ZeroTorque {
    fn name(&self) -> &'static str {
        "none"
    }

    fn compute(
        &mut self,
        _input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        out.torques.fill(0.0);
        Ok(())
    }
}

/// τ = g(q): the arm floats where it is put.
pub struct GravityCompensation {
    model: Model,
    data: Data,
}

impl GravityCompensation {
    pub fn new(model: &Model) -> Self {
        GravityCompensation {
            model: model.clone(),
            data: Data::new(model),
        }
    }
}

impl Controller for GravityCompensation {
    fn name(&self) -> &'static str {
        "gravity_compensation"
    }

    fn compute(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        self.model
            .gravity_torques(&mut self.data, input.q, &mut out.torques);
        check_torques(&out.torques)
    }
}

/// τ = g(q) + K (q* − q) − D q̇: a spring-damper per joint around a target posture, on top
/// of gravity compensation.
pub struct JointImpedance {
    gravity: GravityCompensation,
    target: DVector<f64>,
    stiffness: DVector<f64>,
    damping: DVector<f64>,
}

impl JointImpedance {
    /// A joint impedance around `target` with per-joint `stiffness` (N·m/rad). Without
    /// `damping` (N·m·s/rad) each joint is critically damped for its own inertia at the
    /// target: dᵢ = 2 √(kᵢ Mᵢᵢ(q*)).
    ///
    /// # Panics
    /// If a vector does not have one entry per joint (the scene loader checks this).
    pub fn new(
        model: &Model,
        target: DVector<f64>,
        stiffness: DVector<f64>,
        damping: Option<DVector<f64>>,
    ) -> Self {
        let n = model.dof();
        assert!(
            target.len() == n && stiffness.len() == n,
            "one value per joint"
        );
        let damping =
            damping.unwrap_or_else(|| critical_joint_damping(model, &target, |i| stiffness[i]));
        assert!(damping.len() == n, "one value per joint");
        JointImpedance {
            gravity: GravityCompensation::new(model),
            target,
            stiffness,
            damping,
        }
    }

    /// The posture held.
    pub fn target(&self) -> &DVector<f64> {
        &self.target
    }

    /// The damping used (given or critical).
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }
}

impl Controller for JointImpedance {
    fn name(&self) -> &'static str {
        "joint_impedance"
    }

    fn compute(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        self.gravity.compute(input, out)?;
        add_joint_spring(
            &mut out.torques,
            &self.target,
            input,
            |i| self.stiffness[i],
            |i| self.damping[i],
        );
        check_torques(&out.torques)
    }
}
