//! The joints stage: every joint's endpoints (declared links, one parent per link), origin,
//! type, axis, limits and dynamics checked.

use nalgebra::Vector3;

use super::document::Document;
use super::index::XmlIndex;
use super::links::{Links, finite_pose};
use crate::error::ModelError;
use crate::input::shown_number;
use crate::model::JointKind;

/// A joint of the URDF with its endpoints (indices of links) and its kind (`None`: fixed).
pub(super) struct JointSpec<'r> {
    pub urdf: &'r urdf_rs::Joint,
    pub parent: usize,
    pub child: usize,
    pub kind: Option<JointKind>,
}

/// The robot's joints, in the URDF's order, and per link the joint it is the child of.
pub(super) struct Joints<'r> {
    pub specs: Vec<JointSpec<'r>>,
    pub parent_joint: Vec<Option<usize>>,
}

/// Checks every joint of `robot`; those named in `fixed` are taken as fixed.
pub(super) fn joints<'r>(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &'r urdf_rs::Robot,
    links: &Links<'_>,
    fixed: &[String],
) -> Result<Joints<'r>, ModelError> {
    let mut specs = Vec::with_capacity(robot.joints.len());
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for joint in &robot.joints {
        let at = index.joint_at(&joint.name);
        let element = format!("joint \"{}\"", joint.name);
        let endpoint = |role: &str, link: &str| {
            links.by_name.get(link).copied().ok_or_else(|| {
                document.invalid(
                    at,
                    &element,
                    format!("{role} link \"{link}\" is not declared in this robot"),
                )
            })
        };
        let parent = endpoint("parent", &joint.parent.link)?;
        let child = endpoint("child", &joint.child.link)?;
        if parent == child {
            return Err(document.topology(
                at,
                format!(
                    "{element}: links form a cycle: \"{}\" is its own parent",
                    joint.child.link
                ),
            ));
        }
        if let Some(other) = parent_joint[child] {
            return Err(document.topology(
                at,
                format!(
                    "{element}: link \"{}\" already has the parent joint \"{}\"; a link can have \
                     only one parent (closed chains are not supported)",
                    joint.child.link, robot.joints[other].name
                ),
            ));
        }
        parent_joint[child] = Some(specs.len());
        let has_limit = index.joints.get(&joint.name).is_some_and(|e| e.has_limit);
        let kind = joint_kind(document, at, &element, joint, has_limit)?
            .filter(|_| !fixed.contains(&joint.name));
        specs.push(JointSpec {
            urdf: joint,
            parent,
            child,
            kind,
        });
    }
    Ok(Joints {
        specs,
        parent_joint,
    })
}

/// A joint's kind (`None`: fixed), with its origin, axis, limits and dynamics checked;
/// `has_limit` says whether the joint has a `<limit>`.
fn joint_kind(
    document: &Document<'_>,
    at: Option<(usize, usize)>,
    element: &str,
    joint: &urdf_rs::Joint,
    has_limit: bool,
) -> Result<Option<JointKind>, ModelError> {
    if !finite_pose(&joint.origin) {
        return Err(document.invalid(at, element, "<origin> has a non-finite value"));
    }
    let kind = match joint.joint_type {
        urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
        urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        urdf_rs::JointType::Fixed => None,
        // Rejected by the index pass with the element's position.
        _ => {
            return Err(document.invalid(at, element, "unsupported joint type"));
        }
    };
    if kind.is_some() {
        let a = joint.axis.xyz;
        let axis = Vector3::new(a[0], a[1], a[2]);
        if !axis.iter().all(|v| v.is_finite()) {
            return Err(document.invalid(at, element, "<axis> has a non-finite value"));
        }
        if axis.norm() < 1e-9 {
            return Err(document.invalid(
                at,
                element,
                format!(
                    "<axis xyz=\"{} {} {}\"> has zero length; a joint axis needs a direction",
                    a[0], a[1], a[2]
                ),
            ));
        }
    }
    if matches!(kind, Some(JointKind::Revolute | JointKind::Prismatic)) {
        if !has_limit {
            return Err(document.invalid(
                at,
                element,
                format!(
                    "a {} joint needs <limit lower=.. upper=.. effort=.. velocity=..>",
                    kind.unwrap().urdf_name()
                ),
            ));
        }
        let l = &joint.limit;
        if !(l.lower.is_finite() && l.upper.is_finite()) {
            return Err(document.invalid(
                at,
                element,
                format!(
                    "<limit> lower and upper must be finite (got {} and {})",
                    shown_number(l.lower),
                    shown_number(l.upper)
                ),
            ));
        }
        if l.lower > l.upper {
            return Err(document.invalid(
                at,
                element,
                format!(
                    "<limit> lower ({}) is above upper ({})",
                    shown_number(l.lower),
                    shown_number(l.upper)
                ),
            ));
        }
    }
    if kind.is_some() && has_limit {
        for (name, value) in [
            ("effort", joint.limit.effort),
            ("velocity", joint.limit.velocity),
        ] {
            if value.is_nan() || value < 0.0 {
                return Err(document.invalid(
                    at,
                    element,
                    format!("<limit> {name} must be >= 0 (got {})", shown_number(value)),
                ));
            }
        }
    }
    if let Some(d) = &joint.dynamics {
        for (name, value) in [("damping", d.damping), ("friction", d.friction)] {
            if !value.is_finite() || value < 0.0 {
                return Err(document.invalid(
                    at,
                    element,
                    format!(
                        "<dynamics> {name} must be >= 0 (got {})",
                        shown_number(value)
                    ),
                ));
            }
        }
    }
    Ok(kind)
}
