//! Several cameras fused into one estimate: never less conservative than any camera's own
//! readings, a point one camera alone sees still found, and unknown space only where no
//! camera sees (docs/perception.md, "Several cameras").

use nalgebra::Point3;
use workcell_perception::{
    CameraView, FusionSettings, Perception, PerceptionOutput, PerceptionSettings, SelfFilter,
    UnknownPolicy, fuse,
};
use workcell_scene::{Scene, parse_scene};
use workcell_sensor::{DepthSensor, Frame};
use workcell_sim::Simulation;

/// The iiwa14 with a ball beside its hand, seen by two Kinects on opposite sides, and a
/// narrow camera on the front that looks past the ball; a small screen between the front
/// camera and the hand hides part of the hand's zone from it; a floor and two walls
/// (declared background) give every ray a reading.
const CELL: &str = r#"
[scene]
name = "two cameras"
duration = 1.0
floor = true
[robot]
model = "iiwa14"
q = [0.0, 0.6, 0.0, -1.2, 0.0, 0.9, 0.0]
[[camera]]
name = "front"
preset = "kinect_v2"
position = [1.9, 0.3, 1.4]
look_at = [0.5, 0.0, 0.6]
up = [0.0, 0.0, 1.0]
[[camera]]
name = "back"
preset = "kinect_v2"
position = [-1.0, -0.4, 1.5]
look_at = [0.5, 0.0, 0.6]
up = [0.0, 0.0, 1.0]
[[camera]]
name = "narrow"
preset = "custom"
width = 512
height = 424
fx = 1500.0
fy = 1500.0
cx = 255.5
cy = 211.5
position = [1.9, 0.3, 1.4]
look_at = [0.6, 0.45, 0.75]
up = [0.0, 0.0, 1.0]
[[obstacle]]
name = "west wall"
shape = "box"
half_extents = [0.05, 3.0, 1.5]
position = [-1.7, 0.0, 1.5]
static = true
[[obstacle]]
name = "east wall"
shape = "box"
half_extents = [0.05, 3.0, 1.5]
position = [2.6, 0.0, 1.5]
static = true
[[obstacle]]
name = "screen"
shape = "box"
half_extents = [0.02, 0.08, 0.08]
position = [1.31, 0.40, 0.96]
[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.08
position = [0.62, -0.32, 0.75]
"#;

fn cell() -> Scene {
    parse_scene(CELL, std::path::Path::new("cell.toml")).expect("valid")
}

/// Camera `c`'s first frame (noise off) and what its own pipeline (reporting for a fusion,
/// or alone; EE control point only; the floor and walls declared as background) makes of it.
fn perceive(scene: &Scene, c: usize, settings: PerceptionSettings) -> Seen {
    let sim = Simulation::new(scene);
    let mut sensor = DepthSensor::from_scene(&scene.cameras[c], 7, c);
    sensor.noise = sensor.noise.without_noise();
    let frame = sensor.capture(&sim.snapshot(), 0).expect("a frame");
    let background = sensor
        .capture(&workcell_sim::static_snapshot(scene), 0)
        .expect("a frame");
    let declared: Vec<f32> = background
        .depth
        .iter()
        .map(|&z| if z > 0.0 { z } else { -1.0 })
        .collect();
    let mut perception = Perception::with_background(
        &scene.robot.model,
        sensor.camera.clone(),
        settings,
        declared,
    );
    let output = perception.process(&frame, &scene.robot.initial_q, 0.0);
    Seen {
        frame,
        output,
        pipeline: perception,
    }
}

/// A camera's frame, its pipeline's output, and the pipeline.
struct Seen {
    frame: Frame,
    output: PerceptionOutput,
    pipeline: Perception,
}

impl Seen {
    fn view(&self) -> CameraView<'_> {
        CameraView {
            output: &self.output,
            camera: self.pipeline.camera(),
            depth: &self.frame.depth,
        }
    }
}

/// Whether a point lies inside the robot (its capsules with the self-filter's margin) at
/// the scene's posture.
fn inside_robot(scene: &Scene) -> impl Fn(&Point3<f64>) -> bool {
    let model = &scene.robot.model;
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, &scene.robot.initial_q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    let filter = SelfFilter::default();
    move |p| filter.is_robot(&capsules, p)
}

fn fused_settings() -> PerceptionSettings {
    PerceptionSettings {
        fusion: true,
        ..PerceptionSettings::default()
    }
}

fn seen_distance(output: &PerceptionOutput) -> Option<f64> {
    output
        .points
        .iter()
        .filter(|p| !p.unseen)
        .map(|p| p.distance.distance)
        .reduce(f64::min)
}

#[test]
fn the_fused_distance_is_never_above_a_cameras_own() {
    let scene = cell();
    let front = perceive(&scene, 0, fused_settings());
    let back = perceive(&scene, 1, fused_settings());
    let views = [front.view(), back.view()];
    let points = front.pipeline.control_points();
    let fused = fuse(
        points,
        &views,
        &FusionSettings::default(),
        inside_robot(&scene),
    );
    assert_eq!(fused.used, [true, true]);
    let fused_distance = fused.points[0].distance.distance;
    for (name, own) in [("front", &front.output), ("back", &back.output)] {
        let own = seen_distance(own).expect("both cameras see the ball");
        assert!(
            fused_distance <= own,
            "{name}: {own}, fused {fused_distance}"
        );
    }
    // The fused unknown fraction is no more than either camera's.
    assert!(fused.unknown[0] <= front.output.unknown[0].min(back.output.unknown[0]));
}

#[test]
fn a_point_one_camera_alone_sees_is_still_found() {
    // Readings alone (unknown space off): the ball is what the fusion must find.
    let scene = cell();
    let readings = PerceptionSettings {
        unknown: UnknownPolicy::Off,
        ..fused_settings()
    };
    let narrow = perceive(&scene, 2, readings);
    let back = perceive(&scene, 1, readings);
    // The narrow camera sees no reading near the hand: the ball is outside its image.
    assert_eq!(
        seen_distance(&narrow.output),
        None,
        "{:?}",
        narrow.output.points
    );
    let back_distance = seen_distance(&back.output).expect("the back camera sees the ball");
    let views = [narrow.view(), back.view()];
    let fused = fuse(
        narrow.pipeline.control_points(),
        &views,
        &FusionSettings::default(),
        inside_robot(&scene),
    );
    let ee = &fused.points[0];
    assert!(ee.distance.distance <= back_distance + 1e-12, "{ee:?}");
    // The ball's surface, 8 cm about its centre.
    let ball = Point3::new(0.62, -0.32, 0.75);
    assert!(((ee.obstacle - ball).norm() - 0.08).abs() < 0.03, "{ee:?}");
}

#[test]
fn unknown_space_is_only_what_no_camera_sees() {
    let scene = cell();
    let front = perceive(&scene, 0, fused_settings());
    let back = perceive(&scene, 1, fused_settings());
    let views = [front.view(), back.view()];
    // Each camera alone has the ball's shadow as unknown space, and part of it the other
    // camera sees.
    for (a, b) in [(0, 1), (1, 0)] {
        let stretches = &views[a].output.unknown_stretches[0];
        assert!(
            !stretches.is_empty(),
            "camera {a} leaves part of the zone unknown"
        );
        let seen_by_other = stretches
            .iter()
            .filter(|[from, to]| views[b].sees(&nalgebra::center(from, to), 0.02))
            .count();
        assert!(
            seen_by_other > 0,
            "camera {b} sees none of camera {a}'s shadow"
        );
    }
    let settings = FusionSettings::default();
    let points = front.pipeline.control_points();
    let fused = fuse(points, &views, &settings, inside_robot(&scene));
    // Whatever the fusion keeps as unknown, neither camera sees.
    for p in fused.points.iter().filter(|p| p.unseen) {
        assert!(
            views
                .iter()
                .all(|v| !v.sees(&p.obstacle, settings.seen_tolerance))
        );
    }
    // Without the readings, the nearest unknown point: the fusion's is farther than either
    // camera's alone, since each sees part of what the other leaves unknown.
    let unknown_only: Vec<PerceptionOutput> = [&front, &back]
        .into_iter()
        .map(|seen| PerceptionOutput {
            points: Vec::new(),
            ..seen.output.clone()
        })
        .collect();
    let unknown_views: Vec<CameraView<'_>> = unknown_only
        .iter()
        .zip(&views)
        .map(|(output, v)| CameraView { output, ..*v })
        .collect();
    let nearest = |views: &[CameraView<'_>]| {
        let fused = fuse(points, views, &settings, inside_robot(&scene));
        assert!(fused.points.iter().all(|p| p.unseen));
        fused
            .points
            .first()
            .map_or(f64::INFINITY, |p| p.distance.direct)
    };
    let (front_alone, back_alone) = (nearest(&unknown_views[..1]), nearest(&unknown_views[1..]));
    let both = nearest(&unknown_views);
    assert!(
        both > front_alone.min(back_alone) + 0.01,
        "{front_alone} {back_alone} {both}"
    );
    // And it lies outside the robot, on one camera's unknown stretch.
    let inside = inside_robot(&scene);
    for p in fused.points.iter().filter(|p| p.unseen) {
        assert!(!inside(&p.obstacle));
        let on_a_stretch = views.iter().any(|v| {
            v.output.unknown_stretches[0].iter().any(|[from, to]| {
                let (along, to_p) = (to - from, p.obstacle - from);
                along.cross(&to_p).norm() <= 1e-9 * along.norm().max(1e-9)
                    && to_p.dot(&along) >= -1e-12
                    && to_p.norm() <= along.norm() + 1e-12
            })
        });
        assert!(on_a_stretch, "{p:?}");
    }
}
