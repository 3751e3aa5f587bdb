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
