//! The occupancy of the whole cell (docs/perception.md, "Cell occupancy"): unknown where no
//! camera sees, behind a reading from every camera, free where either camera sees through,
//! and a hazard that keeps a hidden person but lets space seen free stay free.

use nalgebra::Point3;
use workcell_perception::{
    CellOccupancy, MonitoredVolume, OccupancySettings, OccupancyView, Perception,
    PerceptionSettings, SelfFilter, TrackClass, Tracker, TrackerSettings, Voxel, clusters,
};
use workcell_scene::{Scene, parse_scene};
use workcell_sensor::DepthSensor;
use workcell_sim::Simulation;

/// The iiwa14 between two Kinects on opposite sides, a floor and two walls declared as
/// background.
const ROOM: &str = r#"
[scene]
name = "occupancy"
duration = 2.0
floor = true
[robot]
model = "iiwa14"
q = [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]
[[camera]]
name = "front"
preset = "kinect_v2"
position = [2.2, 0.0, 1.6]
look_at = [0.3, 0.0, 0.5]
up = [0.0, 0.0, 1.0]
[[camera]]
name = "back"
preset = "kinect_v2"
position = [-1.4, 0.0, 1.6]
look_at = [0.5, 0.0, 0.5]
up = [0.0, 0.0, 1.0]
[[obstacle]]
name = "west wall"
shape = "box"
half_extents = [0.05, 3.0, 1.5]
position = [-1.9, 0.0, 1.5]
static = true
[[obstacle]]
name = "east wall"
shape = "box"
half_extents = [0.05, 3.0, 1.5]
position = [2.7, 0.0, 1.5]
static = true
"#;

/// In the room: a ball in the open beside the arm; a small crate between two screens, each
/// hiding it from one camera.
const CELL: &str = r#"
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [0.5, -0.7, 0.6]
[[obstacle]]
name = "front screen"
shape = "box"
half_extents = [0.02, 0.25, 0.3]
position = [0.95, 0.75, 0.45]
[[obstacle]]
name = "crate"
shape = "box"
half_extents = [0.08, 0.08, 0.08]
position = [0.6, 0.75, 0.3]
[[obstacle]]
name = "back screen"
shape = "box"
half_extents = [0.02, 0.25, 0.3]
position = [0.25, 0.75, 0.45]
"#;

/// The room with `extra` in it.
fn in_room(extra: &str) -> Scene {
    parse_scene(&format!("{ROOM}{extra}"), std::path::Path::new("cell.toml")).expect("valid")
}

/// One camera's pipeline after the scene's first frame (noise off, the static cell declared).
fn perceive(scene: &Scene, c: usize) -> Perception {
    let sim = Simulation::new(scene);
    let mut sensor = DepthSensor::from_scene(&scene.cameras[c], 7, c);
    sensor.noise = sensor.noise.without_noise();
    let frame = sensor.capture(&sim.snapshot(), 0).expect("a frame");
    let background = sensor
        .capture(&workcell_sim::static_snapshot(scene), 0)
        .expect("a frame");
    let declared: Vec<f32> = (background.depth.iter())
        .map(|&z| if z > 0.0 { z } else { -1.0 })
        .collect();
    let mut perception = Perception::with_background(
        &scene.robot.model,
        sensor.camera.clone(),
        PerceptionSettings::default(),
        declared,
    );
    perception.process(&frame, &scene.robot.initial_q, 0.0);
    perception
}

/// The cell, both cameras' pipelines, the volume and the robot's capsules.
struct Cell {
    pipelines: Vec<Perception>,
    volume: MonitoredVolume,
    capsules: Vec<workcell_model::PosedCapsule>,
}

fn cell() -> Cell {
    let scene = in_room(CELL);
    let pipelines = vec![perceive(&scene, 0), perceive(&scene, 1)];
    let model = &scene.robot.model;
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    let volume = MonitoredVolume::new(
        Point3::new(-1.0, -1.5, 0.0),
        Point3::new(2.0, 1.5, 2.0),
        0.05,
    )
    .unwrap();
    Cell {
        pipelines,
        volume,
        capsules,
    }
}

impl Cell {
    /// The occupancy seen by the cameras `cameras` at `time`, fed into `occupancy` (a new
    /// one when `None`).
    fn occupancy(
        &self,
        cameras: &[usize],
        time: f64,
        occupancy: Option<CellOccupancy>,
    ) -> CellOccupancy {
        let mut occupancy = occupancy.unwrap_or_else(|| {
            CellOccupancy::new(
                self.volume,
                self.pipelines.iter().map(|p| p.camera().clone()).collect(),
                OccupancySettings::default(),
            )
        });
        let views: Vec<OccupancyView<'_>> = cameras
            .iter()
            .map(|&c| OccupancyView {
                camera: c,
                image: self.pipelines[c].sampled_image(),
                foreground: self.pipelines[c].foreground(),
            })
            .collect();
        occupancy.update(time, &views, &self.capsules, SelfFilter::default().margin);
        occupancy
    }
}

/// 0.35 m behind the ball's centre as the front camera looks (0.25 m behind its surface).
const BEHIND_BALL: [f64; 3] = [0.215, -0.817, 0.433];

fn at(occupancy: &CellOccupancy, p: [f64; 3]) -> Voxel {
    let volume = occupancy.volume();
    occupancy.voxels()[volume.index_of(&Point3::from(p)).expect("in the volume")]
}

#[test]
fn a_voxel_no_camera_sees_is_unknown() {
    let cell = cell();
    let front = cell.occupancy(&[0], 0.0, None);
    // Right under the front camera, out of its image; and the open air in front of it.
    assert_eq!(at(&front, [1.9, 0.0, 1.9]), Voxel::Unknown);
    assert_eq!(at(&front, [1.5, -0.4, 1.0]), Voxel::Free);
    // The floor is the declared background, the arm is the robot, the ball a reading.
    assert_eq!(at(&front, [1.0, -0.3, 0.025]), Voxel::Static);
    assert_eq!(at(&front, [0.0, 0.0, 0.3]), Voxel::Robot);
    assert_eq!(at(&front, [0.5, -0.7, 0.725]), Voxel::Occupied);
    // Behind the ball, from the front camera: unknown.
    assert_eq!(at(&front, BEHIND_BALL), Voxel::Unknown);
    let [unknown, robot, _, free, occupied] = front.counts();
    assert!(unknown > 0 && robot > 0 && free > unknown / 10 && occupied > 0);
}

#[test]
fn a_box_hidden_behind_another_from_every_camera_is_unknown() {
    let cell = cell();
    let both = cell.occupancy(&[0, 1], 0.0, None);
    // The crate between the screens: hidden from both cameras.
    assert_eq!(at(&both, [0.6, 0.75, 0.325]), Voxel::Unknown);
    assert_eq!(at(&both, [0.6, 0.75, 0.175]), Voxel::Unknown);
    // Each screen's face towards its camera is a reading.
    assert_eq!(at(&both, [0.975, 0.75, 0.5]), Voxel::Occupied);
    assert_eq!(at(&both, [0.225, 0.75, 0.5]), Voxel::Occupied);
    // Above the screens the space is seen.
    assert_eq!(at(&both, [0.6, 0.75, 1.3]), Voxel::Free);
}

#[test]
fn two_cameras_clear_what_either_sees_free() {
    let cell = cell();
    let front = cell.occupancy(&[0], 0.0, None);
    let back = cell.occupancy(&[1], 0.0, None);
    let both = cell.occupancy(&[0, 1], 0.0, None);
    // Behind the ball from the front, in the back camera's view.
    let behind_ball = BEHIND_BALL;
    assert_eq!(at(&front, behind_ball), Voxel::Unknown);
    assert_eq!(at(&back, behind_ball), Voxel::Free);
    assert_eq!(at(&both, behind_ball), Voxel::Free);
    // Everywhere: what either camera sees through is free in the fusion (or holds a
    // reading or the robot the other camera sees), and unknown only where both are unknown.
    let mut cleared = 0;
    for ((f, b), fused) in (front.voxels().iter().zip(back.voxels())).zip(both.voxels()) {
        if *f == Voxel::Free || *b == Voxel::Free {
            assert!(*fused >= Voxel::Free, "{f:?} {b:?} -> {fused:?}");
        }
        assert_eq!(
            *fused == Voxel::Unknown,
            *f == Voxel::Unknown && *b == Voxel::Unknown
        );
        cleared += usize::from(*f == Voxel::Unknown && *fused == Voxel::Free);
    }
    assert!(
        cleared > 1000,
        "{cleared} voxels cleared by the back camera"
    );
}

#[test]
fn the_hazard_keeps_hidden_space_near_a_reading_and_lets_space_seen_free_stay_free() {
    let cell = cell();
    // Both cameras at first: the space behind the ball (from the front) is seen free.
    let occupancy = cell.occupancy(&[0, 1], 0.0, None);
    let behind_ball = BEHIND_BALL;
    let index = occupancy
        .volume()
        .index_of(&Point3::from(behind_ball))
        .unwrap();
    assert!(!occupancy.hazard()[index]);
    // Then the back camera fails: the ball's shadow is unknown, but nobody could have got
    // 0.25 m into it from the ball or from outside within a frame.
    let occupancy = cell.occupancy(&[0], 1.0 / 30.0, Some(occupancy));
    assert_eq!(occupancy.voxels()[index], Voxel::Unknown);
    assert!(!occupancy.hazard()[index]);
    // A second later a person at 2 m/s could have reached anywhere in the shadow, and the
    // crate hidden between two readings (screens a hand could be behind).
    let crate_at = occupancy
        .volume()
        .index_of(&Point3::new(0.6, 0.75, 0.325))
        .unwrap();
    let mut occupancy = occupancy;
    for frame in 2..32 {
        occupancy = cell.occupancy(&[0], frame as f64 / 30.0, Some(occupancy));
    }
    assert!(occupancy.hazard()[index]);
    assert!(occupancy.hazard()[crate_at]);
    // Seen free space never is hazard; every occupied voxel is.
    for (h, v) in occupancy.hazard().iter().zip(occupancy.voxels()) {
        assert!(!(*h && *v >= Voxel::Robot && *v <= Voxel::Free) && (*v != Voxel::Occupied || *h));
    }
}

#[test]
fn at_the_start_only_unknown_space_joined_to_the_sides_is_hazard() {
    let cell = cell();
    let occupancy = cell.occupancy(&[0], 0.0, None);
    // Out of the front camera's image, along the volume's side: hazard.
    let outside = occupancy
        .volume()
        .index_of(&Point3::new(1.9, 0.0, 1.9))
        .unwrap();
    assert!(occupancy.hazard()[outside]);
    // The shadow of the ball, closed off by what the camera sees: nobody is hidden there
    // when the run begins.
    let shadow = occupancy
        .volume()
        .index_of(&Point3::from(BEHIND_BALL))
        .unwrap();
    assert_eq!(occupancy.voxels()[shadow], Voxel::Unknown);
    assert!(!occupancy.hazard()[shadow]);
    // Every occupied voxel is hazard; no seen voxel is.
    for (h, v) in occupancy.hazard().iter().zip(occupancy.voxels()) {
        assert!(*v != Voxel::Occupied || *h);
        assert!(!*h || matches!(v, Voxel::Unknown | Voxel::Occupied));
    }
}

#[test]
fn the_nearest_hazard_to_a_capsule_is_the_nearest_of_all_hazard_voxels() {
    let cell = cell();
    let occupancy = cell.occupancy(&[0], 0.0, None);
    let volume = *occupancy.volume();
    for c in &cell.capsules {
        let (distance, voxel) = occupancy.nearest_hazard(&c.a, &c.b, c.radius).unwrap();
        let brute = (0..volume.len())
            .filter(|&i| occupancy.hazard()[i])
            .map(|i| {
                let p = volume.centre(i);
                (p - workcell_model::closest_on_segment(&p, &c.a, &c.b)).norm() - c.radius
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (distance - brute).abs() < 1e-12,
            "{distance} against {brute}"
        );
        let d = (voxel - workcell_model::closest_on_segment(&voxel, &c.a, &c.b)).norm();
        assert!((d - c.radius - distance).abs() < 1e-12);
    }
}

#[test]
fn a_volume_that_makes_no_sense_is_refused_with_why() {
    let p = Point3::new;
    let too_small = MonitoredVolume::new(p(0.0, 0.0, 0.0), p(1.0, 1.0, 1.0), 0.0);
    assert!(too_small.unwrap_err().contains("voxel size must be > 0"));
    let inverted = MonitoredVolume::new(p(0.0, 0.0, 1.0), p(1.0, 1.0, 0.0), 0.05);
    assert!(
        inverted
            .unwrap_err()
            .contains("upper corner must lie above")
    );
    let huge = MonitoredVolume::new(p(0.0, 0.0, 0.0), p(100.0, 1.0, 1.0), 0.05);
    assert!(huge.unwrap_err().contains("over 1024 voxels"));
    let volume = MonitoredVolume::new(p(-1.0, -1.0, 0.0), p(1.0, 1.0, 2.0), 0.05).unwrap();
    assert_eq!(volume.dims(), [40, 40, 40]);
    let index = volume.index_of(&p(0.51, -0.49, 1.02)).unwrap();
    assert!((volume.centre(index) - p(0.525, -0.475, 1.025)).norm() < 1e-12);
    assert_eq!(volume.index_of(&p(1.0, 0.0, 0.5)), None);
}

/// In the room: a worker walking past the arm at 1.6 m/s.
const WALK: &str = r#"
[[person]]
name = "worker"
position = [1.7, -0.9]
[person.walk]
waypoints = [[-0.9, -0.9]]
speed = 1.6
"#;

#[test]
fn a_worker_walking_at_1_6_m_s_is_tracked_as_a_person_at_that_speed() {
    let scene = in_room(WALK);
    let model = &scene.robot.model;
    let mut sim = Simulation::new(&scene);
    let sensors: Vec<DepthSensor> = (0..2)
        .map(|c| {
            let mut sensor = DepthSensor::from_scene(&scene.cameras[c], 7, c);
            sensor.noise = sensor.noise.without_noise();
            sensor
        })
        .collect();
    let mut pipelines: Vec<Perception> = sensors
        .iter()
        .map(|sensor| {
            let background = sensor
                .capture(&workcell_sim::static_snapshot(&scene), 0)
                .expect("a frame");
            let declared: Vec<f32> = (background.depth.iter())
                .map(|&z| if z > 0.0 { z } else { -1.0 })
                .collect();
            Perception::with_background(
                model,
                sensor.camera.clone(),
                PerceptionSettings::default(),
                declared,
            )
        })
        .collect();
    let cell = cell();
    let mut occupancy = CellOccupancy::new(
        cell.volume,
        sensors.iter().map(|s| s.camera.clone()).collect(),
        OccupancySettings::default(),
    );
    let mut tracker = Tracker::new(TrackerSettings::default());
    let mut data = workcell_model::Data::new(model);
    let mut hold = nalgebra::DVector::zeros(model.dof());
    let mut velocities = Vec::new();
    for frame in 0..36u64 {
        while sim.time() < frame as f64 / 30.0 - 1e-9 {
            model.gravity_torques(&mut data, sim.q(), &mut hold);
            sim.step(&hold).unwrap();
        }
        let time = sim.time();
        let snapshot = sim.snapshot();
        for (sensor, pipeline) in sensors.iter().zip(&mut pipelines) {
            let image = sensor.capture(&snapshot, frame).expect("a frame");
            pipeline.process(&image, sim.q(), time);
        }
        let views: Vec<OccupancyView<'_>> = (pipelines.iter().enumerate())
            .map(|(c, p)| OccupancyView {
                camera: c,
                image: p.sampled_image(),
                foreground: p.foreground(),
            })
            .collect();
        occupancy.update(time, &views, &cell.capsules, SelfFilter::default().margin);
        tracker.update(time, &clusters(&occupancy, 4));
        if frame >= 15 {
            let person = (tracker.tracks())
                .find(|t| t.class == TrackClass::Person)
                .expect("the worker is a person");
            velocities.push(person.velocity);
        }
    }
    // From half a second on, the walk's velocity within 10 % over the floor (the centroid
    // of what the cameras see of a walking figure also bobs up and down with its gait).
    assert_eq!(velocities.len(), 21);
    for v in &velocities {
        let error = (v.xy() - nalgebra::Vector2::new(-1.6, 0.0)).norm();
        assert!(error <= 0.16, "{v:?}: {error} m/s off");
        assert!(v.z.abs() < 0.3, "{v:?}");
    }
}
