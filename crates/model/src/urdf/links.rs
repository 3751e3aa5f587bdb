//! The links stage: every link's mass properties checked, so that errors name the link.

use std::collections::HashMap;

use nalgebra::{Matrix3, Point3, Rotation3, Translation3};

use super::document::Document;
use super::index::XmlIndex;
use crate::error::ModelError;
use crate::input::shown_number;
use crate::model::{Pose, RigidInertia};

/// Relative tolerance for the inertia checks (positive definiteness, triangle inequality).
const INERTIA_TOLERANCE: f64 = 1e-9;

/// The robot's links: their places in the URDF's list by name, and each one's mass
/// properties in its own frame.
pub(super) struct Links<'r> {
    pub by_name: HashMap<&'r str, usize>,
    pub inertia: Vec<RigidInertia>,
}

/// Checks every link's `<inertial>`; a robot needs at least one link.
pub(super) fn links<'r>(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &'r urdf_rs::Robot,
) -> Result<Links<'r>, ModelError> {
    let mut by_name = HashMap::new();
    let mut inertia = Vec::with_capacity(robot.links.len());
    for (i, link) in robot.links.iter().enumerate() {
        by_name.insert(link.name.as_str(), i);
        let element = format!("link \"{}\"", link.name);
        let checked = validate_inertial(&link.inertial)
            .map_err(|m| document.invalid(index.link_at(&link.name), &element, m))?;
        inertia.push(checked);
    }
    if robot.links.is_empty() {
        return Err(document.topology(None, "the robot has no <link>".into()));
    }
    Ok(Links { by_name, inertia })
}

/// A URDF `<origin>` as a pose.
pub(super) fn pose_from_urdf(p: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// Whether every number of an `<origin>` is finite.
pub(super) fn finite_pose(p: &urdf_rs::Pose) -> bool {
    p.xyz.iter().chain(p.rpy.iter()).all(|v| v.is_finite())
}

fn eigenvalues_symmetric(m: &Matrix3<f64>) -> [f64; 3] {
    let eig = m.symmetric_eigenvalues();
    [eig[0], eig[1], eig[2]]
}

/// Checks one link's `<inertial>`; returns its mass properties in the link frame.
fn validate_inertial(inertial: &urdf_rs::Inertial) -> Result<RigidInertia, String> {
    let mass = inertial.mass.value;
    if !mass.is_finite() {
        return Err(format!(
            "<inertial> mass must be a finite number (got {})",
            shown_number(mass)
        ));
    }
    if mass < 0.0 {
        return Err(format!(
            "<inertial> mass must be >= 0 (got {})",
            shown_number(mass)
        ));
    }
    if !finite_pose(&inertial.origin) {
        return Err("<inertial> origin has a non-finite value".into());
    }
    let i = &inertial.inertia;
    let values = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if values.iter().any(|v| !v.is_finite()) {
        return Err("<inertia> has a non-finite value".into());
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let scale = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let eig = eigenvalues_symmetric(&tensor);
    let smallest = eig.iter().copied().fold(f64::INFINITY, f64::min);
    let describe = || {
        format!(
            "ixx={} ixy={} ixz={} iyy={} iyz={} izz={}",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        )
    };
    if mass > 0.0 {
        if smallest <= INERTIA_TOLERANCE * scale || scale == 0.0 {
            return Err(format!(
                "<inertia> is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e}; {})",
                eig[0],
                eig[1],
                eig[2],
                describe()
            ));
        }
        // A rigid body's principal moments satisfy the triangle inequality.
        let [a, b, c] = eig;
        let slack = INERTIA_TOLERANCE * scale.max(1e-12) * 10.0;
        if a + b < c - slack || b + c < a - slack || a + c < b - slack {
            return Err(format!(
                "<inertia> is not physically possible: principal moments {a:.6e}, {b:.6e}, {c:.6e} \
                 violate the triangle inequality ({})",
                describe()
            ));
        }
    } else if smallest < -INERTIA_TOLERANCE * scale {
        return Err(format!(
            "<inertia> of a massless link must be zero or positive semi-definite ({})",
            describe()
        ));
    }
    let origin = pose_from_urdf(&inertial.origin);
    let local = RigidInertia {
        mass,
        com: Point3::origin(),
        inertia_com: tensor,
    };
    Ok(local.transformed(&origin))
}
