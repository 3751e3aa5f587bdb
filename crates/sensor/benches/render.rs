//! One frame of the benchmark cell (scenes/bench_workcell.toml): a per-pixel ray cast
//! through the physics engine's BVH as the baseline, and the project's renderer, ideal and
//! with every noise effect, on one and two threads.

#[path = "../tests/common/bench_cell.rs"]
mod bench_cell;

use criterion::{Criterion, criterion_group, criterion_main};
use workcell_scene::NoiseSettings;
use workcell_sensor::{DepthSensor, Frame, render_ideal_into};

fn bench(c: &mut Criterion) {
    let (sim, camera) = bench_cell::bench_cell();
    let snapshot = sim.snapshot();
    let origin = camera.pose * nalgebra::Point3::origin();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a two-thread pool");

    c.bench_function("frame/baseline: engine ray cast per pixel", |b| {
        b.iter(|| {
            let mut hits = 0usize;
            for v in 0..camera.height() {
                for u in 0..camera.width() {
                    let d = camera.pose.rotation * camera.ray(u, v);
                    hits += usize::from(sim.cast_ray(&origin, &d, 100.0).is_some());
                }
            }
            hits
        })
    });
    // A camera in a run renders into the same frame every time.
    let mut frame = Frame::default();
    c.bench_function("frame/ideal, 1 thread", |b| {
        b.iter(|| render_ideal_into(&camera, &snapshot, false, &mut frame))
    });
    c.bench_function("frame/ideal, 2 threads", |b| {
        b.iter(|| two.install(|| render_ideal_into(&camera, &snapshot, true, &mut frame)))
    });
    let full = NoiseSettings {
        edge_filter: true,
        pixel_dropout: 0.01,
        offset_m: 0.01,
        ..NoiseSettings::default()
    };
    let mut sensor = DepthSensor {
        camera: camera.clone(),
        noise: full,
        seed: 1,
        parallel: false,
    };
    c.bench_function("frame/full noise, 1 thread", |b| {
        b.iter(|| sensor.capture_into(&snapshot, 3, &mut frame))
    });
    sensor.parallel = true;
    c.bench_function("frame/full noise, 2 threads", |b| {
        b.iter(|| two.install(|| sensor.capture_into(&snapshot, 3, &mut frame)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
