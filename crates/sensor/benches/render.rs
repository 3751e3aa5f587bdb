//! One frame of the benchmark cell (scenes/bench_workcell.toml): a per-pixel ray cast
//! through the physics engine's BVH as the baseline, and the project's renderer, ideal and
//! with every noise effect, on one and two threads.

use criterion::{Criterion, criterion_group, criterion_main};
use workcell_scene::{NoiseSettings, load_scene};
use workcell_sensor::{CameraModel, DepthSensor, render_ideal};
use workcell_sim::Simulation;

fn bench(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench_workcell.toml"
    );
    let scene = load_scene(path).expect("the benchmark scene loads");
    let mut sim = Simulation::new(&scene);
    let model = scene.robot.model.clone();
    let mut data = workcell_model::Data::new(&model);
    let mut tau = nalgebra::DVector::zeros(model.dof());
    model.gravity_torques(&mut data, sim.q(), &mut tau);
    sim.step(&tau).unwrap();
    let snapshot = sim.snapshot();
    let camera = CameraModel::from_scene(&scene.cameras[0]);
    let origin = camera.pose * nalgebra::Point3::origin();
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };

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
    c.bench_function("frame/ideal, 1 thread", |b| {
        b.iter(|| render_ideal(&camera, &snapshot, false))
    });
    let two = pool(2);
    c.bench_function("frame/ideal, 2 threads", |b| {
        b.iter(|| two.install(|| render_ideal(&camera, &snapshot, true)))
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
        b.iter(|| sensor.capture(&snapshot, 3))
    });
    sensor.parallel = true;
    c.bench_function("frame/full noise, 2 threads", |b| {
        b.iter(|| two.install(|| sensor.capture(&snapshot, 3)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
