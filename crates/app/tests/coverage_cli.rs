//! `workcell coverage` against geometry worked out by hand: one camera straight above a box
//! on the floor, whose shadow is what the camera cannot see; and the command's output,
//! PNG and errors.

mod common;

use common::{scene_file, workcell};
use std::path::Path;

use nalgebra::{Point3, Vector3};
use workcell_model::{Data, closest_between_segments};
use workcell_run::coverage::{CoverageSettings, coverage};
use workcell_scene::parse_scene;
use workcell_sensor::CameraModel;

/// A camera 3 m above the robot's base looking straight down, and a box on the floor beside
/// the robot.
const CELL: &str = r#"
[scene]
name = "one camera, one box"
duration = 1.0
floor = true
[robot]
model = "iiwa14"
q = [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]
[[camera]]
name = "above"
preset = "kinect_v2"
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
up = [1.0, 0.0, 0.0]
[[obstacle]]
name = "box"
shape = "box"
half_extents = [0.2, 0.15, 0.4]
position = [-0.6, 0.4, 0.4]
"#;

/// Whether the segment from `a` to `b` passes through the axis-aligned box `lo`..`hi`
/// (the slab test).
fn crosses_box(a: &Point3<f64>, b: &Point3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        if d[k].abs() < 1e-15 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (u, v) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
        t0 = t0.max(u.min(v));
        t1 = t1.min(u.max(v));
    }
    t0 <= t1
}

#[test]
fn one_camera_sees_all_but_the_shadow_of_a_box_to_within_the_grid() {
    let scene = parse_scene(CELL, std::path::Path::new("cell.toml")).expect("valid");
    let settings = CoverageSettings {
        radius: 1.2,
        height: 1.6,
        spacing: 0.05,
    };
    let found = coverage(&scene, &settings).expect("measured");
    let camera = CameraModel::from_scene(&scene.cameras[0]);
    let eye = Point3::from(camera.pose.translation.vector);
    let (lo, hi) = (Vector3::new(-0.8, 0.25, 0.0), Vector3::new(-0.4, 0.55, 0.8));
    let model = &scene.robot.model;
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    // Seen by hand: in the image and range, and the sight line (up to the point) crosses
    // neither the box nor a capsule of the robot.
    let expected = |p: &Point3<f64>| {
        let Some((u, v, z)) = camera.project(p) else {
            return false;
        };
        let in_view = (0.0..camera.width() as f64 - 0.5).contains(&u.round())
            && (0.0..camera.height() as f64 - 0.5).contains(&v.round())
            && (camera.range.0..=camera.range.1).contains(&z);
        // Stop short of the point, so that one on a surface is seen.
        let short = p + (eye - p).normalize() * (settings.spacing / 2.0);
        in_view
            && !crosses_box(&eye, &short, &lo, &hi)
            && capsules.iter().all(|c| {
                let (s, q) = closest_between_segments(&eye, &short, &c.a, &c.b);
                (s - q).norm() > c.radius
            })
    };
    let mut shadow = 0;
    let mut off_boundary = Vec::new();
    for (p, bits) in found.points.iter().zip(&found.seen_by) {
        let (seen, want) = (*bits != 0, expected(p));
        shadow += usize::from(!want && crosses_box(&eye, p, &lo, &hi));
        if seen != want {
            // Only where the hand-worked answer flips within a grid step.
            let s = settings.spacing;
            let flips = [
                Vector3::x(),
                -Vector3::x(),
                Vector3::y(),
                -Vector3::y(),
                Vector3::z(),
                -Vector3::z(),
            ]
            .iter()
            .any(|step| expected(&(p + step * s)) != want);
            if !flips {
                off_boundary.push(*p);
            }
        }
    }
    assert!(shadow > 1000, "the box casts a shadow of {shadow} points");
    assert!(
        off_boundary.is_empty(),
        "{} points: {:?}",
        off_boundary.len(),
        &off_boundary[..off_boundary.len().min(5)]
    );
    // The camera sees most of the cylinder but not all.
    assert!((0.5..0.95).contains(&found.seen()), "{}", found.seen());
    assert!((found.seen() + found.unseen() - 1.0).abs() < 1e-12);
}

#[test]
fn the_command_prints_the_fractions_and_draws_the_unseen_region() {
    let path = scene_file("coverage", CELL);
    let png = path.with_extension("png");
    let (code, stdout, stderr) = workcell(&[
        "coverage",
        path.to_str().unwrap(),
        "--spacing",
        "0.1",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    for line in [
        "seen by above",
        "seen by at least one",
        "seen by none",
        "unseen at 0.0-0.5 m",
    ] {
        assert!(stdout.contains(line), "{stdout}");
    }
    let bytes = std::fs::read(&png).expect("the PNG");
    assert_eq!(&bytes[1..4], b"PNG");
    // As JSON, the same fractions.
    let (code, stdout, _) = workcell(&[
        "coverage",
        path.to_str().unwrap(),
        "--spacing",
        "0.1",
        "--json",
    ]);
    assert_eq!(code, 0);
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let (seen, unseen) = (
        json["seen"].as_f64().unwrap(),
        json["unseen"].as_f64().unwrap(),
    );
    assert!((seen + unseen - 1.0).abs() < 1e-12);
    assert_eq!(json["seen_by_camera"]["above"].as_f64().unwrap(), seen);
    // Bad options are named.
    let (code, _, stderr) = workcell(&["coverage", path.to_str().unwrap(), "--spacing", "0"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--spacing must be a positive number"),
        "{stderr}"
    );
    let (code, _, stderr) = workcell(&["coverage", path.to_str().unwrap(), "--spacing", "0.001"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("million points"), "{stderr}");
}

#[test]
fn only_the_cameras_perception_reads_are_measured() {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/s023_walk_in_from_behind.toml");
    let measure = |set: &[&str]| {
        let mut args = vec![
            "coverage",
            scene.to_str().unwrap(),
            "--spacing",
            "0.2",
            "--json",
        ];
        args.extend_from_slice(set);
        let (code, stdout, stderr) = workcell(&args);
        assert_eq!(code, 0, "{stderr}");
        serde_json::from_str::<serde_json::Value>(&stdout).expect("JSON")
    };
    let both = measure(&[]);
    let front = measure(&["--set", "perception.cameras=[\"kinect_front\"]"]);
    let cameras = |j: &serde_json::Value| j["seen_by_camera"].as_object().unwrap().len();
    assert_eq!((cameras(&both), cameras(&front)), (2, 1));
    assert_eq!(front["seen"], both["seen_by_camera"]["kinect_front"]);
    // The back camera sees much of what the front one cannot.
    assert!(both["seen"].as_f64().unwrap() > front["seen"].as_f64().unwrap() + 0.3);
}

#[test]
fn over_a_run_the_unseen_points_are_those_of_the_postures_the_robot_took() {
    let path = scene_file("coverage_run", CELL);
    let measure = |settings: &[&str]| {
        let mut args = vec![
            "coverage",
            path.to_str().unwrap(),
            "--spacing",
            "0.1",
            "--over-run",
            "--json",
        ];
        for s in settings {
            args.extend(["--set", s]);
        }
        let (code, stdout, stderr) = workcell(&args);
        assert_eq!(code, 0, "{stderr}");
        let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
        let run = &json["over_run"];
        (
            json["unseen"].as_f64().unwrap(),
            run["unseen_sometimes"].as_f64().unwrap(),
            run["unseen_always"].as_f64().unwrap(),
            run["postures"].as_u64().unwrap(),
        )
    };
    // Held still, every posture is the first: the same points unseen throughout.
    let (still, sometimes, always, postures) = measure(&["controller.kind=gravity_compensation"]);
    assert_eq!(postures, 10, "one second, every 0.1 s");
    assert!((sometimes - still).abs() < 0.002 && (always - still).abs() < 0.002);
    // Without torques the arm falls: its shadow moves, so some points are unseen only at
    // times, and fewer throughout than at any one posture.
    let (start, sometimes, always, _) = measure(&["controller.kind=none"]);
    assert!(sometimes > always + 0.003, "{sometimes} {always}");
    assert!(always <= start + 1e-9 && sometimes >= start - 0.002);
}

#[test]
fn the_sp_envelope_along_the_task_is_seen_by_two_kinects_not_by_one() {
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/s024_cell_ssm_walk_in.toml");
    let measure = |extra: &[&str]| {
        let mut args = vec![
            "coverage",
            scene.to_str().unwrap(),
            "--spacing",
            "0.2",
            "--set",
            "scene.duration=1.0",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, stdout, stderr) = workcell(&args);
        assert_eq!(code, 0, "{stderr}");
        let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
        json["envelope"].clone()
    };
    let both = measure(&["--envelope"]);
    let overhead = measure(&["--envelope", "--set", "perception.cameras=[\"overhead\"]"]);
    // The scene's S_p for a walking person and its 0.5 s stop: about a metre.
    let reach = both["distance_m"].as_f64().unwrap();
    assert!((0.9..1.3).contains(&reach), "{reach}");
    assert_eq!(both["postures"], 10);
    let seen = |e: &serde_json::Value| e["seen"].as_f64().unwrap();
    assert!(
        seen(&both) > 0.95 && seen(&overhead) < 0.8,
        "{both} {overhead}"
    );
    assert_eq!(both["seen_by_height"].as_array().unwrap().len(), 4);
    // A reach given in metres; a larger one holds more points.
    let given = measure(&["--envelope", "0.5"]);
    assert_eq!(given["distance_m"], 0.5);
    assert!(given["points"].as_u64() < both["points"].as_u64());
    let (code, _, stderr) = workcell(&["coverage", scene.to_str().unwrap(), "--envelope", "far"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--envelope takes a number of metres"),
        "{stderr}"
    );
}
