//! Scenes for the simulation tests, written as TOML the way users write them.

#![allow(dead_code)]

use nalgebra::DVector;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use workcell_model::Model;
use workcell_scene::{Scene, parse_scene};

/// A scene with `robot` at `q`, no floor unless `extra` adds one, and `extra` appended.
pub fn scene(robot: &str, q: &[f64], extra: &str) -> Scene {
    let q: Vec<String> = q.iter().map(|v| format!("{v:?}")).collect();
    let text = format!(
        "[scene]\nname = \"test\"\nduration = 10.0\nfloor = false\n\n\
         [robot]\nmodel = \"{robot}\"\nq = [{}]\n\n[controller]\nkind = \"none\"\n\n{extra}",
        q.join(", ")
    );
    match parse_scene(&text, std::path::Path::new("test.toml")) {
        Ok(s) => s,
        Err(e) => panic!("test scene does not load:\n{e}\n{text}"),
    }
}

pub fn model(robot: &str) -> Model {
    Model::from_robot_name(robot).expect("built-in robot")
}

/// A configuration drawn uniformly from the middle `fraction` of every joint range.
pub fn random_q(model: &Model, rng: &mut ChaCha8Rng, fraction: f64) -> DVector<f64> {
    DVector::from_iterator(
        model.dof(),
        model.joints().map(|j| {
            let (lo, hi) = if j.lower.is_finite() {
                (j.lower, j.upper)
            } else {
                (-3.0, 3.0)
            };
            let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0 * fraction);
            rng.random_range(mid - half..mid + half)
        }),
    )
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}
