//! A scene written out with its settings loads to the same scene as the file with them.

use std::path::{Path, PathBuf};

use workcell_scene::{parse_scene, parse_scene_with, scene_text_with};

fn scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("scenes/ lists")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_scene_written_out_loads_to_the_same_scene() {
    for path in scenes() {
        let text = std::fs::read_to_string(&path).expect("the scene reads");
        let written = scene_text_with(&text, &path, &[]).expect("the scene is valid");
        let original = parse_scene(&text, &path).expect("the scene loads");
        let again = parse_scene(&written, &path).unwrap_or_else(|e| {
            panic!(
                "{}: the written scene does not load:\n{e}\n{written}",
                path.display()
            )
        });
        assert_eq!(
            format!("{original:?}"),
            format!("{again:?}"),
            "{}",
            path.display()
        );
    }
}

#[test]
fn settings_written_in_give_the_scene_the_settings_give() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/s018_walk_in.toml");
    let text = std::fs::read_to_string(&path).expect("the scene reads");
    let settings: Vec<String> = [
        "scene.seed=77",
        "ssm.enabled=false",
        "person.worker.walk.speed=1.2345678901234567",
        "person.worker.walk.waypoints=[[0.9, 0.1], [2.8, 1.2]]",
        "camera.0.noise.axial=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // The scene has no camera: that setting is an error, and the text is refused.
    let refused = scene_text_with(&text, &path, &settings).expect_err("no camera 0");
    assert!(
        refused.to_string().contains("camera.0.noise.axial=false"),
        "{refused}"
    );
    let settings = &settings[..4];
    let written = scene_text_with(&text, &path, settings).expect("valid settings");
    let expected = parse_scene_with(&text, &path, settings).expect("valid settings");
    let again = parse_scene(&written, &path).expect("the written scene loads");
    assert_eq!(format!("{expected:?}"), format!("{again:?}"));
    assert_eq!(again.seed, 77);
    assert!(!again.ssm.enabled);
}
