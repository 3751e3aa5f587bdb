//! `[[obstacle]]`: rigid objects of one or more primitive shapes, standing still or moving
//! along a script.

use nalgebra::{Point3, UnitQuaternion};

use super::motion::waypoint_list;
use crate::motion::MotionScript;
use crate::reader::Table;
use crate::types::{Obstacle, Shape, ShapeKind, ShapePart};

pub(super) fn obstacle(t: &Table<'_, '_>, name: &str) -> Option<Obstacle> {
    let shape = shape_parts(t);
    let colour = t.colour(Obstacle::DEFAULT_COLOUR);
    let reflectivity = t.in_range(
        "reflectivity",
        Some(Obstacle::DEFAULT_REFLECTIVITY),
        0.0,
        1.0,
    );
    let has_pose = t.contains("position") || t.contains("rpy_deg");
    let pose = t.pose();
    let is_static = t.bool_or("static", false);
    let motion = match t.opt_table("motion", format!("obstacle \"{name}\" motion")) {
        Some(m) => {
            if is_static {
                m.error(
                    &m.span(),
                    "a `static` obstacle is part of the cell's background and cannot move: \
                     remove `static` or the `motion`",
                );
            }
            if has_pose {
                m.error(&m.span(), "an obstacle with a `motion` takes its pose from the waypoints: remove `position`/`rpy_deg`");
            }
            let script = waypoint_list(&m, None);
            m.finish();
            script
        }
        None => Some(MotionScript::fixed(
            pose.translation.vector,
            UnitQuaternion::from_rotation_matrix(&pose.rotation),
        )),
    };
    let (kind, parts) = shape?;
    Some(Obstacle {
        name: name.to_string(),
        kind,
        parts,
        colour,
        reflectivity: reflectivity?,
        motion: motion?,
        is_static,
    })
}

/// The shape keys of a table (`shape` plus its dimensions) as obstacle parts.
fn shape_parts(t: &Table<'_, '_>) -> Option<(ShapeKind, Vec<ShapePart>)> {
    let choices: Vec<(&str, ShapeKind)> = ShapeKind::ALL.iter().map(|k| (k.name(), *k)).collect();
    let kind = t.kind_choice("shape", None, &choices)?;
    let single = |shape: Option<Shape>| shape.map(|s| vec![ShapePart::at_origin(s)]);
    let axis_capsule = |default_radius: Option<f64>| -> Option<Shape> {
        let radius = t.positive("radius", default_radius);
        let from = t.opt_vec3("from");
        let to = t.opt_vec3("to");
        let (a, b) = match (from, to) {
            (Some((a, _)), Some((b, _))) => (Point3::from(a), Point3::from(b)),
            (None, None) => {
                let half = t.positive("length", None)? / 2.0;
                (Point3::new(0.0, 0.0, -half), Point3::new(0.0, 0.0, half))
            }
            _ => {
                t.error(
                    &t.span(),
                    "give both `from` and `to`, or `length` along the local z axis",
                );
                return None;
            }
        };
        Some(Shape::Capsule {
            a,
            b,
            radius: radius?,
        })
    };
    let parts = match kind {
        ShapeKind::Box => {
            let half = t.opt_vec3("half_extents");
            match half {
                Some((h, span)) if h.iter().any(|v| *v <= 0.0) => {
                    t.error(
                        &span,
                        format!(
                            "half_extents must all be > 0 (got [{}, {}, {}])",
                            h.x, h.y, h.z
                        ),
                    );
                    None
                }
                Some((h, _)) => single(Some(Shape::Box { half_extents: h })),
                None if t.contains("half_extents") => None,
                None => {
                    t.error(
                        &t.span(),
                        "missing required key `half_extents` (three half sizes in m)",
                    );
                    None
                }
            }
        }
        ShapeKind::Sphere => single(
            t.positive("radius", None)
                .map(|radius| Shape::Sphere { radius }),
        ),
        ShapeKind::Capsule => single(axis_capsule(None)),
        ShapeKind::Stick => single(axis_capsule(Some(Shape::DEFAULT_STICK_RADIUS))),
        ShapeKind::Cylinder => {
            let radius = t.positive("radius", None);
            let length = t.positive("length", None);
            single(radius.zip(length).map(|(radius, l)| Shape::Cylinder {
                radius,
                half_length: l / 2.0,
            }))
        }
        ShapeKind::Container => {
            let inner = t.opt_vec3("inner_size");
            let wall = t.positive("wall", Some(ShapePart::DEFAULT_CONTAINER_WALL));
            match (inner, wall) {
                (Some((s, span)), _) if s.iter().any(|v| *v <= 0.0) => {
                    t.error(&span, "inner_size must all be > 0");
                    None
                }
                (Some((s, _)), Some(w)) => Some(ShapePart::container(s, w)),
                (None, _) if t.contains("inner_size") => None,
                (None, _) => {
                    t.error(
                        &t.span(),
                        "missing required key `inner_size` (inner x, y, z in m)",
                    );
                    None
                }
                _ => None,
            }
        }
        ShapeKind::Compound => {
            let mut parts = Vec::new();
            let tables = t.tables("parts", &format!("{} part", t.context));
            if tables.is_empty() {
                t.error(
                    &t.span(),
                    "a compound shape needs `parts = [{ shape = .., position = .. }, ..]`",
                );
            }
            let mut complete = true;
            for p in tables {
                let offset = p.pose();
                match shape_parts(&p) {
                    Some((k, sub)) if !matches!(k, ShapeKind::Compound | ShapeKind::Container) => {
                        parts.extend(sub.into_iter().map(|s| ShapePart {
                            offset: offset * s.offset,
                            shape: s.shape,
                        }))
                    }
                    Some(_) => {
                        p.error(
                            &p.span(),
                            "a compound part must be a box, sphere, capsule, stick or cylinder",
                        );
                        complete = false;
                    }
                    None => complete = false,
                }
                p.finish();
            }
            complete.then_some(parts)
        }
    }?;
    Some((kind, parts))
}
