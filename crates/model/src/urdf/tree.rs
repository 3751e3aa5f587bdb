//! The tree stage: one root link with every link reachable from it, walked depth-first:
//! a movable joint opens a body, a fixed one merges its child into its parent's body.

use nalgebra::{Rotation3, Unit, Vector3};

use super::document::Document;
use super::index::XmlIndex;
use super::joints::Joints;
use super::links::{Links, pose_from_urdf};
use crate::error::ModelError;
use crate::model::{AxisKind, Body, BodyId, Joint, JointKind, OriginRotation, Pose, RigidInertia};

/// The bodies in depth-first order (parents first), and per link of the URDF the body it
/// belongs to and its pose in that body's frame, and the links in the order visited.
pub(super) struct Tree {
    pub bodies: Vec<Body>,
    pub placement: Vec<Option<(BodyId, Pose)>>,
    pub order: Vec<usize>,
}

/// Walks the robot's links from its root.
pub(super) fn tree(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &urdf_rs::Robot,
    links: &Links<'_>,
    joints: &Joints<'_>,
) -> Result<Tree, ModelError> {
    let Joints {
        specs,
        parent_joint,
    } = joints;
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    // The joint that closes the cycle reached by walking up from `start`.
    let closing_joint = |start: usize| -> Option<&str> {
        let mut visited = vec![false; robot.links.len()];
        let mut current = start;
        loop {
            let j = parent_joint[current]?;
            if visited[current] {
                return Some(specs[j].urdf.name.as_str());
            }
            visited[current] = true;
            current = specs[j].parent;
        }
    };
    let root = match roots.as_slice() {
        [root] => *root,
        [] => {
            let closing = closing_joint(0).unwrap_or(specs[0].urdf.name.as_str());
            return Err(ModelError::Topology {
                location: document.at(index.joint_at(closing)),
                message: format!(
                    "links form a cycle closed by joint \"{closing}\": every link is the child \
                     of a joint, so there is no root link"
                ),
            });
        }
        [first, second, ..] => {
            let names: Vec<&str> = roots
                .iter()
                .map(|&l| robot.links[l].name.as_str())
                .collect();
            return Err(ModelError::Topology {
                location: document.at(index.link_at(&robot.links[*second].name)),
                message: format!(
                    "the robot has {} root links ({}); links \"{}\" and \"{}\" are not connected \
                     by any joint chain — a robot is one tree",
                    roots.len(),
                    names.join(", "),
                    robot.links[*first].name,
                    robot.links[*second].name
                ),
            });
        }
    };
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, spec) in specs.iter().enumerate() {
        children[spec.parent].push(j);
    }

    // Depth-first walk from the root: movable joints open new bodies, fixed ones merge.
    let mut bodies = vec![Body {
        name: robot.links[root].name.clone(),
        parent: None,
        joint: None,
        joint_origin: Pose::identity(),
        inertia: RigidInertia::zero(),
        dof: None,
        mimic: None,
        origin_rotation: OriginRotation::General,
    }];
    // (body, pose of the link in the body frame) per link, once visited.
    let mut placement: Vec<Option<(BodyId, Pose)>> = vec![None; robot.links.len()];
    let mut order = Vec::with_capacity(robot.links.len());
    placement[root] = Some((BodyId(0), Pose::identity()));
    // Links are visited depth-first in declaration order; a body is created when its link
    // is visited, so bodies (and joint coordinates) come in depth-first pre-order.
    let mut stack: Vec<(usize, Option<usize>)> = vec![(root, None)];
    while let Some((link, via)) = stack.pop() {
        if let Some(j) = via {
            let spec = &specs[j];
            let (parent_body, parent_pose) = placement[spec.parent].expect("parent visited first");
            let origin = parent_pose * pose_from_urdf(&spec.urdf.origin);
            placement[link] = Some(match spec.kind {
                None => (parent_body, origin),
                Some(kind) => {
                    bodies.push(movable_body(
                        spec.urdf,
                        kind,
                        &robot.links[link].name,
                        parent_body,
                        origin,
                        index,
                    ));
                    (BodyId(bodies.len() - 1), Pose::identity())
                }
            });
        }
        order.push(link);
        // Push in reverse so children are visited in declaration order.
        for &j in children[link].iter().rev() {
            stack.push((specs[j].child, Some(j)));
        }
    }
    if order.len() != robot.links.len() {
        let stranded: Vec<&str> = (0..robot.links.len())
            .filter(|&l| placement[l].is_none())
            .map(|l| robot.links[l].name.as_str())
            .collect();
        let closing = closing_joint(links.by_name[stranded[0]]);
        return Err(ModelError::Topology {
            location: document.at(closing.and_then(|j| index.joint_at(j))),
            message: format!(
                "links form a cycle: {} cannot be reached from the root link \"{}\"",
                stranded
                    .iter()
                    .map(|n| format!("\"{n}\""))
                    .collect::<Vec<_>>()
                    .join(", "),
                robot.links[root].name
            ),
        });
    }
    Ok(Tree {
        bodies,
        placement,
        order,
    })
}

/// The body opened by a movable joint.
fn movable_body(
    joint: &urdf_rs::Joint,
    kind: JointKind,
    child_name: &str,
    parent: BodyId,
    origin: Pose,
    index: &XmlIndex,
) -> Body {
    let a = joint.axis.xyz;
    let axis = Unit::new_normalize(Vector3::new(a[0], a[1], a[2]));
    let (origin_rotation, rotation) = OriginRotation::classify(origin.rotation.matrix());
    let joint_origin = Pose::from_parts(
        origin.translation,
        Rotation3::from_matrix_unchecked(rotation),
    );
    let limit = &joint.limit;
    let entry = index.joints.get(&joint.name);
    let given = |i: usize| entry.is_some_and(|e| e.has_limit && e.limit_attributes[i]);
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (limit.lower, limit.upper),
    };
    Body {
        name: child_name.to_string(),
        parent: Some(parent),
        joint: Some(Joint {
            name: joint.name.clone(),
            kind,
            axis,
            axis_kind: axis_kind(&axis),
            lower,
            upper,
            // A limit of 0, like one not given, is no limit.
            velocity_limit: if given(3) && limit.velocity > 0.0 {
                limit.velocity
            } else {
                f64::INFINITY
            },
            effort_limit: if given(2) && limit.effort > 0.0 {
                limit.effort
            } else {
                f64::INFINITY
            },
            damping: joint.dynamics.as_ref().map_or(0.0, |d| d.damping),
            friction: joint.dynamics.as_ref().map_or(0.0, |d| d.friction),
        }),
        joint_origin,
        inertia: RigidInertia::zero(),
        dof: None,
        mimic: None,
        origin_rotation,
    }
}

fn axis_kind(axis: &Vector3<f64>) -> AxisKind {
    if *axis == Vector3::x() {
        AxisKind::X
    } else if *axis == Vector3::y() {
        AxisKind::Y
    } else if *axis == Vector3::z() {
        AxisKind::Z
    } else {
        AxisKind::General
    }
}
