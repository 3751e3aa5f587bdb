//! What `workcell check` warns of in a valid scene: the settings that will not work as
//! meant.

use crate::reader::rounded;
use crate::types::{Camera, Scene};

impl Scene {
    /// What a valid scene sets that will not work as meant: a `stale_after` below the age the
    /// perception camera's newest frame reaches between two frames (the arm then stops and
    /// resumes with every frame).
    pub fn warnings(&self) -> Vec<String> {
        let scene = self;
        let mut warnings: Vec<String> = scene
            .robot
            .model
            .load_warnings()
            .iter()
            .map(|w| format!("warning: {w}"))
            .collect();
        warnings.extend(stale_warning(scene));
        warnings.extend(learning_warning(scene));
        warnings
    }
}

/// A learned background takes whatever stands in view while it learns for the static cell:
/// the scene's moving obstacles and people could be among it.
fn learning_warning(scene: &Scene) -> Option<String> {
    if !scene.perception.background.learned() || scene.cameras.is_empty() {
        return None;
    }
    let movers: Vec<String> = scene
        .obstacles
        .iter()
        .filter(|o| !o.is_static)
        .map(|o| format!("obstacle \"{}\"", o.name))
        .chain(
            scene
                .people
                .iter()
                .map(|p| format!("person \"{}\"", p.name)),
        )
        .collect();
    (!movers.is_empty()).then(|| {
        format!(
            "warning: {}: the background is learned from the first {} s, and whatever stands in \
             view then becomes background, to be missed where it later moves away from the \
             camera; this scene has {} in the cell (mark fixtures `static = true` and use \
             background = \"declared\" to be safe)",
            scene.source.display(),
            rounded(scene.perception.background_learn_s),
            movers.join(", ")
        )
    })
}

/// A `stale_after` below what the perception camera can deliver.
fn stale_warning(scene: &Scene) -> Option<String> {
    let uses = scene.obstacle_use();
    let stale_after = (uses.acted_on && uses.source.from_camera())
        .then_some(uses.stale_after)
        .flatten();
    // The slowest of the cameras perception reads.
    let slowest = scene
        .perception
        .cameras
        .iter()
        .filter_map(|&c| scene.cameras.get(c))
        .max_by(|a, b| {
            let age = |c: &Camera| 1.0 / c.rate_hz + c.latency_ticks as f64 * scene.step;
            age(a).total_cmp(&age(b))
        });
    let (Some(limit), Some(camera)) = (stale_after, slowest) else {
        return None;
    };
    let latency = camera.latency_ticks as f64 * scene.step;
    let age = 1.0 / camera.rate_hz + latency;
    if limit >= age {
        return None;
    }
    Some(format!(
        "warning: {}: stale_after = {limit} s is below what camera \"{}\" can deliver: a \
         frame every {:.3} s plus {:.3} s latency leaves the newest estimate up to {:.3} s \
         old, so the arm stops before each frame arrives; leave stale_after out to use the \
         camera's limit ({:.3} s)",
        scene.source.display(),
        camera.name,
        1.0 / camera.rate_hz,
        latency,
        age,
        camera.stale_limit(scene.step)
    ))
}
