//! Hostile but realistic scene input: each case gives a clear error at its cause (and
//! only there), never a panic or a scene that cannot run.

use std::path::{Path, PathBuf};

use workcell_scene::{load_scene, parse_scene, parse_scene_with};

const VALID: &str = r#"[scene]
name = "t"
duration = 2.0

[robot]
model = "iiwa14"

[[obstacle]]
name = "box"
shape = "box"
half_extents = [0.1, 0.1, 0.1]
position = [0.5, 0.0, 0.5]
"#;

const CAMERA: &str = r#"
[[camera]]
name = "kinect"
preset = "kinect_v2"
position = [2.0, 0.0, 1.5]
look_at = [0.0, 0.0, 0.5]
"#;

fn errors_with(text: &str, settings: &[&str]) -> Vec<String> {
    let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    match parse_scene_with(text, Path::new("scenes/x.toml"), &settings) {
        Ok(_) => panic!("expected errors for:\n{text}\nwith {settings:?}"),
        Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
    }
}

fn errors(text: &str) -> Vec<String> {
    errors_with(text, &[])
}

/// The only error, which must start at the first occurrence of `at` and contain `parts`.
fn one_error_at(text: &str, at: &str, parts: &[&str]) -> String {
    let all = errors(text);
    assert_eq!(all.len(), 1, "{all:#?}");
    let offset = text.find(at).expect("the marker is in the text");
    let line = text[..offset].matches('\n').count() + 1;
    let column = text[..offset]
        .chars()
        .rev()
        .take_while(|c| *c != '\n')
        .count()
        + 1;
    let place = format!("scenes/x.toml:{line}:{column}:");
    assert!(all[0].starts_with(&place), "{} is not at {place}", all[0]);
    for part in parts {
        assert!(all[0].contains(part), "{:?} lacks {part:?}", all[0]);
    }
    all[0].clone()
}

/// A folder of this test process with `files` written into it.
fn folder(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-robust-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    dir
}

const RIGID: &str = r#"<robot name="rigid">
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="base"/><child link="tip"/></joint>
</robot>
"#;

#[test]
fn a_robot_without_movable_joints_is_refused_whatever_the_controller() {
    for controller in [
        "",
        "[controller]\nkind = \"redundancy_resolution\"\nstrategy = \"parallel_system\"\n",
        "[controller]\nkind = \"redundancy_resolution\"\nstrategy = \"tracking\"\ntask = \"planar\"\n",
    ] {
        let scene =
            format!("[scene]\nduration = 0.1\n[robot]\nmodel = \"rigid.urdf\"\n{controller}");
        let dir = folder("rigid", &[("rigid.urdf", RIGID), ("s.toml", &scene)]);
        let errors = load_scene(dir.join("s.toml")).expect_err("a rigid robot cannot run");
        assert_eq!(errors.0.len(), 1, "{errors}");
        let message = errors.0[0].to_string();
        assert!(message.contains("s.toml:4:9:"), "{message}");
        assert!(message.contains("has no movable joints"), "{message}");
    }
}

#[test]
fn a_camera_too_large_to_allocate_is_refused() {
    let text = format!(
        "{VALID}\n[[camera]]\npreset = \"custom\"\nwidth = 65535\nheight = 65535\n\
         fx = 300\nfy = 300\ncx = 1\ncy = 1\nposition = [1, 1, 1]\nlook_at = [0, 0, 0]\n"
    );
    one_error_at(
        &text,
        "65535\nheight",
        &["4294836225 pixels", "at most 4194304"],
    );
}

#[test]
fn a_camera_faster_than_the_step_is_refused() {
    let text = format!("{VALID}{CAMERA}rate_hz = 2000.0\n");
    one_error_at(
        &text,
        "2000.0",
        &["rate_hz 2000", "1000 per second", "one frame per step"],
    );
}

#[test]
fn a_setting_with_a_line_break_is_refused() {
    let all = errors_with(VALID, &["scene.seed=1\n[robot]\nmodel = \"planar3\""]);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(
        all[0].contains("--set scene.seed=1\\n[robot]\\nmodel"),
        "{}",
        all[0]
    );
    assert!(all[0].contains("line break"), "{}", all[0]);
    assert_eq!(all[0].lines().count(), 1, "one line: {}", all[0]);
}

#[test]
fn implausible_magnitudes_are_refused_and_shown_short() {
    let text = VALID.replace("position = [0.5, 0.0, 0.5]", "position = [1e300, 0.0, 0.5]");
    let message = one_error_at(&text, "1e300", &["implausibly large", "1e300"]);
    assert!(message.len() < 200, "{message}");
    let text = VALID.replace("duration = 2.0", "duration = 1e-300");
    let message = one_error_at(&text, "1e-300", &["1e-300"]);
    assert!(message.len() < 200, "{message}");
}

#[test]
fn nan_and_integers_beyond_64_bits_get_messages_about_their_values() {
    let text = VALID.replace("position = [0.5, 0.0, 0.5]", "position = [0.5, nan, 0.5]");
    one_error_at(&text, "nan", &["must be a finite number", "NaN"]);
    let text = VALID.replace(
        "position = [0.5, 0.0, 0.5]",
        "position = [0.5, 99999999999999999999, 0.5]",
    );
    one_error_at(&text, "9999", &["implausibly large"]);
    let text = VALID.replace(
        "duration = 2.0",
        "duration = 2.0\nseed = 99999999999999999999",
    );
    one_error_at(
        &text,
        "9999",
        &["whole number from 0 to 18446744073709551615"],
    );
}

#[test]
fn an_entry_in_error_causes_no_follow_up_errors() {
    // A camera in error: no "avoidance needs a camera", no "no camera named".
    let text = format!(
        "{}\n[controller]\nkind = \"cartesian_impedance\"\n[perception]\ncamera = \"kinect\"\n",
        format!("{VALID}{CAMERA}").replace("look_at = [0.0, 0.0, 0.5]", "look_at = \"up\"")
    );
    one_error_at(&text, "\"up\"", &["look_at"]);
    // An obstacle in error: no "is not an obstacle or person of this scene ()".
    let text = format!(
        "{}\n[[expect]]\nname = \"clear\"\nkind = \"no_contact\"\nobject = \"box\"\n",
        VALID.replace(
            "half_extents = [0.1, 0.1, 0.1]",
            "half_extents = [0.1, -0.1, 0.1]"
        )
    );
    one_error_at(&text, "[0.1, -0.1, 0.1]", &["half_extents"]);
    // An object nobody declared is still an error, listing what there is.
    let text =
        format!("{VALID}\n[[expect]]\nname = \"c\"\nkind = \"no_contact\"\nobject = \"ball\"\n");
    one_error_at(
        &text,
        "\"ball\"",
        &["is not \"any\" or an obstacle", "(box)"],
    );
}

#[test]
fn an_unclosed_array_is_one_error_where_it_stops_making_sense() {
    let text = VALID.replace(
        "half_extents = [0.1, 0.1, 0.1]",
        "half_extents = [0.1, 0.1, 0.1",
    );
    let all = errors(&text);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(all[0].contains("invalid TOML"), "{}", all[0]);
    // The array opens on line 11 and the parser finds it broken on the next.
    let line: usize = all[0].split(':').nth(1).unwrap().parse().unwrap();
    assert!((11..=12).contains(&line), "{}", all[0]);
}

#[test]
fn a_setting_cannot_invent_a_list_element() {
    let all = errors_with(VALID, &["person.0.stature=1.8"]);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(all[0].contains("--set person.0.stature=1.8"), "{}", all[0]);
    assert!(all[0].contains("has no `person` list"), "{}", all[0]);
}

#[test]
fn an_error_a_setting_causes_in_the_file_names_the_setting() {
    let text = format!("{VALID}\n[controller]\nkind = \"joint_impedance\"\nstiffness = 100.0\n");
    parse_scene(&text, Path::new("scenes/x.toml")).expect("valid without the setting");
    let all = errors_with(&text, &["controller.kind=gravity_compensation"]);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(all[0].contains("unknown key `stiffness`"), "{}", all[0]);
    assert!(
        all[0].contains("(after --set controller.kind=gravity_compensation)"),
        "{}",
        all[0]
    );
}

#[test]
fn a_scene_name_is_a_plain_file_name() {
    for name in ["../../x", "a/b", ".hidden", ""] {
        let text = VALID.replace("name = \"t\"", &format!("name = {name:?}"));
        one_error_at(&text, &format!("{name:?}"), &["`name`", "out/<name>.rrd"]);
    }
}

#[test]
fn devices_and_directories_are_refused_before_reading() {
    let dir = folder("inputs", &[]);
    let message = load_scene(&dir).expect_err("a folder").to_string();
    assert!(message.contains("a directory"), "{message}");
    if Path::new("/dev/zero").exists() {
        let message = load_scene("/dev/zero").expect_err("a device").to_string();
        assert!(message.contains("/dev/zero:1:1:"), "{message}");
        assert!(message.contains("not a regular file"), "{message}");
    }
}

#[test]
fn perception_reads_every_camera_unless_told_and_names_bad_lists() {
    let second = CAMERA
        .replace("name = \"kinect\"", "name = \"kinect_back\"")
        .replace("position = [2.0, 0.0, 1.5]", "position = [-2.0, 0.0, 1.5]");
    let two = format!("{VALID}{CAMERA}{second}");
    let path = Path::new("scenes/x.toml");
    let scene = parse_scene(&two, path).expect("valid");
    assert_eq!(scene.perception.cameras, [0, 1], "every camera by default");
    let back = parse_scene(
        &format!("{two}\n[perception]\ncameras = [\"kinect_back\"]\n"),
        path,
    )
    .expect("valid");
    assert_eq!(back.perception.cameras, [1]);
    let one = parse_scene(
        &format!("{two}\n[perception]\ncamera = \"kinect_back\"\n"),
        path,
    )
    .expect("valid");
    assert_eq!(one.perception.cameras, [1]);
    for (table, at, part) in [
        (
            "[perception]\ncamera = \"kinect\"\ncameras = [\"kinect\"]\n",
            "[\"kinect\"]",
            "not both",
        ),
        (
            "[perception]\ncameras = [\"kinect\", \"kinect_side\"]\n",
            "\"kinect_side\"",
            "no camera named `kinect_side` (the cameras: kinect, kinect_back)",
        ),
        (
            "[perception]\ncameras = [\"kinect\", \"kinect\"]\n",
            "\"kinect\"]",
            "listed twice",
        ),
        ("[perception]\ncameras = []\n", "[]", "at least one camera"),
        ("[perception]\ncameras = [3]\n", "3]", "lists camera names"),
    ] {
        one_error_at(&format!("{two}\n{table}"), at, &[part]);
    }
}

#[test]
fn a_scenario_family_given_as_a_scene_is_named_as_one() {
    let family = "# a family\n\n[family]\nname = \"walk_in\"\nbase = \"../scenes/s018_walk_in.toml\"\n\n[[approach]]\nkind = \"walk_in\"\nperson = \"worker\"\n\n[[method]]\nname = \"on\"\nset = [\"ssm.enabled=true\"]\n";
    one_error_at(
        family,
        "[family]",
        &["scenario family, not a scene", "workcell sweep"],
    );
}
