//! The last stage: a moving body without mass given the minimum, the end effector chosen,
//! the model made, and refused when its mass matrix would be singular.

use nalgebra::{Matrix3, Point3, Vector3};

use super::document::Document;
use super::geometry::Geometry;
use super::index::XmlIndex;
use super::tree::Tree;
use crate::error::ModelError;
use crate::input::shown_number;
use crate::model::{Body, BodyId, FrameId, LinkFrame, Model, Pose, RigidInertia};
use crate::spatial::SpatialInertia;

/// Mass (kg) given to a moving link that has none and carries none.
pub const MINIMUM_LINK_MASS: f64 = 0.01;
/// Radius (m) of the solid sphere whose inertia such a link gets, about its frame origin.
pub const MINIMUM_LINK_RADIUS: f64 = 0.02;

/// A moving body whose links, and every link it carries, have no mass would make the mass
/// matrix singular: it gets a small documented mass instead, with a warning
/// (docs/robots.md, "Links without mass"). The warnings.
pub(super) fn give_massless_links_mass(document: &Document<'_>, tree: &mut Tree) -> Vec<String> {
    let mut warnings = Vec::new();
    let bodies = &mut tree.bodies;
    let mut carried = vec![0.0; bodies.len()];
    for i in (1..bodies.len()).rev() {
        let inertia = &bodies[i].inertia;
        carried[i] += inertia.mass + inertia.inertia_com.trace();
        if let Some(parent) = bodies[i].parent {
            carried[parent.0] += carried[i];
        }
    }
    for (i, body) in bodies.iter_mut().enumerate().skip(1) {
        if carried[i] > 0.0 {
            continue;
        }
        let moment = 0.4 * MINIMUM_LINK_MASS * MINIMUM_LINK_RADIUS * MINIMUM_LINK_RADIUS;
        body.inertia = RigidInertia {
            mass: MINIMUM_LINK_MASS,
            com: Point3::origin(),
            inertia_com: Matrix3::identity() * moment,
        };
        warnings.push(format!(
            "{}: link \"{}\" (moved by joint \"{}\") has no mass and carries none; it is \
             given {} kg and the inertia of a {} m sphere so that the mass matrix stays invertible",
            document.source.display(),
            body.name,
            body.joint.as_ref().map_or("", |j| j.name.as_str()),
            MINIMUM_LINK_MASS,
            MINIMUM_LINK_RADIUS
        ));
    }
    warnings
}

/// The model of `robot` from its stages' results, checked for a singular mass matrix.
pub(super) fn model(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &urdf_rs::Robot,
    (tree, dof): (Tree, usize),
    geometry: Geometry,
    warnings: Vec<String>,
) -> Result<Model, ModelError> {
    let Geometry {
        frames,
        capsules,
        hulls,
        visuals,
    } = geometry;
    let bodies = tree.bodies;
    let ee_frame = choose_ee_frame(&frames, &bodies);
    let spatial_inertia = bodies
        .iter()
        .map(|b| SpatialInertia::from_rigid(&b.inertia))
        .collect();
    let model = Model {
        spatial_inertia,
        dof,
        name: robot.name.clone(),
        source: document.source.clone(),
        bodies,
        frames,
        capsules,
        hulls,
        visuals,
        ee_frame,
        base_pose: Pose::identity(),
        gravity: Vector3::new(0.0, 0.0, -9.81),
        warnings,
        packages: Vec::new(),
    };
    // A joint that moves no mass and no inertia makes M singular: refuse it here rather
    // than as a failed factorisation in a controller.
    let n = model.dof();
    let mut data = crate::Data::new(&model);
    let mut mass = nalgebra::DMatrix::zeros(n, n);
    let zero = nalgebra::DVector::zeros(n);
    model.mass_matrix(&mut data, &zero, &mut mass);
    let mut gravity = nalgebra::DVector::zeros(n);
    model.gravity_torques(&mut data, &zero, &mut gravity);
    if mass.iter().chain(gravity.iter()).any(|v| !v.is_finite()) {
        return Err(ModelError::Invalid {
            location: document.at(Some((1, 1))),
            element: "<robot>".into(),
            message: "the mass matrix or the gravity torques are not finite at q = 0: check \
                      the masses, inertias and origins for extreme values"
                .into(),
        });
    }
    for i in 0..n {
        if mass[(i, i)].is_nan() || mass[(i, i)] <= 1e-12 {
            let name = &model.joint(i).name;
            let moved = carried_mass(&model, i);
            let why = if moved > 0.0 {
                format!(
                    "moves {} kg but almost no inertia about its axis ({} kg·m² or kg, at most \
                     1e-12), so the mass matrix would be singular: check the <inertia> of the \
                     links it carries",
                    shown_number(moved),
                    shown_number(mass[(i, i)])
                )
            } else {
                "moves no mass or inertia (the links it carries have no <inertial>), so the \
                 mass matrix would be singular"
                    .to_string()
            };
            return Err(document.invalid(index.joint_at(name), format!("joint \"{name}\""), why));
        }
    }
    Ok(model)
}

/// The mass (kg) that joint `joint` of `model` moves: its body's and its descendants'.
fn carried_mass(model: &Model, joint: usize) -> f64 {
    let bodies = model.bodies();
    let moved = |b: usize| {
        let mut current = Some(BodyId(b));
        while let Some(c) = current {
            if bodies[c.0].dof == Some(joint) {
                return true;
            }
            current = bodies[c.0].parent;
        }
        false
    };
    (0..bodies.len())
        .filter(|&b| moved(b))
        .map(|b| bodies[b].inertia.mass)
        .sum()
}

/// A frame named `*_ee` if any; otherwise the last frame of the deepest chain, leaving out
/// a gripper's fingers: bodies moved by a mimic joint, and a body whose joint a mimic joint
/// beside it (not carried by it) follows.
fn choose_ee_frame(frames: &[LinkFrame], bodies: &[Body]) -> FrameId {
    if let Some(i) = frames.iter().position(|f| f.name.ends_with("_ee")) {
        return FrameId(i);
    }
    let fingers = crate::model::finger_bodies(bodies);
    let finger = |body: BodyId| fingers[body.0];
    let depth = |body: BodyId| {
        let mut d = 0;
        let mut current = bodies[body.0].parent;
        while let Some(p) = current {
            d += 1;
            current = bodies[p.0].parent;
        }
        d
    };
    // Frames come in depth-first order, so among frames on the deepest body the last one
    // is the tip of its chain (fixed children follow their parent link).
    let mut best = 0;
    let mut best_depth = 0;
    for (i, frame) in frames.iter().enumerate() {
        if finger(frame.body) {
            continue;
        }
        let d = depth(frame.body);
        let continues_chain = i > 0 && frames[best].body == frame.body;
        if d > best_depth || (d == best_depth && continues_chain) {
            best = i;
            best_depth = d;
        }
    }
    FrameId(best)
}
