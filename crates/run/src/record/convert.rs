//! Our geometry and colours as the viewer's types: points, poses, capsules, meshes and
//! primitive shapes.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use re_sdk::RecordingStream;
use workcell_model::Pose;
use workcell_scene::{ObjectId, Shape, VisualMesh};

/// The rerun types a recording is made of.
pub(super) mod rr {
    pub use re_sdk_types::archetypes::*;
    pub use re_sdk_types::components::{Color, FillMode, MediaType};
    pub use re_sdk_types::datatypes::{Quaternion, Rgba32, UVec3D};
}

/// A recording error's message.
pub(super) fn error(e: impl std::fmt::Display) -> String {
    format!("recording: {e}")
}

pub(super) fn point(p: &Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

pub(super) fn transform(pose: &Pose) -> rr::Transform3D {
    let t = pose.translation.vector;
    let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    rr::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rr::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// Capsules between pairs of points: rerun's capsules run along +z from their origin.
pub(super) fn capsules(
    segments: impl IntoIterator<Item = (Point3<f64>, Point3<f64>, f64)>,
) -> rr::Capsules3D {
    let (mut lengths, mut radii, mut starts, mut rotations) = (vec![], vec![], vec![], vec![]);
    for (a, b, radius) in segments {
        let axis = b - a;
        let rotation = UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), &axis)
            .unwrap_or_else(|| {
                // Parallel (or zero length): identity, or a half turn for −z.
                if axis.z < 0.0 {
                    UnitQuaternion::from_axis_angle(
                        &nalgebra::Vector3::x_axis(),
                        std::f64::consts::PI,
                    )
                } else {
                    UnitQuaternion::identity()
                }
            });
        lengths.push(axis.norm() as f32);
        radii.push(radius as f32);
        starts.push(point(&a));
        rotations.push(rr::Quaternion::from_xyzw([
            rotation.i as f32,
            rotation.j as f32,
            rotation.k as f32,
            rotation.w as f32,
        ]));
    }
    rr::Capsules3D::from_lengths_and_radii(lengths, radii)
        .with_translations(starts)
        .with_quaternions(rotations)
}

pub(super) fn colour(rgb: [f64; 3]) -> rr::Color {
    let c = rgb.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    rr::Color::from_rgb(c[0], c[1], c[2])
}

/// A visual mesh as the viewer's mesh, its vertices in the link's frame, with smooth normals
/// (each vertex's the area-weighted sum of its triangles') and the URDF's colour.
pub(super) fn visual_mesh(visual: &VisualMesh) -> rr::Mesh3D {
    let (points, mesh) = (&visual.mesh.vertices, &visual.mesh);
    let mut normals = vec![Vector3::<f64>::zeros(); points.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let n = (points[b] - points[a]).cross(&(points[c] - points[a]));
        for i in [a, b, c] {
            normals[i] += n;
        }
    }
    let rgba = visual.rgba.unwrap_or([0.85, 0.85, 0.85, 1.0]);
    let c = rgba.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    rr::Mesh3D::new(points.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]))
        .with_triangle_indices(mesh.triangles.iter().map(|t| rr::UVec3D::from(*t)))
        .with_vertex_normals(normals.iter().map(|n| {
            let n = n.try_normalize(1e-18).unwrap_or(Vector3::z());
            [n.x as f32, n.y as f32, n.z as f32]
        }))
        .with_albedo_factor(rr::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3]))
}

/// Logs `shape` at `offset` (in the entity's frame) under `entity`.
pub(super) fn log_shape(
    stream: &RecordingStream,
    entity: &str,
    shape: &Shape,
    offset: &Pose,
    rgb: [f64; 3],
) -> Result<(), String> {
    let t = offset.translation.vector;
    let centre = [t.x as f32, t.y as f32, t.z as f32];
    let q = UnitQuaternion::from_rotation_matrix(&offset.rotation);
    let rotation = rr::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
    let c = colour(rgb);
    let result = match *shape {
        Shape::Box { half_extents } => stream.log_static(
            entity,
            &rr::Boxes3D::from_centers_and_half_sizes(
                [centre],
                [[
                    half_extents.x as f32,
                    half_extents.y as f32,
                    half_extents.z as f32,
                ]],
            )
            .with_quaternions([rotation])
            .with_colors([c])
            .with_fill_mode(rr::FillMode::Solid),
        ),
        Shape::Sphere { radius } => stream.log_static(
            entity,
            &rr::Ellipsoids3D::from_centers_and_radii([centre], [radius as f32])
                .with_colors([c])
                .with_fill_mode(rr::FillMode::Solid),
        ),
        Shape::Capsule { a, b, radius } => stream.log_static(
            entity,
            &capsules([(offset * a, offset * b, radius)]).with_colors([c]),
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => stream.log_static(
            entity,
            &rr::Cylinders3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_centers([centre])
                .with_quaternions([rotation])
                .with_colors([c]),
        ),
    };
    result.map_err(error)
}

/// Point colours by ground-truth label.
pub(super) fn label_colour(label: ObjectId) -> [u8; 3] {
    match label {
        ObjectId::Robot(_) => [240, 140, 30],
        ObjectId::Person { .. } => [60, 130, 240],
        ObjectId::Obstacle(_) => [70, 200, 90],
        ObjectId::Floor => [150, 150, 150],
    }
}
