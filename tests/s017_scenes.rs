//! Perception that knows what it cannot see (docs/perception.md, "Background model",
//! "Unknown space", "Sensor health", "Calibration check"): each scene with a twin run under
//! the papers' behaviour (no background, unseen space taken for free, no health or
//! calibration checks) that shows what the new steps change. Distances are ground truth.

mod common;

use common::*;

/// The papers' perception: every reading off the robot is an obstacle, what the camera
/// cannot see is free, and nothing checks the camera.
const PAPERS: [&str; 4] = [
    "perception.background=off",
    "perception.unknown=off",
    "perception.sensor_fault_stop=false",
    "perception.calibration_check=off",
];

fn stop_time(metrics: &workcell::run::metrics::Metrics, reason: &str) -> f64 {
    metrics
        .safe_stop_by_reason_s
        .get(reason)
        .copied()
        .unwrap_or(0.0)
}

#[test]
fn a_covered_camera_is_a_sensor_fault_and_the_arm_stops_before_contact() {
    let on = run("s017_covered_camera.toml");
    assert_expectations_passed(&on);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    let stopped = stop_time(&on, "sensor_fault");
    assert!(stopped >= 0.9, "stopped {stopped} s for the covered second");
    let health = on.sensor_health.as_ref().expect("perception ran");
    assert_eq!(health.fault_frames.get("blinded"), Some(&30));
    assert_eq!(health.valid_fraction_min, 0.0);
    // The papers' behaviour takes the covered camera for an empty cell: the box hits.
    let blind = run_with("s017_covered_camera.toml", &PAPERS);
    assert!(
        !blind.contacts.is_empty(),
        "without the health check the box reaches the arm"
    );
    assert_eq!(blind.safe_stop_s, 0.0);
}

#[test]
fn a_worker_the_sensor_cannot_see_is_kept_off_as_unknown_space() {
    let on = run("s017_dark_worker.toml");
    assert_expectations_passed(&on);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    let unknown = on.sensor_health.as_ref().unwrap().unknown_fraction_max;
    assert!(
        unknown > 0.2,
        "the dark worker leaves {unknown} of a zone unknown"
    );
    let free = run_with("s017_dark_worker.toml", &["perception.unknown=off"]);
    assert!(
        free.contacts.iter().any(|c| c.object == "worker"),
        "taking unseen space for free, the hand reaches the arm: {:?}",
        free.contacts
    );
}

#[test]
fn an_empty_cell_gives_no_ghost_repulsion_with_whole_arm_points() {
    let on = run("s017_empty_cell_floor.toml");
    assert_expectations_passed(&on);
    assert!(
        on.max_repulsive_force_n < 1.0,
        "{} N in an empty cell",
        on.max_repulsive_force_n
    );
    // Without a background the floor is an obstacle next to the base and the EE.
    let floor = run_with("s017_empty_cell_floor.toml", &PAPERS);
    assert!(
        floor.max_repulsive_force_n > 30.0 && floor.ee_error_m.max > 0.1,
        "without a background: {} N, EE pushed {} m",
        floor.max_repulsive_force_n,
        floor.ee_error_m.max
    );
}

#[test]
fn a_5_cm_calibration_error_is_detected_and_1_cm_is_not() {
    let wrong = run("s017_calibration_5cm.toml");
    assert_expectations_passed(&wrong);
    let health = wrong.sensor_health.as_ref().unwrap();
    let residual = health.calibration_residual_m.unwrap();
    assert!(health.calibration_fault && residual > 0.01, "{residual} m");
    // The fitted offset of the robot's image is about the error.
    let offset = health.calibration_offset_m.unwrap();
    assert!((0.03..0.07).contains(&offset), "offset {offset} m");
    let close = run_with(
        "s017_calibration_5cm.toml",
        &["camera.kinect.calibration_error.position=[0.01, 0.0, 0.0]"],
    );
    let health = close.sensor_health.as_ref().unwrap();
    let residual = health.calibration_residual_m.unwrap();
    assert!(!health.calibration_fault && residual < 0.01, "{residual} m");
    assert_eq!(close.safe_stop_s, 0.0);
    assert!(close.ee_error_m.max < 0.02, "{} m", close.ee_error_m.max);
    // Unchecked, the arm flees its own misplaced image.
    let unchecked = run_with(
        "s017_calibration_5cm.toml",
        &["perception.calibration_check=off"],
    );
    assert!(
        unchecked.ee_error_m.max > 0.1,
        "{} m",
        unchecked.ee_error_m.max
    );
}

#[test]
fn a_rotated_camera_with_a_person_in_the_cell_stops_for_calibration() {
    let on = run("s017_calibration_2deg_person.toml");
    assert_expectations_passed(&on);
    assert!(stop_time(&on, "calibration") > 2.5);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    // The other pairs: 5 cm with the person walking past, 2 degrees in the empty cell.
    let shifted = run_with(
        "s017_calibration_2deg_person.toml",
        &[
            "camera.kinect.calibration_error.rpy_deg=[0.0, 0.0, 0.0]",
            "camera.kinect.calibration_error.position=[0.05, 0.0, 0.0]",
        ],
    );
    assert_expectations_passed(&shifted);
    let turned = run_with(
        "s017_calibration_5cm.toml",
        &[
            "camera.kinect.calibration_error.position=[0.0, 0.0, 0.0]",
            "camera.kinect.calibration_error.rpy_deg=[2.0, 0.0, 0.0]",
        ],
    );
    assert_expectations_passed(&turned);
    assert!(stop_time(&turned, "calibration") > 2.5);
}

#[test]
fn a_5_hz_camera_gets_a_stale_limit_it_can_meet() {
    let on = run("s017_camera_5hz.toml");
    assert_expectations_passed(&on);
    assert_eq!(stop_time(&on, "stale_perception"), 0.0);
    assert!(on.max_repulsive_force_n > 10.0, "it avoided the box");
    // The old fixed limit stops the arm before every frame.
    let fixed = run_with("s017_camera_5hz.toml", &["controller.stale_after=0.2"]);
    assert!(
        stop_time(&fixed, "stale_perception") > 0.5,
        "{:?}",
        fixed.safe_stop_by_reason_s
    );
}

#[test]
fn a_frozen_camera_is_a_sensor_fault_too() {
    let frozen = run_with(
        "s017_covered_camera.toml",
        &["camera.kinect.fault.0.kind=\"frozen\""],
    );
    assert_expectations_passed(&frozen);
    let health = frozen.sensor_health.as_ref().unwrap();
    // 30 frames of the fault: the first is one repeat of the last frame before it, every
    // later one is the second or more in a row, a frozen camera.
    assert_eq!(health.fault_frames.get("frozen"), Some(&29));
    assert!(stop_time(&frozen, "sensor_fault") > 0.9);
}
