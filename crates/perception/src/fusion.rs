//! Several cameras, one estimate (docs/perception.md, "Several cameras").
//!
//! Each camera's pipeline runs on its own frames, in its own believed frame. The fusion
//! takes the newest output of every camera and, per control point, the most conservative
//! distance: the smallest of the cameras' estimates from readings, and of the unknown space
//! that no camera sees. A camera's unknown stretch of a zone stays unknown only where every
//! other camera fails to see it too (no reading, a reading in front of it, or out of its
//! image); the nearest such point stands for an obstacle. A camera that cannot be trusted
//! (blinded, frozen, miscalibrated) drops out, and the others carry on.

use nalgebra::{Point3, Vector3};
use workcell_sensor::CameraModel;

use crate::distance::{DistanceEstimate, Occlusion};
use crate::pipeline::{ControlPoint, PerceptionOutput, PerceptionStop, PointEstimate};

/// One camera's newest output with the frame it came from.
#[derive(Clone, Copy)]
pub struct CameraView<'a> {
    pub output: &'a PerceptionOutput,
    /// The camera as its pipeline believes it.
    pub camera: &'a CameraModel,
    /// The frame's depth image (m, row-major, 0 = no reading).
    pub depth: &'a [f32],
}

impl CameraView<'_> {
    /// Whether this camera sees world point `p`: `p` lies in its image and the pixel's
    /// reading is at `p` or beyond it (give or take `tolerance`), so the camera knows what is
    /// there, free space or a surface it reports itself.
    pub fn sees(&self, p: &Point3<f64>, tolerance: f64) -> bool {
        let Some((u, v, z)) = self.camera.pixel_of(p) else {
            return false;
        };
        let reading = self.depth[v * self.camera.width() + u] as f64;
        reading > 0.0 && reading >= z - tolerance
    }

    /// The camera drops out of the fusion: its image cannot be trusted (blinded, frozen,
    /// or its believed pose failed the calibration check).
    fn untrusted(&self) -> bool {
        self.output.health.fault.is_some() || self.output.calibration_fault
    }
}

/// How the fusion weighs unknown space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionSettings {
    /// A point counts as seen by a camera whose reading lies at most this far (m) in front
    /// of it (the sensor's noise).
    pub seen_tolerance: f64,
    /// Unknown stretches are walked in steps of this length (m).
    pub step: f64,
    /// With the unknown policy `stop`: a zone whose fused unknown fraction exceeds this
    /// stops the arm.
    pub stop_fraction: Option<f64>,
}

impl Default for FusionSettings {
    fn default() -> Self {
        FusionSettings {
            seen_tolerance: 0.02,
            step: 0.02,
            stop_fraction: None,
        }
    }
}

/// The fused estimate of several cameras.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FusedOutput {
    /// Exposure time of the oldest frame used (s): the estimate's age is measured from it.
    pub frame_time: f64,
    /// Each camera's frame time (s), in the order of the views.
    pub frame_times: Vec<f64>,
    /// Which cameras took part (the others could not be trusted).
    pub used: Vec<bool>,
    /// Control points with an obstacle, a reading or unknown space, in their zone.
    pub points: Vec<PointEstimate>,
    /// Per control point, the largest unknown fraction the fused estimate allows: the
    /// smallest of the cameras' fractions (the truly unknown part is at most that).
    pub unknown: Vec<f64>,
    pub stop: Option<PerceptionStop>,
}

/// Fuses the newest output of every camera (`views`, each from a pipeline with
/// [`PerceptionSettings::fusion`](crate::PerceptionSettings::fusion) over the same
/// `control_points`). `inside_robot` tells the points inside the robot, where nothing can
/// stand. A camera found blinded, frozen or miscalibrated drops out; when none is left,
/// all of them are used and the first one's request to stop the arm stands. The cameras'
/// own requests to stop for unknown space are replaced by the fused one.
pub fn fuse(
    control_points: &[ControlPoint],
    views: &[CameraView<'_>],
    settings: &FusionSettings,
    inside_robot: impl Fn(&Point3<f64>) -> bool,
) -> FusedOutput {
    let trusted: Vec<bool> = views.iter().map(|v| !v.untrusted()).collect();
    // With no camera left to trust, all of them, and the first one's request to stop.
    let none_trusted = !trusted.contains(&true);
    let used = if none_trusted {
        vec![true; views.len()]
    } else {
        trusted
    };
    let fault_stop = none_trusted
        .then(|| views.iter().find_map(|v| v.output.stop))
        .flatten();
    let frame_times: Vec<f64> = views.iter().map(|v| v.output.frame_time).collect();
    let trusted: Vec<&CameraView<'_>> = views
        .iter()
        .zip(&used)
        .filter_map(|(v, &u)| u.then_some(v))
        .collect();
    let Some(newest) = trusted
        .iter()
        .max_by(|a, b| a.output.frame_time.total_cmp(&b.output.frame_time))
    else {
        return FusedOutput::default();
    };
    let frame_time = trusted
        .iter()
        .map(|v| v.output.frame_time)
        .fold(f64::INFINITY, f64::min);
    let mut points = Vec::new();
    let mut unknown = Vec::with_capacity(control_points.len());
    for (k, point) in control_points.iter().enumerate() {
        // The most conservative reading-based estimate.
        let seen = trusted
            .iter()
            .flat_map(|v| v.output.points.iter())
            .filter(|p| p.control_point == *point && !p.unseen)
            .min_by(|a, b| a.distance.distance.total_cmp(&b.distance.distance))
            .copied();
        let position = newest.output.positions.get(k).copied();
        let fraction = trusted
            .iter()
            .filter_map(|v| v.output.unknown.get(k).copied())
            .fold(f64::INFINITY, f64::min);
        if fraction.is_finite() {
            unknown.push(fraction);
        }
        // The nearest point every camera leaves unknown, if it is nearer than the readings.
        let bound = seen.map_or(f64::INFINITY, |p| p.distance.distance);
        let unseen = position.and_then(|position| {
            nearest_unknown(k, &position, &trusted, settings, bound, &inside_robot)
                .map(|obstacle| (position, obstacle))
        });
        let fused = match (seen, unseen) {
            (_, Some((position, obstacle))) => Some(PointEstimate {
                control_point: *point,
                position,
                obstacle,
                velocity: Vector3::zeros(),
                distance: DistanceEstimate {
                    distance: (obstacle - position).norm(),
                    direct: (obstacle - position).norm(),
                    case: Occlusion::InFront,
                    contour: 0.0,
                },
                unseen: true,
            }),
            (seen, None) => seen,
        };
        points.extend(fused);
    }
    let stop = fault_stop.or(match settings.stop_fraction {
        Some(limit) if unknown.iter().any(|&u| u > limit) => Some(PerceptionStop::UnknownZone),
        _ => None,
    });
    FusedOutput {
        frame_time,
        frame_times,
        used,
        points,
        unknown,
        stop,
    }
}

/// Unknown stretches of one zone walked per camera at most (taken evenly).
const MAX_STRETCHES: usize = 1024;

/// The point nearest `position`, closer than `bound`, on any trusted camera's unknown
/// stretches of zone `k` that no other trusted camera sees (and not inside the robot).
fn nearest_unknown(
    k: usize,
    position: &Point3<f64>,
    views: &[&CameraView<'_>],
    settings: &FusionSettings,
    bound: f64,
    inside_robot: &impl Fn(&Point3<f64>) -> bool,
) -> Option<Point3<f64>> {
    // Every camera's stretches, nearest first (by the distance of their point nearest the
    // control point): once an unknown point is found, no stretch farther than it can hold
    // a nearer one.
    let mut order: Vec<(f64, usize, &[Point3<f64>; 2], f64)> = Vec::new();
    for (a, view) in views.iter().enumerate() {
        let Some(stretches) = view.output.unknown_stretches.get(k) else {
            continue;
        };
        // Neighbouring rays' stretches all but coincide: at most MAX_STRETCHES per camera.
        let every = stretches.len().div_ceil(MAX_STRETCHES).max(1);
        for stretch in stretches.iter().step_by(every) {
            let [from, to] = stretch;
            let along = to - from;
            let length2 = along.norm_squared();
            let s0 = if length2 > 0.0 {
                ((position - from).dot(&along) / length2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let nearest = (from + along * s0 - position).norm();
            if nearest < bound {
                order.push((nearest, a, stretch, s0));
            }
        }
    }
    order.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best: Option<(f64, Point3<f64>)> = None;
    for (nearest, a, [from, to], s0) in order {
        let within = best.map_or(bound, |(b, _)| b);
        if nearest >= within {
            break;
        }
        let unknown_to_all = |p: &Point3<f64>| {
            !inside_robot(p)
                && views
                    .iter()
                    .enumerate()
                    .all(|(b, other)| b == a || !other.sees(p, settings.seen_tolerance))
        };
        // A stretch whose point nearest the control point lies inside the robot gives no
        // stand-in, as for a camera on its own (docs/perception.md, "Unknown space").
        let along = to - from;
        if inside_robot(&(from + along * s0)) {
            continue;
        }
        // The distance from the control point grows both ways from the stretch's point
        // nearest it: walk out each way to the first point every camera leaves unknown, or
        // to the nearest point found so far.
        let steps = (along.norm() / settings.step).ceil().max(1.0);
        for direction in [-1.0, 1.0] {
            let mut n = 0.0;
            loop {
                let s = s0 + direction * n / steps;
                if !(0.0..=1.0).contains(&s) {
                    break;
                }
                let p = from + along * s;
                let d = (p - position).norm();
                if d >= best.map_or(bound, |(b, _)| b) {
                    break;
                }
                if unknown_to_all(&p) {
                    best = Some((d, p));
                    break;
                }
                n += 1.0;
            }
        }
    }
    best.map(|(_, p)| p)
}
