//! `workcell stop-test`: stopping times and distances as a table and as JSON.

mod common;
use common::workcell;

#[test]
fn the_iiwa14_stops_each_tested_joint_and_faster_joints_go_further() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_hand_approach.toml"
    );
    let (code, stdout, stderr) = workcell(&["stop-test", scene, "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
    assert_eq!(json["robot"], "iiwa14");
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 9, "three joints at three speeds");
    for joint in rows.chunks(3) {
        let name = joint[0]["joint"].as_str().unwrap();
        let mut last = (0.0, 0.0, 0.0);
        for row in joint {
            assert_eq!(row["joint"], name);
            let time = row["stopping_time_s"].as_f64().expect("it stops");
            let angle = row["stopping_angle"].as_f64().unwrap();
            let ee = row["ee_travel_m"].as_f64().unwrap();
            // A stop within 0.1 s, never shorter at a higher speed.
            assert!(time > 0.0 && time < 0.1, "{name}: {time} s");
            assert!(
                time >= last.0 && angle >= last.1 && ee >= last.2,
                "{name}: {row}"
            );
            last = (time, angle, ee);
        }
    }
    // The table says the same.
    let (code, table, _) = workcell(&["stop-test", scene]);
    assert_eq!(code, 0);
    assert!(
        table.contains("iiwa_joint_1") && table.contains("100%"),
        "{table}"
    );
}

#[test]
fn an_unknown_robot_is_refused_with_the_known_ones() {
    let (code, _, stderr) = workcell(&["stop-test", "nosuch"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no robot named \"nosuch\"") && stderr.contains("iiwa14"),
        "{stderr}"
    );
    let (code, _, stderr) = workcell(&["stop-test", "planar3", "--set", "robot.q=[0,0,0]"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--set applies to a scene file"), "{stderr}");
}

#[test]
fn a_grippers_fingers_are_left_out_of_the_stop_test() {
    // With its finger slides the Panda "stopped" in 3.3 s at its zero posture, and not
    // within 5 s at q4 = -0.5, though the arm alone stands in a fraction of a second.
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s022_panda_spheres.toml"
    );
    for args in [
        vec!["stop-test", "panda", "--json"],
        vec![
            "stop-test",
            scene,
            "--json",
            "--set",
            "robot.q=[0,0,0,-0.5,0,0,0,0]",
        ],
    ] {
        let (code, stdout, stderr) = workcell(&args);
        assert_eq!(code, 0, "{stderr}");
        let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
        let rows = json["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 9, "{args:?}");
        for row in rows {
            assert!(!row["joint"].as_str().unwrap().contains("finger"), "{row}");
            let time = row["stopping_time_s"].as_f64().expect("the arm stops");
            assert!(time < 0.2, "{args:?}: {row}");
        }
    }
}

#[test]
fn a_relative_urdf_path_is_read_from_the_current_folder() {
    // A robot given by a relative path was looked for beside itself (the path doubled) and
    // its errors placed in a scene nobody wrote.
    let dir = std::env::temp_dir().join(format!("workcell-stop-test-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    let urdf = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/planar3.urdf"
    ))
    .unwrap();
    std::fs::write(dir.join("robots/arm.urdf"), &urdf).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args(["stop-test", "robots/arm.urdf", "--json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    // A bad one is reported at its own line.
    std::fs::write(
        dir.join("robots/bad.urdf"),
        urdf.replacen("<limit", "<limit lower=\"x\"", 1),
    )
    .unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_workcell"))
        .args(["stop-test", "robots/bad.urdf"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("robots/bad.urdf:") && !stderr.contains("robots/robots"),
        "{stderr}"
    );
}
