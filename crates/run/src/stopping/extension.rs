//! The arm's extension in a stop test (ISO 10218-1 Annex B; docs/safety.md, "Stop test"):
//! how far the EE stands from the axis of the joint braked, as a share of the farthest the
//! joints beyond it can put it, and postures at a given share.

use std::f64::consts::PI;

use nalgebra::DVector;
use workcell_model::{Data, Model};

/// Samples over a joint's range in the search for the farthest posture.
const SAMPLES: usize = 72;
/// Rounds of one joint at a time in that search.
const ROUNDS: usize = 2;
/// Samples over the elbow's range for the postures at a share.
const ELBOW_SAMPLES: usize = 360;

/// The EE's distance from the axis of rotational joint `j` at posture `q` (m).
pub(super) fn axis_distance(model: &Model, data: &mut Data, q: &DVector<f64>, j: usize) -> f64 {
    model.forward_kinematics(data, q);
    let (axis, origin) = model.joint_axis_world(data, j);
    let r = model.ee_pose(data).translation.vector - origin.coords;
    (r - axis * axis.dot(&r)).norm()
}

/// Joint `k`'s range, a continuous joint's as one turn about `around`.
fn range(model: &Model, k: usize, around: f64) -> (f64, f64) {
    let joint = model.joint(k);
    let lower = if joint.lower.is_finite() {
        joint.lower
    } else {
        around - PI
    };
    let upper = if joint.upper.is_finite() {
        joint.upper
    } else {
        around + PI
    };
    (lower, upper)
}

/// `samples + 1` evenly spaced values over joint `k`'s range about `around`.
fn sweep(model: &Model, k: usize, around: f64, samples: usize) -> impl Iterator<Item = f64> {
    let (lower, upper) = range(model, k, around);
    (0..=samples).map(move |i| lower + (upper - lower) * i as f64 / samples as f64)
}

/// The rotational joints after `j` (those that can move the EE relative to j's axis).
fn beyond(model: &Model, j: usize) -> Vec<usize> {
    (j + 1..model.dof())
        .filter(|&k| model.joint(k).kind.is_rotational())
        .collect()
}

/// The posture from `q` with the joints after `j` turned, one at a time over their ranges,
/// to put the EE farthest from j's axis, and that distance (m). `None` for a prismatic
/// joint or one with no rotational joint after it.
pub(super) fn farthest(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    j: usize,
) -> Option<(DVector<f64>, f64)> {
    let later = beyond(model, j);
    if !model.joint(j).kind.is_rotational() || later.is_empty() {
        return None;
    }
    let mut best = (q.clone(), axis_distance(model, data, q, j));
    for _ in 0..ROUNDS {
        for &k in &later {
            let mut trial = best.0.clone();
            for value in sweep(model, k, best.0[k], SAMPLES) {
                trial[k] = value;
                let d = axis_distance(model, data, &trial, j);
                if d > best.1 + 1e-9 {
                    best = (trial.clone(), d);
                }
            }
        }
    }
    Some(best)
}

/// Postures with the EE at about `share` of `far_d` from joint `j`'s axis: the farthest
/// posture `far_q` with its elbow (the joint after `j` whose turning changes the distance
/// most) turned, nearest the share first (then nearest `far_q`), each with the share it
/// reaches. A share the elbow's range cannot reach comes as near as it can. None when no
/// joint beyond `j` changes the distance.
pub(super) fn at_share(
    model: &Model,
    data: &mut Data,
    (far_q, far_d): (&DVector<f64>, f64),
    j: usize,
    share: f64,
) -> Vec<(DVector<f64>, f64)> {
    let elbow_span = |k: usize, data: &mut Data| {
        let mut trial = far_q.clone();
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for value in sweep(model, k, far_q[k], SAMPLES) {
            trial[k] = value;
            let d = axis_distance(model, data, &trial, j);
            (low, high) = (low.min(d), high.max(d));
        }
        high - low
    };
    // No elbow when no joint beyond changes the distance (a wrist's last axis).
    let Some(elbow) = beyond(model, j)
        .into_iter()
        .map(|k| (k, elbow_span(k, data)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, span)| *span > 1e-3 * far_d)
        .map(|(k, _)| k)
    else {
        return Vec::new();
    };
    let mut candidates: Vec<(DVector<f64>, f64)> = sweep(model, elbow, far_q[elbow], ELBOW_SAMPLES)
        .chain(std::iter::once(far_q[elbow]))
        .map(|value| {
            let mut posture = far_q.clone();
            posture[elbow] = value;
            let reached = axis_distance(model, data, &posture, j) / far_d;
            (posture, reached)
        })
        .collect();
    let key = |(posture, reached): &(DVector<f64>, f64)| {
        (
            (reached - share).abs(),
            (posture[elbow] - far_q[elbow]).abs(),
        )
    };
    candidates.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    candidates
}
