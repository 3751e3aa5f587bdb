//! What both benchmarks time with: medians of repeated runs, thread pools, the machine's
//! vector units, a physics step, a whole run, and a cell with its camera.

use std::path::Path;
use std::time::{Duration, Instant};

use nalgebra::DVector;
use workcell_run::run_scene;
use workcell_scene::Scene;
use workcell_sim::Simulation;

/// A line for the user, formatted.
macro_rules! tell {
    ($say:expr, $($arg:tt)*) => {
        $say(format!($($arg)*))
    };
}
pub(crate) use tell;

/// Median wall time of `rounds` runs of `f` (s).
pub(super) fn median_s(rounds: u32, mut f: impl FnMut()) -> f64 {
    let [seconds] = medians_in_turn_s(rounds, [&mut f]);
    seconds
}

/// Median wall times (s) of `rounds` runs of each of `f`, one of each in turn, so that all
/// meet the same load on the machine.
pub(super) fn medians_in_turn_s<const N: usize>(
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

pub(super) fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// The CPU's vector extensions the program could use here.
pub(super) fn vector_units() -> String {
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
pub(super) fn step_us(scene: &Scene) -> Result<f64, String> {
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
pub(super) fn whole_run(scene: &Scene) -> Result<f64, String> {
    let start = Instant::now();
    let metrics = run_scene(scene).map_err(|e| e.to_string())?;
    Ok(metrics.sim_time_s / start.elapsed().as_secs_f64())
}

/// The scene at `path`, which must have a camera to time, and its world after one step
/// under gravity compensation (which puts every collider in the engine's tree).
pub(super) fn cell_with_camera(
    path: &Path,
    settings: &[String],
) -> Result<(Scene, Simulation), String> {
    let scene = crate::load_scene(path, settings)?;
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
