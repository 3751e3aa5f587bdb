//! Golden metrics: every scene in `scenes/` is run (shortened where it is long) and its
//! metrics, wall-clock figures removed, must equal `tests/golden/<scene>.json` bit for bit.
//! A change meant to leave runs alone must leave these files alone; a change meant to move
//! figures regenerates them with
//!
//! ```sh
//! WORKCELL_BLESS=1 cargo test --test golden
//! ```
//!
//! and says in its commit which figures moved and why.

mod common;

use std::path::PathBuf;

use serde_json::Value;

/// Every scene of `scenes/` with the simulated seconds its golden run lasts (`None`: the
/// whole scene). Long scenes are cut where their behaviour has shown itself, so that the
/// test suite stays quick; the regression tests in this folder run them whole.
const SCENES: &[(&str, Option<f64>)] = &[
    ("bench_workcell.toml", Some(0.5)),
    ("demo_person_walkby.toml", Some(2.5)),
    ("example.toml", Some(1.5)),
    ("s000_stick.toml", Some(4.0)),
    ("s002_dodging.toml", Some(3.0)),
    ("s002_hand_approach.toml", Some(2.0)),
    ("s002_occluded_box.toml", Some(3.0)),
    ("s002_repeated_attempts.toml", Some(3.0)),
    ("s003_planar.toml", None),
    ("s004_container.toml", None),
    ("s004_spheres.toml", None),
    ("s017_calibration_2deg_person.toml", Some(1.0)),
    ("s017_calibration_5cm.toml", Some(1.0)),
    ("s017_camera_5hz.toml", Some(3.0)),
    ("s017_covered_camera.toml", Some(4.0)),
    ("s017_dark_worker.toml", Some(2.0)),
    ("s017_empty_cell_floor.toml", Some(1.0)),
    ("s018_hand_approach_ssm.toml", Some(2.0)),
    ("s018_person_present.toml", Some(3.0)),
    ("s018_walk_in.toml", Some(3.0)),
    ("s022_panda_hand_approach.toml", Some(2.0)),
    ("s022_panda_spheres.toml", None),
    ("s023_camera_covered.toml", Some(2.0)),
    ("s023_reach_under_the_arm.toml", Some(2.0)),
    ("s023_walk_in_from_behind.toml", Some(2.7)),
    ("s024_cell_ssm_walk_in.toml", Some(2.5)),
];

/// Golden runs of a scene with `--set` settings: the name of the golden file, the scene,
/// the simulated seconds and the settings. They cover what the scenes leave out: encoder
/// noise (its random stream) and dropped camera frames.
const VARIANTS: &[(&str, &str, f64, &[&str])] = &[(
    "s002_occluded_box_faults",
    "s002_occluded_box.toml",
    2.5,
    &[
        "robot.encoder_noise.position_std=0.0005",
        "robot.encoder_noise.velocity_std=0.005",
        "camera.kinect.noise.frame_drop=0.2",
    ],
)];

/// The keys that measure the machine, not the run.
const WALL_CLOCK_KEYS: [&str; 3] = ["wall_time_s", "real_time_factor", "timing_us"];

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.json"))
}

/// The golden run called `name` (a scene of `SCENES` without `.toml`, or a variant):
/// its scene file and settings.
fn golden_setup(name: &str) -> (&'static str, Vec<String>) {
    let duration = |d: f64| format!("scene.duration={d}");
    if let Some(&(scene, duration_s)) = SCENES
        .iter()
        .find(|(s, _)| s.trim_end_matches(".toml") == name)
    {
        return (scene, duration_s.map(duration).into_iter().collect());
    }
    let &(_, scene, duration_s, settings) = VARIANTS
        .iter()
        .find(|(n, ..)| *n == name)
        .unwrap_or_else(|| panic!("{name} is neither a scene of SCENES nor a variant"));
    let mut all = vec![duration(duration_s)];
    all.extend(settings.iter().map(|s| s.to_string()));
    (scene, all)
}

/// The metrics JSON of the golden run `name`, without the wall-clock keys.
fn golden_run(name: &str) -> String {
    let (scene, settings) = golden_setup(name);
    let settings: Vec<&str> = settings.iter().map(String::as_str).collect();
    let mut json = common::run_with(scene, &settings).to_json();
    let object = json.as_object_mut().expect("metrics are an object");
    for key in WALL_CLOCK_KEYS {
        assert!(object.remove(key).is_some(), "metrics lost `{key}`");
    }
    serde_json::to_string_pretty(&json).expect("metrics serialise") + "\n"
}

/// Paths of the values that differ between two JSON trees (at most `limit`).
fn differences(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                let (u, v) = (
                    x.get(key).unwrap_or(&Value::Null),
                    y.get(key).unwrap_or(&Value::Null),
                );
                differences(&format!("{path}.{key}"), u, v, out);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(&format!("{path}[{i}]"), u, v, out);
            }
        }
        _ if a != b => out.push(format!("{path}: golden {a}, now {b}")),
        _ => {}
    }
}

/// Runs the golden run `name` and compares with its file, or writes the file when
/// blessing.
fn check(name: &str) {
    let now = golden_run(name);
    let path = golden_path(name);
    if std::env::var_os("WORKCELL_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().expect("in tests/golden")).expect("mkdir");
        std::fs::write(&path, &now).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let golden = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}\n(write it with `WORKCELL_BLESS=1 cargo test --test golden`)",
            path.display()
        )
    });
    if golden != now {
        let parse = |text: &str| serde_json::from_str::<Value>(text).expect("JSON");
        let mut diff = Vec::new();
        differences("", &parse(&golden), &parse(&now), &mut diff);
        panic!(
            "{name}: the metrics differ from {} in {} places:\n  {}\n\
             If the change is meant to move them, regenerate with \
             `WORKCELL_BLESS=1 cargo test --test golden` and say why in the commit.",
            path.display(),
            diff.len(),
            diff.join("\n  ")
        );
    }
}

#[test]
fn every_scene_has_a_golden_run() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenes/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".toml"))
        .collect();
    files.sort();
    let listed: Vec<String> = SCENES.iter().map(|(s, _)| s.to_string()).collect();
    assert_eq!(
        files, listed,
        "SCENES lists every file of scenes/, in order"
    );
}

macro_rules! golden {
    ($($test:ident: $scene:literal,)*) => {
        $(
            #[test]
            fn $test() {
                check($scene);
            }
        )*
    };
}

golden! {
    bench_workcell: "bench_workcell",
    demo_person_walkby: "demo_person_walkby",
    example: "example",
    s000_stick: "s000_stick",
    s002_dodging: "s002_dodging",
    s002_hand_approach: "s002_hand_approach",
    s002_occluded_box: "s002_occluded_box",
    s002_repeated_attempts: "s002_repeated_attempts",
    s003_planar: "s003_planar",
    s004_container: "s004_container",
    s004_spheres: "s004_spheres",
    s017_calibration_2deg_person: "s017_calibration_2deg_person",
    s017_calibration_5cm: "s017_calibration_5cm",
    s017_camera_5hz: "s017_camera_5hz",
    s017_covered_camera: "s017_covered_camera",
    s017_dark_worker: "s017_dark_worker",
    s017_empty_cell_floor: "s017_empty_cell_floor",
    s018_hand_approach_ssm: "s018_hand_approach_ssm",
    s018_person_present: "s018_person_present",
    s018_walk_in: "s018_walk_in",
    s022_panda_hand_approach: "s022_panda_hand_approach",
    s022_panda_spheres: "s022_panda_spheres",
    s023_camera_covered: "s023_camera_covered",
    s023_reach_under_the_arm: "s023_reach_under_the_arm",
    s023_walk_in_from_behind: "s023_walk_in_from_behind",
    s024_cell_ssm_walk_in: "s024_cell_ssm_walk_in",
    s002_occluded_box_faults: "s002_occluded_box_faults",
}
