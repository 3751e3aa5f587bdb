//! `workcell bench-sensor` measures the benchmark cell and refuses scenes it cannot measure.

mod common;
use common::workcell;

#[test]
fn the_benchmark_cell_is_measured_and_its_depth_image_written() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench_workcell.toml"
    );
    let png = std::env::temp_dir().join(format!("workcell-bench-{}.png", std::process::id()));
    let (code, stdout, stderr) = workcell(&[
        "bench-sensor",
        scene,
        "--frames",
        "1",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    for line in [
        "baseline: engine ray cast per pixel, 1 thread",
        "ideal, 1 thread",
        "ideal, 2 threads",
        "with the scene's noise, 2 threads",
    ] {
        assert!(stdout.contains(line), "{stdout}");
    }
    assert!(stdout.contains("camera kinect (512x424)"), "{stdout}");
    // A 16-bit greyscale PNG of 512 × 424 (IHDR: width, height, bit depth 16, colour type 0).
    let bytes = std::fs::read(&png).unwrap();
    std::fs::remove_file(&png).ok();
    assert_eq!(&bytes[1..4], b"PNG");
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 512);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 424);
    assert_eq!((bytes[24], bytes[25]), (16, 0));
}

#[test]
fn a_scene_without_a_camera_is_refused() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/example.toml");
    let text = std::fs::read_to_string(scene).unwrap();
    // The example with its camera tables removed.
    let mut kept = Vec::new();
    let mut in_camera = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_camera = line.starts_with("[[camera]]") || line.starts_with("[camera.");
        }
        if !in_camera {
            kept.push(line);
        }
    }
    let dir = std::env::temp_dir().join(format!("workcell-nocam-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("no_camera.toml");
    std::fs::write(&path, kept.join("\n")).unwrap();
    let (code, _, stderr) = workcell(&["bench-sensor", path.to_str().unwrap(), "--frames", "1"]);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("no_camera.toml: the scene has no [[camera]] to measure"),
        "{stderr}"
    );
    let (code, _, stderr) = workcell(&["bench-sensor", "--frames", "0"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("--frames"), "{stderr}");
}

#[test]
fn workcell_bench_measures_the_frame_the_step_and_whole_runs() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench_workcell.toml"
    );
    let (code, stdout, stderr) = workcell(&["bench", scene, "--frames", "1", "--seconds", "0.05"]);
    assert_eq!(code, 0, "{stderr}");
    for part in [
        "scene \"bench_workcell\"",
        "cores",
        "frame, camera kinect (512x424)",
        "1 thread   ideal",
        "noisy / ideal",
        "physics step, held by gravity compensation (µs): arm alone",
        "whole runs of 0.05 s",
        "no camera",
        "two single-threaded runs side by side",
        "with perception on every camera, fused",
        "1 camera ",
        "3 cameras",
    ] {
        assert!(stdout.contains(part), "{part:?} missing from:\n{stdout}");
    }
    let (code, _, stderr) = workcell(&["bench", scene, "--seconds=-1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("not a number of seconds"), "{stderr}");
}

#[test]
fn a_robot_seen_as_meshes_is_measured_against_its_capsules() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s022_panda_hand_approach.toml"
    );
    let (code, stdout, stderr) = workcell(&[
        "bench-sensor",
        scene,
        "--frames",
        "1",
        "--set",
        "robot.seen_as=meshes",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("meshes of 3472 triangles"), "{stdout}");
    for line in [
        "ideal, robot as capsules, 1 thread",
        "noisy, robot as capsules, 2 threads",
    ] {
        assert!(stdout.contains(line), "{stdout}");
    }
    assert!(stdout.contains("(meshes: "), "{stdout}");

    // Without meshes there is nothing to compare; a wrong key is refused by name.
    let (code, stdout, _) = workcell(&["bench-sensor", scene, "--frames", "1"]);
    assert_eq!(code, 0);
    assert!(!stdout.contains("robot as capsules"), "{stdout}");
    let (code, _, stderr) = workcell(&[
        "bench-sensor",
        scene,
        "--frames",
        "1",
        "--set",
        "robot.seen_as=triangles",
    ]);
    assert_ne!(code, 0);
    assert!(stderr.contains("seen_as"), "{stderr}");
}
