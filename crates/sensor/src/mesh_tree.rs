//! Large meshes cast through a bounding-volume tree (docs/sensor.md, "Meshes"): a mesh of
//! more than [`TREE_TRIANGLES`] triangles is one primitive whose rays descend the tree of
//! its triangles, built once per mesh, instead of a primitive per triangle. Far from the
//! camera such a mesh has many triangles per pixel; per-pixel rays through its tree then
//! cost a small part of preparing every triangle, and take no memory per triangle.
//!
//! The tree is parry's triangle-mesh tree (geometry only: the sensor never sees the physics
//! engine's world). Triangles that face away from the ray are skipped, as the renderer skips
//! a mesh triangle that faces away from the camera.

use std::sync::{Arc, Mutex, OnceLock, Weak};

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::Vector as TreeVector;
use parry3d_f64::query::{Ray, RayCullingMode};
use parry3d_f64::shape::TriMesh;
use workcell_model::{Pose, TriangleMesh};

/// Meshes of more triangles than this may be cast through their tree; smaller ones are
/// always cast a triangle at a time.
pub(crate) const TREE_TRIANGLES: usize = 50_000;

/// The cost model that chooses, per frame, between a mesh's tree and its triangles: the
/// time of a noisy frame (what runs render) in microseconds on the two-core machine of the
/// README's figures (docs/sensor.md, "Meshes"), for a pixel of the mesh's rectangle cast
/// through the tree and shaded, a triangle facing the camera prepared, and each row of
/// pixels such a triangle spans.
const TREE_PIXEL_US: f64 = 1.5;
const TRIANGLE_US: f64 = 0.6;
const TRIANGLE_ROW_US: f64 = 0.1;

/// Hits beyond this parameter along a ray are not looked for: farther than any coordinate
/// a scene may hold.
const MAX_RAY_PARAMETER: f64 = 1e9;

/// What the renderer keeps of a large mesh: its box and mean triangle size, found when a
/// camera first sees it, and its tree, built the first time it is cast through it.
pub(crate) struct MeshTree {
    /// The mesh's box in its own frame.
    low: Vector3<f64>,
    high: Vector3<f64>,
    /// Mean over its triangles of the largest side of each one's box (m).
    mean_extent: f64,
    triangles: usize,
    /// The tree; `None` when the geometry library refuses the mesh (it is then cast a
    /// triangle at a time).
    tree: OnceLock<Option<TriMesh>>,
    mesh: Weak<TriangleMesh>,
}

impl MeshTree {
    /// The renderer's record of `mesh` when it has more than [`TREE_TRIANGLES`] triangles.
    pub(crate) fn of(mesh: &Arc<TriangleMesh>) -> Option<Arc<MeshTree>> {
        (mesh.triangles.len() > TREE_TRIANGLES).then(|| record_of(mesh))
    }

    fn tree(&self) -> Option<&TriMesh> {
        self.tree
            .get_or_init(|| {
                let mesh = self.mesh.upgrade()?;
                let vertices = mesh
                    .vertices
                    .iter()
                    .map(|v| tree_vector(&v.coords))
                    .collect();
                TriMesh::new(vertices, mesh.triangles.clone()).ok()
            })
            .as_ref()
    }
}

/// A large mesh seen from one camera: its record and where the camera is in the mesh's
/// frame.
#[derive(Clone)]
pub(crate) struct MeshView {
    record: Arc<MeshTree>,
    /// Rotation from the camera frame into the mesh frame.
    to_mesh: Matrix3<f64>,
    /// The camera's optical centre in the mesh frame.
    origin: Vector3<f64>,
}

impl std::fmt::Debug for MeshView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshView")
            .field("triangles", &self.record.triangles)
            .field("to_mesh", &self.to_mesh)
            .field("origin", &self.origin)
            .finish()
    }
}

impl PartialEq for MeshView {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.record, &other.record)
            && self.to_mesh == other.to_mesh
            && self.origin == other.origin
    }
}

impl MeshView {
    /// The mesh of `record` posed at `pose` (its frame in the world), seen from a camera
    /// whose optical frame is at `camera`.
    pub(crate) fn new(record: Arc<MeshTree>, pose: &Pose, camera: &Pose) -> MeshView {
        let camera_in_mesh = pose.inverse() * camera;
        MeshView {
            record,
            to_mesh: *camera_in_mesh.rotation.matrix(),
            origin: camera_in_mesh.translation.vector,
        }
    }

    /// Whether casting the `pixels` of the mesh's rectangle through its tree is cheaper
    /// than casting its triangles, for a camera of focal length `focal` (pixels), by the
    /// cost model above; builds the tree when it is (false if the tree cannot be built).
    pub(crate) fn tree_is_cheaper(&self, pixels: usize, focal: f64) -> bool {
        let record = &self.record;
        let depth = ((record.low + record.high) / 2.0 - self.origin)
            .norm()
            .max(0.05);
        let rows = 1.0 + record.mean_extent * focal / depth;
        let facing = record.triangles as f64 / 2.0;
        let triangles_us = facing * (TRIANGLE_US + TRIANGLE_ROW_US * rows);
        pixels as f64 * TREE_PIXEL_US < triangles_us && record.tree().is_some()
    }

    /// The mesh's bounding box in the camera frame (around its own box): its smallest and
    /// largest corner.
    pub(crate) fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let record = &self.record;
        let centre = (record.low + record.high) / 2.0;
        let half = (record.high - record.low) / 2.0;
        let to_camera = self.to_mesh.transpose();
        let centre = to_camera * (centre - self.origin);
        let extent = to_camera.abs() * half;
        (centre - extent, centre + extent)
    }

    /// Where the ray t·d (camera frame) first meets a triangle that faces it at a depth of
    /// at least `near` (the near clipping plane): t and the triangle's unit normal in the
    /// camera frame.
    pub(crate) fn cast(&self, d: &Vector3<f64>, near: f64) -> Option<(f64, Vector3<f64>)> {
        let direction = self.to_mesh * d;
        let hit = self.cast_from(&self.origin, &direction, 0.0)?;
        if hit.0 * d.z >= near {
            return Some(hit);
        }
        // Cut by the near clipping plane: the first triangle beyond it.
        let start = near / d.z;
        self.cast_from(&(self.origin + direction * start), &direction, start)
    }

    fn cast_from(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        offset: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        let ray = Ray::new(tree_vector(origin), tree_vector(direction));
        let hit = self.record.tree()?.cast_local_ray_with_culling(
            &ray,
            MAX_RAY_PARAMETER,
            RayCullingMode::IgnoreBackfaces,
        )?;
        let normal = (self.to_mesh.transpose() * vector(hit.normal)).try_normalize(1e-12)?;
        Some((offset + hit.time_of_impact, normal))
    }
}

fn vector(v: TreeVector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn tree_vector(v: &Vector3<f64>) -> TreeVector {
    TreeVector::new(v.x, v.y, v.z)
}

/// The records made so far, one per mesh: keyed by the mesh's allocation, which the weak
/// reference keeps from being reused while the record lives.
static RECORDS: Mutex<Vec<Arc<MeshTree>>> = Mutex::new(Vec::new());

/// The record of `mesh`, made the first time any camera sees it.
fn record_of(mesh: &Arc<TriangleMesh>) -> Arc<MeshTree> {
    let mut records = RECORDS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    records.retain(|record| record.mesh.strong_count() > 0);
    if let Some(record) = records
        .iter()
        .find(|record| std::ptr::eq(record.mesh.as_ptr(), Arc::as_ptr(mesh)))
    {
        return record.clone();
    }
    let (low, high) = mesh.bounds();
    let extent: f64 = (mesh.triangles.iter())
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            (a.coords.sup(&b.coords).sup(&c.coords) - a.coords.inf(&b.coords).inf(&c.coords)).max()
        })
        .sum();
    let record = Arc::new(MeshTree {
        low: low.coords,
        high: high.coords,
        mean_extent: extent / mesh.triangles.len() as f64,
        triangles: mesh.triangles.len(),
        tree: OnceLock::new(),
        mesh: Arc::downgrade(mesh),
    });
    records.push(record.clone());
    record
}
