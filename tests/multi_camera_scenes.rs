//! Several cameras fused (docs/perception.md, "Several cameras"): a reach the overhead
//! Kinect alone misses is avoided with a second camera, so is a worker walking in from
//! behind the robot, and a covered camera drops out of the fusion while the other keeps the
//! cell safe, each against its single-camera twin.

mod common;

use common::*;

const TOP_ONLY: &str = "perception.cameras=[\"kinect_top\"]";
const FRONT_ONLY: &str = "perception.cameras=[\"kinect_front\"]";

#[test]
fn a_worker_walking_in_from_behind_is_seen_by_the_back_camera() {
    let fused = run("s023_walk_in_from_behind.toml");
    assert_expectations_passed(&fused);
    assert!(fused.contacts.is_empty(), "{:?}", fused.contacts);
    // The front camera alone cannot see behind the robot: the hand touches the upper arm.
    let alone = run_with("s023_walk_in_from_behind.toml", &[FRONT_ONLY]);
    assert!(
        alone
            .contacts
            .iter()
            .any(|c| c.object == "worker" && c.robot_link == "iiwa_link_3"),
        "{:?}",
        alone.contacts
    );
}

#[test]
fn an_empty_two_camera_cell_leaves_the_arm_where_it_is() {
    // The first second, before the worker comes near: nothing is seen and nothing near the
    // arm is unknown. The readings the noise drops along the pedestal's outline and on the
    // far floor are foretold by the declared background (docs/perception.md, "Background
    // model"), not taken for unknown space the arm would flee.
    let quiet = run_with("s023_walk_in_from_behind.toml", &["scene.duration=1.0"]);
    assert_eq!(quiet.max_repulsive_force_n, 0.0);
    assert!(quiet.ee_error_m.max < 1e-3, "{:?}", quiet.ee_error_m);
}

#[test]
fn a_second_camera_sees_the_hand_the_overhead_one_misses() {
    let fused = run("s023_reach_under_the_arm.toml");
    assert_expectations_passed(&fused);
    assert!(fused.contacts.is_empty(), "{:?}", fused.contacts);
    assert_eq!(fused.sensor_health_by_camera.len(), 2);
    // The overhead camera alone: the hand reaches the arm.
    let alone = run_with("s023_reach_under_the_arm.toml", &[TOP_ONLY]);
    assert!(
        alone.contacts.iter().any(|c| c.object == "worker"),
        "{:?}",
        alone.contacts
    );
    assert!(alone.sensor_health_by_camera.is_empty());
}

#[test]
fn a_covered_camera_drops_out_and_the_other_keeps_the_cell_safe() {
    let fused = run("s023_camera_covered.toml");
    assert_expectations_passed(&fused);
    let health = &fused.sensor_health_by_camera;
    let (top, side) = (&health[0], &health[1]);
    assert_eq!(
        (top.camera.as_str(), side.camera.as_str()),
        ("kinect_top", "kinect_side")
    );
    // Covered from 0.8 s of 3 s at 30 Hz: most of its frames are blinded, none of the other's.
    assert!(top.fault_frames["blinded"] > 50, "{top:?}");
    assert!(side.fault_frames.is_empty(), "{side:?}");
    assert!(fused.safe_stop_reasons.is_empty());
    // Alone, the covered camera stops the arm for the rest of the run.
    let alone = run_with("s023_camera_covered.toml", &[TOP_ONLY]);
    assert_eq!(alone.safe_stop_reasons, ["sensor_fault"]);
    assert!(alone.safe_stop_by_reason_s["sensor_fault"] > 2.0);
}

#[test]
fn cameras_at_their_own_rates_and_latencies_are_fused_on_their_newest_frames() {
    // The side camera at half the rate and 50 ms late: each camera keeps its own pace.
    let slow = run_with(
        "s023_reach_under_the_arm.toml",
        &[
            "camera.kinect_side.rate_hz=15",
            "camera.kinect_side.latency_ticks=50",
        ],
    );
    let health = &slow.sensor_health_by_camera;
    assert_eq!((health[0].frames, health[1].frames), (90, 45));
    assert!(health[1].longest_frame_gap_s > 0.06 && health[1].longest_frame_gap_s < 0.07);
    assert!(slow.contacts.is_empty(), "{:?}", slow.contacts);
}
