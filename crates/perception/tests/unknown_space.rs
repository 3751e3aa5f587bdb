//! The steps that keep perception from taking what it cannot see for free space, on frames
//! rendered with the full sensor noise: the background model (with the frame's ground-truth
//! labels as the truth), the unknown fraction of a zone, sensor health and the calibration
//! check.

use nalgebra::{Point3, Translation3, Vector3};
use workcell_model::{Data, Pose};
use workcell_perception::{
    Background, BackgroundSettings, CalibrationCheck, CalibrationSettings, Comparison,
    DeclaredBackground, HealthMonitor, HealthSettings, Perception, PerceptionSettings,
    PerceptionStop, SensorFault, UnknownPolicy, calibration_estimate,
};
use workcell_scene::{ObjectId, Scene, parse_scene};
use workcell_sensor::{CameraModel, DepthSensor, Frame};
use workcell_sim::Simulation;

/// The iiwa14 under the camera of Nascimento et al. (seed 002), beside a table and a crate,
/// with a box that can be moved in front of the EE.
const CELL: &str = r#"
[scene]
name = "unknown space"
duration = 1.0
[robot]
model = "iiwa14"
q = [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]
[[camera]]
name = "kinect"
preset = "kinect_v2"
position = [0.140, 0.431, 2.302]
look_at = [0.6, 0.0, 0.5]
up = [1.0, 0.0, 0.0]
[camera.noise]
edge_filter = true
[[obstacle]]
name = "table"
shape = "box"
half_extents = [0.25, 0.2, 0.2]
position = [0.3, 0.6, 0.2]
[[obstacle]]
name = "crate"
shape = "container"
inner_size = [0.3, 0.3, 0.2]
wall = 0.01
position = [0.9, -0.5, 0.0]
"#;

fn cell() -> Scene {
    parse_scene(CELL, std::path::Path::new("cell.toml")).expect("valid")
}

/// Frame `k` of the cell as the scene's camera sees it (every sensor effect on).
fn frame(sensor: &DepthSensor, sim: &Simulation, k: u64) -> Frame {
    sensor.capture(&sim.snapshot(), k).expect("no frame drops")
}

#[test]
fn after_learning_every_reading_of_a_static_cell_is_background_or_robot() {
    let scene = cell();
    let sim = Simulation::new(&scene);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 3, 0);
    let (w, h) = (sensor.camera.width(), sensor.camera.height());
    let settings = BackgroundSettings {
        learn_frames: 30,
        ..BackgroundSettings::default()
    };
    let mut background = Background::new(w, h, Vec::new(), settings);
    let robot = |f: &Frame, i: usize| matches!(f.label(i), Some(ObjectId::Robot(_)));
    for k in 0..30 {
        let f = frame(&sensor, &sim, k);
        for i in 0..f.depth.len() {
            background.learn(i, f.depth[i], robot(&f, i));
        }
        background.end_frame();
    }
    assert!(!background.learning());
    // Later frames: fresh noise, the same static cell.
    let (mut checked, mut foreground) = (0, 0);
    for k in 30..40 {
        let f = frame(&sensor, &sim, k);
        for i in 0..f.depth.len() {
            if f.depth[i] > 0.0 && !robot(&f, i) {
                checked += 1;
                let c = background.compare(i, f.depth[i]);
                if c == Comparison::InFront {
                    foreground += 1;
                }
            }
        }
    }
    assert!(checked > 1_000_000, "{checked} readings");
    assert_eq!(foreground, 0, "of {checked} static readings");
}

#[test]
fn the_declared_floor_keeps_an_empty_cell_free_of_obstacle_points() {
    let scene = cell();
    let sim = Simulation::new(&scene);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 5, 0);
    // The declared background: the floor only (the table and crate are not `static`).
    let mut quiet = sensor.clone();
    quiet.noise.axial = false;
    quiet.noise.lateral_mm = 0.0;
    quiet.noise.flying_pixels = false;
    quiet.noise.edge_filter = false;
    quiet.noise.quantize = false;
    let floor = quiet
        .capture(&workcell_sim::static_snapshot(&scene), 0)
        .unwrap();
    let f = frame(&sensor, &sim, 1);
    let mut perception = Perception::with_background(
        &scene.robot.model,
        sensor.camera.clone(),
        PerceptionSettings {
            whole_arm: true,
            ..PerceptionSettings::default()
        },
        floor.depth.clone(),
    );
    let out = perception.process(&f, &scene.robot.initial_q, 0.0);
    // The floor is background; the table and crate are what is left, and no floor point is.
    assert!(out.background_points > 10_000, "{}", out.background_points);
    let floor_points = out
        .points
        .iter()
        .filter(|p| p.obstacle.z.abs() < 0.01)
        .count();
    assert_eq!(floor_points, 0, "{:?}", out.points);
    // Without it, the floor comes into the zones of the base's control points.
    let mut bare = Perception::new(
        &scene.robot.model,
        sensor.camera.clone(),
        PerceptionSettings {
            whole_arm: true,
            ..PerceptionSettings::default()
        },
    );
    let out = bare.process(&f, &scene.robot.initial_q, 0.0);
    assert!(out.points.iter().any(|p| p.obstacle.z.abs() < 0.01));
}

#[test]
fn silence_the_declared_background_foretells_is_no_unknown_space_and_no_mismatch() {
    let scene = cell();
    let sim = Simulation::new(&scene);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 5, 0);
    let mut quiet = sensor.clone();
    quiet.noise = quiet.noise.without_noise();
    let declared = quiet
        .capture(&workcell_sim::static_snapshot(&scene), 0)
        .unwrap()
        .depth;
    // The floor seen about the EE gives no reading in this frame (as far floor near the
    // range limit would).
    let mut f = frame(&sensor, &sim, 1);
    let settings = PerceptionSettings::default();
    let model = &scene.robot.model;
    let open =
        Perception::with_background(model, sensor.camera.clone(), settings, declared.clone())
            .process(&f, &scene.robot.initial_q, 0.0);
    let (u0, v0, _) = sensor
        .camera
        .pixel_of(&open.positions[0])
        .expect("the EE is in view");
    let mut silenced = vec![false; declared.len()];
    for v in v0.saturating_sub(40)..(v0 + 40).min(f.height) {
        for u in u0.saturating_sub(40)..(u0 + 40).min(f.width) {
            let i = f.index(u, v);
            if declared[i] > 0.0 && (f.depth[i] - declared[i]).abs() < 0.03 {
                f.depth[i] = 0.0;
                silenced[i] = true;
            }
        }
    }
    assert!(silenced.iter().filter(|&&s| s).count() > 1000);
    // Not foretold: the silence is unknown space and a mismatch.
    let plain =
        Perception::with_background(model, sensor.camera.clone(), settings, declared.clone())
            .process(&f, &scene.robot.initial_q, 0.0);
    assert!(
        plain.unknown[0] > open.unknown[0] + 0.1,
        "{} {}",
        plain.unknown[0],
        open.unknown[0]
    );
    assert!(plain.health.background_mismatch > open.health.background_mismatch + 0.01);
    // Foretold (marginal pixels): as if the floor had been read.
    let marked = DeclaredBackground {
        depth: declared.clone(),
        may_fall_silent: silenced,
    };
    let foretold = Perception::with_background(model, sensor.camera.clone(), settings, marked)
        .process(&f, &scene.robot.initial_q, 0.0);
    assert!(
        (foretold.unknown[0] - open.unknown[0]).abs() < 0.02,
        "{} {}",
        foretold.unknown[0],
        open.unknown[0]
    );
    assert!(foretold.health.background_mismatch <= open.health.background_mismatch + 1e-3);
}

/// A box in front of the EE, between it and the camera, or the camera covered.
fn occluded(scene: &Scene, covered: bool) -> (Frame, DepthSensor) {
    let mut text = CELL.to_string();
    text.push_str(
        r#"
[[obstacle]]
name = "board"
shape = "box"
half_extents = [0.3, 0.3, 0.01]
position = [0.45, 0.2, 1.6]
"#,
    );
    let with_board = parse_scene(&text, std::path::Path::new("board.toml")).unwrap();
    let sim = Simulation::new(&with_board);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 9, 0);
    let mut f = frame(&sensor, &sim, 0);
    if covered {
        f.depth.fill(0.0);
    }
    (f, sensor)
}

#[test]
fn a_hidden_zone_is_unknown_and_a_blinded_camera_is_a_fault() {
    let scene = cell();
    let sim = Simulation::new(&scene);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 9, 0);
    let floor = workcell_sim::static_snapshot(&scene);
    let mut quiet = sensor.clone();
    quiet.noise.lateral_mm = 0.0;
    quiet.noise.axial = false;
    let declared = quiet.capture(&floor, 0).unwrap().depth;
    let settings = PerceptionSettings {
        unknown: UnknownPolicy::Stop { fraction: 0.5 },
        ..PerceptionSettings::default()
    };
    let model = &scene.robot.model;
    let pipeline =
        || Perception::with_background(model, sensor.camera.clone(), settings, declared.clone());
    // In the open, the EE's zone is seen.
    let open = pipeline().process(&frame(&sensor, &sim, 0), &scene.robot.initial_q, 0.0);
    assert!(open.unknown[0] < 0.1, "{}", open.unknown[0]);
    assert_eq!(open.stop, None);
    assert_eq!(open.health.fault, None);
    // A board between camera and EE hides most of its zone.
    let (board, _) = occluded(&scene, false);
    let hidden = pipeline().process(&board, &scene.robot.initial_q, 0.0);
    assert!(hidden.unknown[0] > 0.5, "{}", hidden.unknown[0]);
    assert_eq!(hidden.stop, Some(PerceptionStop::UnknownZone));
    // A covered lens: no readings at all where the floor should be.
    let (covered, _) = occluded(&scene, true);
    let blind = pipeline().process(&covered, &scene.robot.initial_q, 0.0);
    assert_eq!(blind.health.fault, Some(SensorFault::Blinded));
    assert_eq!(
        blind.stop,
        Some(PerceptionStop::SensorFault(SensorFault::Blinded))
    );
    assert!(blind.unknown[0] > 0.9, "{}", blind.unknown[0]);
    // Under the conservative policy the hidden zone holds stand-in obstacle points instead.
    let mut conservative = Perception::with_background(
        model,
        sensor.camera.clone(),
        PerceptionSettings::default(),
        declared.clone(),
    );
    let out = conservative.process(&board, &scene.robot.initial_q, 0.0);
    assert_eq!(out.stop, None);
    assert!(!out.points.is_empty(), "the hidden zone counts as occupied");
}

#[test]
fn identical_frames_of_a_noisy_camera_are_a_frozen_camera() {
    let settings = HealthSettings::default();
    let mut monitor = HealthMonitor::default();
    let depth = vec![1.5_f32; 100];
    let mut faults = Vec::new();
    for _ in 0..4 {
        faults.push(monitor.assess(&settings, &depth, 100, 100, 100, 0).fault);
    }
    assert_eq!(
        faults,
        [
            None,
            None,
            Some(SensorFault::Frozen),
            Some(SensorFault::Frozen)
        ]
    );
    // A frame that differs ends it.
    let mut other = depth.clone();
    other[7] = 1.501;
    assert_eq!(
        monitor.assess(&settings, &other, 100, 100, 100, 0).fault,
        None
    );
    // Unchecked (a camera without noise repeats itself legitimately).
    let unchecked = HealthSettings {
        frozen_frames: 0,
        ..settings
    };
    let mut monitor = HealthMonitor::default();
    for _ in 0..5 {
        assert_eq!(
            monitor.assess(&unchecked, &depth, 100, 100, 100, 0).fault,
            None
        );
    }
}

/// The robot's readings (ground-truth labels) seen through a camera believed `error` off.
fn robot_readings(error: Pose) -> (Vec<Point3<f64>>, Vec<workcell_model::PosedCapsule>) {
    let scene = cell();
    let sim = Simulation::new(&scene);
    let sensor = DepthSensor::from_scene(&scene.cameras[0], 13, 0);
    let f = frame(&sensor, &sim, 0);
    let believed: CameraModel = sensor.camera.with_pose(sensor.camera.pose * error);
    let mut points = Vec::new();
    for v in (0..f.height).step_by(2) {
        for u in (0..f.width).step_by(2) {
            let i = f.index(u, v);
            if f.depth[i] > 0.0 && matches!(f.label(i), Some(ObjectId::Robot(_))) {
                points.push(believed.back_project(u as f64, v as f64, f.depth[i] as f64));
            }
        }
    }
    let model = &scene.robot.model;
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    (points, capsules)
}

#[test]
fn the_calibration_check_finds_5_cm_and_passes_1_cm() {
    let settings = CalibrationSettings {
        mode: CalibrationCheck::Start,
        ..CalibrationSettings::default()
    };
    let shifted = |x: f64| {
        Pose::from_parts(
            Translation3::new(x, 0.0, 0.0),
            nalgebra::Rotation3::identity(),
        )
    };
    let (points, capsules) = robot_readings(shifted(0.0));
    let exact = calibration_estimate(&settings, &capsules, &points).unwrap();
    assert!(exact.residual < 0.003, "{}", exact.residual);
    assert!(exact.offset.norm() < 0.005, "{}", exact.offset.norm());
    let (points, capsules) = robot_readings(shifted(0.01));
    let small = calibration_estimate(&settings, &capsules, &points).unwrap();
    assert!(small.residual < settings.threshold, "{}", small.residual);
    let (points, capsules) = robot_readings(shifted(0.05));
    let large = calibration_estimate(&settings, &capsules, &points).unwrap();
    assert!(large.residual > settings.threshold, "{}", large.residual);
    // The fit finds the image's shift: the camera's x axis, 5 cm, in the world.
    assert!(
        (large.offset.norm() - 0.05).abs() < 0.015,
        "{:?}",
        large.offset
    );
    let camera_x = cell().cameras[0].pose.rotation * nalgebra::Vector3::x();
    assert!(
        large.offset.normalize().dot(&camera_x) > 0.9,
        "{:?}",
        large.offset
    );
}

#[test]
fn the_calibration_check_measures_readings_against_meshes() {
    use std::sync::Arc;
    use workcell_model::{BodyId, PosedCapsule, TriangleMesh};
    use workcell_perception::{RobotMeshes, calibration_estimate_on_meshes};
    // A 0.2 m cube mesh on body 1, posed at (1, 0, 0.5); its covering capsule reaches well
    // beyond it, as a link's capsule does beyond its mesh.
    let h = 0.1;
    let cube = TriangleMesh::cuboid(Point3::new(-h, -h, -h), Point3::new(h, h, h));
    let meshes = RobotMeshes::new(&[(BodyId(1), Arc::new(cube))]);
    let poses = [Pose::identity(), Pose::translation(1.0, 0.0, 0.5)];
    let capsule = PosedCapsule {
        body: BodyId(1),
        a: Point3::new(1.0, 0.0, 0.4),
        b: Point3::new(1.0, 0.0, 0.6),
        radius: 0.2,
    };
    // The distance to the nearest face, and the direction away from it.
    let (d, n) = meshes
        .nearest(&poses, &Point3::new(1.13, 0.02, 0.5), 0.1)
        .unwrap();
    assert!((d - 0.03).abs() < 1e-12 && (n - Vector3::x()).norm() < 1e-12);
    let (d, _) = meshes
        .nearest(&poses, &Point3::new(1.05, 0.0, 0.5), 0.1)
        .unwrap();
    assert!(
        (d - 0.05).abs() < 1e-12,
        "inside, 5 cm from the +x face: {d}"
    );
    assert!(
        meshes
            .nearest(&poses, &Point3::new(1.3, 0.0, 0.5), 0.1)
            .is_none()
    );

    // Readings on the three faces a camera at -x, -y, +z sees; then shifted 1 cm into the
    // cube through each of them.
    let settings = CalibrationSettings::default();
    let mut readings = Vec::new();
    for i in 0..40 {
        for j in 0..40 {
            let (s, t) = (-h + 0.2 * i as f64 / 39.0, -h + 0.2 * j as f64 / 39.0);
            for local in [
                Vector3::new(-h, s, t),
                Vector3::new(s, -h, t),
                Vector3::new(s, t, h),
            ] {
                readings.push(Point3::new(1.0, 0.0, 0.5) + local);
            }
        }
    }
    let exact =
        calibration_estimate_on_meshes(&settings, &meshes, &poses, &[capsule], &readings).unwrap();
    assert!(
        exact.residual < 1e-9 && exact.offset.norm() < 1e-6,
        "{exact:?}"
    );
    let shift = Vector3::new(0.01, 0.01, -0.01);
    let shifted: Vec<_> = readings.iter().map(|p| p + shift).collect();
    let off =
        calibration_estimate_on_meshes(&settings, &meshes, &poses, &[capsule], &shifted).unwrap();
    assert!((off.offset - shift).norm() < 2e-3, "{off:?}");
    // Most readings lie 1 cm inside a face; those near an edge are nearer another.
    assert!(
        off.residual > 0.007 && off.residual <= 0.01 + 1e-9,
        "{off:?}"
    );
    // Against the covering capsule instead, the exact readings already look off.
    let on_capsules = calibration_estimate(&settings, &[capsule], &readings).unwrap();
    assert!(on_capsules.residual > 0.05, "{on_capsules:?}");
}
