//! `key=value` settings (the CLI's `--set`) override scene keys and are validated like them.

use std::path::Path;

use workcell_scene::{ControllerSettings, Scene, Shape, parse_scene_with};

const SCENE: &str = r#"[scene]
name = "t"
duration = 2.0
seed = 4

[robot]
model = "iiwa14"

[controller]
kind = "joint_impedance"
stiffness = 100.0

[[camera]]
name = "kinect"
preset = "kinect_v2"
position = [2.0, 0.0, 1.5]
look_at = [0.0, 0.0, 0.5]

[[obstacle]]
name = "box"
shape = "box"
half_extents = [0.1, 0.1, 0.1]
position = [0.5, 0.0, 0.5]

[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.5, 0.5, 0.5]
"#;

fn with(settings: &[&str]) -> Result<Scene, Vec<String>> {
    let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    parse_scene_with(SCENE, Path::new("scenes/x.toml"), &settings)
        .map_err(|e| e.0.iter().map(|e| e.to_string()).collect())
}

fn one_error(settings: &[&str]) -> String {
    let errors = with(settings).expect_err("the settings are invalid");
    assert_eq!(errors.len(), 1, "{errors:#?}");
    errors[0].clone()
}

#[test]
fn settings_replace_and_add_keys() {
    let scene = with(&[
        "scene.seed=9",
        "controller.stiffness=[1, 2, 3, 4, 5, 6, 7]",
        "camera.kinect.noise.axial=false",
        "obstacle.1.radius = 0.25",
        "obstacle.box.colour=[1, 0, 0]",
    ])
    .unwrap();
    assert_eq!(scene.seed, 9);
    let ControllerSettings::JointImpedance { stiffness, .. } = &scene.controller else {
        panic!("{:?}", scene.controller);
    };
    assert_eq!(stiffness, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    assert!(!scene.cameras[0].noise.axial);
    assert_eq!(
        scene.obstacles[1].parts[0].shape,
        Shape::Sphere { radius: 0.25 }
    );
    assert_eq!(scene.obstacles[0].colour, [1.0, 0.0, 0.0]);
    // Without settings the file's values stand.
    let plain = with(&[]).unwrap();
    assert_eq!(plain.seed, 4);
    assert!(plain.cameras[0].noise.axial);
}

#[test]
fn a_bare_word_is_a_string() {
    let scene = with(&["camera.kinect.name=overhead"]).unwrap();
    assert_eq!(scene.cameras[0].name, "overhead");
    // The kind is read as a string; the file's `stiffness` then belongs to no key of
    // gravity compensation, and the error points into the file.
    let errors = with(&["controller.kind=gravity_compensation"]).expect_err("stiffness is left");
    assert_eq!(errors.len(), 1, "{errors:#?}");
    assert!(
        errors[0].starts_with("scenes/x.toml:11:1: [controller]: unknown key `stiffness`"),
        "{}",
        errors[0]
    );
}

#[test]
fn bad_values_name_the_setting_and_key() {
    let e = one_error(&["controller.stiffness=-5"]);
    assert!(
        e.starts_with("scenes/x.toml: --set controller.stiffness=-5: [controller]:"),
        "{e}"
    );
    assert!(e.contains("`stiffness` must be >= 0"), "{e}");
    let e = one_error(&["scene.duration=soon"]);
    assert!(e.contains("--set scene.duration=soon"), "{e}");
    assert!(
        e.contains("`duration` must be a number, not a string"),
        "{e}"
    );
}

#[test]
fn unknown_keys_and_bad_paths_are_errors() {
    let e = one_error(&["controller.stifness=400"]);
    assert!(e.contains("--set controller.stifness=400"), "{e}");
    assert!(e.contains("unknown key `stifness`"), "{e}");
    let e = one_error(&["camera.noise.axial=false"]);
    assert!(e.contains("`camera` has no element `noise`"), "{e}");
    assert!(e.contains("named: kinect"), "{e}");
    let e = one_error(&["obstacle.7.radius=1"]);
    assert!(
        e.contains("`obstacle` has no element `7` (2 elements"),
        "{e}"
    );
    let e = one_error(&["camera=1"]);
    assert!(e.starts_with("scenes/x.toml: --set camera=1:"), "{e}");
}

#[test]
fn malformed_arguments_are_errors() {
    let e = one_error(&["controller.stiffness"]);
    assert!(e.contains("expected `key=value`"), "{e}");
    let e = one_error(&["controller..stiffness=3"]);
    assert!(e.contains("is not a key path"), "{e}");
    let e = one_error(&["scene.seed.x=3"]);
    assert!(e.contains("`scene.seed` is a value, not a table"), "{e}");
    let e = one_error(&["obstacle=3", "scene.seed=1"]);
    assert!(e.starts_with("scenes/x.toml: --set obstacle=3:"), "{e}");
}

#[test]
fn file_errors_come_before_setting_errors() {
    let text = SCENE.replace("duration = 2.0", "duration = -2.0");
    let errors = parse_scene_with(
        &text,
        Path::new("scenes/x.toml"),
        &["scene.seed=-1".to_string()],
    )
    .expect_err("both are invalid");
    let errors: Vec<String> = errors.0.iter().map(|e| e.to_string()).collect();
    assert_eq!(errors.len(), 2, "{errors:#?}");
    assert!(errors[0].starts_with("scenes/x.toml:3:12:"), "{errors:#?}");
    assert!(
        errors[1].starts_with("scenes/x.toml: --set scene.seed=-1:"),
        "{errors:#?}"
    );
}
