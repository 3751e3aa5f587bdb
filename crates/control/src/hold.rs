//! The posture holders: no torque, gravity compensation, and a joint impedance about a
//! target posture.

use nalgebra::DVector;
use workcell_model::{Data, Model};

use crate::controller::{
    ControlError, ControlInput, ControlOutput, Controller, add_joint_spring, check_torques,
    critical_joint_damping,
};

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
