//! `workcell bench`: the camera frame (ideal, noisy; 1 and all threads), the physics step
//! (arm alone, cell), whole runs and two side by side, and whole runs with 1, 2 and 3
//! cameras fused.

use std::path::PathBuf;
use std::time::Instant;

use workcell_run::{Assembly, ObstacleSource, run_scene};
use workcell_scene::Scene;
use workcell_sensor::{CameraModel, DepthSensor, Frame, render_ideal_into};

use super::timing::{cell_with_camera, median_s, pool, step_us, tell, vector_units, whole_run};

/// What `workcell bench` measures.
#[derive(Debug, Clone)]
pub struct BenchRequest {
    /// The scene measured; its first camera is the one timed.
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    pub frames: u32,
    /// Simulated seconds of each whole run.
    pub seconds: f64,
}

pub fn bench(args: &BenchRequest, say: &mut dyn FnMut(String)) -> Result<(), String> {
    let (scene, sim) = cell_with_camera(&args.scene, &[])?;
    let camera_settings = &scene.cameras[0];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    tell!(
        say,
        "workcell bench: scene \"{}\", {} cores, {} ({}), {} build",
        scene.name,
        cores,
        vector_units(),
        std::env::consts::ARCH,
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        }
    );

    // The frame: the cell after one step, ideal and with the scene's noise.
    let snapshot = sim.snapshot();
    let camera = CameraModel::from_scene(camera_settings);
    let sensor = DepthSensor::from_scene(camera_settings, scene.seed, 0);
    let mut frame = Frame::default();
    let thread_counts = if cores > 1 { vec![1, cores] } else { vec![1] };
    tell!(
        say,
        "frame, camera {} ({}x{}), median of {} (ms):",
        camera_settings.name,
        camera.width(),
        camera.height(),
        args.frames
    );
    // Where the renderer uses AVX2, also one thread without it (the same frames).
    let mut variants: Vec<(usize, bool)> = thread_counts.iter().map(|&t| (t, true)).collect();
    if workcell_sensor::wide_vector_units() {
        variants.push((1, false));
    }
    for (threads, wide) in variants {
        workcell_sensor::allow_wide_vector_units(wide);
        let workers = pool(threads)?;
        let ideal_ms = workers.install(|| {
            median_s(args.frames, || {
                render_ideal_into(&camera, &snapshot, true, &mut frame)
            })
        }) * 1e3;
        let mut index = 0;
        let noisy_ms = workers.install(|| {
            median_s(args.frames, || {
                index += 1;
                sensor.capture_into(&snapshot, index, &mut frame);
            })
        }) * 1e3;
        tell!(
            say,
            "  {threads} thread{:<2} ideal {ideal_ms:>7.2}   noisy {noisy_ms:>7.2}   noisy / ideal {:>5.2}{}",
            if threads == 1 { "" } else { "s" },
            noisy_ms / ideal_ms,
            if wide { "" } else { "   (SSE2 only)" }
        );
    }
    workcell_sensor::allow_wide_vector_units(true);

    // The physics step: the arm alone, and in the cell.
    let mut alone = scene.clone();
    alone.obstacles.clear();
    alone.people.clear();
    alone.cameras.clear();
    tell!(
        say,
        "physics step, held by gravity compensation (µs): arm alone {:.1}, in the cell {:.1}",
        step_us(&alone)?,
        step_us(&scene)?
    );

    // Whole runs, without recording.
    let mut timed = scene.clone();
    timed.ticks = Scene::ticks_for(args.seconds, scene.step)?;
    let mut clean = timed.clone();
    for camera in &mut clean.cameras {
        camera.noise = camera.noise.without_noise();
    }
    let mut blind = timed.clone();
    blind.cameras.clear();
    tell!(
        say,
        "whole runs of {} s, no recording (× real time):",
        args.seconds
    );
    tell!(
        say,
        "  the scene's noise {:>6.1}   ideal camera {:>6.1}   no camera {:>6.1}",
        whole_run(&timed)?,
        whole_run(&clean)?,
        whole_run(&blind)?
    );
    // Two single-threaded runs side by side, as a sweep would run them.
    let side_by_side: Result<Vec<f64>, String> = std::thread::scope(|s| {
        let runs: Vec<_> = (0..2)
            .map(|_| s.spawn(|| pool(1)?.install(|| whole_run(&timed))))
            .collect();
        runs.into_iter()
            .map(|r| r.join().map_err(|_| "a run panicked".to_string())?)
            .collect()
    });
    let side_by_side = side_by_side?;
    tell!(
        say,
        "  two single-threaded runs side by side: {:.1} + {:.1} = {:.1} simulated s per wall s",
        side_by_side[0],
        side_by_side[1],
        side_by_side.iter().sum::<f64>()
    );
    perception_alone(args, say)?;
    several_cameras(args, say)
}

/// Perception on its own, on one thread: the scene's first camera read for whole-arm
/// distancing, fed `args.frames` noisy frames of the still cell (rendered beforehand), the
/// median per frame. The figure the whole runs below give for perception is measured
/// beside the sensor and the loop, which compete with it for the cores.
fn perception_alone(args: &BenchRequest, say: &mut dyn FnMut(String)) -> Result<(), String> {
    let (mut scene, sim) = cell_with_camera(&args.scene, &AVOIDING.map(String::from))?;
    scene.perception.cameras = vec![0];
    let assembly = Assembly::new(&scene)?;
    let ObstacleSource::Perception { mut pipelines, .. } = assembly.obstacles else {
        return Err("the scene's camera is not read by perception".to_string());
    };
    let (camera, pipeline) = pipelines.first_mut().ok_or("no perception pipeline")?;
    let sensor = DepthSensor::from_scene(&scene.cameras[*camera], scene.seed, 0);
    let snapshot = sim.snapshot();
    let frames: Vec<Frame> = (1..=u64::from(args.frames))
        .filter_map(|index| sensor.capture(&snapshot, index))
        .collect();
    if frames.is_empty() {
        return Err("every frame was dropped".to_string());
    }
    let q = &scene.robot.initial_q;
    let mut next = 0usize;
    let ms = pool(1)?.install(|| {
        median_s(args.frames, || {
            let frame = &frames[next % frames.len()];
            let time = next as f64 / 30.0;
            std::hint::black_box(pipeline.process(frame, q, time));
            next += 1;
        })
    }) * 1e3;
    tell!(
        say,
        "perception alone, 1 thread, whole arm ({} control points), median of {} (ms per frame): {ms:.2}",
        pipeline.control_points().len(),
        args.frames
    );
    cell_occupancy(&scene, pipeline, &frames, args.frames, say)
}

/// The cell's occupancy from the frames `frames` of `pipeline`'s camera, on one thread: a
/// 4 × 4 × 2.5 m volume about the robot's base in voxels of 5 cm (320 000), the median
/// update per frame (the pipeline's classification of the frame before it not counted).
fn cell_occupancy(
    scene: &workcell_scene::Scene,
    pipeline: &mut workcell_perception::Perception,
    frames: &[Frame],
    rounds: u32,
    say: &mut dyn FnMut(String),
) -> Result<(), String> {
    use workcell_perception::{CellOccupancy, MonitoredVolume, OccupancySettings, OccupancyView};
    let base = scene.robot.model.base_pose.translation.vector;
    let volume = MonitoredVolume::new(
        nalgebra::Point3::new(base.x - 2.0, base.y - 2.0, 0.0),
        nalgebra::Point3::new(base.x + 2.0, base.y + 2.0, 2.5),
        0.05,
    )?;
    let model = &scene.robot.model;
    let q = &scene.robot.initial_q;
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, q);
    let mut capsules = Vec::new();
    model.posed_capsules(&data, &mut capsules);
    let mut occupancy = CellOccupancy::new(
        volume,
        vec![pipeline.camera().clone()],
        OccupancySettings::default(),
    );
    // Each frame classified by the pipeline first; only the occupancy's update is timed.
    let mut updates: Vec<f64> = pool(1)?.install(|| {
        (0..rounds as usize)
            .map(|next| {
                let time = next as f64 / 30.0;
                pipeline.process(&frames[next % frames.len()], q, time);
                let view = OccupancyView {
                    camera: 0,
                    image: pipeline.sampled_image(),
                    foreground: pipeline.foreground(),
                };
                let start = std::time::Instant::now();
                occupancy.update(time, &[view], &capsules, 0.03);
                std::hint::black_box(occupancy.hazard());
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect()
    });
    updates.sort_by(f64::total_cmp);
    let ms = updates[updates.len() / 2];
    let [unknown, _, _, free, occupied] = occupancy.counts();
    tell!(
        say,
        "the cell's occupancy alone, 1 thread, {} voxels of 5 cm ({unknown} unknown, {free} free, {occupied} occupied), median of {rounds} (ms per frame): {ms:.2}",
        volume.len()
    );
    Ok(())
}

/// What makes the benchmark's robot avoid what perception sees with its whole arm.
const AVOIDING: [&str; 3] = [
    "controller.kind=cartesian_impedance",
    "controller.avoidance.strategy=distancing",
    "controller.avoidance.whole_arm=true",
];

/// Whole runs with 1, 2 and 3 cameras, each read by perception for whole-arm distancing
/// and fused: the scene's first camera, turned about the robot's base by 120° for each
/// one added (docs/perception.md, "Several cameras").
fn several_cameras(args: &BenchRequest, say: &mut dyn FnMut(String)) -> Result<(), String> {
    let avoiding: Vec<String> = AVOIDING.map(String::from).to_vec();
    let base = crate::load_scene(&args.scene, &avoiding)?;
    let first = base
        .cameras
        .first()
        .ok_or("the scene has no [[camera]]")?
        .clone();
    let axis = base.robot.model.base_pose.translation.vector;
    tell!(
        say,
        "whole runs of {} s with perception on every camera, fused (× real time; ms per frame \
         and camera, developed beside the loop):",
        args.seconds
    );
    for n in 1..=3usize {
        let mut scene = base.clone();
        scene.ticks = Scene::ticks_for(args.seconds, scene.step)?;
        scene.cameras = (0..n)
            .map(|k| {
                let turn = workcell_model::Pose::from_parts(
                    nalgebra::Translation3::new(axis.x, axis.y, 0.0),
                    nalgebra::Rotation3::from_axis_angle(
                        &nalgebra::Vector3::z_axis(),
                        k as f64 * std::f64::consts::TAU / 3.0,
                    ),
                ) * workcell_model::Pose::translation(-axis.x, -axis.y, 0.0);
                let mut camera = first.clone();
                camera.name = format!("{}_{k}", first.name);
                camera.pose = turn * first.pose;
                camera.believed_pose = turn * first.believed_pose;
                camera
            })
            .collect();
        scene.perception.cameras = (0..n).collect();
        let start = Instant::now();
        let metrics = run_scene(&scene).map_err(|e| e.to_string())?;
        let factor = metrics.sim_time_s / start.elapsed().as_secs_f64();
        let ms = |us: Option<f64>| us.map_or("-".to_string(), |us| format!("{:.2}", us / 1e3));
        tell!(
            say,
            "  {n} camera{:<2} {factor:>6.2}   sensor {:>6}   perception {:>6}   fusion {:>6}",
            if n == 1 { "" } else { "s" },
            ms(metrics.timing_us.sensor_frame),
            ms(metrics.timing_us.perception_frame),
            ms(metrics.timing_us.fusion),
        );
    }
    Ok(())
}
