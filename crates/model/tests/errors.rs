//! Every way a URDF can be wrong gets a message that names the file, the line and the
//! element, and no panic.

use workcell_model::{Model, ModelError};

/// A two-link arm; tests replace parts of it.
const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.15"/>
      <geometry><capsule radius="0.04" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="2"/>
  </joint>
</robot>
"#;

fn load(text: &str) -> Result<Model, ModelError> {
    Model::from_urdf_str(text, "cell/two_link.urdf")
}

fn error_of(text: &str) -> String {
    match load(text) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// Line (1-based) of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

fn assert_message(message: &str, prefix: &str, parts: &[&str]) {
    assert!(
        message.starts_with(prefix),
        "{message:?} does not start with {prefix:?}"
    );
    for part in parts {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
}

#[test]
fn the_template_is_valid() {
    let model = load(GOOD).unwrap();
    assert_eq!(model.dof(), 2);
    assert_eq!(model.frame(model.ee_frame()).name, "lower");
}

#[test]
fn missing_file() {
    let message = Model::from_urdf_file("no/such/robot.urdf")
        .unwrap_err()
        .to_string();
    assert_message(
        &message,
        "no/such/robot.urdf: cannot read robot description",
        &[],
    );
}

#[test]
fn unknown_robot_name_lists_the_known_ones() {
    let message = Model::from_robot_name("iiwa15").unwrap_err().to_string();
    assert_message(
        &message,
        "",
        &["no robot named \"iiwa15\"", "iiwa14", "planar3"],
    );
}

#[test]
fn malformed_xml() {
    let text = GOOD.replace("<link name=\"base\"/>", "<link name=\"base\">");
    let message = error_of(&text);
    assert_message(&message, "cell/two_link.urdf:", &["malformed URDF"]);
    // The position is reported as line:column.
    let location = message.split(": malformed").next().unwrap();
    assert_eq!(location.matches(':').count(), 2, "{message}");

    let message = error_of("<robot name=\"x\"><link name=\"a\"></robot>");
    assert_message(&message, "cell/two_link.urdf:1:", &["malformed URDF"]);

    let message = error_of("<?xml version=\"1.0\"?>\n<model name=\"x\"/>\n");
    assert_message(
        &message,
        "cell/two_link.urdf:2:1: malformed URDF",
        &["<model>", "<robot>"],
    );
}

#[test]
fn unknown_parent_and_child() {
    let text = GOOD.replace("<parent link=\"upper\"/>", "<parent link=\"uper\"/>");
    let line = line_of(&text, "<joint name=\"elbow\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"elbow\""),
        &["parent link \"uper\" is not declared"],
    );
    let text = GOOD.replace("<child link=\"lower\"/>", "<child link=\"hand\"/>");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"elbow\""),
        &["child link \"hand\" is not declared"],
    );
}

#[test]
fn cycles() {
    // base -> upper -> lower -> upper: "upper" gets two parents.
    let extra = r#"  <joint name="back" type="fixed">
    <parent link="lower"/>
    <child link="upper"/>
  </joint>
</robot>"#;
    let text = GOOD.replace("</robot>", extra);
    let line = line_of(&text, "<joint name=\"back\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"back\""),
        &["\"upper\" already has the parent joint \"shoulder\""],
    );
    // A closed loop with no root at all.
    let text = r#"<robot name="loop">
  <link name="a"/>
  <link name="b"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>
</robot>"#;
    assert_message(
        &error_of(text),
        "cell/two_link.urdf:5:3:",
        &["cycle closed by joint \"ba\"", "no root"],
    );
    // A loop beside a valid tree: unreachable from the root.
    let loop_links = r#"  <link name="p"/>
  <link name="r"/>
  <joint name="pr" type="fixed"><parent link="p"/><child link="r"/></joint>
  <joint name="rp" type="fixed"><parent link="r"/><child link="p"/></joint>
</robot>"#;
    let text = GOOD.replace("</robot>", loop_links);
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["cycle", "\"p\", \"r\"", "root link \"base\""],
    );
    // A link that is its own parent.
    let text = GOOD.replace("<parent link=\"upper\"/>", "<parent link=\"lower\"/>");
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["cycle", "its own parent"],
    );
}

#[test]
fn two_roots() {
    let text = GOOD.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"/>\n  <link name=\"tool\"/>",
    );
    let line = line_of(&text, "<link name=\"tool\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3:"),
        &["2 root links (base, tool)", "one tree"],
    );
}

#[test]
fn unsupported_and_unknown_joint_types() {
    let text = GOOD.replace(
        "name=\"elbow\" type=\"revolute\"",
        "name=\"elbow\" type=\"floating\"",
    );
    let line = line_of(&text, "<joint name=\"elbow\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"elbow\""),
        &[
            "unsupported joint type \"floating\"",
            "revolute, continuous, prismatic and fixed",
        ],
    );
    let text = GOOD.replace(
        "name=\"elbow\" type=\"revolute\"",
        "name=\"elbow\" type=\"ball\"",
    );
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"elbow\""),
        &["unknown joint type \"ball\""],
    );
}

#[test]
fn negative_mass() {
    let text = GOOD.replace("<mass value=\"1.0\"/>", "<mass value=\"-1\"/>");
    let line = line_of(&text, "<link name=\"lower\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: link \"lower\""),
        &["mass must be >= 0 (got -1)"],
    );
}

#[test]
fn inertia_that_is_not_positive_definite() {
    let text = GOOD.replace(
        "iyy=\"0.02\" iyz=\"0\" izz=\"0.002\"",
        "iyy=\"-0.02\" iyz=\"0\" izz=\"0.002\"",
    );
    let line = line_of(&text, "<link name=\"upper\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: link \"upper\""),
        &["not positive definite", "iyy=-0.02"],
    );
    // Positive moments that no rigid body can have.
    let text = GOOD.replace(
        "ixx=\"0.02\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.002\"",
        "ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.01\"",
    );
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: link \"upper\""),
        &["triangle inequality"],
    );
}

#[test]
fn zero_length_axis() {
    let text = GOOD.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    let line = line_of(&text, "<joint name=\"shoulder\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"shoulder\""),
        &["<axis xyz=\"0 0 0\"> has zero length"],
    );
}

#[test]
fn limits() {
    let text = GOOD.replacen(
        "<limit lower=\"-2\" upper=\"2\" effort=\"50\" velocity=\"2\"/>",
        "",
        1,
    );
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["joint \"shoulder\"", "needs <limit"],
    );
    let text = GOOD.replacen(
        "lower=\"-2\" upper=\"2\" effort=\"50\"",
        "lower=\"2\" upper=\"-2\" effort=\"50\"",
        1,
    );
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["joint \"shoulder\"", "lower (2) is above upper (-2)"],
    );
    let text = GOOD.replacen("effort=\"50\"", "effort=\"-5\"", 1);
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["joint \"shoulder\"", "effort must be >= 0 (got -5)"],
    );
    // Continuous joints need no limit; their range is unbounded.
    let text = GOOD
        .replacen("type=\"revolute\"", "type=\"continuous\"", 1)
        .replacen(
            "<limit lower=\"-2\" upper=\"2\" effort=\"50\" velocity=\"2\"/>",
            "",
            1,
        );
    let model = load(&text).unwrap();
    assert!(model.joint(0).upper.is_infinite() && model.joint(0).effort_limit.is_infinite());
}

#[test]
fn joint_dynamics() {
    let limit = "<limit lower=\"-2\" upper=\"2\" effort=\"30\" velocity=\"2\"/>";
    let text = GOOD.replacen(
        limit,
        &format!("{limit}<dynamics damping=\"0.7\" friction=\"0.2\"/>"),
        1,
    );
    let model = load(&text).unwrap();
    assert_eq!(
        (model.joint(1).damping, model.joint(1).friction),
        (0.7, 0.2)
    );
    assert_eq!(
        (model.joint(0).damping, model.joint(0).friction),
        (0.0, 0.0)
    );
    let text = GOOD.replacen(limit, &format!("{limit}<dynamics damping=\"-0.1\"/>"), 1);
    let line = line_of(&text, "name=\"elbow\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:"),
        &[
            "joint \"elbow\"",
            "<dynamics> damping must be >= 0 (got -0.1)",
        ],
    );
}

#[test]
fn duplicate_names_and_bad_geometry() {
    let text = GOOD.replace(
        "<link name=\"base\"/>",
        "<link name=\"base\"/>\n  <link name=\"base\"/>",
    );
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:4:3: link \"base\"",
        &["a second link with this name"],
    );
    let text = GOOD.replace("<capsule radius=\"0.04\"", "<capsule radius=\"-0.04\"");
    let line = line_of(&text, "<link name=\"lower\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: link \"lower\""),
        &["<capsule> radius must be > 0 (got -0.04)"],
    );
    let text = GOOD.replace(
        "<capsule radius=\"0.04\" length=\"0.3\"/>",
        "<mesh filename=\"lower.stl\"/>",
    );
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: link \"lower\""),
        &["mesh `lower.stl`: cell/lower.stl does not exist"],
    );
}

#[test]
fn values_that_are_not_numbers() {
    let text = GOOD.replace("<mass value=\"1.0\"/>", "<mass value=\"heavy\"/>");
    let line = line_of(&text, "value=\"heavy\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:7: <mass>"),
        &["value=\"heavy\" must be a number"],
    );
    let text = GOOD.replacen("<origin xyz=\"0 0 0.1\"/>", "<origin xyz=\"0 0.1\"/>", 1);
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["<origin>", "xyz=\"0 0.1\" must be 3 numbers"],
    );
}

#[test]
fn required_elements_and_unsupported_features() {
    // <limit> without velocity (urdf-rs would fail without saying where).
    let text = GOOD.replacen("effort=\"50\" velocity=\"2\"", "effort=\"50\"", 1);
    let line = line_of(&text, "effort=\"50\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:5: joint \"shoulder\""),
        &["<limit> needs lower, upper, effort, velocity (missing velocity)"],
    );
    // A revolute joint without lower/upper would be locked at 0.
    let text = GOOD.replacen("lower=\"-2\" upper=\"2\" ", "", 1);
    assert_message(
        &error_of(&text),
        "cell/two_link.urdf:",
        &["joint \"shoulder\"", "missing lower, upper"],
    );
    // A joint without <parent>.
    let text = GOOD.replacen("<parent link=\"base\"/>", "", 1);
    let line = line_of(&text, "<joint name=\"shoulder\"");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:3: joint \"shoulder\""),
        &["missing <parent link=..>"],
    );
    // <inertial> without <mass>.
    let text = GOOD.replacen("<mass value=\"2.0\"/>", "", 1);
    let line = line_of(&text, "<inertial>");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:5: link \"upper\""),
        &["<inertial> is missing <mass"],
    );
    // A mimic joint that follows a joint the robot lacks is refused at its <mimic>.
    let text = GOOD.replacen("<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-2\" upper=\"2\" effort=\"30\"", "<axis xyz=\"0 1 0\"/>\n    <mimic joint=\"knee\"/>\n    <limit lower=\"-2\" upper=\"2\" effort=\"30\"", 1);
    let line = line_of(&text, "<mimic");
    assert_message(
        &error_of(&text),
        &format!("cell/two_link.urdf:{line}:5: joint \"elbow\""),
        &["<mimic joint=\"knee\">: that joint is not declared in this robot"],
    );
}

#[test]
fn a_joint_moving_mass_without_inertia_about_its_axis_is_told_so() {
    // A 1 kg link whose mass sits on the joint axis and whose inertia is 1e-300: the joint
    // moves mass, but nothing about its axis (not "no <inertial>").
    let text = GOOD.replacen(
        "<origin xyz=\"0 0 0.15\"/>\n      <mass value=\"1.0\"/>\n      <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.001\"/>",
        "<origin xyz=\"0 0 0\"/>\n      <mass value=\"1.0\"/>\n      <inertia ixx=\"1e-300\" ixy=\"0\" ixz=\"0\" iyy=\"1e-300\" iyz=\"0\" izz=\"1e-300\"/>",
        1,
    );
    assert_ne!(text, GOOD);
    let message = error_of(&text);
    let line = line_of(&text, "<joint name=\"elbow\"");
    assert_message(
        &message,
        &format!("cell/two_link.urdf:{line}:3: joint \"elbow\""),
        &[
            "moves 1 kg but almost no inertia about its axis",
            "check the <inertia>",
        ],
    );
    assert!(!message.contains("have no <inertial>"), "{message}");
}

#[test]
fn a_link_without_mass_gets_the_documented_minimum_with_a_warning() {
    let extra = r#"  <link name="tool"/>
  <joint name="spin" type="continuous">
    <parent link="lower"/>
    <child link="tool"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>"#;
    let text = GOOD.replace("</robot>", extra);
    let model = Model::from_urdf_str(&text, "cell/two_link.urdf").expect("loads");
    let tool = model.body(model.body_of_link("tool").unwrap());
    assert_eq!(tool.inertia.mass, workcell_model::MINIMUM_LINK_MASS);
    let r = workcell_model::MINIMUM_LINK_RADIUS;
    let moment = 0.4 * workcell_model::MINIMUM_LINK_MASS * r * r;
    assert!((tool.inertia.inertia_com[(2, 2)] - moment).abs() < 1e-18);
    let warnings = model.load_warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .starts_with("cell/two_link.urdf: link \"tool\" (moved by joint \"spin\") has no mass"),
        "{}",
        warnings[0]
    );
    // The links that have mass are left as they are, without a warning.
    let plain = Model::from_urdf_str(GOOD, "cell/two_link.urdf").unwrap();
    assert!(plain.load_warnings().is_empty());
}

#[test]
fn joints_of_a_tree_are_numbered_depth_first_in_declaration_order() {
    // torso with a left arm declared before a right arm, each two joints long.
    let link = |name: &str| {
        format!(
            r#"  <link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
"#
        )
    };
    let joint = |name: &str, parent: &str, child: &str| {
        format!(
            r#"  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
"#
        )
    };
    let mut text = String::from("<robot name=\"twin\">\n  <link name=\"torso\"/>\n");
    for l in ["l1", "l2", "r1", "r2"] {
        text += &link(l);
    }
    text += &joint("left_1", "torso", "l1");
    text += &joint("right_1", "torso", "r1");
    text += &joint("right_2", "r1", "r2");
    text += &joint("left_2", "l1", "l2");
    text += "</robot>\n";
    let model = load(&text).unwrap();
    let names: Vec<&str> = model.joints().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["left_1", "left_2", "right_1", "right_2"]);
    // Parents come before children.
    for (i, body) in model.bodies().iter().enumerate().skip(1) {
        assert!(body.parent.unwrap().0 < i);
    }
}
