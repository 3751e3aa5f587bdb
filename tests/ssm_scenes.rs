//! Speed and separation monitoring (docs/safety.md, "The supervisor"): each scene with the
//! supervisor on passes `ssm_ok` and `pfl_ok`; its twin without the supervisor moves towards
//! the person inside S_p.

mod common;

use common::*;
use workcell::run::metrics::{Metrics, SsmMetrics};

fn ssm(metrics: &Metrics) -> &SsmMetrics {
    metrics
        .ssm
        .as_ref()
        .expect("a scene with a person measures SSM")
}

#[test]
fn the_hand_reaches_an_arm_held_in_a_protective_stop_and_every_touch_passes_pfl() {
    let on = run("s018_hand_approach_ssm.toml");
    assert_expectations_passed(&on);
    let s = ssm(&on);
    assert!(s.enabled && s.stopping_from == "stop_test");
    assert_eq!(s.violation_s, 0.0);
    // Blind until the first reading, then the worker within reach: stopped for good.
    assert_eq!(s.stops, 1);
    assert_eq!(s.stopped_s, 3.0, "{s:?}");
    // Seen through the camera: T_r is the frame interval, the latency and one step.
    assert!((s.reaction_time_s - (1.0 / 30.0 + 0.033 + 0.001)).abs() < 1e-12);
    assert!(s.intrusion_m > 0.0 && s.sensing_uncertainty_m == 0.05);
    // The hand still runs into the standing arm: each touch is scored, the person's own
    // (the arm does not move into the hand), and none presses over the quasi-static limit.
    assert!(!on.pfl.is_empty());
    for e in &on.pfl {
        assert_eq!(e.region, "hand_and_fingers");
        assert!(e.person_initiated && e.robot_approach_m_s <= 0.01, "{e:?}");
        assert!(e.passed && e.person_approach_m_s > 0.1, "{e:?}");
        if let Some(f) = e.sustained_force_n {
            assert!(f < e.quasi_static_limit_n, "{e:?}");
        }
    }
    // The twin is s002_hand_approach: whole-arm distancing alone moves the arm towards the
    // hand inside S_p.
    let off = run("s002_hand_approach.toml");
    let s = ssm(&off);
    assert!(!s.enabled && s.stops == 0 && s.stopped_s == 0.0);
    assert!(s.violation_s > 0.3, "{s:?}");
    // With the EE as the only control point the hand touches the moving arm, and the
    // supervisor still holds it.
    let ee_only = ["controller.avoidance.whole_arm=false"];
    let off = run_with("s002_hand_approach.toml", &ee_only);
    assert!(!off.contacts.is_empty() && ssm(&off).violation_s > 0.3);
    let on = run_with("s018_hand_approach_ssm.toml", &ee_only);
    assert_expectations_passed(&on);
    // SSM judges the robot's own motion: the ticks of a contact and the 0.1 s after are
    // counted apart, and no margin falls below minus the arm's reach (the EE's distance from
    // the base stretched upright at q = 0).
    let model = &scene("s002_hand_approach.toml").robot.model;
    let mut data = workcell::model::Data::new(model);
    model.forward_kinematics(&mut data, &nalgebra::DVector::zeros(model.dof()));
    let reach =
        (model.ee_pose(&data).translation.vector - model.base_pose.translation.vector).norm();
    assert!((reach - 1.306).abs() < 0.01, "{reach}");
    for metrics in [&off, &on] {
        let s = ssm(metrics);
        assert!(s.pushed_s >= 0.1, "{s:?}");
        assert!(s.min_margin_m.unwrap() > -reach, "{s:?}");
        assert!(s.min_moving_margin_m.is_none_or(|m| m > -reach), "{s:?}");
    }
}

#[test]
fn a_worker_walking_in_slows_and_stops_the_arm_which_resumes_and_finishes_later() {
    let on = run("s018_walk_in.toml");
    assert_expectations_passed(&on);
    let s = ssm(&on);
    assert_eq!(s.violation_s, 0.0);
    assert_eq!(s.stops, 1, "{s:?}");
    // Stopped while the worker passes, at least the hold; then the loop goes on.
    assert!((0.5..2.0).contains(&s.stopped_s), "{s:?}");
    assert!(s.mean_speed_scale < 0.95, "{s:?}");
    let done = s.task_completed_s.expect("the loop ends");
    assert!(done > 5.0 + s.stopped_s, "done at {done} s: {s:?}");
    assert!(on.contacts.is_empty());
    // Ground truth: T_r is the controller period, C and Z_d are 0.
    assert_eq!(
        (s.reaction_time_s, s.intrusion_m, s.sensing_uncertainty_m),
        (0.001, 0.0, 0.0)
    );
    assert_eq!(s.stopping_from, "stop_test");
    // The twin keeps its pace, on time, and moves towards the worker inside S_p.
    let off = run_with("s018_walk_in.toml", &["ssm.enabled=false"]);
    let s = ssm(&off);
    assert_eq!(s.task_completed_s, Some(5.0));
    assert!(s.violation_s > 0.05, "{s:?}");
    let check = off
        .expectations
        .iter()
        .find(|e| e.name == "no SSM violation");
    assert!(!check.unwrap().passed);
}

#[test]
fn a_worker_present_the_whole_time_slows_the_arm_without_a_stop() {
    let on = run("s018_person_present.toml");
    assert_expectations_passed(&on);
    let s = ssm(&on);
    assert_eq!((s.violation_s, s.stops, s.stopped_s), (0.0, 0, 0.0));
    assert!(s.min_margin_m.unwrap() > 0.0, "{s:?}");
    assert!(s.mean_speed_scale < 0.85, "{s:?}");
    let done = s.task_completed_s.expect("the loop ends");
    assert!(done > 6.5, "done at {done} s");
    // The twin passes the worker inside S_p at full speed.
    let off = run_with("s018_person_present.toml", &["ssm.enabled=false"]);
    let s = ssm(&off);
    assert!(s.min_margin_m.unwrap() < -0.3, "{s:?}");
    assert_eq!(s.task_completed_s, Some(5.0));
}

#[test]
fn a_worker_with_mass_is_stopped_by_the_held_arm_and_presses_within_the_hands_limit() {
    // s018_hand_approach_ssm's worker as a body of mass: the hand reaches for the EE of the
    // arm held in its protective stop, is stopped by it (millimetres deep, not through it),
    // and presses on with its pull, within the hand's quasi-static limit.
    let on = run_with(
        "s018_hand_approach_ssm.toml",
        &["person.worker.body=\"dynamic\""],
    );
    assert_expectations_passed(&on);
    assert!(!on.contacts.is_empty());
    let deepest = on.contacts.iter().map(|c| c.depth_m).fold(0.0, f64::max);
    assert!(deepest < 0.01, "{deepest} m deep");
    for e in &on.pfl {
        assert_eq!(e.region, "hand_and_fingers");
        assert!(e.passed && e.person_initiated, "{e:?}");
        // The person's speed at the touch is the hand's, never above its reach's 2 m/s.
        assert!(e.person_approach_m_s < 2.5, "{e:?}");
        if let Some(f) = e.sustained_force_n {
            assert!(f <= 0.5 * e.quasi_static_limit_n + 1.0, "{e:?}");
        }
    }
}

#[test]
fn the_supervisor_on_the_whole_cell_stops_for_what_no_camera_sees() {
    // s024: two Kinects, the supervisor on the cell's occupancy. The arm is held at the
    // start until both cameras have reported and the hold has passed, then works until the
    // worker comes; the robot never moves into the worker.
    let short = ["scene.duration=3.5"];
    let two = run_with("s024_cell_ssm_walk_in.toml", &short);
    let s = ssm(&two);
    assert!(s.enabled && s.stops >= 1, "{s:?}");
    assert!(s.mean_speed_scale > 0.05, "the arm works: {s:?}");
    assert!(two.pfl.iter().all(|e| e.person_initiated), "{:?}", two.pfl);
    // The overhead Kinect alone leaves the space behind and beside the robot unseen, joined
    // to the cell's sides: a person may be coming there, and the arm stays stopped for it.
    let overhead = run_with(
        "s024_cell_ssm_walk_in.toml",
        &["scene.duration=3.5", "perception.cameras=[\"overhead\"]"],
    );
    let o = ssm(&overhead);
    assert!(o.stopped_unseen_s > 3.0, "{o:?}");
    assert_eq!(o.mean_speed_scale, 0.0, "{o:?}");
    // On the controllers' zones the same supervisor lets the arm move towards the worker
    // inside S_p for longer than on the cell.
    let zones = run_with(
        "s024_cell_ssm_walk_in.toml",
        &["scene.duration=3.5", "ssm.source=\"zones\""],
    );
    assert!(
        ssm(&zones).violation_s > s.violation_s,
        "{:?} {s:?}",
        ssm(&zones)
    );
    assert_eq!(ssm(&zones).stopped_unseen_s, 0.0);
}
