//! Cartesian impedance at the end effector with repulsive forces from obstacle estimates
//! (Nascimento et al., seed 002; docs/perception.md).

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3, Vector6};
use workcell_model::linalg::{Damping, task_space_inertia};
use workcell_model::{Data, Model, Pose};

use crate::controller::{
    AppliedForce, ControlError, ControlInput, ControlOutput, Controller, Reference,
    add_joint_spring, check_torques, critical_joint_damping, damping_for_ratio,
    estimate_stop_reason, leave_out_fingers, orientation_error,
};
use crate::safe_stop::SafeStopReason;

/// When and how the controller stops the arm instead of avoiding: perception silent for
/// longer than `stale_after`, an invalid estimate, or non-finite task torques. The arm then
/// holds the posture it had when the stop began, with a joint spring `stiffness` (N·m/rad)
/// critically damped per joint, on top of gravity compensation; the task resumes once a
/// fresh, valid estimate arrives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafeStop {
    /// Largest age (s) of the obstacle estimate, from its frame's exposure.
    pub stale_after: f64,
    pub stiffness: f64,
}

impl Default for SafeStop {
    fn default() -> Self {
        SafeStop {
            stale_after: 0.2,
            stiffness: 200.0,
        }
    }
}

/// The repulsion strategy of Nascimento et al. (seed 002).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strategy {
    /// F₁: away from the obstacle point.
    Distancing,
    /// F₂: sideways, in the plane of the EE frame's x and y axes.
    Dodging,
    /// β₁F₁ + β₂F₂.
    Combined { beta1: f64, beta2: f64 },
}

/// The inverted-sigmoid intensity law and the strategy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Repulsion {
    /// V_max (N).
    pub max_force: f64,
    /// α, the steepness.
    pub alpha: f64,
    /// ρ (m): V(ρ/2) = V_max / 2.
    pub rho: f64,
    pub strategy: Strategy,
}

impl Default for Repulsion {
    fn default() -> Self {
        Repulsion {
            max_force: 45.0,
            alpha: 5.0,
            rho: 0.425,
            strategy: Strategy::Distancing,
        }
    }
}

/// A repulsive force and whether dodging had to fall back to distancing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepulsiveForce {
    pub force: Vector3<f64>,
    /// True when the obstacle lay along the EE's z axis, where the dodging direction is
    /// undefined, and F₁ was used for F₂.
    pub dodge_fallback: bool,
}

impl Repulsion {
    /// V(d) = V_max / (1 + exp((2d/ρ − 1)·α)).
    pub fn intensity(&self, distance: f64) -> f64 {
        self.max_force / (1.0 + ((2.0 * distance / self.rho - 1.0) * self.alpha).exp())
    }

    /// The force on a control point at `point` from the obstacle point `obstacle` at the
    /// estimated `distance`; `z_axis` is the EE frame's z axis (for dodging).
    pub fn force(
        &self,
        point: &Point3<f64>,
        obstacle: &Point3<f64>,
        distance: f64,
        z_axis: &Vector3<f64>,
    ) -> RepulsiveForce {
        let v = self.intensity(distance);
        let d = point - obstacle;
        let Some(away) = d.try_normalize(1e-12) else {
            return RepulsiveForce {
                force: Vector3::zeros(),
                dodge_fallback: false,
            };
        };
        let f1 = away * v;
        let sideways = d - z_axis * z_axis.dot(&d);
        let (f2, dodge_fallback) = match sideways.try_normalize(1e-6 * d.norm()) {
            Some(s) => (s * v, false),
            None => (f1, true),
        };
        let (force, uses_f2) = match self.strategy {
            Strategy::Distancing => (f1, false),
            Strategy::Dodging => (f2, true),
            Strategy::Combined { beta1, beta2 } => (f1 * beta1 + f2 * beta2, beta2 != 0.0),
        };
        RepulsiveForce {
            force,
            dodge_fallback: dodge_fallback && uses_f2,
        }
    }
}

/// Gains of [`CartesianImpedance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Translational stiffness per world axis (N/m).
    pub stiffness: Vector3<f64>,
    /// Rotational stiffness per world axis (N·m/rad).
    pub rotational_stiffness: Vector3<f64>,
    /// Damping ratio ζ of every task axis: D = 2ζ√(K Λᵢᵢ) with Λ the task-space inertia.
    pub damping_ratio: f64,
    /// Joint stiffness (N·m/rad) pulling the redundant motion to the initial posture, in the
    /// null space of the task; critically damped per joint.
    pub null_stiffness: f64,
}

impl Default for ImpedanceGains {
    fn default() -> Self {
        ImpedanceGains {
            stiffness: Vector3::repeat(300.0),
            rotational_stiffness: Vector3::repeat(30.0),
            damping_ratio: 1.0,
            null_stiffness: 10.0,
        }
    }
}

/// τ = Jᵀ(K e − D ẋ + F) + g(q) + N(K_n (q₀ − q) − D_n q̇): a spring-damper holding the EE
/// pose (position and orientation), repulsive forces F superposed at their control points
/// through their own point Jacobians, a posture spring in the task's null space, gravity
/// compensation.
pub struct CartesianImpedance {
    model: Model,
    data: Data,
    gains: ImpedanceGains,
    repulsion: Option<Repulsion>,
    safe_stop: SafeStop,
    /// The posture held during a safe stop (taken when it began).
    stopped: Option<DVector<f64>>,
    target: Pose,
    reference: Option<Reference>,
    posture: DVector<f64>,
    null_damping: DVector<f64>,
    jacobian: Matrix6xX<f64>,
    point_jacobian: Matrix6xX<f64>,
    /// Coordinates of a gripper's fingers ([`Model::finger_coordinates`]), which the
    /// repulsive forces leave alone.
    fingers: Vec<usize>,
    mass: DMatrix<f64>,
}

impl CartesianImpedance {
    /// Holds the EE pose that `posture` gives (and that posture in the null space);
    /// `repulsion` None means no avoidance (and no safe stop for stale perception).
    pub fn new(
        model: &Model,
        posture: DVector<f64>,
        gains: ImpedanceGains,
        repulsion: Option<Repulsion>,
    ) -> Self {
        Self::with_safe_stop(model, posture, gains, repulsion, SafeStop::default())
    }

    /// [`CartesianImpedance::new`] with explicit safe-stop settings.
    pub fn with_safe_stop(
        model: &Model,
        posture: DVector<f64>,
        gains: ImpedanceGains,
        repulsion: Option<Repulsion>,
        safe_stop: SafeStop,
    ) -> Self {
        let n = model.dof();
        assert_eq!(posture.len(), n, "one value per joint");
        let mut data = Data::new(model);
        let null_damping = critical_joint_damping(model, &posture, |_| gains.null_stiffness);
        model.forward_kinematics(&mut data, &posture);
        let target = model.ee_pose(&data);
        CartesianImpedance {
            model: model.clone(),
            data,
            gains,
            repulsion,
            safe_stop,
            stopped: None,
            target,
            reference: None,
            posture,
            null_damping,
            jacobian: Matrix6xX::zeros(n),
            point_jacobian: Matrix6xX::zeros(n),
            fingers: model.finger_coordinates(),
            mass: DMatrix::zeros(n, n),
        }
    }

    /// The EE pose held (the initial one when a reference moves it).
    pub fn target(&self) -> &Pose {
        &self.target
    }

    /// Tracks `reference` instead of holding the initial EE pose; the damping acts on the
    /// velocity error.
    pub fn with_reference(mut self, reference: Reference) -> Self {
        self.reference = Some(reference);
        self
    }

    /// Why the arm must stop now, if it must (before computing the task).
    fn stop_reason(&self, input: &ControlInput<'_>) -> Option<SafeStopReason> {
        self.repulsion?;
        estimate_stop_reason(input, self.safe_stop.stale_after)
    }

    /// τ = g(q) + K (q_stop − q) − D q̇, critically damped per joint, and no repulsion.
    fn stop(&mut self, input: &ControlInput<'_>, reason: SafeStopReason, out: &mut ControlOutput) {
        // The posture is taken when the stop begins and kept while it lasts.
        let hold = self.stopped.get_or_insert_with(|| input.q.clone());
        let tau = &mut out.torques;
        self.model
            .mass_matrix(&mut self.data, input.q, &mut self.mass);
        self.model.gravity_torques(&mut self.data, input.q, tau);
        let k = self.safe_stop.stiffness;
        let mass = &self.mass;
        add_joint_spring(
            tau,
            hold,
            input,
            |_| k,
            |i| damping_for_ratio(1.0, k, mass[(i, i)]),
        );
        out.applied_forces.clear();
        out.safe_stop = Some(reason);
    }
}

impl Controller for CartesianImpedance {
    fn name(&self) -> &'static str {
        "cartesian_impedance"
    }

    fn compute(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        if let Some(reason) = self.stop_reason(input) {
            self.stop(input, reason, out);
            return check_torques(&out.torques);
        }
        let task = self.task_torques(input, out);
        if task.is_err() || out.torques.iter().any(|t| !t.is_finite()) {
            self.stop(input, SafeStopReason::NonFiniteTorque, out);
            return check_torques(&out.torques);
        }
        self.stopped = None;
        Ok(())
    }
}

impl CartesianImpedance {
    /// The impedance task with repulsion (no safe-stop logic).
    fn task_torques(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        let (model, data) = (&self.model, &mut self.data);
        let tau = &mut out.torques;
        let (q, qd) = (input.q, input.qd);
        // Both also refresh the body poses in `data` for the Jacobians below.
        model.mass_matrix(data, q, &mut self.mass);
        model.gravity_torques(data, q, tau);
        model.ee_jacobian(data, &mut self.jacobian);
        let ee = model.ee_pose(data);
        let inertia = task_space_inertia(&self.jacobian, &self.mass, Damping::default())
            .map_err(|e| ControlError::Numerical(e.to_string()))?;
        let (target, linear, angular) = match &self.reference {
            Some(reference) => input.reference.sample(reference),
            None => (self.target, Vector3::zeros(), Vector3::zeros()),
        };
        let mut velocity: Vector6<f64> = &self.jacobian * qd;
        for k in 0..3 {
            velocity[k] -= linear[k];
            velocity[3 + k] -= angular[k];
        }
        let position_error = target.translation.vector - ee.translation.vector;
        let orientation_error = orientation_error(&target.rotation, &ee.rotation);
        let g = &self.gains;
        let mut wrench = Vector6::zeros();
        for k in 0..3 {
            let damping = |stiffness: f64, axis: usize| {
                damping_for_ratio(g.damping_ratio, stiffness, inertia.lambda[(axis, axis)])
            };
            wrench[k] =
                g.stiffness[k] * position_error[k] - damping(g.stiffness[k], k) * velocity[k];
            wrench[3 + k] = g.rotational_stiffness[k] * orientation_error[k]
                - damping(g.rotational_stiffness[k], 3 + k) * velocity[3 + k];
        }
        *tau += self.jacobian.transpose() * wrench;
        let posture_torque = DVector::from_iterator(
            q.len(),
            (0..q.len()).map(|i| {
                g.null_stiffness * (self.posture[i] - q[i]) - self.null_damping[i] * qd[i]
            }),
        );
        *tau += inertia.torque_null_space(&self.jacobian) * posture_torque;

        if let (Some(repulsion), Some(estimate)) = (&self.repulsion, input.obstacles) {
            let z_axis = ee.rotation * Vector3::z();
            for p in &estimate.points {
                let point = data.body_pose(p.body) * p.offset;
                let push = repulsion.force(&point, &p.obstacle, p.distance, &z_axis);
                model.point_jacobian(data, p.body, &point, &mut self.point_jacobian);
                leave_out_fingers(&mut self.point_jacobian, &self.fingers);
                *tau += self.point_jacobian.fixed_rows::<3>(0).transpose() * push.force;
                out.applied_forces.push(AppliedForce {
                    body: p.body,
                    point,
                    force: push.force,
                });
            }
        }
        check_torques(tau)
    }
}
