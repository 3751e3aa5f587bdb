//! The annotated example scene of docs/scenes.md loads into the values it states.

use nalgebra::Vector3;
use workcell_scene::*;

fn example() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/example.toml");
    load_scene(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_example_scene_loads_as_documented() {
    let scene = example();
    assert_eq!(scene.name, "example");
    assert_eq!(scene.ticks, 6000);
    assert_eq!(scene.step, 0.001);
    assert_eq!(scene.seed, 42);
    assert_eq!(scene.robot.model.dof(), 7);
    assert_eq!(scene.robot.initial_q[3], -1.2);

    let camera = &scene.cameras[0];
    assert_eq!(camera.intrinsics, Intrinsics::KINECT_V2);
    assert_eq!(camera.latency_ticks, 33);
    // The optical z axis points at the look-at point; x is horizontal; y points down.
    let eye = Vector3::new(2.0, 1.0, 1.3);
    let target = Vector3::new(0.0, 0.0, 0.6);
    let z = camera.pose.rotation * Vector3::z();
    assert!((z - (target - eye).normalize()).norm() < 1e-12);
    let x = camera.pose.rotation * Vector3::x();
    assert!(x.z.abs() < 1e-12);
    assert!((camera.pose.rotation * Vector3::y()).z < 0.0);
    assert_eq!(camera.believed_pose, camera.pose);

    let names: Vec<&str> = scene.obstacles.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["table", "pole", "crate", "tool"]);
    let crate_ = &scene.obstacles[2];
    assert_eq!(crate_.kind, workcell_scene::ShapeKind::Container);
    assert_eq!(crate_.parts.len(), 5);
    assert!(!crate_.motion.is_static());
    // Back and forth: at 4 s the crate is back where it started.
    let p = crate_.motion.pose_at(4.0).translation.vector;
    assert!((p - Vector3::new(-0.55, -0.45, 0.0)).norm() < 1e-12);
    assert_eq!(scene.obstacles[3].parts.len(), 2);

    let worker = &scene.people[0];
    assert_eq!(worker.reaches.len(), 2);
    assert!(matches!(
        scene.controller,
        ControllerSettings::JointImpedance { ref stiffness, damping: None, target: None } if stiffness == &vec![200.0; 7]
    ));
    assert_eq!(scene.expectations.len(), 3);
    assert_eq!(
        scene.expectations[0].check,
        Check::MinDistance {
            part: RobotPart::Robot,
            object: ObjectRef::Named("worker".into()),
            at_least: Some(0.05),
            at_most: None
        }
    );
}

#[test]
fn the_documented_example_is_the_example_file() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let doc = std::fs::read_to_string(format!("{root}/docs/scenes.md")).unwrap();
    let file = std::fs::read_to_string(format!("{root}/scenes/example.toml")).unwrap();
    let block = doc
        .split("```toml\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("a toml block in docs/scenes.md");
    assert_eq!(block, file, "docs/scenes.md and scenes/example.toml differ");
}
