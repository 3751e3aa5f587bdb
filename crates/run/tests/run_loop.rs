//! The run loop's camera frames: developed beside the physics, counted and delivered as if
//! each had been developed on the spot, also when a run ends early.

use std::path::Path;

use workcell_run::observer::Progress;
use workcell_run::{Observer, run_observed, run_scene};
use workcell_scene::load_scene_with;

fn scene(name: &str, settings: &[&str]) -> workcell_scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    load_scene_with(&path, &settings).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Asks the run to end after a given number of ticks, as Ctrl-C does.
struct StopAfter(u64, u64);

impl Observer for StopAfter {
    fn after_tick(&mut self, progress: &Progress<'_>) {
        self.1 = progress.ticks_done;
    }
    fn stop_requested(&self) -> bool {
        self.1 >= self.0
    }
}

#[test]
fn frames_still_developing_when_a_run_stops_are_counted() {
    // 30 Hz at 1 ms ticks: frames are exposed at ticks 0, 33 and 66.
    for (name, what) in [
        ("bench_workcell.toml", "frames nobody reads"),
        (
            "s002_occluded_box.toml",
            "frames perception reads 33 ticks late",
        ),
    ] {
        let scene = scene(name, &[]);
        let metrics = run_observed(&scene, &mut StopAfter(70, 0)).expect("runs");
        assert_eq!(metrics.ticks, 70, "{what}");
        assert!(!metrics.completed, "{what}");
        assert_eq!(metrics.camera_frames, 3, "{what}");
    }
}

#[test]
fn perception_reaches_the_controller_after_the_latency_and_runs_repeat_exactly() {
    // The occluded box with its camera's latency and with none: the estimates differ, and
    // each run repeats bit for bit (frames are collected at ticks the scene fixes, never
    // when a thread happens to finish).
    let run = |latency: &str| {
        let setting = format!("camera.kinect.latency_ticks={latency}");
        let scene = scene("s002_occluded_box.toml", &["scene.duration=2.6", &setting]);
        run_scene(&scene).expect("runs")
    };
    let (late, mut late_again, prompt) = (run("33"), run("33"), run("0"));
    // Only the wall clock may differ.
    late_again.wall_time_s = late.wall_time_s;
    late_again.real_time_factor = late.real_time_factor;
    late_again.timing_us = late.timing_us;
    assert_eq!(late, late_again);
    assert_eq!(late.camera_frames, 78);
    let error = |m: &workcell_run::Metrics| m.perception_error_m.as_ref().map(|e| e.frames);
    assert!(
        error(&late).is_some_and(|frames| frames > 0),
        "the box was seen"
    );
    assert_ne!(
        late.ee_error_m, prompt.ee_error_m,
        "the latency changes the estimates used"
    );
}

#[test]
fn frames_developed_beside_the_physics_give_the_run_of_frames_developed_on_the_spot() {
    // Inside rayon's pool a run develops every frame on the spot, in the loop; outside it,
    // frames perception reads 33 ticks late develop on another thread meanwhile. The two
    // runs must be the same, bit for bit.
    let scene = scene("s002_occluded_box.toml", &["scene.duration=2.6"]);
    let beside = run_scene(&scene).expect("runs");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let mut on_the_spot = pool.install(|| run_scene(&scene)).expect("runs");
    on_the_spot.wall_time_s = beside.wall_time_s;
    on_the_spot.real_time_factor = beside.real_time_factor;
    on_the_spot.timing_us = beside.timing_us;
    assert!(
        beside.perception_error_m.is_some(),
        "perception read the frames"
    );
    assert_eq!(beside, on_the_spot);
}

#[test]
fn a_distance_never_measured_passes_no_check() {
    // Nothing to measure a distance to: the check has no value, and does not pass.
    let text = "[scene]\nduration = 0.01\n[robot]\nmodel = \"planar3\"\n\
                [[expect]]\nname = \"clear\"\nkind = \"min_distance\"\nat_least = 0.1\n";
    let scene = workcell_scene::parse_scene(text, Path::new("empty.toml")).expect("valid");
    let metrics = run_scene(&scene).expect("runs");
    let check = &metrics.expectations[0];
    assert!(check.value.is_infinite(), "{check:?}");
    assert!(!check.passed, "{check:?}");
    assert!(!metrics.passed());
}
