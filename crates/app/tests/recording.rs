//! Recordings as the viewer reads them: every entity of docs/recording.md is in the file,
//! with the blueprint, and a run stopped by Ctrl-C still leaves a complete file.

mod common;

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{scene_file, workcell};
use re_sdk::StoreKind;
use re_sdk::external::re_log_encoding::DecoderApp;
use re_sdk::log::{Chunk, LogMsg};

/// The planar arm under a camera, beside a ball.
const CELL: &str = r#"
[scene]
name = "cell"
duration = 0.4
[robot]
model = "planar3"
q = [0.3, 0.2, 0.1]
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.45, 0.2, 0.3]
[[camera]]
name = "cam"
preset = "kinect_v2"
position = [1.8, 0.0, 1.2]
look_at = [0.3, 0.0, 0.3]
[record]
rate_hz = 50.0
depth_rate_hz = 10.0
cloud_stride = 8
"#;

/// What a recording holds: rows per entity of the recording store, and the number of
/// blueprint messages. Fails if any message does not decode.
struct Contents {
    rows: BTreeMap<String, usize>,
    blueprint_messages: usize,
}

fn read(path: &Path) -> Contents {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = DecoderApp::decode_eager(BufReader::new(file)).expect("an rrd file");
    let mut contents = Contents {
        rows: BTreeMap::new(),
        blueprint_messages: 0,
    };
    for message in decoder {
        let message = message.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let LogMsg::ArrowMsg(store, arrow) = &message {
            if store.kind() == StoreKind::Blueprint {
                contents.blueprint_messages += 1;
                continue;
            }
            let chunk = Chunk::from_arrow_msg(arrow).expect("a chunk");
            *contents
                .rows
                .entry(chunk.entity_path().to_string())
                .or_default() += chunk.num_rows();
        }
    }
    contents
}

/// Runs the scene `text` (written as `name`) with a recording and reads the recording.
fn recorded(name: &str, text: &str) -> Contents {
    let scene = scene_file(name, text);
    let out = scene.with_extension("rrd");
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    read(&out)
}

#[test]
fn a_recording_holds_geometry_camera_cloud_plots_and_a_blueprint() {
    let contents = recorded("full", CELL);
    let rows = |entity: &str| contents.rows.get(entity).copied().unwrap_or(0);
    // 0.4 s at 50 Hz: 20 states; 10 Hz depth and cloud: 4 frames.
    for entity in [
        "/world/robot/planar_link_2",
        "/plots/distance/overall",
        "/plots/distance/planar_link_2",
        "/plots/torque/planar_joint_1",
        "/plots/ee_error_m",
        "/world/closest",
    ] {
        assert_eq!(rows(entity), 20, "{entity}: {:?}", contents.rows.keys());
    }
    assert_eq!(rows("/world/cameras/cam/depth"), 4);
    assert_eq!(rows("/world/cloud/cam"), 4);
    // No avoidance, no repulsive forces.
    assert_eq!(rows("/world/repulsion"), 0);
    assert!(rows("/world/obstacles/ball/part_0") >= 1);
    assert!(rows("/world/cameras/cam") >= 1, "pinhole and pose");
    assert!(contents.blueprint_messages > 0, "the layout is in the file");
}

/// Runs a long scene, sends it `signals` once it is recording, and checks that it stops
/// with exit code 130, a complete recording of the ticks that ran, and the metrics.
fn stopped_by(name: &str, signals: &[&str]) {
    let scene = scene_file(name, &CELL.replace("duration = 0.4", "duration = 600.0"));
    let out = scene.with_extension("rrd");
    let metrics = scene.with_extension("json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--metrics",
            metrics.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start workcell");
    // Let it record for a while, then signal it.
    let started = Instant::now();
    while std::fs::metadata(&out).map_or(0, |m| m.len()) == 0
        && started.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(700));
    for signal in signals {
        let signalled = Command::new("kill")
            .args([*signal, &child.id().to_string()])
            .status()
            .expect("kill");
        assert!(signalled.success());
        std::thread::sleep(Duration::from_millis(5));
    }
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("the run did not stop after {signals:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let json: Option<serde_json::Value> = std::fs::read_to_string(&metrics)
        .ok()
        .and_then(|text| serde_json::from_str(&text).ok());
    // Every message decodes (read before the folder goes: a recording of a long run is
    // hundreds of megabytes).
    let contents = read(&out);
    if let Some(folder) = scene.parent() {
        std::fs::remove_dir_all(folder).ok();
    }
    assert_eq!(status.code(), Some(130), "{signals:?}: {stdout}{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let json = json.expect("the metrics were written");
    assert_eq!(json["completed"], false);
    let ticks = json["ticks"].as_u64().unwrap();
    assert!(ticks > 0 && ticks < 600_000, "{ticks}");
    // The states recorded match the ticks that ran (50 Hz).
    let states = contents.rows["/plots/ee_error_m"] as u64;
    assert_eq!(states, ticks / 20, "{signals:?}: {ticks} ticks");
}

#[test]
fn ctrl_c_stops_the_run_and_leaves_a_complete_recording() {
    stopped_by("sigint", &["-INT"]);
}

#[test]
fn sigterm_stops_the_run_as_ctrl_c_does() {
    stopped_by("sigterm", &["-TERM"]);
}

#[test]
fn a_second_ctrl_c_still_finishes_the_outputs() {
    stopped_by("twice", &["-INT", "-INT"]);
}

#[test]
fn perception_is_recorded_with_each_frame() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_occluded_box.toml"
    );
    let out = std::env::temp_dir().join(format!("workcell-rec-{}-s002.rrd", std::process::id()));
    let metrics = out.with_extension("json");
    // The box enters the EE's zone (0.55 m) about 2.4 s in.
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene,
        "--duration",
        "3.0",
        "--out",
        out.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let contents = read(&out);
    let rows = |entity: &str| contents.rows.get(entity).copied().unwrap_or(0);
    // Frames at 0, 1/30, ..., 89/30 s: 90 of them, the later ones with an estimate (the
    // box itself, and before it the unknown space it hides, which the conservative policy
    // counts as occupied).
    assert_eq!(rows("/perception/nearest"), 90);
    assert_eq!(rows("/perception/segments"), 90);
    let estimated = rows("/plots/distance/estimated");
    assert!(
        (5..90).contains(&estimated),
        "{estimated} frames with an estimate"
    );
    assert_eq!(rows("/plots/sensor/valid_fraction"), 90);
    assert_eq!(rows("/plots/sensor/stop_requested"), 90);
    // The repulsive forces at every recorded step (30 Hz), present once the box is near.
    assert_eq!(rows("/world/repulsion"), 90);
    assert_eq!(rows("/plots/repulsive_force_n"), 90);
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    let force = metrics["max_repulsive_force_n"].as_f64().unwrap();
    assert!(
        force > 1.0 && force <= 45.0,
        "largest repulsive force {force} N"
    );
}

#[test]
fn each_contact_with_a_person_is_marked_with_its_pfl_score() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_hand_approach.toml"
    );
    let out = std::env::temp_dir().join(format!("workcell-rec-{}-pfl.rrd", std::process::id()));
    let metrics = out.with_extension("json");
    // Without avoidance the hand reaches the EE: exit 1, the checks fail.
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene,
        "--set",
        "controller.avoidance.enabled=false",
        "--out",
        out.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    let contents = read(&out);
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&metrics).unwrap()).unwrap();
    let scored = metrics["pfl"].as_array().unwrap().len();
    assert!(scored > 0);
    assert_eq!(contents.rows.get("/world/pfl").copied(), Some(scored));
}

#[test]
fn a_mesh_robot_is_recorded_with_its_visual_meshes() {
    // The shipped Panda (assets/robots/panda.urdf): one mesh per link, logged once in the
    // link's frame, which the link's transform poses at every recorded step.
    let contents = recorded(
        "panda",
        r#"
[scene]
name = "panda"
duration = 0.1
[robot]
model = "panda"
q = [0.0, 0.1, 0.0, -1.0, 0.0, 1.9, 0.785, 0.02]
[record]
rate_hz = 50.0
"#,
    );
    let meshes: Vec<&String> = contents
        .rows
        .keys()
        .filter(|e| e.contains("/visual_"))
        .collect();
    assert_eq!(meshes.len(), 11, "{meshes:?}");
    assert!(
        contents
            .rows
            .contains_key("/world/robot/panda_link1/visual_1"),
        "{meshes:?}"
    );
    assert_eq!(
        contents.rows["/world/robot/panda_link7"], 5,
        "posed every step"
    );
}

#[test]
fn fused_cameras_are_recorded_each_under_its_name_with_their_ages_and_the_unseen_region() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s023_reach_under_the_arm.toml"
    );
    let out = std::env::temp_dir().join(format!("workcell-fused-{}.rrd", std::process::id()));
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene,
        "--duration",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let contents = read(&out);
    std::fs::remove_file(&out).ok();
    let rows = |entity: &str| contents.rows.get(entity).copied().unwrap_or(0);
    // 0.5 s at 30 Hz: 15 frames per camera, each camera's perception under its name.
    for camera in ["kinect_top", "kinect_side"] {
        assert_eq!(
            rows(&format!("/perception/{camera}/nearest")),
            15,
            "{camera}"
        );
        assert_eq!(rows(&format!("/plots/sensor/{camera}/valid_fraction")), 15);
        assert!(
            rows(&format!("/plots/sensor/age_s/{camera}")) > 0,
            "{camera}"
        );
    }
    assert!(rows("/plots/sensor/age_s/fused") > 0);
    assert_eq!(
        rows("/perception/nearest"),
        0,
        "nothing logged over another camera"
    );
    assert_eq!(rows("/world/coverage/unseen"), 1, "the unseen region, once");
}

#[test]
fn the_cells_occupancy_and_tracks_are_recorded_with_each_fused_frame() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s024_cell_ssm_walk_in.toml"
    );
    let out = std::env::temp_dir().join(format!("workcell-cell-{}.rrd", std::process::id()));
    let (code, stdout, stderr) = workcell(&[
        "run",
        scene,
        "--duration",
        "1.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{stdout}{stderr}");
    let contents = read(&out);
    std::fs::remove_file(&out).ok();
    let rows = |entity: &str| contents.rows.get(entity).copied().unwrap_or(0);
    // The occupancy after every change of a camera's newest reading (both cameras at
    // 30 Hz, each reading due 33 ticks after its exposure), the unseen space at 5 Hz.
    let occupied = rows("/world/cell/occupied");
    assert!((25..=62).contains(&occupied), "{occupied}");
    assert_eq!(rows("/world/cell/tracks"), occupied);
    assert_eq!(rows("/world/cell/velocity"), occupied);
    let unseen = rows("/world/cell/unseen");
    assert!((4..=6).contains(&unseen), "{unseen}");
    assert!(contents.blueprint_messages > 0);
}
