//! `workcell stop-test`: stopping times and distances as a table and as JSON.

mod common;
use common::workcell;

/// The rows of `workcell stop-test <args> --json`.
fn stop_rows(args: &[&str]) -> Vec<serde_json::Value> {
    let mut all = vec!["stop-test"];
    all.extend_from_slice(args);
    all.push("--json");
    let (code, stdout, stderr) = workcell(&all);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
    json["rows"].as_array().unwrap().clone()
}

#[test]
fn the_iiwa14_stops_each_tested_joint_in_each_category_and_faster_joints_go_further() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_hand_approach.toml"
    );
    let every = stop_rows(&[scene]);
    // Three joints at three speeds in three categories, at the scene's payload (none) and
    // at 33, 66 and 100 % of the iiwa14's rated 14 kg; then the extension rows.
    let at_posture = &every[0]["posture"];
    let all: Vec<_> = every
        .iter()
        .filter(|r| &r["posture"] == at_posture)
        .cloned()
        .collect();
    assert_eq!(all.len(), 4 * 27, "{}", all.len());
    let rows: Vec<_> = all
        .iter()
        .filter(|r| r["payload_kg"] == 0.0)
        .cloned()
        .collect();
    assert_eq!(rows.len(), 27);
    // A controlled stop ramps at the configured deceleration whatever the payload; with the
    // power cut, the brakes take longer to stop a heavier arm.
    let at_full = |category: u64, payload: f64| {
        all.iter()
            .find(|r| {
                r["joint"] == "iiwa_joint_2"
                    && r["category"] == category
                    && r["speed_fraction"] == 1.0
                    && (r["payload_kg"].as_f64().unwrap() - payload).abs() < 1e-9
            })
            .unwrap_or_else(|| panic!("a row at {payload} kg"))["stopping_time_s"]
            .as_f64()
            .unwrap()
    };
    let mut last = 0.0;
    for payload in [0.0, 0.33 * 14.0, 0.66 * 14.0, 14.0] {
        assert!((at_full(2, payload) - at_full(2, 0.0)).abs() < 0.003);
        let zero = at_full(0, payload);
        assert!(zero > last, "category 0 at {payload} kg: {zero} s");
        last = zero;
    }
    for category in 0..3 {
        for joint in 0..3 {
            let of_joint: Vec<_> = rows
                .iter()
                .filter(|r| r["category"] == category)
                .skip(3 * joint)
                .take(3)
                .collect();
            let name = of_joint[0]["joint"].as_str().unwrap();
            let mut last = (0.0, 0.0);
            for row in of_joint {
                assert_eq!(row["joint"], name);
                let time = row["stopping_time_s"].as_f64().expect("it stops");
                let ee = row["ee_travel_m"].as_f64().unwrap();
                // Real braking: tenths of a second, never quicker at a higher speed.
                assert!(time > 0.09 && time < 0.5, "{name}: {time} s");
                if category > 0 {
                    assert!(time >= last.0 && ee >= last.1, "{name}: {row}");
                }
                last = (time, ee);
            }
        }
    }
    // The table says the same.
    let (code, table, _) = workcell(&["stop-test", scene]);
    assert_eq!(code, 0);
    assert!(
        table.contains("iiwa_joint_1")
            && table.contains("100%")
            && table.contains("reaction 0.030 s"),
        "{table}"
    );
}

#[test]
fn a_controlled_stop_takes_the_reaction_time_plus_v_over_a_and_travels_accordingly() {
    // The scene's braking: 40 ms of reaction, every joint at 6 rad/s², brakes in 0.1 s.
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_hand_approach.toml"
    );
    let rows = stop_rows(&[
        scene,
        "--set",
        "robot.braking.reaction_time=0.04",
        "--set",
        "robot.braking.deceleration=6.0",
        "--set",
        "robot.braking.brake_engagement=0.1",
    ]);
    let (t_r, a, standing) = (0.04, 6.0, 0.01);
    for row in &rows {
        let v = row["speed"].as_f64().unwrap();
        let time = row["stopping_time_s"].as_f64().expect("it stops");
        let angle = row["stopping_angle"].as_f64().unwrap().to_radians();
        let ramp = (v - standing) / a;
        match row["category"].as_u64().unwrap() {
            2 => {
                // Standing (below 0.01 rad/s) within a step or two of T_r + v / a.
                assert!((time - (t_r + ramp)).abs() < 0.0025, "{row}");
                let travel = v * t_r + (v * v - standing * standing) / (2.0 * a);
                assert!(
                    (angle - travel).abs() < 0.01 * travel + 2e-3,
                    "{row}: {travel}"
                );
            }
            1 => assert!((time - (t_r + ramp + 0.1)).abs() < 0.0025, "{row}"),
            // Power cut after T_r, brakes holding 0.1 s later: never before then.
            _ => assert!(time >= t_r + 0.1 - 1e-9, "{row}"),
        }
    }
    // The defaults: 235 ms from full speed to standstill in a controlled stop.
    for row in stop_rows(&[scene]) {
        if row["category"] == 2 && row["speed_fraction"] == 1.0 {
            let time = row["stopping_time_s"].as_f64().unwrap();
            assert!((time - 0.234).abs() < 0.003, "{row}");
        }
    }
}

#[test]
fn each_tested_joint_is_stopped_at_a_third_two_thirds_and_all_of_its_extension() {
    // The iiwa14 upright: the joints beyond each tested joint turned to reach farthest from
    // its axis, then the elbow bent.
    let rows = stop_rows(&["iiwa14"]);
    // After the 27 stops at each of the four payloads.
    let extended: Vec<_> = rows[4 * 27..].iter().collect();
    let joints: Vec<&str> = {
        let mut j: Vec<&str> = extended
            .iter()
            .map(|r| r["joint"].as_str().unwrap())
            .collect();
        j.dedup();
        j
    };
    assert!(joints.len() >= 2, "{joints:?}");
    for joint in joints {
        let of = |category: u64| -> Vec<&serde_json::Value> {
            (extended.iter().copied())
                .filter(|r| r["joint"] == joint && r["category"] == category)
                .collect()
        };
        let shares: Vec<f64> = of(2)
            .iter()
            .map(|r| r["extension"].as_f64().unwrap())
            .collect();
        // At least two shares, rising to the full extension; each stop at full speed.
        assert!(shares.len() >= 2, "{joint}: {shares:?}");
        assert!(
            shares.windows(2).all(|w| w[0] < w[1]),
            "{joint}: {shares:?}"
        );
        assert!(
            (shares.last().unwrap() - 1.0).abs() < 0.01,
            "{joint}: {shares:?}"
        );
        for category in 0..3 {
            let stops = of(category);
            assert!(stops.iter().all(|r| r["speed_fraction"] == 1.0));
            // The same joint travel takes the EE further the farther it reaches.
            let travel: Vec<f64> = stops
                .iter()
                .map(|r| r["ee_travel_m"].as_f64().unwrap())
                .collect();
            if category > 0 {
                assert!(
                    travel.windows(2).all(|w| w[0] < w[1]),
                    "{joint}: {travel:?}"
                );
            }
        }
        // The brakes of a power cut stop the base turning later the more it carries out.
        if joint == "iiwa_joint_1" {
            let times: Vec<f64> = of(0)
                .iter()
                .map(|r| r["stopping_time_s"].as_f64().unwrap())
                .collect();
            assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
        }
    }
    // The table shows each posture the rows after it stop from.
    let (code, table, _) = workcell(&["stop-test", "iiwa14"]);
    assert_eq!(code, 0);
    assert!(
        table.contains("  at q = [0.0, 0.0, 0.0, -2.094,"),
        "{table}"
    );
}

#[test]
fn a_braking_key_out_of_range_is_an_error_naming_it() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_hand_approach.toml"
    );
    for (setting, says) in [
        ("robot.braking.deceleration=0", "`deceleration` must be > 0"),
        (
            "robot.braking.reaction_time=-1",
            "reaction_time must be >= 0",
        ),
        (
            "robot.braking.brake_torque=[1,2]",
            "`brake_torque` has 2 values but the robot has 7 joints",
        ),
        ("robot.braking.ramp=1", "unknown key `ramp`"),
    ] {
        let (code, _, stderr) = workcell(&["stop-test", scene, "--set", setting]);
        assert_eq!(code, 2, "{setting}");
        assert!(stderr.contains(says), "{setting}: {stderr}");
    }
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
        assert!(
            rows.len() > 4 * 27,
            "{args:?}: and at the Panda's rated 3 kg, then the extensions"
        );
        for row in rows {
            assert!(!row["joint"].as_str().unwrap().contains("finger"), "{row}");
            let time = row["stopping_time_s"].as_f64().expect("the arm stops");
            assert!(time < 0.5, "{args:?}: {row}");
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
