//! Which pairs of robot bodies may collide with each other.
//!
//! Bodies joined by a joint never do: their capsules meet at the joint. Bodies two joints
//! apart do not either: around a short middle link (a spherical wrist or shoulder) their
//! capsules overlap whenever the middle joint folds, an artefact of covering links with
//! capsules; the middle joint's limits are what keeps the real links apart. Beyond that, a
//! pair whose capsules overlap in every one of many random configurations is a pair the
//! geometry cannot separate; contacts between them would only fight the joints, so such
//! pairs are excluded too, the way robot description tools mark pairs "always in
//! collision". Every other pair collides.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use workcell_model::{BodyId, Data, Model, Pose, PosedCapsule};
use workcell_scene::Shape;

use crate::distance::capsule_shape_distance;

/// Body pairs whose contacts are ignored: neighbours and inseparable pairs.
pub fn excluded_pairs(model: &Model) -> Vec<(BodyId, BodyId)> {
    let mut pairs = neighbour_pairs(model);
    pairs.extend(inseparable_pairs(model));
    pairs.sort();
    pairs.dedup();
    pairs
}

/// Random configurations tried per robot; the seed is fixed so every run agrees.
const SAMPLES: usize = 256;
const SEED: u64 = 0x5e1f_c011;

/// Bodies one or two joints apart in the tree (lower id first): parent and child,
/// grandparent and grandchild, and two children of one body (a gripper's fingers).
pub fn neighbour_pairs(model: &Model) -> Vec<(BodyId, BodyId)> {
    let parent = |b: usize| model.bodies()[b].parent.map(|p| p.0);
    let mut pairs = Vec::new();
    for j in 0..model.body_count() {
        if let Some(p) = parent(j) {
            pairs.push((BodyId(p), BodyId(j)));
            if let Some(g) = parent(p) {
                pairs.push((BodyId(g), BodyId(j)));
            }
            for k in j + 1..model.body_count() {
                if parent(k) == Some(p) {
                    pairs.push((BodyId(j), BodyId(k)));
                }
            }
        }
    }
    pairs.sort();
    pairs
}

/// Pairs of bodies more than two joints apart (lower id first) whose capsules overlap in
/// every sampled configuration within the joint limits.
pub fn inseparable_pairs(model: &Model) -> Vec<(BodyId, BodyId)> {
    let neighbours = neighbour_pairs(model);
    let has_capsules = |b: usize| model.capsules().iter().any(|c| c.body.0 == b);
    let n = model.body_count();
    // Candidates: every pair still overlapping in all configurations tried so far.
    let mut candidates: Vec<(BodyId, BodyId)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (BodyId(i), BodyId(j))))
        .filter(|&(i, j)| !neighbours.contains(&(i, j)) && has_capsules(i.0) && has_capsules(j.0))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut data = Data::new(model);
    let mut capsules: Vec<PosedCapsule> = Vec::new();
    let mut q = nalgebra::DVector::zeros(model.dof());
    for _ in 0..SAMPLES {
        if candidates.is_empty() {
            break;
        }
        for (i, (lower, upper)) in model.position_limits().enumerate() {
            let (lo, hi) = if lower.is_finite() && upper.is_finite() {
                (lower, upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            q[i] = if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            };
        }
        model.forward_kinematics(&mut data, &q);
        model.posed_capsules(&data, &mut capsules);
        candidates.retain(|&(i, j)| {
            capsules.iter().filter(|c| c.body == i).any(|c1| {
                capsules.iter().filter(|c| c.body == j).any(|c2| {
                    let other = Shape::Capsule {
                        a: c2.a,
                        b: c2.b,
                        radius: c2.radius,
                    };
                    capsule_shape_distance(c1, &other, &Pose::identity()).0 < 0.0
                })
            })
        });
    }
    candidates
}
