//! A second robot end to end: the Franka Panda of `assets/robots/panda.urdf`, a public
//! description with collision meshes under `package://` paths and a mimic finger, through
//! the seed-002 pipeline (Kinect, perception, whole-arm distancing) and through redundancy
//! resolution, each against a twin that fails.

mod common;

use common::*;
use workcell::model::Model;

#[test]
fn the_panda_loads_with_mesh_capsules_and_a_mimic_finger() {
    let model = Model::from_robot_name("panda").expect("the shipped Panda loads");
    assert_eq!(model.dof(), 8, "seven arm joints and one finger");
    assert_eq!(model.mimic_bodies().len(), 1);
    assert_eq!(model.finger_coordinates(), vec![7]);
    assert_eq!(model.frame(model.ee_frame()).name, "panda_grasptarget");
    // One capsule per collision mesh, each covering its mesh (volume ratio at least 1).
    assert_eq!(model.capsules().len(), 11);
    for capsule in model.capsules() {
        let fit = capsule.fit.as_ref().expect("fitted to a mesh");
        assert!(
            fit.geometry.starts_with("mesh package://franka_panda/"),
            "{}",
            fit.geometry
        );
        let ratio = fit.volume_ratio.expect("closed meshes");
        assert!((1.0..4.0).contains(&ratio), "{}: {ratio}", capsule.link);
    }
    assert!(
        model.load_warnings().is_empty(),
        "{:?}",
        model.load_warnings()
    );
}

#[test]
fn whole_arm_distancing_keeps_a_fast_hand_off_the_panda() {
    let on = run("s022_panda_hand_approach.toml");
    assert_expectations_passed(&on);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    assert!(on.min_distance_overall_m.unwrap() > 0.05);
    // With the EE as the only control point the hand reaches the arm.
    let ee_only = run_with(
        "s022_panda_hand_approach.toml",
        &["controller.avoidance.whole_arm=false"],
    );
    assert!(
        ee_only.contacts.iter().any(|c| c.object == "worker"),
        "EE-only: {:?}",
        ee_only.contacts
    );
}

#[test]
fn the_kinect_sees_the_pandas_meshes_and_the_self_filter_still_removes_the_arm() {
    // The camera renders the links' meshes (3 472 triangles) instead of their capsules;
    // the calibration check (on, as by default) compares the readings with the meshes, which
    // lie up to centimetres inside the capsules (docs/perception.md, "Calibration check").
    let seen = ["robot.seen_as=meshes"];
    let on = run_with("s022_panda_hand_approach.toml", &seen);
    assert_expectations_passed(&on);
    let health = on.sensor_health.as_ref().expect("a camera ran");
    assert!(!health.calibration_fault);
    assert!(health.calibration_residual_m.unwrap() < 0.003, "{health:?}");
    // A 5 cm calibration error is still found on the meshes and stops the arm.
    let miscalibrated = run_with(
        "s022_panda_hand_approach.toml",
        &[
            "robot.seen_as=meshes",
            "camera.kinect.calibration_error.position=[0.05, 0.0, 0.0]",
        ],
    );
    let health = miscalibrated.sensor_health.as_ref().expect("a camera ran");
    assert!(health.calibration_fault);
    assert!(health.calibration_residual_m.unwrap() > 0.01, "{health:?}");
    assert_eq!(miscalibrated.safe_stop_reasons, ["calibration"]);
    assert!(on.contacts.is_empty(), "{:?}", on.contacts);
    let perception = on.perception_error_m.expect("perception ran");
    assert!(perception.mean < 0.01, "{perception:?}");
    let mut ee_only = seen.to_vec();
    ee_only.push("controller.avoidance.whole_arm=false");
    let ee_only = run_with("s022_panda_hand_approach.toml", &ee_only);
    assert!(
        ee_only.contacts.iter().any(|c| c.object == "worker"),
        "{:?}",
        ee_only.contacts
    );
}

#[test]
fn task_transition_takes_the_panda_around_a_sphere_where_maciejewski_klein_collides() {
    let transition = run("s022_panda_spheres.toml");
    assert_expectations_passed(&transition);
    assert!(transition.contacts.is_empty(), "{:?}", transition.contacts);
    assert!(transition.min_distance_overall_m.unwrap() >= 0.03);
    assert!(
        transition.ee_error_m.last < 0.005,
        "{:?}",
        transition.ee_error_m
    );
    assert!(transition.ee_error_m.max > 0.05, "the hand left its path");
    let baseline = run_with(
        "s022_panda_spheres.toml",
        &["controller.strategy=maciejewski_klein"],
    );
    // With the meshes' convex hulls in the engine and the distances, the detour keeps
    // more room (the hulls lie inside the capsules) and the baseline still collides.
    let convex = run_with("s022_panda_spheres.toml", &["robot.collision=convex"]);
    assert_eq!(convex.robot_collision, "convex");
    assert_expectations_passed(&convex);
    assert!(
        convex.min_distance_overall_m.unwrap() > transition.min_distance_overall_m.unwrap(),
        "convex {:?} against capsules {:?}",
        convex.min_distance_overall_m,
        transition.min_distance_overall_m
    );
    let convex_baseline = run_with(
        "s022_panda_spheres.toml",
        &[
            "controller.strategy=maciejewski_klein",
            "robot.collision=convex",
        ],
    );
    assert!(
        convex_baseline
            .contacts
            .iter()
            .any(|c| c.object == "on_path"),
        "{:?}",
        convex_baseline.contacts
    );
    assert!(
        baseline.contacts.iter().any(|c| c.object == "on_path"),
        "{:?}",
        baseline.contacts
    );
}
