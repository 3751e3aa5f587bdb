//! `workcell inspect` as a user runs it: JSON that matches the independent iiwa14 oracle,
//! and bad input that ends with a clear message and exit code 2.

mod common;
use common::workcell;

use serde_json::Value;

fn oracle_sample() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model/tests/data/iiwa14_oracle.json"
    );
    let oracle: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    oracle["samples"][3].clone()
}

fn flatten(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items.iter().flat_map(flatten).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not numeric: {other}"),
    }
}

#[test]
fn json_output_matches_the_oracle() {
    let sample = oracle_sample();
    let q: Vec<String> = flatten(&sample["q"])
        .iter()
        .map(|v| format!("{v:.17}"))
        .collect();
    let q = q.join(",");
    let (code, stdout, stderr) = workcell(&["inspect", "iiwa14", "--q", &q, "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let report: Value = serde_json::from_str(&stdout).expect("one JSON object");
    assert_eq!(report["ee_frame"], "iiwa_link_ee");
    assert_eq!(report["joints"].as_array().unwrap().len(), 7);
    assert_eq!(report["joints"][0], "iiwa_joint_1");
    for (ours, theirs) in [
        ("T_world_ee", "T_world_ee"),
        ("J_ee", "J_ee_lwa"),
        ("M", "M"),
        ("g", "g"),
    ] {
        let a = flatten(&report[ours]);
        let b = flatten(&sample[theirs]);
        assert_eq!(a.len(), b.len(), "{ours}");
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9, "{ours}: {x} vs {y}");
        }
    }
}

#[test]
fn text_output_has_the_tables() {
    let (code, stdout, _) = workcell(&["inspect", "baxter_right_arm"]);
    assert_eq!(code, 0);
    for part in [
        "right_s0",
        "revolute",
        "total mass",
        "T_world_ee",
        "J_ee",
        "M (kg m^2)",
        "g (N m",
    ] {
        assert!(stdout.contains(part), "missing {part:?} in\n{stdout}");
    }
}

#[test]
fn negative_joint_values_are_accepted() {
    let (code, stdout, stderr) = workcell(&["inspect", "planar3", "--q", "-0.5,0.25,-1", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let report: Value = serde_json::from_str(&stdout).unwrap();
    // Closed form: x = Σ 0.3 cos φ_k.
    let phi = [-0.5f64, -0.25, -1.25];
    let x: f64 = phi.iter().map(|p| 0.3 * p.cos()).sum();
    assert!((report["T_world_ee"][0][3].as_f64().unwrap() - x).abs() < 1e-12);
}

#[test]
fn bad_input_is_reported_with_exit_code_2() {
    let (code, _, stderr) = workcell(&["inspect", "iiwa14", "--q", "1,2"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--q: 2 values given, but iiwa14 has 7 joints"),
        "{stderr}"
    );

    let (code, _, stderr) = workcell(&["inspect", "iiwa14", "--q", "0,0,0,zero,0,0,0"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("value 4 (\"zero\") is not a finite number"),
        "{stderr}"
    );

    let (code, _, stderr) = workcell(&["inspect", "iiwa15"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no robot named \"iiwa15\"") && stderr.contains("iiwa14"),
        "{stderr}"
    );

    let dir = std::env::temp_dir().join(format!("workcell-inspect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.urdf");
    std::fs::write(&bad, "<robot name=\"b\">\n  <link name=\"a\">\n</robot>\n").unwrap();
    let (code, _, stderr) = workcell(&["inspect", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("broken.urdf:3:") && stderr.contains("malformed URDF"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();

    let (code, _, stderr) = workcell(&["inspect"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("ROBOT"), "{stderr}");
}

#[test]
fn a_public_description_lists_its_mimic_finger_and_mesh_capsules() {
    let (code, stdout, stderr) = workcell(&["inspect", "panda"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("8 joints, 10 bodies, end effector \"panda_grasptarget\""),
        "{stdout}"
    );
    let mimic = stdout
        .lines()
        .skip_while(|l| !l.starts_with("mimic joints"))
        .nth(2)
        .expect("a mimic joints table");
    let cells: Vec<&str> = mimic.split_whitespace().collect();
    assert_eq!(
        cells,
        [
            "panda_finger_joint2",
            "prismatic",
            "panda_finger_joint1",
            "1",
            "0"
        ]
    );
    assert_eq!(
        stdout
            .matches("mesh package://franka_panda/meshes/collision/")
            .count(),
        11,
        "{stdout}"
    );
    let (code, stdout, _) = workcell(&["inspect", "panda", "--json"]);
    assert_eq!(code, 0);
    let report: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["joints"].as_array().unwrap().len(), 8);
    assert_eq!(report["mimic_joints"][0]["follows"], "panda_finger_joint1");
}

#[test]
fn package_path_finds_meshes_a_copied_description_left_behind() {
    // The Panda's URDF copied away from its meshes: package://franka_panda/... is found
    // only through --package-path.
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/robots");
    let dir = std::env::temp_dir().join(format!("workcell-inspect-pkg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let copy = dir.join("panda.urdf");
    std::fs::copy(format!("{assets}/panda.urdf"), &copy).unwrap();
    let copy = copy.to_str().unwrap();
    let (code, _, stderr) = workcell(&["inspect", copy]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("package `franka_panda` has no such file; tried")
            && stderr.contains("--package-path"),
        "{stderr}"
    );
    let (code, stdout, stderr) = workcell(&["inspect", copy, "--package-path", assets]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("panda_finger_joint2"), "{stdout}");
}
