//! `workcell bench`: one run that measures what sets the simulator's pace on this machine
//! (the camera frame, the physics step, whole runs, two runs side by side), so that
//! machines and commits can be compared (README, "Benchmarks").

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use nalgebra::DVector;
use workcell_app::run::run_scene;
use workcell_scene::Scene;
use workcell_sensor::{CameraModel, DepthSensor, Frame, render_ideal_into};
use workcell_sim::Simulation;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scene file (TOML) measured; its first camera is the one timed.
    #[arg(default_value = "scenes/bench_workcell.toml")]
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Simulated seconds of each whole run.
    #[arg(long, default_value_t = 2.0, value_parser = positive_seconds)]
    pub seconds: f64,
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!("{text:?} is not a number of seconds in (0, 3600]")),
    }
}

/// Median wall time of `rounds` runs of `f` (s).
pub(crate) fn median_s(rounds: u32, mut f: impl FnMut()) -> f64 {
    let [seconds] = medians_in_turn_s(rounds, [&mut f]);
    seconds
}

/// Median wall times (s) of `rounds` runs of each of `f`, one of each in turn, so that all
/// meet the same load on the machine.
pub(crate) fn medians_in_turn_s<const N: usize>(
    rounds: u32,
    mut f: [&mut dyn FnMut(); N],
) -> [f64; N] {
    let mut times = [(); N].map(|_| Vec::with_capacity(rounds as usize));
    for _ in 0..rounds {
        for (f, times) in f.iter_mut().zip(&mut times) {
            let start = Instant::now();
            f();
            times.push(start.elapsed());
        }
    }
    times.map(|mut t: Vec<Duration>| {
        t.sort();
        t[t.len() / 2].as_secs_f64()
    })
}

pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// The CPU's vector extensions the program could use here.
fn vector_units() -> String {
    #[cfg(target_arch = "x86_64")]
    {
        let mut found = Vec::new();
        if std::arch::is_x86_feature_detected!("avx2") {
            found.push("AVX2");
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            found.push("AVX-512");
        }
        if found.is_empty() {
            "SSE2".to_string()
        } else {
            found.join(", ")
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        std::env::consts::ARCH.to_string()
    }
}

/// Microseconds per physics step of `scene` held by gravity compensation: the median of
/// rounds of 500 steps.
fn step_us(scene: &Scene) -> Result<f64, String> {
    let model = &scene.robot.model;
    let mut sim = Simulation::new(scene);
    let mut data = workcell_model::Data::new(model);
    let mut tau = DVector::zeros(model.dof());
    let mut failure = None;
    let seconds = median_s(7, || {
        for _ in 0..500 {
            model.gravity_torques(&mut data, sim.q(), &mut tau);
            if let Err(e) = sim.step(&tau) {
                failure.get_or_insert(e.to_string());
            }
        }
    });
    match failure {
        Some(e) => Err(format!("physics step: {e}")),
        None => Ok(seconds / 500.0 * 1e6),
    }
}

/// Simulated seconds per wall second of a whole run of `scene`, without recording.
fn whole_run(scene: &Scene) -> Result<f64, String> {
    let start = Instant::now();
    let metrics = run_scene(scene, None).map_err(|e| e.to_string())?;
    Ok(metrics.sim_time_s / start.elapsed().as_secs_f64())
}

/// The scene at `path`, which must have a camera to time, and its world after one step
/// under gravity compensation (which puts every collider in the engine's tree).
pub(crate) fn cell_with_camera(
    path: &Path,
    settings: &[String],
) -> Result<(Scene, Simulation), String> {
    let scene = crate::check::load(path, settings)?;
    if scene.cameras.is_empty() {
        return Err(format!(
            "{}: the scene has no [[camera]] to measure",
            path.display()
        ));
    }
    let mut sim = Simulation::new(&scene);
    let model = &scene.robot.model;
    let mut tau = DVector::zeros(model.dof());
    model.gravity_torques(&mut workcell_model::Data::new(model), sim.q(), &mut tau);
    sim.step(&tau).map_err(|e| e.to_string())?;
    Ok((scene, sim))
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let (scene, sim) = cell_with_camera(&args.scene, &[])?;
    let camera_settings = &scene.cameras[0];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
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
    say!(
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
        say!(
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
    say!(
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
    say!(
        "whole runs of {} s, no recording (× real time):",
        args.seconds
    );
    say!(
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
    say!(
        "  two single-threaded runs side by side: {:.1} + {:.1} = {:.1} simulated s per wall s",
        side_by_side[0],
        side_by_side[1],
        side_by_side.iter().sum::<f64>()
    );
    several_cameras(args)
}

/// Whole runs with 1, 2 and 3 cameras, each read by perception for whole-arm distancing
/// and fused: the scene's first camera, turned about the robot's base by 120° for each
/// one added (docs/perception.md, "Several cameras").
fn several_cameras(args: &BenchArgs) -> Result<(), String> {
    let avoiding: Vec<String> = [
        "controller.kind=cartesian_impedance",
        "controller.avoidance.strategy=distancing",
        "controller.avoidance.whole_arm=true",
    ]
    .map(String::from)
    .to_vec();
    let base = crate::check::load(&args.scene, &avoiding)?;
    let first = base
        .cameras
        .first()
        .ok_or("the scene has no [[camera]]")?
        .clone();
    let axis = base.robot.model.base_pose.translation.vector;
    say!(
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
        let metrics = run_scene(&scene, None).map_err(|e| e.to_string())?;
        let factor = metrics.sim_time_s / start.elapsed().as_secs_f64();
        let ms = |us: Option<f64>| us.map_or("-".to_string(), |us| format!("{:.2}", us / 1e3));
        say!(
            "  {n} camera{:<2} {factor:>6.2}   sensor {:>6}   perception {:>6}   fusion {:>6}",
            if n == 1 { "" } else { "s" },
            ms(metrics.timing_us.sensor_frame),
            ms(metrics.timing_us.perception_frame),
            ms(metrics.timing_us.fusion),
        );
    }
    Ok(())
}
