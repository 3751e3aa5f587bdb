//! The regression harness: run a scene file exactly as `workcell run` does and get its
//! metrics back.

#![allow(dead_code)]

use std::path::PathBuf;

use workcell::scene::{Scene, load_scene};
use workcell_app::metrics::Metrics;
use workcell_app::run::run_scene;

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
    run_scene(&scene(name), None).unwrap_or_else(|e| panic!("{name} failed: {e}"))
}

/// Panics with the failed checks unless every `[[expect]]` passed.
pub fn assert_expectations_passed(metrics: &Metrics) {
    let failed: Vec<_> = metrics.expectations.iter().filter(|e| !e.passed).collect();
    assert!(failed.is_empty(), "failed checks: {failed:#?}");
}
