//! `workcell bench-sensor`: how long one camera frame of a scene takes, against a plain
//! per-pixel ray cast through the physics engine.

use std::path::PathBuf;

use clap::Args;
use workcell_sensor::{CameraModel, DepthSensor, Frame, render_ideal_into};

#[derive(Debug, Args)]
pub struct BenchSensorArgs {
    /// The scene file (TOML); its first camera is measured.
    #[arg(default_value = "scenes/bench_workcell.toml")]
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Also write the noisy depth image as a 16-bit PNG (millimetres).
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// Median wall time of `frames` runs of `f`, in milliseconds.
fn median_ms(frames: u32, f: impl FnMut()) -> f64 {
    crate::bench::median_s(frames, f) * 1e3
}

pub fn run(args: &BenchSensorArgs) -> Result<(), String> {
    let (scene, sim) = crate::bench::cell_with_camera(&args.scene)?;
    let camera_settings = &scene.cameras[0];
    let snapshot = sim.snapshot();
    let camera = CameraModel::from_scene(camera_settings);
    let origin = camera.pose * nalgebra::Point3::origin();
    let sensor = DepthSensor::from_scene(camera_settings, scene.seed, 0);
    let (one, two) = (crate::bench::pool(1)?, crate::bench::pool(2)?);
    let mut frame = Frame::default();

    let baseline = median_ms(args.frames, || {
        for v in 0..camera.height() {
            for u in 0..camera.width() {
                let direction = camera.pose.rotation * camera.ray(u, v);
                std::hint::black_box(sim.cast_ray(&origin, &direction, 100.0));
            }
        }
    });
    let mut ideal = [0.0; 2];
    let mut noisy = [0.0; 2];
    for (k, threads) in [&one, &two].into_iter().enumerate() {
        ideal[k] = threads.install(|| {
            median_ms(args.frames, || {
                render_ideal_into(&camera, &snapshot, true, &mut frame)
            })
        });
        let mut index = 0;
        noisy[k] = threads.install(|| {
            median_ms(args.frames, || {
                index += 1;
                sensor.capture_into(&snapshot, index, &mut frame);
            })
        });
    }
    say!(
        "scene \"{}\", camera {} ({}x{}), {} shapes",
        scene.name,
        camera_settings.name,
        camera.width(),
        camera.height(),
        snapshot.shapes.len()
    );
    say!("median of {} frames, ms per frame:", args.frames);
    say!(
        "  {:<44} {baseline:>8.2}",
        "baseline: engine ray cast per pixel, 1 thread"
    );
    for (name, times) in [("ideal", ideal), ("with the scene's noise", noisy)] {
        for (threads, ms) in [1, 2].iter().zip(times) {
            let label = format!(
                "{name}, {threads} thread{}",
                if *threads == 1 { "" } else { "s" }
            );
            say!("  {label:<44} {ms:>8.2}");
        }
    }
    if let Some(path) = &args.png {
        if !sensor.capture_into(&snapshot, 0, &mut frame) {
            render_ideal_into(&camera, &snapshot, true, &mut frame);
        }
        let png = frame.depth_png().map_err(|e| format!("depth image: {e}"))?;
        std::fs::write(path, png).map_err(|e| format!("{}: {e}", path.display()))?;
        say!("depth image written to {}", path.display());
    }
    Ok(())
}
