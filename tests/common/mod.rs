//! The regression harness: run a scene file exactly as `workcell run` does and get its
//! metrics back.

#![allow(dead_code)]

use std::path::PathBuf;

use workcell::run::metrics::Metrics;
use workcell::run::run_scene;
use workcell::scene::{Scene, load_scene, load_scene_with};

/// A file under the repository's `scenes/`.
pub fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// Loads `scenes/<name>`.
pub fn scene(name: &str) -> Scene {
    load_scene(scene_path(name)).unwrap_or_else(|e| panic!("{name} does not load:\n{e}"))
}

/// Runs `scenes/<name>` to its end.
pub fn run(name: &str) -> Metrics {
    run_scene(&scene(name)).unwrap_or_else(|e| panic!("{name} failed: {e}"))
}

/// Runs `scenes/<name>` with `--set`-style settings, as `workcell run --set` does.
pub fn run_with(name: &str, settings: &[&str]) -> Metrics {
    let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    let scene = load_scene_with(scene_path(name), &settings)
        .unwrap_or_else(|e| panic!("{name} with {settings:?} does not load:\n{e}"));
    run_scene(&scene).unwrap_or_else(|e| panic!("{name} failed: {e}"))
}

/// The measured value of the `[[expect]]` check called `name`.
pub fn expectation_value(metrics: &Metrics, name: &str) -> f64 {
    metrics
        .expectations
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("no check named {name:?}"))
        .value
}

/// Panics with the failed checks unless every `[[expect]]` passed.
pub fn assert_expectations_passed(metrics: &Metrics) {
    let failed: Vec<_> = metrics.expectations.iter().filter(|e| !e.passed).collect();
    assert!(failed.is_empty(), "failed checks: {failed:#?}");
}
