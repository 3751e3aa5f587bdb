//! The geometry stage: per link, in the depth-first order of links, its frame, its mass
//! properties added to its body's, its collision geometry as capsules (and the points of
//! their convex hull) and its visuals.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};

use super::document::Document;
use super::index::XmlIndex;
use super::links::{Links, finite_pose, pose_from_urdf};
use super::tree::Tree;
use crate::error::ModelError;
use crate::input::shown_number;
use crate::mesh::{
    TriangleMesh, capsule_volume, covering_capsule, covering_capsules,
    package_path_from_environment, resolve_mesh_path,
};
use crate::model::{
    BodyId, Capsule, CapsuleFit, CollisionHull, LinkFrame, Pose, Visual, VisualShape,
};

/// Points on each rim of a collision cylinder, for its convex hull.
const CYLINDER_RIM_POINTS: usize = 64;

/// The most capsules one collision mesh is covered by.
pub const MAX_CAPSULES_PER_MESH: usize = 3;

/// What the links are seen and touched as.
pub(super) struct Geometry {
    pub frames: Vec<LinkFrame>,
    pub capsules: Vec<Capsule>,
    pub hulls: Vec<CollisionHull>,
    pub visuals: Vec<Visual>,
}

/// The links' frames, geometry and visuals; their inertias go into `tree`'s bodies.
pub(super) fn geometry(
    document: &Document<'_>,
    index: &XmlIndex,
    robot: &urdf_rs::Robot,
    links: &Links<'_>,
    tree: &mut Tree,
    packages: &[PathBuf],
) -> Result<Geometry, ModelError> {
    let meshes = MeshPaths {
        base: document.source.parent().unwrap_or(Path::new(".")),
        packages: packages
            .iter()
            .cloned()
            .chain(package_path_from_environment())
            .collect(),
    };
    let materials: HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
        .collect();
    let mut geometry = Geometry {
        frames: Vec::with_capacity(robot.links.len()),
        capsules: Vec::new(),
        hulls: Vec::new(),
        visuals: Vec::new(),
    };
    for &l in &tree.order {
        let link = &robot.links[l];
        let (body, link_pose) = tree.placement[l].expect("all links placed");
        geometry.frames.push(LinkFrame {
            name: link.name.clone(),
            body,
            offset: link_pose,
        });
        let inertia = links.inertia[l].transformed(&link_pose);
        let body_inertia = &mut tree.bodies[body.0].inertia;
        *body_inertia = body_inertia.combined(&inertia);
        let element = format!("link \"{}\"", link.name);
        for collision in &link.collision {
            let parts = collision_capsules(collision, &meshes)
                .map_err(|m| document.invalid(index.link_at(&link.name), &element, m))?;
            add_collision(&mut geometry, body, &link.name, &link_pose, parts);
        }
        for visual in &link.visual {
            let shape = visual_shape(visual, &meshes)
                .map_err(|m| document.invalid(index.link_at(&link.name), &element, m))?;
            let rgba = visual.material.as_ref().and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| materials.get(m.name.as_str()).copied())
            });
            geometry.visuals.push(Visual {
                body,
                link: link.name.clone(),
                offset: link_pose * pose_from_urdf(&visual.origin),
                shape,
                rgba,
            });
        }
    }
    Ok(geometry)
}

/// Adds a collision element's capsules of `body` (link `link`, at `link_pose` in the body)
/// and its hull, with how well they fit what they cover.
fn add_collision(
    geometry: &mut Geometry,
    body: BodyId,
    link: &str,
    link_pose: &Pose,
    (parts, covered, points): CollisionParts,
) {
    let capsules = &mut geometry.capsules;
    if let Some(points) = points {
        geometry.hulls.push(CollisionHull {
            body,
            link: link.to_string(),
            points: points.iter().map(|p| link_pose * p).collect(),
            capsules: capsules.len()..capsules.len() + parts.len(),
        });
    }
    // The fit is the group's: all its capsules' volume over the geometry's.
    let total: f64 = parts
        .iter()
        .map(|(a, b, r)| capsule_volume((b - a).norm(), *r))
        .sum();
    let count = parts.len();
    for (k, (a, b, radius)) in parts.into_iter().enumerate() {
        let fit = covered.as_ref().map(|(geometry, volume)| CapsuleFit {
            geometry: geometry.clone(),
            volume_ratio: volume.map(|v| total / v),
            part: (k + 1, count),
        });
        capsules.push(Capsule {
            body,
            link: link.to_string(),
            a: link_pose * a,
            b: link_pose * b,
            radius,
            fit,
        });
    }
}

fn positive(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!("{name} must be > 0 (got {})", shown_number(value)))
    }
}

/// What a capsule covers, when it is fitted to other geometry: its description, and the
/// geometry's volume when it has one (m³).
type Covered = Option<(String, Option<f64>)>;

/// One capsule (a, b, radius) in the link frame.
type Segment = (Point3<f64>, Point3<f64>, f64);

/// A collision element's capsules, what they cover, and its points for a convex hull.
type CollisionParts = (Vec<Segment>, Covered, Option<Vec<Point3<f64>>>);

/// Collision geometry in the link frame as capsules: a capsule or sphere as it is, a
/// cylinder or box covered by the tightest capsule along its principal axis, a mesh by one
/// such capsule or, for a long or bent mesh, a few (`covering_capsules`). A box, cylinder or
/// mesh also gives its points, for its convex hull.
fn collision_capsules(
    collision: &urdf_rs::Collision,
    meshes: &MeshPaths<'_>,
) -> Result<CollisionParts, String> {
    if !finite_pose(&collision.origin) {
        return Err("<collision> origin has a non-finite value".into());
    }
    let origin = pose_from_urdf(&collision.origin);
    match &collision.geometry {
        urdf_rs::Geometry::Capsule { radius, length } => {
            let radius = positive("<capsule> radius", *radius)?;
            if !length.is_finite() || *length < 0.0 {
                return Err(format!("<capsule> length must be >= 0 (got {length})"));
            }
            let half = Vector3::new(0.0, 0.0, length / 2.0);
            Ok((
                vec![(
                    origin * Point3::from(-half),
                    origin * Point3::from(half),
                    radius,
                )],
                None,
                None,
            ))
        }
        urdf_rs::Geometry::Sphere { radius } => {
            let radius = positive("<sphere> radius", *radius)?;
            let centre = origin * Point3::origin();
            Ok((vec![(centre, centre, radius)], None, None))
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            // The capsule that covers a cylinder best: its axis, ends at the faces.
            let radius = positive("<cylinder> radius", *radius)?;
            let length = positive("<cylinder> length", *length)?;
            let half = Vector3::new(0.0, 0.0, length / 2.0);
            let volume = std::f64::consts::PI * radius * radius * length;
            let rims = (0..2 * CYLINDER_RIM_POINTS)
                .map(|k| {
                    let angle = std::f64::consts::TAU * (k % CYLINDER_RIM_POINTS) as f64
                        / CYLINDER_RIM_POINTS as f64;
                    let z = if k < CYLINDER_RIM_POINTS {
                        -half.z
                    } else {
                        half.z
                    };
                    origin * Point3::new(radius * angle.cos(), radius * angle.sin(), z)
                })
                .collect();
            Ok((
                vec![(
                    origin * Point3::from(-half),
                    origin * Point3::from(half),
                    radius,
                )],
                Some(("cylinder".to_string(), Some(volume))),
                Some(rims),
            ))
        }
        urdf_rs::Geometry::Box { size } => {
            let half = Vector3::new(
                positive("<box> size x", size[0])? / 2.0,
                positive("<box> size y", size[1])? / 2.0,
                positive("<box> size z", size[2])? / 2.0,
            );
            let corners: Vec<Point3<f64>> = (0..8)
                .map(|k| {
                    let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    origin * Point3::new(sign(1) * half.x, sign(2) * half.y, sign(4) * half.z)
                })
                .collect();
            let volume = 8.0 * half.x * half.y * half.z;
            Ok((
                vec![covering_capsule(&corners)],
                Some(("box".to_string(), Some(volume))),
                Some(corners),
            ))
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0], s[1], s[2]));
            if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
                return Err(format!(
                    "<mesh> scale must be finite and not 0 (mesh `{filename}`)"
                ));
            }
            let path = resolve_mesh_path(filename, meshes.base, &meshes.packages)?;
            let mesh = TriangleMesh::load(&path, &scale)?;
            let points: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| origin * v).collect();
            let volume = mesh.volume();
            Ok((
                covering_capsules(&points, &mesh.triangles, MAX_CAPSULES_PER_MESH),
                Some((format!("mesh {filename}"), (volume > 0.0).then_some(volume))),
                Some(points),
            ))
        }
    }
}

/// Where a URDF's meshes are looked for: its folder and the package search path.
struct MeshPaths<'p> {
    base: &'p Path,
    packages: Vec<PathBuf>,
}

fn visual_shape(visual: &urdf_rs::Visual, meshes: &MeshPaths<'_>) -> Result<VisualShape, String> {
    if !finite_pose(&visual.origin) {
        return Err("<visual> origin has a non-finite value".into());
    }
    Ok(match &visual.geometry {
        urdf_rs::Geometry::Box { size } => VisualShape::Box {
            half_extents: Vector3::new(
                positive("<box> size x", size[0])? / 2.0,
                positive("<box> size y", size[1])? / 2.0,
                positive("<box> size z", size[2])? / 2.0,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => VisualShape::Cylinder {
            radius: positive("<cylinder> radius", *radius)?,
            length: positive("<cylinder> length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Capsule {
            radius: positive("<capsule> radius", *radius)?,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => VisualShape::Sphere {
            radius: positive("<sphere> radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0], s[1], s[2]));
            if !scale.iter().all(|v| v.is_finite() && *v != 0.0) {
                return Err(format!(
                    "<visual> mesh `{filename}`: scale must be finite and non-zero on every axis"
                ));
            }
            VisualShape::Mesh {
                filename: filename.clone(),
                path: resolve_mesh_path(filename, meshes.base, &meshes.packages)
                    .map_err(|m| format!("<visual> {m}"))?,
                scale,
            }
        }
    })
}
