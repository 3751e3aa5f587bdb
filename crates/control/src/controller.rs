//! What every controller is: the [`Controller`] trait, what it sees at a tick and what it
//! gives back, why it stops, and the helpers controllers share (state checks, saturation,
//! critical damping).

use nalgebra::{DMatrix, DVector, Point3, Rotation3, UnitQuaternion, Vector3};
use workcell_model::{BodyId, Data, Model, Pose};

use crate::estimate::ObstacleEstimate;
use crate::safe_stop::SafeStopReason;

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

/// Checks that a state is finite before a controller uses it.
pub(crate) fn check_state(input: &ControlInput<'_>) -> Result<(), ControlError> {
    match (0..input.q.len()).find(|&i| !input.q[i].is_finite() || !input.qd[i].is_finite()) {
        Some(joint) => Err(ControlError::NonFiniteState { joint }),
        None => Ok(()),
    }
}

/// τᵢ += kᵢ (targetᵢ − qᵢ) − dᵢ q̇ᵢ: a spring-damper on every joint.
pub(crate) fn add_joint_spring(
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
pub(crate) fn orientation_error(target: &Rotation3<f64>, current: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(&(target * current.inverse())).scaled_axis()
}

pub(crate) fn check_torques(tau: &DVector<f64>) -> Result<(), ControlError> {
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

/// A moving EE reference: pose, linear and angular velocity (world) at a time.
pub type Reference = Box<dyn Fn(f64) -> (Pose, Vector3<f64>, Vector3<f64>) + Send>;

/// Why a controller that depends on perception must stop at `input`: no estimate or one
/// older than `stale_after` (s, from its frame's exposure), one holding a non-finite value,
/// or one that asks for a stop itself.
pub(crate) fn estimate_stop_reason(
    input: &ControlInput<'_>,
    stale_after: f64,
) -> Option<SafeStopReason> {
    let Some(estimate) = input.obstacles else {
        return (input.time > stale_after).then_some(SafeStopReason::StalePerception);
    };
    let valid = estimate.frame_time.is_finite()
        && estimate.points.iter().all(|p| {
            p.distance.is_finite()
                && p.obstacle.coords.iter().all(|v| v.is_finite())
                && p.offset.coords.iter().all(|v| v.is_finite())
        });
    if !valid {
        Some(SafeStopReason::InvalidEstimate)
    } else if input.time - estimate.frame_time > stale_after {
        Some(SafeStopReason::StalePerception)
    } else {
        estimate.stop
    }
}
