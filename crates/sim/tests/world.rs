//! Distances against hand-computed cases, scripted objects, contacts, snapshots and
//! repeatability.

mod common;

use common::*;
use nalgebra::{DVector, Point3, Rotation3, Translation3, Vector3};
use workcell_model::{BodyId, Data, Pose, PosedCapsule};
use workcell_scene::{ObjectId, Shape};
use workcell_sim::{Simulation, capsule_shape_distance};

/// A vertical capsule from the origin to (0, 0, 1) of radius 0.1.
fn capsule() -> PosedCapsule {
    PosedCapsule {
        body: BodyId(1),
        a: Point3::origin(),
        b: Point3::new(0.0, 0.0, 1.0),
        radius: 0.1,
    }
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::translation(x, y, z)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() < tol
}

#[test]
fn capsule_to_sphere() {
    let sphere = Shape::Sphere { radius: 0.2 };
    // Beside the axis: 0.5 − 0.1 − 0.2.
    let (d, p, o) = capsule_shape_distance(&capsule(), &sphere, &at(0.5, 0.0, 0.5));
    assert!(close(d, 0.2, 1e-12), "{d}");
    assert!((p - Point3::new(0.1, 0.0, 0.5)).norm() < 1e-12);
    assert!((o - Point3::new(0.3, 0.0, 0.5)).norm() < 1e-12);
    // Beyond the end cap, on a diagonal: |(0.3, 0.4)| = 0.5 from the top end point.
    let (d, p, _) = capsule_shape_distance(&capsule(), &sphere, &at(0.3, 0.0, 1.4));
    assert!(close(d, 0.5 - 0.3, 1e-12), "{d}");
    assert!((p - Point3::new(0.06, 0.0, 1.08)).norm() < 1e-12);
    // Overlapping by 5 cm.
    let (d, _, _) = capsule_shape_distance(&capsule(), &sphere, &at(0.25, 0.0, 0.2));
    assert!(close(d, -0.05, 1e-12), "{d}");
}

#[test]
fn capsule_to_capsule() {
    // A horizontal capsule crossing above the top: the gap is 0.3 − 0.1 − 0.05.
    let other = Shape::Capsule {
        a: Point3::new(-1.0, 0.0, 0.0),
        b: Point3::new(1.0, 0.0, 0.0),
        radius: 0.05,
    };
    let (d, p, o) = capsule_shape_distance(&capsule(), &other, &at(0.0, 0.0, 1.3));
    assert!(close(d, 0.15, 1e-12), "{d}");
    assert!((p - Point3::new(0.0, 0.0, 1.1)).norm() < 1e-12);
    assert!((o - Point3::new(0.0, 0.0, 1.25)).norm() < 1e-12);
    // Parallel, 0.4 apart: any facing pair of points, 0.25 apart.
    let other = Shape::Capsule {
        a: Point3::new(0.0, 0.0, 0.2),
        b: Point3::new(0.0, 0.0, 0.8),
        radius: 0.05,
    };
    let (d, p, o) = capsule_shape_distance(&capsule(), &other, &at(0.0, 0.4, 0.0));
    assert!(close(d, 0.25, 1e-12), "{d}");
    assert!(close((o - p).norm(), 0.25, 1e-12));
}

#[test]
fn capsule_to_box() {
    let cube = Shape::Box {
        half_extents: Vector3::new(0.2, 0.2, 0.2),
    };
    // Face on: the face at x = 0.8 is 0.8 − 0.1 from the capsule's surface.
    let (d, p, o) = capsule_shape_distance(&capsule(), &cube, &at(1.0, 0.0, 0.5));
    assert!(close(d, 0.7, 1e-9), "{d}");
    assert!(close(p.x, 0.1, 1e-9) && close(o.x, 0.8, 1e-9));
    assert!((0.3 - 1e-9..=0.7 + 1e-9).contains(&o.z));
    // Turned 45° about z: the nearest edge is at x = 1 − 0.2√2.
    let turned = Pose::from_parts(
        Translation3::new(1.0, 0.0, 0.5),
        Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4),
    );
    let (d, _, o) = capsule_shape_distance(&capsule(), &cube, &turned);
    assert!(close(d, 1.0 - 0.2 * 2f64.sqrt() - 0.1, 1e-9), "{d}");
    assert!(close(o.x, 1.0 - 0.2 * 2f64.sqrt(), 1e-9) && close(o.y, 0.0, 1e-9));
    // Below a corner: from the top end (0, 0, 1)... the box's lower corner nearest it.
    let (d, _, _) = capsule_shape_distance(&capsule(), &cube, &at(0.5, 0.5, 1.5));
    let corner = Vector3::new(0.3, 0.3, 1.3) - Vector3::new(0.0, 0.0, 1.0);
    assert!(close(d, corner.norm() - 0.1, 1e-9), "{d}");
    // A thin plate the core passes through: it must move 0.2 sideways to get out, so the
    // capsule is 0.3 deep.
    let plate = Shape::Box {
        half_extents: Vector3::new(0.2, 0.3, 0.05),
    };
    let (d, _, _) = capsule_shape_distance(&capsule(), &plate, &at(0.0, 0.0, 0.5));
    assert!(close(d, -0.3, 1e-9), "{d}");
}

#[test]
fn capsule_to_cylinder() {
    // A cylinder along z of radius 0.1 centred 1 m away: 1 − 0.1 − 0.1.
    let cylinder = Shape::Cylinder {
        radius: 0.1,
        half_length: 0.5,
    };
    let (d, _, o) = capsule_shape_distance(&capsule(), &cylinder, &at(1.0, 0.0, 0.5));
    assert!(close(d, 0.8, 1e-6), "{d}");
    assert!(close(o.x, 0.9, 1e-6));
    // Lying along x above the capsule: its curved side is 0.2 above the top end.
    let lying = Pose::from_parts(
        Translation3::new(0.0, 0.0, 1.4),
        Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
    );
    let (d, _, _) = capsule_shape_distance(&capsule(), &cylinder, &lying);
    assert!(close(d, 0.4 - 0.1 - 0.1, 1e-6), "{d}");
}

const OBJECTS: &str = r#"
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.45, 0.0, 0.3]

[[obstacle]]
name = "crate"
shape = "box"
half_extents = [0.1, 0.1, 0.1]
[obstacle.motion]
waypoints = [{ t = 0.0, position = [0.0, -0.8, 0.4] }, { t = 0.5, position = [0.0, -0.4, 0.4], rpy_deg = [0, 0, 30] }]
interpolation = "minimum_jerk"
after = "back_and_forth"

[[person]]
name = "visitor"
position = [1.5, 0.5]
heading_deg = 180.0
body = "kinematic"
[person.walk]
waypoints = [[1.0, 0.5]]
speed = 0.8
[[person.reach]]
t = 1.2
point = [0.6, 0.3, 1.0]
"#;

#[test]
fn the_cell_world_distances_are_the_geometry_of_the_posed_shapes() {
    // The planar arm stretched along x at height 0.
    let mut sim = Simulation::new(&scene("planar3", &[0.0, 0.0, 0.0], OBJECTS));
    let d = sim.distances();
    let model = sim.model().clone();
    let n_capsules = model.capsules().len();
    assert_eq!(d.pairs.len(), n_capsules * (1 + 1 + 13));
    // The link-2 capsule core runs along x from 0.34 to 0.56 at z = 0 with radius 0.025; the
    // ball of radius 0.1 is at (0.45, 0, 0.3).
    let ball = d
        .closest(|p| p.object == ObjectId::Obstacle(0))
        .expect("ball distances");
    assert!(
        close(ball.distance, 0.3 - 0.025 - 0.1, 1e-9),
        "{}",
        ball.distance
    );
    assert!(close(ball.on_object.z, 0.2, 1e-9));
    // Everything agrees with the independent queries on the snapshot's shapes.
    let tau = DVector::zeros(3);
    let mut data = Data::new(&model);
    let mut capsules = Vec::new();
    for _ in 0..700 {
        sim.step(&tau).unwrap();
    }
    model.forward_kinematics(&mut data, sim.q());
    model.posed_capsules(&data, &mut capsules);
    let snapshot = sim.snapshot();
    for pair in &sim.distances().pairs {
        let shapes: Vec<_> = snapshot
            .shapes
            .iter()
            .filter(|s| s.object == pair.object)
            .collect();
        let shape = shapes[pair.part];
        let (expected, _, _) =
            capsule_shape_distance(&capsules[pair.capsule], &shape.shape, &shape.pose);
        assert!(close(pair.distance, expected, 1e-9));
    }
    let min = sim.distances().minimum().unwrap();
    assert!(
        sim.distances()
            .pairs
            .iter()
            .all(|p| p.distance >= min.distance)
    );
}

#[test]
fn scripted_objects_follow_their_scripts_exactly() {
    let mut sim = Simulation::new(&scene("planar3", &[1.0, 0.5, 0.0], OBJECTS));
    let tau = DVector::zeros(3);
    let crate_script = sim.scene().obstacles[1].motion.clone();
    let person = sim.scene().people[0].clone();
    for _ in 0..1500 {
        sim.step(&tau).unwrap();
        let t = sim.time();
        let engine = sim.obstacle_pose(1);
        let script = crate_script.pose_at(t);
        assert!((engine.translation.vector - script.translation.vector).amax() < 1e-12);
        assert!((engine.rotation.matrix() - script.rotation.matrix()).amax() < 1e-12);
        assert_eq!(sim.person_parts()[0], person.parts_at(t));
        assert_eq!(
            sim.obstacle_pose(0),
            sim.scene().obstacles[0].motion.pose_at(0.0)
        );
    }
}

#[test]
fn a_person_with_mass_touching_nothing_keeps_to_the_script() {
    // The same visitor as a body of mass: pulled along its walk and reach.
    let objects = OBJECTS.replace("body = \"kinematic\"", "body = \"dynamic\"");
    let mut sim = Simulation::new(&scene("planar3", &[1.0, 0.5, 0.0], &objects));
    let tau = DVector::zeros(3);
    let person = sim.scene().people[0].clone();
    let mut worst: f64 = 0.0;
    for _ in 0..3000 {
        sim.step(&tau).unwrap();
        let script = person.parts_at(sim.time());
        for (engine, part) in sim.person_parts()[0].iter().zip(&script) {
            let centre = |p: &workcell_scene::BodyPart| nalgebra::center(&p.a, &p.b);
            worst = worst.max((centre(engine) - centre(part)).norm());
        }
        assert!(sim.contacts().is_empty(), "the visitor touches nothing");
    }
    // Exactly where its script has it at every velocity jump (setting off, stopping), the
    // pull's feedback catches up the integration's lag within millimetres.
    assert!(
        worst < 3e-3,
        "the figure keeps within {worst} m of its script"
    );
}

#[test]
fn a_moving_box_pushes_into_the_arm_and_contacts_are_reported() {
    // The iiwa14 stands upright; a box slides into link 4 and is not pushed back.
    let extra = r#"
[[obstacle]]
name = "pusher"
shape = "box"
half_extents = [0.1, 0.1, 0.1]
[obstacle.motion]
waypoints = [{ t = 0.0, position = [0.5, 0.0, 0.75] }, { t = 1.0, position = [0.05, 0.0, 0.75] }]
"#;
    let model = model("iiwa14");
    let mut data = Data::new(&model);
    let mut sim = Simulation::new(&scene("iiwa14", &[0.0; 7], extra));
    let mut tau = DVector::zeros(7);
    let mut first_contact = None;
    for _ in 0..1000 {
        model.gravity_torques(&mut data, sim.q(), &mut tau);
        sim.step(&tau).unwrap();
        if first_contact.is_none() && !sim.contacts().is_empty() {
            first_contact = Some((sim.tick(), sim.contacts()[0]));
        }
    }
    let (tick, contact) = first_contact.expect("the box reaches the arm");
    assert_eq!(contact.other, ObjectId::Obstacle(0));
    assert!(contact.depth >= 0.0);
    // The box's face meets the 0.07 m link capsules around x = 0.17 m: t ≈ (0.5 − 0.17)/0.45.
    let t = tick as f64 * 1e-3;
    assert!((0.6..0.85).contains(&t), "first contact at {t} s");
    let script = sim.scene().obstacles[0].motion.pose_at(sim.time());
    assert_eq!(sim.obstacle_pose(0).translation, script.translation);
    assert!(
        sim.qd().amax() > 0.01 || (sim.q().amax() > 0.01),
        "the arm was pushed"
    );
}

#[test]
fn the_snapshot_lists_every_shape_with_its_owner() {
    let text = OBJECTS.to_string();
    let mut s = scene("iiwa14", &[0.0; 7], &text);
    s.floor = true;
    let sim = Simulation::new(&s);
    let snapshot = sim.snapshot();
    let count =
        |f: &dyn Fn(&ObjectId) -> bool| snapshot.shapes.iter().filter(|s| f(&s.object)).count();
    assert_eq!(count(&|o| *o == ObjectId::Floor), 1);
    assert_eq!(count(&|o| o.is_robot()), sim.model().capsules().len());
    assert_eq!(count(&|o| matches!(o, ObjectId::Obstacle(_))), 2);
    assert_eq!(count(&|o| matches!(o, ObjectId::Person { .. })), 13);
    let floor = &snapshot.shapes[0];
    match floor.shape {
        Shape::Box { half_extents } => {
            assert!(close(floor.pose.translation.z + half_extents.z, 0.0, 1e-12))
        }
        _ => panic!("the floor is a slab"),
    }
}

#[test]
fn the_same_scene_runs_the_same_twice() {
    let run = || {
        let mut s = scene("iiwa14", &[0.3, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0], OBJECTS);
        s.floor = true;
        let model = s.robot.model.clone();
        let mut data = Data::new(&model);
        let mut sim = Simulation::new(&s);
        let mut trace = Vec::new();
        let mut tau = DVector::zeros(7);
        for k in 0..2000 {
            model.gravity_torques(&mut data, sim.q(), &mut tau);
            tau[1] += 15.0 * (k as f64 * 0.004).sin();
            sim.step(&tau).unwrap();
            trace.extend(sim.q().iter().map(|v| v.to_bits()));
            trace.extend(sim.qd().iter().map(|v| v.to_bits()));
            trace.push(sim.distances().minimum().unwrap().distance.to_bits());
            trace.push(sim.contacts().len() as u64);
        }
        trace
    };
    assert!(run() == run(), "two runs of one scene differ");
}

#[test]
fn self_contacts_skip_neighbours_two_joints_apart() {
    use workcell_sim::{excluded_pairs, inseparable_pairs, neighbour_pairs};
    let model = model("iiwa14");
    let pairs = neighbour_pairs(&model);
    // Seven parent–child pairs and six grandparent–grandchild pairs along the chain.
    assert_eq!(pairs.len(), 13);
    assert!(pairs.contains(&(BodyId(0), BodyId(2))) && pairs.contains(&(BodyId(5), BodyId(7))));
    assert!(!pairs.contains(&(BodyId(0), BodyId(3))));
    assert!(inseparable_pairs(&model).is_empty());
    assert_eq!(excluded_pairs(&model), pairs);

    // A gripper's two fingers hang from one body: two joints apart, like a grandchild.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model/tests/data/gripper.urdf"
    );
    let gripper = workcell_model::Model::from_urdf_file(path).unwrap();
    let body = |link: &str| gripper.body_of_link(link).unwrap();
    let pairs = neighbour_pairs(&gripper);
    let sorted = |a: BodyId, b: BodyId| (a.min(b), a.max(b));
    assert!(pairs.contains(&sorted(body("left_finger"), body("right_finger"))));
    assert!(pairs.contains(&sorted(body("left_finger"), body("thumb_link"))));
    // Three joints apart (base, upper arm, hand, finger): not neighbours.
    assert!(!pairs.contains(&sorted(body("base"), body("right_finger"))));
}

#[test]
fn the_example_scene_runs() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/example.toml");
    let scene = workcell_scene::load_scene(path).expect("the example loads");
    let model = scene.robot.model.clone();
    let mut data = Data::new(&model);
    let mut sim = Simulation::new(&scene);
    let mut tau = DVector::zeros(model.dof());
    let q0 = sim.q().clone();
    for _ in 0..500 {
        model.gravity_torques(&mut data, sim.q(), &mut tau);
        sim.step(&tau).unwrap();
    }
    assert!(
        (sim.q() - q0).amax() < 1e-6,
        "gravity compensation holds the arm"
    );
    assert!(sim.contacts().is_empty());
    let min = sim
        .distances()
        .minimum()
        .expect("the example has obstacles and people");
    assert!(min.distance > 0.0);
}

#[test]
fn point_distances_to_obstacles_are_exact() {
    let scene = scene(
        "planar3",
        &[0.0, 0.0, 0.0],
        r#"
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [1.0, 0.0, 0.5]
[[obstacle]]
name = "crate"
shape = "box"
half_extents = [0.1, 0.2, 0.3]
position = [-1.0, 0.0, 0.5]
rpy_deg = [0.0, 0.0, 90.0]
"#,
    );
    let sim = Simulation::new(&scene);
    let (d, what) = sim.obstacle_distance(&Point3::new(1.0, 0.0, 0.9)).unwrap();
    assert!(
        close(d, 0.3, 1e-9) && what == ObjectId::Obstacle(0),
        "{d} {what:?}"
    );
    // The crate is turned 90° about z: its 0.2 half extent now lies along x.
    let (d, what) = sim.obstacle_distance(&Point3::new(-1.5, 0.0, 0.5)).unwrap();
    assert!(
        close(d, 0.3, 1e-6) && what == ObjectId::Obstacle(1),
        "{d} {what:?}"
    );
    // Off a corner: the distance to the corner (−0.8, 0.1, 0.8).
    let p = Point3::new(-0.5, 0.4, 1.2);
    let (d, _) = sim.obstacle_distance(&p).unwrap();
    let corner = Point3::new(-0.8, 0.1, 0.8);
    assert!(close(d, (p - corner).norm(), 1e-6), "{d}");
    // Inside the ball: negative.
    let (d, _) = sim.obstacle_distance(&Point3::new(1.0, 0.0, 0.45)).unwrap();
    assert!(close(d, -0.05, 1e-9), "{d}");
}

#[test]
fn convex_collision_gives_a_box_links_exact_distance_where_its_capsule_is_conservative() {
    // A link that is a 0.4 × 0.1 × 0.1 m box beside a ball of radius 5 cm whose centre is
    // 0.2 m from the box's axis, so 0.1 m from its face.
    let dir = std::env::temp_dir().join(format!("workcell-convex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("boxbot.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="boxbot">
  <link name="base"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="turn" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <link name="arm">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.3 0 0.5"/><geometry><box size="0.4 0.1 0.1"/></geometry></collision>
  </link>
</robot>
"#,
    )
    .unwrap();
    let ball = "[[obstacle]]\nname = \"ball\"\nshape = \"sphere\"\nradius = 0.05\nposition = [0.3, 0.2, 0.5]\n";
    let distance = |collision: &str| {
        let mut text_scene = scene(urdf.to_str().unwrap(), &[0.0], ball);
        text_scene.robot.collision = match collision {
            "convex" => workcell_scene::RobotCollision::Convex,
            _ => workcell_scene::RobotCollision::Capsules,
        };
        let sim = Simulation::new(&text_scene);
        let pair = *sim.distances().minimum().expect("a ball in the cell");
        (pair.distance, pair.on_robot)
    };
    let (convex, on_hull) = distance("convex");
    assert!((convex - 0.1).abs() < 1e-9, "convex hull distance {convex}");
    assert!((on_hull.y - 0.05).abs() < 1e-9, "the box's face: {on_hull}");
    // The capsule covering the box reaches its edges: radius √(0.05² + 0.05²).
    let (capsules, _) = distance("capsules");
    let expected = 0.2 - 0.05_f64.hypot(0.05) - 0.05;
    assert!(
        (capsules - expected).abs() < 1e-9,
        "capsule distance {capsules}"
    );
    assert!(capsules < convex);
}
