//! `workcell run`: the summary, the metrics file, exit codes and the command-line overrides.

mod common;
use common::{scene_file, workcell};

/// The planar arm held by gravity compensation beside a ball it never reaches.
const HOLD: &str = r#"
[scene]
name = "hold"
duration = 0.5
[robot]
model = "planar3"
q = [0.0, 0.0, 0.0]
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.45, 0.0, 0.3]
[[expect]]
name = "clear"
kind = "min_distance"
object = "ball"
at_least = 0.1
"#;

#[test]
fn a_run_prints_its_summary_and_writes_every_metric() {
    let scene = scene_file("hold", HOLD);
    let metrics = scene.with_extension("json");
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("expect clear"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    for key in [
        "scene",
        "seed",
        "sim_time_s",
        "wall_time_s",
        "real_time_factor",
        "ticks",
        "camera_frames",
        "min_distance_m",
        "min_distance_time_s",
        "contacts",
        "ee_error_m",
        "max_torque_ratio",
        "timing_us",
        "expectations",
    ] {
        assert!(json.get(key).is_some(), "no `{key}` in {json}");
    }
    assert_eq!(json["ticks"], 500);
    // The link-2 capsule (core x from 0.34 to 0.56 at z = 0, radius 0.025) passes 0.3 below
    // the ball's centre: 0.3 − 0.025 − 0.1.
    let overall = json["min_distance_m"]["overall"].as_f64().unwrap();
    assert!((overall - 0.175).abs() < 1e-9, "{overall}");
    let link2 = json["min_distance_m"]["planar_link_2|ball"]
        .as_f64()
        .unwrap();
    assert!((link2 - 0.175).abs() < 1e-9);
    assert_eq!(json["expectations"][0]["passed"], true);
    for part in ["physics_step", "controller"] {
        assert!(json["timing_us"][part].as_f64().unwrap() > 0.0);
    }
    assert!(
        json["timing_us"]["sensor_frame"].is_null(),
        "no camera in this scene"
    );
}

#[test]
fn a_failed_check_exits_1_and_bad_input_exits_2() {
    let failing = scene_file("fail", &HOLD.replace("at_least = 0.1", "at_least = 0.5"));
    let (code, stdout, _) = workcell(&["run", failing.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("expect clear          FAILED"), "{stdout}");
    let scene = scene_file("ok", HOLD);
    let (code, _, stderr) = workcell(&["run", scene.to_str().unwrap(), "--duration", "0.0005"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--duration 0.0005: duration 0.0005 s is not a whole number of 0.001 s"),
        "{stderr}"
    );
    // Negative: our message, not the argument parser's tip about `--`.
    let (code, _, stderr) = workcell(&["run", scene.to_str().unwrap(), "--duration", "-1"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--duration -1: duration -1 s must be > 0"),
        "{stderr}"
    );
    // Longer than a run may be, as in a file.
    let (code, _, stderr) = workcell(&["run", scene.to_str().unwrap(), "--duration", "1e10"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("a run takes 1 to 1000000000000 steps"),
        "{stderr}"
    );
    let (code, _, stderr) = workcell(&["run", "no/such/scene.toml"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no/such/scene.toml"), "{stderr}");
    let (code, _, _) = workcell(&["run", scene.to_str().unwrap(), "--seed", "minus one"]);
    assert_eq!(code, 2);
}

#[test]
fn duration_and_seed_can_be_overridden() {
    let scene = scene_file("override", HOLD);
    let metrics = scene.with_extension("json");
    let (code, _, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--duration",
        "0.25",
        "--seed",
        "7",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(json["ticks"], 250);
    assert_eq!(json["seed"], 7);
}

#[test]
fn settings_override_scene_keys_and_bad_ones_exit_2() {
    let scene = scene_file("set", HOLD);
    let metrics = scene.with_extension("json");
    let path = scene.to_str().unwrap();
    // Moving the ball into the arm's reach makes the expectation fail: exit 1.
    let (code, stdout, stderr) = workcell(&[
        "run",
        path,
        "--no-record",
        "--set",
        "obstacle.ball.position=[0.45, 0.0, 0.05]",
        "--set",
        "scene.duration=0.1",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(json["ticks"], 100);
    assert!(json["min_distance_m"]["overall"].as_f64().unwrap() < 0.1);
    let (code, _, stderr) = workcell(&["run", path, "--set", "controller.stifness=400"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--set controller.stifness=400: [controller]: unknown key `stifness`"),
        "{stderr}"
    );
    let (code, _, stderr) = workcell(&["run", path, "--set", "scene.duration"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("expected `key=value`"), "{stderr}");
    let (code, _, stderr) = workcell(&["check", path, "--set", "obstacle.ball.radius=-1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--set obstacle.ball.radius=-1"), "{stderr}");
}

#[test]
fn a_scripted_ee_trajectory_is_tracked() {
    // The iiwa14's EE starts at (0.645, 0, 0.524) in this posture; it is moved 15 cm
    // sideways and 8 cm up in 2 s, then held.
    let text = r#"
[scene]
name = "track"
duration = 3.0
floor = false
[robot]
model = "iiwa14"
q = [0.0, 0.5, 0.0, -1.3, 0.0, 0.9, 0.0]
[controller]
kind = "cartesian_impedance"
stiffness = 600.0
[controller.avoidance]
enabled = false
[controller.trajectory]
interpolation = "minimum_jerk"
waypoints = [
  { t = 0.0, position = [0.64475, 0.0, 0.52379] },
  { t = 2.0, position = [0.64475, 0.15, 0.60379] },
]
[[expect]]
name = "arrived"
kind = "final_ee_error"
at_most = 0.002
"#;
    let scene = scene_file("track", text);
    let metrics = scene.with_extension("json");
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--no-record",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    let rms = json["ee_error_m"]["rms"].as_f64().unwrap();
    let max = json["ee_error_m"]["max"].as_f64().unwrap();
    // Against the moving reference, not the start: the EE moved 17 cm.
    assert!(
        max < 0.02 && rms < 0.01,
        "tracking error max {max} m, rms {rms} m"
    );
}

#[test]
fn outputs_are_checked_before_the_run() {
    let scene = scene_file("outputs", HOLD);
    let text = std::fs::read_to_string(&scene).unwrap();
    // A metrics path that cannot be written fails before the run, not after a passing one.
    let below_a_file = scene.join("m.json");
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--no-record",
        "--metrics",
        below_a_file.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(stderr.contains("outputs.toml is a file"), "{stderr}");
    assert!(
        !stdout.contains("expect clear"),
        "the run did not start: {stdout}"
    );
    // The recording never overwrites the scene.
    let (code, _, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("that is the scene file"), "{stderr}");
    let (code, _, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--no-record",
        "--metrics",
        scene.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("that is the scene file"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        text,
        "the scene is intact"
    );
}

#[test]
fn a_supervisor_on_the_whole_cell_without_cameras_is_refused_with_why() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s018_walk_in.toml"
    );
    let (code, _, stderr) =
        workcell(&["run", scene, "--no-record", "--set", "ssm.source=\"cell\""]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("s018_walk_in.toml") && stderr.contains("needs cameras read by perception"),
        "{stderr}"
    );
}
