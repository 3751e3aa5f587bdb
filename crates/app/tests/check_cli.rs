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
