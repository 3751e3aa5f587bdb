//! `workcell check` on the example scene and on a broken one.

mod common;
use common::workcell;

#[test]
fn the_example_scene_checks_out() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/example.toml");
    let (code, stdout, stderr) = workcell(&["check", path]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("scene \"example\""), "{stdout}");
    assert!(stdout.contains("6000 steps"), "{stdout}");
    assert!(
        stdout.contains("obstacle crate: container (5 parts, scripted)"),
        "{stdout}"
    );
    assert!(stdout.trim_end().ends_with("ok"));
}

#[test]
fn a_broken_scene_lists_every_error_and_exits_2() {
    let dir = std::env::temp_dir().join(format!("workcell-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.toml");
    std::fs::write(
        &path,
        "[scene]\nduration = 0\n[robot]\nmodel = \"iiwa14\"\n[[obstacle]]\nname = \"ball\"\nshape = \"sphere\"\nradius = -0.1\n",
    )
    .unwrap();
    let (code, _, stderr) = workcell(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("broken.toml:2:12: [scene]: duration must be > 0 (got 0)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("broken.toml:8:10: obstacle \"ball\": radius must be > 0 (got -0.1)"),
        "{stderr}"
    );
    assert!(stderr.contains("2 errors in"), "{stderr}");
    let (code, _, stderr) = workcell(&["check", dir.join("absent.toml").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("absent.toml:1:1: cannot read scene file"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn list_shows_each_scene_with_its_description() {
    let dir = std::env::temp_dir().join(format!("workcell-list-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = "[scene]\nname = \"a\"\nduration = 1.5\n[robot]\nmodel = \"planar3\"\n";
    std::fs::write(
        dir.join("a.toml"),
        scene.replace("duration", "description = \"Arm alone\"\nduration"),
    )
    .unwrap();
    std::fs::write(
        dir.join("b.toml"),
        format!("# Arm from a comment\n\n{scene}"),
    )
    .unwrap();
    std::fs::write(dir.join("c.toml"), "[scene]\nduration = -1\n").unwrap();
    std::fs::write(dir.join("notes.txt"), "not a scene").unwrap();
    let (code, stdout, stderr) = workcell(&["list", "--dir", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    assert!(
        lines[0].contains("a.toml") && lines[0].ends_with("Arm alone (1.5 s)"),
        "{stdout}"
    );
    assert!(lines[1].ends_with("Arm from a comment (1.5 s)"), "{stdout}");
    assert!(
        lines[2].contains("INVALID (2 errors: workcell check"),
        "{stdout}"
    );
    let (code, _, stderr) = workcell(&["list", "--dir", "no/such/folder"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no/such/folder"), "{stderr}");
}

#[test]
fn devices_are_refused_without_reading_them() {
    if !std::path::Path::new("/dev/zero").exists() {
        return;
    }
    for command in ["check", "inspect"] {
        let (code, _, stderr) = workcell(&[command, "/dev/zero"]);
        assert_eq!(code, 2, "{command}: {stderr}");
        assert!(stderr.contains("not a regular file"), "{command}: {stderr}");
    }
}

#[test]
fn a_folder_with_a_rigid_robot_scene_is_still_listed() {
    let dir = std::env::temp_dir().join(format!("workcell-list-rigid-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("rigid.urdf"),
        "<robot name=\"rigid\"><link name=\"base\"/><link name=\"tip\"><inertial>\
         <mass value=\"1\"/><inertia ixx=\"0.1\" iyy=\"0.1\" izz=\"0.1\" ixy=\"0\" ixz=\"0\" \
         iyz=\"0\"/></inertial></link><joint name=\"weld\" type=\"fixed\"><parent \
         link=\"base\"/><child link=\"tip\"/></joint></robot>",
    )
    .unwrap();
    std::fs::write(
        dir.join("a.toml"),
        "[scene]\nduration = 1.0\n[robot]\nmodel = \"rigid.urdf\"\n[controller]\n\
         kind = \"redundancy_resolution\"\nstrategy = \"parallel_system\"\n",
    )
    .unwrap();
    let (code, stdout, stderr) = workcell(&["list", "--dir", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("INVALID (1 error"), "{stdout}");
    let (code, _, stderr) = workcell(&["check", dir.join("a.toml").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("has no movable joints"), "{stderr}");
}

#[test]
fn a_stale_limit_the_camera_cannot_meet_is_warned_about() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s017_camera_5hz.toml"
    );
    // Left to the camera: 2 frame intervals + the latency, and no warning.
    let (code, stdout, stderr) = workcell(&["check", path]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("stop after 0.433 s"), "{stdout}");
    assert!(!stderr.contains("warning"), "{stderr}");
    // 0.2 s is less than one frame interval plus the latency (0.233 s).
    let (code, _, stderr) = workcell(&["check", path, "--set", "controller.stale_after=0.2"]);
    assert_eq!(code, 0, "a warning is no error");
    assert!(
        stderr.contains("warning: ")
            && stderr.contains("stale_after = 0.2 s is below what camera \"kinect\" can deliver")
            && stderr.contains("up to 0.233 s old"),
        "{stderr}"
    );
}

#[test]
fn learning_the_background_with_movers_in_the_cell_is_warned_about() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/s002_occluded_box.toml"
    );
    let (code, _, stderr) = workcell(&["check", path]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("warning"), "declared by default: {stderr}");
    let (code, _, stderr) =
        workcell(&["check", path, "--set", "perception.background=\"learned\""]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("the background is learned from the first 1 s")
            && stderr.contains("obstacle \"box\""),
        "{stderr}"
    );
}
