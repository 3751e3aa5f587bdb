//! `workcell bench-sensor`: ms per camera frame of a scene against the engine's per-pixel
//! ray cast; a robot seen as its meshes against its capsules, in turn.

use std::path::PathBuf;

use workcell_sensor::{CameraModel, DepthSensor, Frame, render_ideal_into};

use super::timing::{self, tell};

/// What `workcell bench-sensor` measures.
#[derive(Debug, Clone)]
pub struct SensorBenchRequest {
    /// The scene; its first camera is measured.
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    pub frames: u32,
    /// Also write the noisy depth image as a 16-bit PNG (millimetres) here.
    pub png: Option<PathBuf>,
    /// `--set` settings for the scene.
    pub settings: Vec<String>,
}

/// Median wall times of `frames` runs of each of `f`, run in turn, in milliseconds.
fn median_ms_in_turn<const N: usize>(frames: u32, f: [&mut dyn FnMut(); N]) -> [f64; N] {
    timing::medians_in_turn_s(frames, f).map(|s| s * 1e3)
}

/// Median wall time of `frames` runs of `f`, in milliseconds.
fn median_ms(frames: u32, f: impl FnMut()) -> f64 {
    timing::median_s(frames, f) * 1e3
}

pub fn bench_sensor(args: &SensorBenchRequest, say: &mut dyn FnMut(String)) -> Result<(), String> {
    let (scene, sim) = timing::cell_with_camera(&args.scene, &args.settings)?;
    let camera_settings = &scene.cameras[0];
    let snapshot = sim.snapshot();
    let camera = CameraModel::from_scene(camera_settings);
    let origin = camera.pose * nalgebra::Point3::origin();
    let sensor = DepthSensor::from_scene(camera_settings, scene.seed, 0);
    let pools = [timing::pool(1)?, timing::pool(2)?];
    let mut frame = Frame::default();
    let baseline = median_ms(args.frames, || {
        for v in 0..camera.height() {
            for u in 0..camera.width() {
                let direction = camera.pose.rotation * camera.ray(u, v);
                std::hint::black_box(sim.cast_ray(&origin, &direction, 100.0));
            }
        }
    });
    // A robot seen as its meshes is measured against the same cell with the robot seen as
    // its capsules, a frame of each in turn so that both meet the same load on the machine.
    let capsule_snapshot = if snapshot.meshes.is_empty() {
        None
    } else {
        let mut settings = args.settings.clone();
        settings.push("robot.seen_as=capsules".into());
        let (_, capsule_sim) = timing::cell_with_camera(&args.scene, &settings)?;
        Some(capsule_sim.snapshot())
    };
    let [
        mut ideal_ms,
        mut noisy_ms,
        mut capsules_ideal_ms,
        mut capsules_noisy_ms,
    ] = [[0.0; 2]; 4];
    let mut capsule_frame = Frame::default();
    for (k, threads) in pools.iter().enumerate() {
        [ideal_ms[k], capsules_ideal_ms[k]] = threads.install(|| {
            median_ms_in_turn(
                args.frames,
                [
                    &mut || render_ideal_into(&camera, &snapshot, true, &mut frame),
                    &mut || {
                        if let Some(capsules) = &capsule_snapshot {
                            render_ideal_into(&camera, capsules, true, &mut capsule_frame)
                        }
                    },
                ],
            )
        });
        // Frames 1, 2, …: the same draws for meshes and capsules.
        let (mut meshes_index, mut capsules_index) = (0, 0);
        [noisy_ms[k], capsules_noisy_ms[k]] = threads.install(|| {
            median_ms_in_turn(
                args.frames,
                [
                    &mut || {
                        meshes_index += 1;
                        sensor.capture_into(&snapshot, meshes_index, &mut frame);
                    },
                    &mut || {
                        if let Some(capsules) = &capsule_snapshot {
                            capsules_index += 1;
                            sensor.capture_into(capsules, capsules_index, &mut capsule_frame);
                        }
                    },
                ],
            )
        });
    }

    let triangles: usize = snapshot.meshes.iter().map(|m| m.mesh.triangles.len()).sum();
    tell!(
        say,
        "scene \"{}\", camera {} ({}x{}), {} shapes{}",
        scene.name,
        camera_settings.name,
        camera.width(),
        camera.height(),
        snapshot.shapes.len(),
        if triangles > 0 {
            format!(
                " and {} meshes of {triangles} triangles",
                snapshot.meshes.len()
            )
        } else {
            String::new()
        }
    );
    tell!(say, "median of {} frames, ms per frame:", args.frames);
    tell!(
        say,
        "  {:<44} {baseline:>8.2}",
        "baseline: engine ray cast per pixel, 1 thread"
    );
    let threads = |k: usize| if k == 0 { "1 thread" } else { "2 threads" };
    for (name, times) in [("ideal", ideal_ms), ("with the scene's noise", noisy_ms)] {
        for (k, ms) in times.iter().enumerate() {
            tell!(say, "  {:<44} {ms:>8.2}", format!("{name}, {}", threads(k)));
        }
    }
    if capsule_snapshot.is_some() {
        for (name, capsules, meshes) in [
            ("ideal", capsules_ideal_ms, ideal_ms),
            ("noisy", capsules_noisy_ms, noisy_ms),
        ] {
            for (k, (ms, meshes)) in capsules.iter().zip(meshes).enumerate() {
                tell!(
                    say,
                    "  {:<44} {ms:>8.2}   (meshes: {:.2}x)",
                    format!("{name}, robot as capsules, {}", threads(k)),
                    meshes / ms
                );
            }
        }
    }
    if let Some(path) = &args.png {
        if !sensor.capture_into(&snapshot, 0, &mut frame) {
            render_ideal_into(&camera, &snapshot, true, &mut frame);
        }
        let png = frame.depth_png().map_err(|e| format!("depth image: {e}"))?;
        std::fs::write(path, png).map_err(|e| format!("{}: {e}", path.display()))?;
        tell!(say, "depth image written to {}", path.display());
    }
    Ok(())
}
