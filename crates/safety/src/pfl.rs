//! Power and force limiting: a contact scored against its body region's limits
//! (docs/safety.md, "Power and force limiting").

use nalgebra::{DMatrix, DVector, Matrix3xX, Vector3};

use crate::BodyRegion;

/// How a contact fares against its region's limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactScore {
    pub region: BodyRegion,
    /// Relative speed along the contact normal at onset (m/s), the robot's effective mass
    /// there (kg) and the reduced mass μ of robot and body region (kg).
    pub relative_speed: f64,
    pub robot_mass: f64,
    pub reduced_mass: f64,
    /// The energy transferred, ½ μ v² (J).
    pub energy: f64,
    /// The force: the estimated peak v √(μ k) of a transient contact, or the sustained force
    /// of a quasi-static one (N).
    pub force: f64,
    /// The limit it is held to (N).
    pub limit: f64,
    /// The largest relative speed the region tolerates at this robot mass (m/s; 0 where no
    /// transient contact is acceptable; infinite for a quasi-static score).
    pub max_speed: f64,
    pub passed: bool,
}

/// The robot's effective mass at a point along the unit direction `normal`: the inverse of
/// nᵀ J M⁻¹ Jᵀ n, with `jacobian` the point's 3 × n positional Jacobian and `mass` the joint
/// space mass matrix (the operational-space inertia along n; Khatib). `None` when the mass
/// matrix is not positive definite or the point cannot move along `normal` (infinite mass).
pub fn effective_mass(
    jacobian: &Matrix3xX<f64>,
    mass: &DMatrix<f64>,
    normal: &Vector3<f64>,
) -> Option<f64> {
    let a: DVector<f64> = jacobian.transpose() * normal;
    let x = mass.clone().cholesky()?.solve(&a);
    let mobility = a.dot(&x);
    (mobility.is_finite() && mobility > 1e-12).then(|| 1.0 / mobility)
}

/// A free (transient) contact of the robot with `region` at `relative_speed` (m/s, along the
/// normal) and effective robot mass `robot_mass` (kg), after ISO/TS 15066 Annex A.3: the
/// energy ½ μ v² and the peak force v √(μ k) against twice the quasi-static limit.
pub fn transient_contact(region: BodyRegion, relative_speed: f64, robot_mass: f64) -> ContactScore {
    let limits = region.limits();
    let reduced_mass = 1.0 / (1.0 / limits.effective_mass + 1.0 / robot_mass);
    let stiffness = (reduced_mass * limits.spring_constant).sqrt();
    let v = relative_speed.max(0.0);
    let force = v * stiffness;
    ContactScore {
        region,
        relative_speed: v,
        robot_mass,
        reduced_mass,
        energy: 0.5 * reduced_mass * v * v,
        force,
        limit: limits.transient_force,
        max_speed: limits.transient_force / stiffness,
        passed: force <= limits.transient_force,
    }
}

/// A sustained (quasi-static, clamping) contact with `region` pressed with `force` (N).
pub fn quasi_static_contact(region: BodyRegion, force: f64, robot_mass: f64) -> ContactScore {
    let limits = region.limits();
    let reduced_mass = 1.0 / (1.0 / limits.effective_mass + 1.0 / robot_mass);
    ContactScore {
        region,
        relative_speed: 0.0,
        robot_mass,
        reduced_mass,
        energy: 0.0,
        force,
        limit: limits.quasi_static_force,
        max_speed: f64::INFINITY,
        passed: force <= limits.quasi_static_force,
    }
}
