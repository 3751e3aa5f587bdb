//! Does the robot's own image fit the model through the believed camera pose?
//! (docs/perception.md, "Calibration check").
//!
//! The robot's pose is known from its joints, so its surface in the image is a free
//! calibration target. Every reading near the robot's capsules is compared with the nearest
//! capsule surface: with a correct camera pose the readings lie on it up to the sensor's
//! noise; with a pose error they lie off it by about that error. The residual is the median
//! of the unsigned distances; a few Gauss–Newton steps of a point-to-surface fit estimate
//! the shift of the robot's image that the pose error causes.

use nalgebra::{Matrix3, Point3, Vector3};
use workcell_model::{PosedCapsule, closest_on_segment};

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
            let Some((d, n)) = surface_distance(capsules, &(p + t)) else {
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
