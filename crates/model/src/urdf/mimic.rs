//! The mimic stage: each mimic joint's master resolved and checked, and the bodies of mimic
//! joints moved after the rest (keeping depth-first order), so that body i moves coordinate
//! i − 1 for every body with a coordinate of its own.

use std::collections::HashMap;

use super::document::Document;
use super::index::XmlIndex;
use super::joints::Joints;
use super::tree::Tree;
use crate::error::ModelError;
use crate::input::{MAX_MAGNITUDE, shown_number};
use crate::model::{Body, BodyId, Mimic};

/// The largest |multiplier| of a mimic joint: a gripper's fingers follow at ±1, a geared
/// linkage at a few times its master; far beyond, the stiff motor that holds a mimic joint
/// drives the arm unstable.
pub const MAX_MIMIC_MULTIPLIER: f64 = 100.0;

/// Per body whose joint mimics another: its master body, multiplier and offset.
type MimicOf = Vec<Option<(usize, f64, f64)>>;

/// Resolves the mimic joints of `tree` and renumbers its bodies; the degrees of freedom.
pub(super) fn mimic(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &urdf_rs::Robot,
    joints: &Joints<'_>,
    tree: &mut Tree,
    fixed: &[String],
) -> Result<usize, ModelError> {
    for spec in &joints.specs {
        if spec.kind.is_none() && spec.urdf.mimic.is_some() && !fixed.contains(&spec.urdf.name) {
            let name = &spec.urdf.name;
            return Err(document.invalid(
                index.joint_at(name),
                format!("joint \"{name}\""),
                "a fixed joint cannot <mimic> another; make it movable or drop the <mimic>",
            ));
        }
    }
    let mimic_of = masters(document, index, robot, &tree.bodies)?;
    check_chains(document, index, &tree.bodies, &mimic_of)?;
    Ok(renumber(tree, &mimic_of))
}

/// Each body's master, if its joint mimics another (a movable joint, not itself).
fn masters(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &urdf_rs::Robot,
    bodies: &[Body],
) -> Result<MimicOf, ModelError> {
    let urdf_joint: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let body_of_joint: HashMap<&str, usize> = bodies
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, b)| (b.joint.as_ref().expect("movable body").name.as_str(), i))
        .collect();
    // (master body, multiplier, offset) per body whose joint mimics another.
    let mut mimic_of: Vec<Option<(usize, f64, f64)>> = vec![None; bodies.len()];
    for (i, body) in bodies.iter().enumerate().skip(1) {
        let name = &body.joint.as_ref().expect("movable body").name;
        let Some(mimic) = &urdf_joint[name.as_str()].mimic else {
            continue;
        };
        let element = format!("joint \"{name}\"");
        let at = index
            .joints
            .get(name)
            .and_then(|e| e.mimic_position)
            .or(index.joint_at(name));
        let master = match body_of_joint.get(mimic.joint.as_str()) {
            Some(&m) if m == i => {
                return Err(document.invalid(at, &element, "<mimic> names the joint itself"));
            }
            Some(&m) => m,
            None => {
                let why = if urdf_joint.contains_key(mimic.joint.as_str()) {
                    "is fixed"
                } else {
                    "is not declared in this robot"
                };
                return Err(document.invalid(
                    at,
                    &element,
                    format!("<mimic joint=\"{}\">: that joint {why}", mimic.joint),
                ));
            }
        };
        let multiplier = mimic.multiplier.unwrap_or(1.0);
        let offset = mimic.offset.unwrap_or(0.0);
        if !multiplier.is_finite() || !offset.is_finite() {
            return Err(document.invalid(
                at,
                &element,
                "<mimic> multiplier and offset must be finite numbers",
            ));
        }
        if multiplier.abs() > MAX_MIMIC_MULTIPLIER || offset.abs() > MAX_MAGNITUDE {
            return Err(document.invalid(
                at,
                &element,
                format!(
                    "<mimic> multiplier {} and offset {}: a mimic joint follows its master at \
                     most {MAX_MIMIC_MULTIPLIER} times as fast, from an offset of at most \
                     {MAX_MAGNITUDE:e} (docs/robots.md, \"Mimic joints\")",
                    shown_number(multiplier),
                    shown_number(offset)
                ),
            ));
        }
        mimic_of[i] = Some((master, multiplier, offset));
    }
    Ok(mimic_of)
}

/// A mimic joint follows a master that mimics nothing, and nothing movable but mimic
/// joints hangs below one.
fn check_chains(
    document: &Document<'_>,
    index: &XmlIndex,
    bodies: &[Body],
    mimic_of: &MimicOf,
) -> Result<(), ModelError> {
    for (i, entry) in mimic_of.iter().enumerate() {
        let Some((master, _, _)) = entry else {
            continue;
        };
        if mimic_of[*master].is_some() {
            let name = &bodies[i].joint.as_ref().expect("movable body").name;
            return Err(document.invalid(
                index.joint_at(name),
                format!("joint \"{name}\""),
                format!(
                    "<mimic> follows \"{}\", which mimics another joint itself; let it follow \
                     that joint's master directly",
                    bodies[*master].joint.as_ref().expect("movable body").name
                ),
            ));
        }
    }
    for (i, body) in bodies.iter().enumerate().skip(1) {
        if mimic_of[i].is_some() {
            continue;
        }
        let mut ancestor = body.parent;
        while let Some(a) = ancestor {
            if mimic_of[a.0].is_some() {
                let name = &body.joint.as_ref().expect("movable body").name;
                return Err(document.invalid(
                    index.joint_at(name),
                    format!("joint \"{name}\""),
                    format!(
                        "is carried by the mimic joint \"{}\"; below a mimic joint only fixed \
                         and mimic joints are supported",
                        bodies[a.0].joint.as_ref().expect("movable body").name
                    ),
                ));
            }
            ancestor = bodies[a.0].parent;
        }
    }
    Ok(())
}

/// Moves the mimic joints' bodies after the others; the degrees of freedom.
fn renumber(tree: &mut Tree, mimic_of: &MimicOf) -> usize {
    let count = tree.bodies.len();
    let order_of_bodies: Vec<usize> = (0..count)
        .filter(|&i| mimic_of[i].is_none())
        .chain((0..count).filter(|&i| mimic_of[i].is_some()))
        .collect();
    let mut new_index = vec![0; count];
    for (new, &old) in order_of_bodies.iter().enumerate() {
        new_index[old] = new;
    }
    let dof = mimic_of.iter().skip(1).filter(|m| m.is_none()).count();
    let mut old_bodies: Vec<Option<Body>> = std::mem::take(&mut tree.bodies)
        .into_iter()
        .map(Some)
        .collect();
    let mut bodies = Vec::with_capacity(old_bodies.len());
    for &old in &order_of_bodies {
        let mut body = old_bodies[old].take().expect("each body once");
        body.parent = body.parent.map(|p| BodyId(new_index[p.0]));
        let new = bodies.len();
        body.dof = (new >= 1 && new <= dof).then(|| new - 1);
        body.mimic = mimic_of[old].map(|(master, multiplier, offset)| Mimic {
            master: new_index[master] - 1,
            multiplier,
            offset,
        });
        bodies.push(body);
    }
    for entry in tree.placement.iter_mut().flatten() {
        entry.0 = BodyId(new_index[entry.0.0]);
    }
    tree.bodies = bodies;
    dof
}
