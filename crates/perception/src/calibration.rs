//! Does the robot's own image fit the model through the believed camera pose?
//! (docs/perception.md, "Calibration check").
//!
//! The robot's pose is known from its joints, so its surface in the image is a free
//! calibration target. Every reading near the robot's surface (its capsules, or the meshes
//! the camera sees) is compared with the nearest point of that surface: with a correct
//! camera pose the readings lie on it up to the sensor's noise; with a pose error they lie
//! off it by about that error. The residual is the median of the unsigned distances; a few
//! Gauss–Newton steps of a point-to-surface fit estimate the shift of the robot's image that
//! the pose error causes.

use std::sync::Arc;

use nalgebra::{Matrix3, Point3, Vector3};
use parry3d_f64::math::Vector as EngineVector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::TriMesh;
use workcell_model::{BodyId, Pose, PosedCapsule, TriangleMesh, closest_on_segment};

/// When the check runs and what it tolerates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationSettings {
    pub mode: CalibrationCheck,
    /// A residual above this (m) means the believed pose is wrong.
    pub threshold: f64,
    /// Readings within this distance (m) of a capsule surface take part.
    pub band: f64,
    /// Fewer readings than this give no measurement.
    pub min_points: usize,
    /// Frames measured by the check at the start (their median residual decides).
    pub start_frames: usize,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        CalibrationSettings {
            mode: CalibrationCheck::Start,
            threshold: 0.01,
            band: 0.1,
            min_points: 100,
            start_frames: 5,
        }
    }
}

/// When the calibration is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationCheck {
    Off,
    /// Over the first frames that measure it; the verdict holds for the run.
    Start,
    /// Every frame on its own.
    Continuous,
}

/// One measurement of how well the robot's image fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationEstimate {
    /// Median distance (m) of the readings from the robot's surface.
    pub residual: f64,
    /// Readings used.
    pub points: usize,
    /// How far the robot's image lies off the model (m, world): the shift that best moves
    /// the readings onto the robot's surface, reversed. A camera pose error shows as this
    /// shift at the robot (a rotation error as its angle times the distance).
    pub offset: Vector3<f64>,
}

/// Signed distance of `p` from the surface of the nearest capsule, with the surface normal
/// there.
fn surface_distance(capsules: &[PosedCapsule], p: &Point3<f64>) -> Option<(f64, Vector3<f64>)> {
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for c in capsules {
        let axis = closest_on_segment(p, &c.a, &c.b);
        let offset = p - axis;
        let length = offset.norm();
        let d = length - c.radius;
        if best.is_none_or(|(b, _)| d < b) && length > 1e-9 {
            best = Some((d, offset / length));
        }
    }
    best
}

/// Most readings fed to the fit (taken evenly from the candidates).
const MAX_FIT_POINTS: usize = 2000;

/// The fit of `points` (readings through the believed pose, background already removed) to
/// the robot's `capsules`; `None` with fewer than `settings.min_points` readings within the
/// band.
pub fn calibration_estimate(
    settings: &CalibrationSettings,
    capsules: &[PosedCapsule],
    points: &[Point3<f64>],
) -> Option<CalibrationEstimate> {
    // Each reading near the robot with its distance from the surface, measured once.
    let near: Vec<(Point3<f64>, f64)> = points
        .iter()
        .filter_map(|p| {
            surface_distance(capsules, p)
                .map(|(d, _)| (*p, d.abs()))
                .filter(|(_, d)| *d <= settings.band)
        })
        .collect();
    fit(settings, &near, |p| surface_distance(capsules, p))
}

/// [`calibration_estimate`] against the robot's meshes (`meshes`, posed by the body poses
/// `poses`), for a camera that sees the robot's true surface rather than its covering
/// `capsules`. The capsules pick the candidates cheaply (a reading within the band of a
/// mesh inside them is within the band outside them); at most twice the fit's points are
/// then measured against the meshes.
pub fn calibration_estimate_on_meshes(
    settings: &CalibrationSettings,
    meshes: &RobotMeshes,
    poses: &[Pose],
    capsules: &[PosedCapsule],
    points: &[Point3<f64>],
) -> Option<CalibrationEstimate> {
    let candidates: Vec<&Point3<f64>> = points
        .iter()
        .filter(|p| surface_distance(capsules, p).is_some_and(|(d, _)| d <= settings.band))
        .collect();
    if candidates.len() < settings.min_points.max(1) {
        return None;
    }
    let every = candidates.len().div_ceil(2 * MAX_FIT_POINTS);
    let surface = |p: &Point3<f64>| meshes.nearest(poses, p, settings.band);
    let near: Vec<(Point3<f64>, f64)> = candidates
        .into_iter()
        .step_by(every)
        .filter_map(|p| surface(p).map(|(d, _)| (*p, d)))
        .collect();
    fit(settings, &near, surface)
}

/// The residual and offset of the readings `near` (each with its unsigned distance from the
/// surface), `surface` giving the signed distance and the direction away from the surface.
fn fit(
    settings: &CalibrationSettings,
    near: &[(Point3<f64>, f64)],
    surface: impl Fn(&Point3<f64>) -> Option<(f64, Vector3<f64>)>,
) -> Option<CalibrationEstimate> {
    if near.len() < settings.min_points.max(1) {
        return None;
    }
    let every = near.len().div_ceil(MAX_FIT_POINTS);
    let sample: Vec<Point3<f64>> = near.iter().step_by(every).map(|(p, _)| *p).collect();
    let mut residuals: Vec<f64> = near.iter().step_by(every).map(|(_, d)| *d).collect();
    residuals.sort_by(f64::total_cmp);
    let residual = residuals[residuals.len() / 2];
    // Gauss–Newton on the shift t that moves every reading to p + t, with Huber weights
    // against readings that are not the robot's. Only the shift: seen from a camera a few
    // metres away, a rotation of the camera moves the robot's image almost as a shift does,
    // and a fit of both could not tell them apart.
    let mut t = Vector3::zeros();
    let huber = (2.0 * residual).max(0.005);
    for _ in 0..10 {
        let mut normal = Matrix3::<f64>::zeros();
        let mut rhs = Vector3::<f64>::zeros();
        for p in &sample {
            let Some((d, n)) = surface(&(p + t)) else {
                continue;
            };
            if d.abs() > settings.band {
                continue;
            }
            let weight = if d.abs() <= huber {
                1.0
            } else {
                huber / d.abs()
            };
            normal += weight * n * n.transpose();
            rhs -= weight * d * n;
        }
        // Levenberg damping keeps directions the surface does not constrain at zero.
        let damping = 1e-3 * normal.trace().max(1e-12) / 3.0;
        let Some(step) = (normal + Matrix3::identity() * damping).cholesky() else {
            break;
        };
        let delta = step.solve(&rhs);
        t += delta;
        if delta.norm() < 1e-5 {
            break;
        }
    }
    Some(CalibrationEstimate {
        residual,
        points: near.len(),
        offset: -t,
    })
}

/// The surface meshes of the robot's links, each with a bounding-volume tree for
/// nearest-point queries: what the calibration check compares with when the camera sees
/// the meshes (docs/perception.md, "Calibration check").
#[derive(Clone)]
pub struct RobotMeshes {
    links: Vec<(BodyId, TriMesh)>,
}

impl std::fmt::Debug for RobotMeshes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotMeshes")
            .field("links", &self.links.len())
            .finish()
    }
}

impl RobotMeshes {
    /// The meshes, each in the frame of its body. A mesh without triangles has no surface
    /// to compare with and is left out.
    pub fn new(meshes: &[(BodyId, Arc<TriangleMesh>)]) -> Self {
        let links = meshes
            .iter()
            .filter_map(|(body, mesh)| {
                let vertices = mesh
                    .vertices
                    .iter()
                    .map(|v| EngineVector::new(v.x, v.y, v.z))
                    .collect();
                // Without flags the only refusal is an empty index list.
                let tree = TriMesh::new(vertices, mesh.triangles.clone()).ok()?;
                Some((*body, tree))
            })
            .collect();
        RobotMeshes { links }
    }

    /// Distance (m, unsigned) of world point `p` from the nearest mesh surface within
    /// `max`, with the unit direction from that surface point to `p` (zero on the surface,
    /// to within 10⁻¹² m); `None` beyond `max`. Links are posed by `poses` (the world pose
    /// of every body).
    pub fn nearest(
        &self,
        poses: &[Pose],
        p: &Point3<f64>,
        max: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        let mut best: Option<(f64, Vector3<f64>)> = None;
        for (body, mesh) in &self.links {
            let pose = &poses[body.0];
            let local = pose.inverse_transform_point(p);
            let within = best.map_or(max, |(d, _)| d);
            let Some(projection) = mesh.project_local_point_with_max_dist(
                EngineVector::new(local.x, local.y, local.z),
                false,
                within,
            ) else {
                continue;
            };
            let q = projection.point;
            let away = local - Point3::new(q.x, q.y, q.z);
            let d = away.norm();
            if d <= within && best.is_none_or(|(b, _)| d < b) {
                // On the surface the direction is undefined: zero, which the fit's normal
                // equations ignore.
                let direction = if d > 1e-12 {
                    away / d
                } else {
                    Vector3::zeros()
                };
                best = Some((d, pose.rotation * direction));
            }
        }
        best
    }
}
