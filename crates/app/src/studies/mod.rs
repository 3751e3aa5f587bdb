//! Studies over many runs (docs/benchmarks.md, docs/falsification.md): sweeps of a
//! scenario family, shard by shard, into one [`table`]; reports of a sweep's table; and
//! searches for the draw that breaks a method. Every PNG they draw is in [`plot`].

pub mod falsify;
pub mod manifest;
pub mod plot;
pub mod report;
pub mod shard;
pub mod stats;
pub mod sweep;
pub mod table;

use std::path::Path;

use workcell_run::{Metrics, run_scene};
use workcell_scene::Scene;
use workcell_study::{Draw, Family, Method};

/// Runs `draw` of `family` under `method`, headless: its scene and metrics, or why there
/// are none (the scene does not load, or the run failed).
pub fn run_draw(family: &Family, draw: &Draw, method: &Method) -> Result<(Scene, Metrics), String> {
    let scene = family
        .scene_of(draw, method)
        .map_err(|errors| errors.to_string())?;
    let metrics = run_scene(&scene).map_err(|error| error.to_string())?;
    Ok((scene, metrics))
}

/// Makes the folders `dirs`, each named in the error when it cannot be made.
pub fn make_dirs<'p>(dirs: impl IntoIterator<Item = &'p Path>) -> Result<(), String> {
    for dir in dirs {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create the output folder {}: {e}", dir.display()))?;
    }
    Ok(())
}

/// Writes `text` to the file `path`.
pub fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The worker threads of a study: `jobs` of them, or one per core.
pub fn pool(jobs: Option<u64>) -> Result<(rayon::ThreadPool, usize), String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = jobs.map_or(cores, |j| j as usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    Ok((pool, jobs))
}

/// The family method called `name`, or an error naming `option` and the methods it has.
pub fn method_named<'f>(
    family: &'f Family,
    name: &str,
    option: &str,
) -> Result<&'f Method, String> {
    family.method(name).ok_or_else(|| {
        let known: Vec<&str> = family.methods.iter().map(|m| m.name.as_str()).collect();
        format!(
            "{option}: {} has no method \"{name}\" (it has: {})",
            family.source.display(),
            known.join(", ")
        )
    })
}
