//! The experiments of Nascimento et al. (seed 002) as regression scenes, each with a twin run
//! without avoidance that shows the scene is a real test. Distances are ground truth from the
//! simulation.

mod common;

use common::*;

#[test]
fn the_occluded_box_is_kept_beyond_the_safety_contour() {
    let on = run("s002_occluded_box.toml");
    assert_expectations_passed(&on);
    let ee = expectation_value(&on, "EE keeps 0.15 m from the box");
    assert!(ee >= 0.15, "EE came within {ee} m of the box");
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    assert_eq!(on.safe_stop_s, 0.0, "perception kept up");
    // Without avoidance the box runs into the arm.
    let off = run_with(
        "s002_occluded_box.toml",
        &["controller.avoidance.enabled=false"],
    );
    let ee_off = expectation_value(&off, "EE keeps 0.15 m from the box");
    assert!(
        !off.contacts.is_empty() && ee_off < ee - 0.05,
        "without avoidance: {} contacts, EE {ee_off} m (with: {ee} m)",
        off.contacts.len()
    );
    // Whole-arm control points keep every link away, not only the EE.
    let whole = run_with(
        "s002_occluded_box.toml",
        &["controller.avoidance.whole_arm=true"],
    );
    assert_expectations_passed(&whole);
    let overall = whole.min_distance_overall_m.unwrap();
    assert!(
        overall > 0.1 && overall > on.min_distance_overall_m.unwrap(),
        "whole arm {overall} m, EE only {:?} m",
        on.min_distance_overall_m
    );
}

#[test]
fn a_fast_hand_does_not_touch_the_arm() {
    let on = run("s002_hand_approach.toml");
    assert_expectations_passed(&on);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    let off = run_with(
        "s002_hand_approach.toml",
        &["controller.avoidance.enabled=false"],
    );
    assert!(
        off.contacts.iter().any(|c| c.object == "worker"),
        "without avoidance the hand reaches the arm: {:?}",
        off.contacts
    );
}

#[test]
fn five_attempts_of_the_occluding_box_all_fail() {
    let on = run("s002_repeated_attempts.toml");
    assert_expectations_passed(&on);
    let ee = expectation_value(&on, "EE keeps 0.15 m from the box");
    assert!(ee >= 0.15, "EE came within {ee} m of the box");
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    // The first approach alone reaches the arm when nothing avoids it.
    let off = run_with(
        "s002_repeated_attempts.toml",
        &["controller.avoidance.enabled=false", "scene.duration=3.0"],
    );
    assert!(
        !off.contacts.is_empty(),
        "without avoidance the box hits the arm"
    );
}

#[test]
fn a_blind_camera_stops_the_arm() {
    // Every frame lost: after `stale_after` the controller holds the arm for the rest of the
    // run instead of trusting an estimate it does not have.
    let blind = run_with(
        "s002_occluded_box.toml",
        &["camera.kinect.noise.frame_drop=1.0", "scene.duration=1.0"],
    );
    assert_eq!(blind.camera_frames, 0);
    assert_eq!(blind.safe_stop_reasons, ["stale_perception"]);
    assert!(
        (blind.safe_stop_s - 0.8).abs() < 0.002,
        "{} s",
        blind.safe_stop_s
    );
    assert!(blind.ee_error_m.max < 0.01, "the arm held still");
}

/// Horizontal distance of the EE from where it was held, at the end of a run.
fn lateral(metrics: &workcell::run::metrics::Metrics) -> f64 {
    let [x, y, _] = metrics.ee_error_m.last_offset;
    x.hypot(y)
}

#[test]
fn a_rising_obstacle_is_dodged_sideways() {
    // The same run cut at growing lengths (runs are deterministic): the riser climbs from
    // 1 s to 4 s and the EE's sideways displacement grows with it.
    let at = |seconds: f64| {
        run_with(
            "s002_dodging.toml",
            &[format!("scene.duration={seconds}").as_str()],
        )
    };
    let (early, middle, full) = (at(2.0), at(3.0), run("s002_dodging.toml"));
    assert!(
        lateral(&early) < lateral(&middle) && lateral(&middle) < lateral(&full),
        "lateral displacement {} -> {} -> {} m",
        lateral(&early),
        lateral(&middle),
        lateral(&full)
    );
    assert!(
        lateral(&full) > 0.05,
        "dodged {} m sideways",
        lateral(&full)
    );
    assert_expectations_passed(&full);
    assert!(full.min_distance_overall_m.unwrap() > 0.0 && full.contacts.is_empty());
    let off = run_with("s002_dodging.toml", &["controller.avoidance.enabled=false"]);
    assert!(
        !off.contacts.is_empty(),
        "without avoidance the riser hits the arm"
    );
}
