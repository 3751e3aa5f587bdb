//! Every validation error names the file, line, column and key; many errors come together.

use std::path::Path;

use workcell_scene::parse_scene;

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

fn errors(text: &str) -> Vec<String> {
    match parse_scene(text, Path::new("scenes/x.toml")) {
        Ok(_) => panic!("expected errors for:\n{text}"),
        Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
    }
}

/// Line and column (1-based) of the first occurrence of `needle`.
fn at(text: &str, needle: &str) -> String {
    let offset = text.find(needle).expect("needle");
    let line = text[..offset].matches('\n').count() + 1;
    let column = offset - text[..offset].rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("scenes/x.toml:{line}:{column}:")
}

fn assert_one(text: &str, location_of: &str, parts: &[&str]) {
    let all = errors(text);
    assert_eq!(all.len(), 1, "{all:#?}");
    let message = &all[0];
    assert!(
        message.starts_with(&at(text, location_of)),
        "{message} does not start at {}",
        at(text, location_of)
    );
    for part in parts {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
}

#[test]
fn the_valid_scene_loads() {
    let scene = parse_scene(VALID, Path::new("scenes/x.toml")).unwrap();
    assert_eq!(scene.ticks, 2000);
}

#[test]
fn negative_radius_names_the_obstacle_and_key() {
    let text = VALID.replace(
        "shape = \"box\"\nhalf_extents = [0.1, 0.1, 0.1]",
        "shape = \"sphere\"\nradius = -0.1",
    );
    assert_one(
        &text,
        "-0.1",
        &["obstacle \"box\": radius must be > 0 (got -0.1)"],
    );
}

#[test]
fn zero_duration() {
    let text = VALID.replace("duration = 2.0", "duration = 0");
    assert_one(&text, "0\n", &["[scene]: duration must be > 0 (got 0)"]);
}

#[test]
fn unknown_keys_are_named_with_the_valid_ones() {
    let text = VALID.replace("half_extents", "half_extent");
    let all = errors(&text);
    let unknown = all
        .iter()
        .find(|m| m.contains("unknown key"))
        .expect("an unknown-key error");
    assert!(unknown.starts_with(&at(&text, "half_extent")), "{unknown}");
    assert!(
        unknown.contains("obstacle \"box\": unknown key `half_extent`"),
        "{unknown}"
    );
    assert!(unknown.contains("expected one of"), "{unknown}");
    // ... together with the key the box now lacks.
    assert!(
        all.iter()
            .any(|m| m.contains("missing required key `half_extents`")),
        "{all:#?}"
    );
    let text = VALID.replace("[robot]", "[robot]\nmodle = 3");
    assert_one(&text, "modle", &["[robot]: unknown key `modle`"]);
    let text = VALID.replace("[robot]", "[robots]\nx = 1\n[robot]");
    assert_one(&text, "robots", &["unknown key `robots`"]);
}

#[test]
fn wrong_types() {
    let text = VALID.replace("duration = 2.0", "duration = \"2 s\"");
    assert_one(
        &text,
        "\"2 s\"",
        &["[scene]: `duration` must be a number, not a string"],
    );
    let text = VALID.replace(
        "half_extents = [0.1, 0.1, 0.1]",
        "half_extents = [0.1, \"x\", 0.1]",
    );
    assert_one(
        &text,
        "\"x\"",
        &["obstacle \"box\": `half_extents` must hold numbers only"],
    );
    let text = VALID.replace(
        "half_extents = [0.1, 0.1, 0.1]",
        "half_extents = [0.1, 0.1]",
    );
    assert_one(
        &text,
        "[0.1, 0.1]",
        &["`half_extents` must have 3 numbers (got 2)"],
    );
}

#[test]
fn missing_required_keys() {
    let text = VALID.replace("model = \"iiwa14\"\n", "");
    assert_one(&text, "[robot]", &["[robot]: missing required key `model`"]);
    let text = VALID.replace("name = \"box\"\n", "");
    assert_one(
        &text,
        "[[obstacle]]",
        &["obstacle #1: missing required key `name`"],
    );
    let text = VALID.replace("[scene]\nname = \"t\"\nduration = 2.0\n", "");
    let all = errors(&text);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(
        all[0].starts_with("scenes/x.toml:1:1: missing required table [scene]"),
        "{all:#?}"
    );
}

#[test]
fn unknown_robot() {
    let text = VALID.replace("\"iiwa14\"", "\"iiwa15\"");
    assert_one(
        &text,
        "\"iiwa15\"",
        &[
            "[robot]: robot model \"iiwa15\"",
            "no robot named \"iiwa15\"",
            "iiwa14",
        ],
    );
    let text = VALID.replace("\"iiwa14\"", "\"robots/missing.urdf\"");
    assert_one(
        &text,
        "\"robots/missing.urdf\"",
        &["cannot read robot description"],
    );
}

#[test]
fn waypoint_times_must_increase() {
    let text = VALID.replace(
        "position = [0.5, 0.0, 0.5]\n",
        "[obstacle.motion]\nwaypoints = [\n  { t = 0.0, position = [0, 0, 0] },\n  { t = 1.5, position = [1, 0, 0] },\n  { t = 1.0, position = [2, 0, 0] },\n]\n",
    );
    assert_one(
        &text,
        "1.0, position = [2",
        &["waypoint 3: t = 1 must be after the previous waypoint's t = 1.5"],
    );
}

#[test]
fn an_oscillation_needs_its_amplitude_and_frequency() {
    let text = VALID.replace(
        "position = [0.5, 0.0, 0.5]\n",
        "[obstacle.motion]\nwaypoints = [{ t = 0.0, position = [0, 0, 0] }]\noscillation = { amplitude = [0, 0, 0.2], omega = 1.0 }\n",
    );
    let all = errors(&text);
    assert_eq!(all.len(), 2, "{all:#?}");
    assert!(
        all.iter()
            .any(|e| e.contains("oscillation") && e.contains("`omega`"))
    );
    assert!(all.iter().any(|e| e.contains("angular_frequency")));
}

#[test]
fn redundancy_resolution_settings_are_checked() {
    let with = |controller: &str| {
        format!("{VALID}[controller]\nkind = \"redundancy_resolution\"\n{controller}")
    };
    // The strategy is required and must be one of the five.
    let missing = errors(&with(""));
    assert!(
        missing
            .iter()
            .any(|e| e.contains("`strategy`") && e.contains("task_transition")),
        "{missing:#?}"
    );
    let text = with("strategy = \"potential_field\"\n");
    assert_one(
        &text,
        "\"potential_field\"",
        &["`strategy` = \"potential_field\" is not one of"],
    );
    // The elbow must be a joint of the robot.
    let text = with("strategy = \"parallel_system\"\n[controller.parallel]\nelbow = \"knee\"\n");
    assert_one(
        &text,
        "\"knee\"",
        &[
            "`elbow` = \"knee\" is not a joint of the robot",
            "iiwa_joint_4",
        ],
    );
    // The full-priority distance lies inside the threshold.
    let text = with(
        "strategy = \"task_transition\"\n[controller.transition]\nthreshold = 0.1\ninner = 0.2\n",
    );
    assert_one(
        &text,
        "0.2\n",
        &["`inner` = 0.2 must be below `threshold` = 0.1"],
    );
    // Gains of the other inner loop are refused rather than ignored.
    let text = with("strategy = \"tracking\"\nstiffness = 200.0\n");
    assert_one(
        &text,
        "200.0",
        &["`stiffness` applies to inner_loop = \"joint_impedance\" only"],
    );
    // A planar task needs a planar arm (the iiwa14 is not one).
    let text = with("strategy = \"tracking\"\ntask = \"planar\"\n");
    assert_one(&text, "\"planar\"", &["needs a planar arm", "iiwa_joint_2"]);
    // Obstacles from a camera need one.
    let text = with("strategy = \"tracking\"\nobstacles = \"stick\"\n");
    assert_one(&text, "\"stick\"", &["need a [[camera]]"]);
}

#[test]
fn values_out_of_range_and_bad_choices() {
    let text = VALID.replace(
        "position = [0.5, 0.0, 0.5]",
        "position = [0.5, 0.0, 0.5]\nreflectivity = 1.5",
    );
    assert_one(
        &text,
        "1.5",
        &["reflectivity must be between 0 and 1 (got 1.5)"],
    );
    let text = VALID.replace("shape = \"box\"", "shape = \"cube\"");
    assert_one(
        &text,
        "\"cube\"",
        &["`shape` = \"cube\" is not one of: box, sphere, capsule"],
    );
    let text = VALID.replace(
        "[robot]\nmodel = \"iiwa14\"",
        "[robot]\nmodel = \"iiwa14\"\nq = [0, 3.0, 0, 0, 0, 0, 0]",
    );
    assert_one(
        &text,
        "[0, 3.0",
        &["q[2] = 3 is outside the limits of iiwa_joint_2"],
    );
    let text = VALID.replace(
        "[robot]\nmodel = \"iiwa14\"",
        "[robot]\nmodel = \"iiwa14\"\nq = [0, 0]",
    );
    assert_one(
        &text,
        "[0, 0]",
        &["`q` has 2 values but iiwa14 has 7 joints"],
    );
    let text = VALID.replace("duration = 2.0", "duration = 2.0005");
    assert_one(&text, "2.0005", &["not a whole number of 0.001 s steps"]);
}

#[test]
fn references_in_checks_are_validated() {
    let text = format!(
        "{VALID}\n[[expect]]\nname = \"clear\"\nkind = \"min_distance\"\npart = \"iiwa_link_9\"\nobject = \"boxx\"\nat_least = 0.1\n"
    );
    let all = errors(&text);
    assert_eq!(all.len(), 2, "{all:#?}");
    assert!(
        all[0].starts_with(&at(&text, "\"iiwa_link_9\""))
            && all[0].contains("expect \"clear\": `part` = \"iiwa_link_9\""),
        "{}",
        all[0]
    );
    assert!(
        all[1].starts_with(&at(&text, "\"boxx\""))
            && all[1].contains("not \"any\" or an obstacle or person of this scene (box)"),
        "{}",
        all[1]
    );
}

#[test]
fn duplicate_names() {
    let text = format!("{VALID}\n[[person]]\nname = \"box\"\nposition = [1, 1]\n");
    let all = errors(&text);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(
        all[0].contains("person \"box\": another object is already named \"box\""),
        "{}",
        all[0]
    );
}

#[test]
fn many_errors_are_reported_together_in_file_order() {
    let text = VALID
        .replace("duration = 2.0", "duration = -1")
        .replace("model = \"iiwa14\"", "model = 7")
        .replace(
            "half_extents = [0.1, 0.1, 0.1]",
            "half_extents = [0.1, -0.1, 0.1]\ncolor = [1, 0, 0]",
        );
    let all = errors(&text);
    assert_eq!(all.len(), 4, "{all:#?}");
    assert!(all[0].contains("duration must be > 0"));
    assert!(all[1].contains("`model` must be a string, not an integer"));
    assert!(all[2].contains("half_extents must all be > 0"));
    assert!(all[3].contains("unknown key `color`"));
    let lines: Vec<usize> = all
        .iter()
        .map(|m| m.split(':').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(lines.windows(2).all(|w| w[0] <= w[1]), "{lines:?}");
}

#[test]
fn invalid_toml_syntax() {
    let text = VALID.replace("name = \"t\"", "name = \"t");
    let all = errors(&text);
    assert!(all[0].starts_with("scenes/x.toml:2:"), "{all:#?}");
    assert!(all[0].contains("invalid TOML"), "{all:#?}");
}

#[test]
fn walks_and_cameras_that_cannot_work() {
    let text = format!(
        "{VALID}\n[[person]]\nname = \"p\"\nposition = [0.0, 0.0]\n[person.walk]\nstart = 1e6\nspeed = 1e6\nwaypoints = [[0.000001, 0.0]]\n"
    );
    let all = errors(&text);
    assert_eq!(all.len(), 1, "{all:#?}");
    assert!(
        all[0].contains("walk waypoint 1: arrival time"),
        "{}",
        all[0]
    );
    for (waypoint, message) in [
        (
            "{ point = [1.0, 0.0], wait = 0 }",
            "walk waypoint 1: `wait` must be a number of seconds > 0",
        ),
        (
            "{ point = [1.0, 0.0], pause = 1 }",
            "walk waypoint 1: unknown key `pause` (expected point, wait)",
        ),
        ("{ wait = 1 }", "walk waypoint 1: missing `point` ([x, y])"),
    ] {
        let text = format!(
            "{VALID}\n[[person]]\nname = \"p\"\nposition = [0.0, 0.0]\n[person.walk]\nwaypoints = [{waypoint}]\n"
        );
        assert_one(&text, waypoint, &[message]);
    }
    let text = format!(
        "{VALID}\n[[camera]]\npreset = \"custom\"\nwidth = 0\nheight = 424\nfx = 300\nfy = 300\ncx = 1\ncy = 1\nposition = [1, 1, 1]\nlook_at = [0, 0, 0]\n"
    );
    assert_one(
        &text,
        "0\nheight",
        &["width must be between 1 and 65535 pixels (got 0)"],
    );
    let text = VALID.replace("duration = 2.0", "duration = 1e-10");
    assert_one(&text, "1e-10", &["a run takes 1 to 1000000000000 steps"]);
}

#[test]
fn controller_settings_report_each_problem_once() {
    let text =
        format!("{VALID}\n[controller]\nkind = \"joint_impedance\"\nstiffness = -1\ndamping = 5\n");
    assert_one(&text, "-1", &["[controller]: `stiffness` must be >= 0"]);
    // Without `kind` the controller compensates gravity, as documented.
    let text = format!("{VALID}\n[controller]\n");
    let scene = parse_scene(&text, Path::new("scenes/x.toml")).unwrap();
    assert_eq!(
        scene.controller,
        workcell_scene::ControllerSettings::GravityCompensation
    );
}

#[test]
fn joint_dynamics_and_floor() {
    let scene = parse_scene(VALID, Path::new("scenes/x.toml")).unwrap();
    assert!(
        scene.floor,
        "a cell has a floor unless the scene says otherwise"
    );
    assert_eq!(
        scene.robot.joint_dynamics,
        workcell_scene::JointDynamics::ideal(7)
    );
    let text = VALID.replace(
        "model = \"iiwa14\"",
        "model = \"iiwa14\"\njoint_damping = 0.2\nrotor_inertia = [0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05]",
    );
    let scene = parse_scene(&text, Path::new("scenes/x.toml")).unwrap();
    assert_eq!(scene.robot.joint_dynamics.damping.as_slice(), &[0.2; 7]);
    assert_eq!(scene.robot.joint_dynamics.rotor_inertia[6], 0.05);
    assert_eq!(scene.robot.joint_dynamics.friction.as_slice(), &[0.0; 7]);
    let text = VALID.replace(
        "model = \"iiwa14\"",
        "model = \"iiwa14\"\njoint_friction = [1, 2]",
    );
    assert_one(
        &text,
        "[1, 2]",
        &["[robot]: `joint_friction` has 2 values but the robot has 7 joints"],
    );
    let text = VALID.replace(
        "model = \"iiwa14\"",
        "model = \"iiwa14\"\njoint_damping = -0.5",
    );
    assert_one(&text, "-0.5", &["[robot]: `joint_damping` must be >= 0"]);
    let text = VALID.replace("duration = 2.0", "duration = 2.0\nfloor = \"yes\"");
    assert_one(&text, "\"yes\"", &["[scene]", "`floor`", "true or false"]);
}

#[test]
fn a_static_obstacle_cannot_move() {
    let text = VALID.replace("position = [0.5, 0.0, 0.5]\n", "")
        + "static = true\n\n[obstacle.motion]\nwaypoints = [{ t = 0.0, position = [0.5, 0.0, 0.5] }]\n";
    assert_one(&text, "[obstacle.motion]", &["static", "cannot move"]);
}

#[test]
fn camera_faults_and_perception_choices_are_checked() {
    let camera = r#"
[[camera]]
name = "k"
position = [0.0, 0.0, 2.0]
look_at = [0.5, 0.0, 0.0]
"#;
    let fault = format!("{VALID}{camera}\n[[camera.fault]]\nkind = \"smudged\"\nduration = 1.0\n");
    assert_one(&fault, "\"smudged\"", &["`kind`", "covered, frozen"]);
    let no_duration = format!("{VALID}{camera}\n[[camera.fault]]\nkind = \"covered\"\n");
    assert_one(&no_duration, "[[camera.fault]]", &["duration"]);
    let policy = format!("{VALID}{camera}\n[perception]\nunknown = \"ignore\"\n");
    assert_one(&policy, "\"ignore\"", &["conservative", "stop", "off"]);
    let fraction = format!("{VALID}{camera}\n[perception]\nunknown_stop_fraction = 1.5\n");
    assert_one(&fraction, "1.5", &["unknown_stop_fraction"]);
    let stale = format!(
        "{VALID}{camera}\n[controller]\nkind = \"cartesian_impedance\"\nstale_after = -0.1\n"
    );
    assert_one(&stale, "-0.1", &["stale_after"]);
    let reason = format!(
        "{VALID}\n[[expect]]\nname = \"r\"\nkind = \"safe_stop_time\"\nreason = \"tired\"\nat_most = 0.0\n"
    );
    assert_one(
        &reason,
        "\"tired\"",
        &["sensor_fault", "unknown_zone", "calibration"],
    );
}

#[test]
fn ssm_keys_load_with_their_defaults_and_refuse_bad_values_at_their_place() {
    let scene = parse_scene(VALID, Path::new("scenes/x.toml")).unwrap();
    assert_eq!(scene.ssm, workcell_scene::SsmSettings::default());
    assert!(!scene.ssm.enabled);
    let text = format!(
        "{VALID}\n[ssm]\nenabled = true\nhuman_speed = \"measured\"\nstopping_time = 0.3\n\
         stopping_distance = 0.1\nintrusion = 0.2\n"
    );
    let s = parse_scene(&text, Path::new("scenes/x.toml")).unwrap().ssm;
    assert!(s.enabled && s.measured_speed);
    assert_eq!(
        (
            s.stopping_time,
            s.stopping_distance,
            s.intrusion,
            s.reaction_time
        ),
        (Some(0.3), Some(0.1), Some(0.2), None)
    );
    // Each bad key on its own line, all reported together.
    let text = format!(
        "{VALID}\n[ssm]\nwalking_speed = -1.0\nhuman_speed = \"fast\"\nhold = -0.5\nsnooze = 1\n"
    );
    let all = errors(&text);
    assert_eq!(all.len(), 4, "{all:#?}");
    for (needle, part) in [
        ("-1.0", "walking_speed must be > 0"),
        ("\"fast\"", "is not one of: standard, measured"),
        ("-0.5", "hold must be >= 0"),
        ("snooze", "unknown key `snooze`"),
    ] {
        assert!(
            all.iter()
                .any(|m| m.starts_with(&at(&text, needle)) && m.contains(part)),
            "no error at {needle} with {part:?}: {all:#?}"
        );
    }
    // S_s without T_s.
    let text = format!("{VALID}\n[ssm]\nstopping_distance = 0.1\n");
    assert_one(
        &text,
        "0.1\n",
        &["`stopping_distance` needs `stopping_time`"],
    );
    // The check kind, with an optional tolerance.
    let text = format!("{VALID}\n[[expect]]\nname = \"s\"\nkind = \"ssm_ok\"\nat_most = -1.0\n");
    assert_one(&text, "-1.0", &["at_most must be >= 0"]);
    let text =
        format!("{VALID}\n[[expect]]\nname = \"t\"\nkind = \"task_completed\"\nat_most = 0.0\n");
    assert_one(&text, "0.0\n", &["at_most must be > 0"]);
}

#[test]
fn package_path_lists_folders_relative_to_the_scene() {
    let text = VALID.replace(
        "model = \"iiwa14\"",
        "model = \"iiwa14\"\npackage_path = [\"descriptions\", 7]",
    );
    assert_one(
        &text,
        "7]",
        &["[robot]", "`package_path` lists folders as strings"],
    );

    // A description whose mesh lives in a package beside the scene, not beside the URDF.
    let root = std::env::temp_dir().join(format!("workcell-package-path-{}", std::process::id()));
    let meshes = root.join("descriptions/tool_description/meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    std::fs::create_dir_all(root.join("urdf")).unwrap();
    let mut obj = String::new();
    for v in 0..8 {
        let c = |bit: i32| if v & bit == 0 { -0.05 } else { 0.05 };
        obj += &format!("v {} {} {}\n", c(1), c(2), c(4));
    }
    for f in [
        "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
    ] {
        obj += &format!("f {f}\n");
    }
    std::fs::write(meshes.join("tool.obj"), obj).unwrap();
    std::fs::write(
        root.join("urdf/tool.urdf"),
        r#"<robot name="tool">
  <link name="base"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="tool"/><axis xyz="0 0 1"/></joint>
  <link name="tool">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://tool_description/meshes/tool.obj"/></geometry></collision>
  </link>
</robot>
"#,
    )
    .unwrap();
    let scene_text = |package_path: &str| {
        format!(
            "[scene]\nname = \"t\"\nduration = 1.0\n\n[robot]\nmodel = \"urdf/tool.urdf\"\n{package_path}\n"
        )
    };
    let scene_path = root.join("cell.toml");
    let without = parse_scene(&scene_text(""), &scene_path).expect_err("mesh not found");
    assert!(
        without.0[0]
            .to_string()
            .contains("package `tool_description` has no such file"),
        "{}",
        without.0[0]
    );
    let scene = parse_scene(
        &scene_text("package_path = [\"descriptions\"]"),
        &scene_path,
    )
    .expect("found through the scene's package_path");
    assert_eq!(scene.robot.model.capsules().len(), 1);
}

#[test]
fn robot_collision_is_capsules_or_convex() {
    let scene = parse_scene(VALID, Path::new("scenes/x.toml")).unwrap();
    assert_eq!(
        scene.robot.collision,
        workcell_scene::RobotCollision::Capsules
    );
    let text = VALID.replace(
        "model = \"iiwa14\"",
        "model = \"iiwa14\"\ncollision = \"meshes\"",
    );
    assert_one(
        &text,
        "\"meshes\"",
        &["`collision` = \"meshes\" is not one of: capsules, convex"],
    );
}

#[test]
fn a_monitored_volume_and_an_ssm_source_that_make_no_sense_are_named() {
    let cell = |body: &str| format!("{VALID}\n[perception.cell]\n{body}\n");
    let text = cell("min = [0.0, 0.0, 0.0]\nmax = [1.0, -1.0, 2.0]");
    assert_one(&text, "[1.0, -1.0", &["max", "must lie above `min`"]);
    let text = cell("min = [0.0, 0.0, 0.0]");
    let all = errors(&text);
    assert!(
        all.len() == 1 && all[0].contains("give both `min` and `max`"),
        "{all:#?}"
    );
    let text = cell("voxel = 0.5");
    assert_one(&text, "0.5\n", &["voxel"]);
    let text = cell("size = 3.0");
    assert_one(&text, "size", &["unknown key `size`"]);
    let text = format!("{VALID}\n[ssm]\nsource = \"everywhere\"\n");
    assert_one(&text, "\"everywhere\"", &["source", "zones", "cell"]);
}
