//! Removing the robot from its own camera image.

use nalgebra::{Point3, Vector3};
use workcell_model::{PosedCapsule, closest_on_segment};

use crate::Cloud;

/// Removes every point inside the robot's collision capsules inflated by `margin`. The
/// capsules come from the measured joint angles and the model, not from the image, so the
/// filter works however much of the robot is hidden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfFilter {
    /// Metres added to every capsule radius (sensor noise, calibration and encoder error).
    pub margin: f64,
}

impl Default for SelfFilter {
    fn default() -> Self {
        SelfFilter { margin: 0.03 }
    }
}

/// Squared distance from `p` to the segment `a`–`b`.
fn segment_distance_squared(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    (p - closest_on_segment(p, a, b)).norm_squared()
}

impl SelfFilter {
    /// True when `p` lies inside one of the inflated `capsules`.
    pub fn is_robot(&self, capsules: &[PosedCapsule], p: &Point3<f64>) -> bool {
        capsules.iter().any(|c| {
            let r = c.radius + self.margin;
            segment_distance_squared(p, &c.a, &c.b) <= r * r
        })
    }

    /// Removes the robot's points from `cloud`; returns how many were removed.
    pub fn apply(&self, capsules: &[PosedCapsule], cloud: &mut Cloud) -> usize {
        if capsules.is_empty() {
            return 0;
        }
        // Most points are far from the arm: one box test first.
        let (lo, hi) = capsule_bounds(capsules, self.margin);
        let before = cloud.len();
        cloud.retain(|p| {
            let outside_box = (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]);
            outside_box || !self.is_robot(capsules, p)
        });
        before - cloud.len()
    }
}

/// The axis-aligned box around `capsules` inflated by `margin`.
pub(crate) fn capsule_bounds(
    capsules: &[PosedCapsule],
    margin: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for c in capsules {
        let r = c.radius + margin;
        lo = lo.inf(&c.a.coords.inf(&c.b.coords).add_scalar(-r));
        hi = hi.sup(&c.a.coords.sup(&c.b.coords).add_scalar(r));
    }
    (lo, hi)
}
