//! Falsification (docs/falsification.md): a search of a family's parameters for the draw
//! that breaks a method, beside a baseline search on the same budget; its evaluations in
//! Parquet, the best counterexamples as scene files, the progress plot and `falsify.md`.

mod evaluate;
mod region;
mod request;
mod robustness;
mod write;

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use workcell_study::{Family, Sampler, Search, SearchSettings};

use super::{make_dirs, method_named, pool};
use evaluate::evaluate;

pub use evaluate::Evaluation;
pub use region::{failing_region, first_failure, running_best};
pub use request::{FalsifyDone, FalsifyRequest};
pub use robustness::{resolved, robustness};

/// Runs the search of `request` on `family`, with a progress bar on stderr, and writes its
/// outputs.
pub fn falsify(family: &Family, request: &FalsifyRequest) -> Result<FalsifyDone, String> {
    let method = method_named(family, &request.method, "--method")?;
    let space = family.space();
    if space.dimensions.is_empty() {
        return Err(format!(
            "{}: the family varies nothing (no [[vary]] or [[approach]]) to search",
            family.source.display()
        ));
    }
    let out = request.out.clone().unwrap_or_else(|| {
        PathBuf::from("out/falsify").join(format!("{}_{}", family.name, method.name))
    });
    make_dirs([
        out.as_path(),
        out.join("counterexamples").as_path(),
        out.join("plots").as_path(),
    ])?;
    let (pool, jobs) = pool(request.jobs)?;
    let samplers: Vec<Sampler> = std::iter::once(request.sampler)
        .chain(request.baseline.filter(|b| *b != request.sampler))
        .collect();
    eprintln!(
        "falsify {} / {}: {} dimensions, {} runs per sampler ({}), batches of {}, {jobs} at a \
         time, robustness {}, into {}",
        family.name,
        method.name,
        space.dimensions.len(),
        request.budget,
        samplers
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        request.batch,
        family.robustness.as_str(),
        out.display()
    );
    let bar = ProgressBar::new(request.budget * samplers.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {msg}, ETA {eta}")
            .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let mut evaluations: Vec<Evaluation> = Vec::new();
    for &sampler in &samplers {
        let mut settings = SearchSettings::new(sampler, request.budget as usize, request.seed);
        settings.batch = request.batch as usize;
        let mut search = Search::new(space.clone(), settings);
        let mut best = f64::INFINITY;
        loop {
            let points = search.ask();
            if points.is_empty() {
                break;
            }
            let generation = search.generation();
            let first = evaluations.iter().filter(|e| e.sampler == sampler).count() as u64;
            let batch: Vec<Evaluation> = pool.install(|| {
                points
                    .par_iter()
                    .enumerate()
                    .map(|(k, point)| {
                        let index = first + k as u64;
                        evaluate(family, method, sampler, (index, generation), point)
                    })
                    .collect()
            });
            let robustness: Vec<f64> = batch
                .iter()
                .map(|e| e.robustness.unwrap_or(f64::NAN))
                .collect();
            search.tell(&points, &robustness);
            for r in robustness.iter().filter(|r| !r.is_nan()) {
                best = best.min(*r);
            }
            bar.inc(batch.len() as u64);
            bar.set_message(format!("{}: best {best:.4}", sampler.as_str()));
            evaluations.extend(batch);
        }
    }
    bar.finish_and_clear();
    let searched = write::Searched {
        family,
        method,
        request,
        space: &space,
        samplers: &samplers,
        evaluations: &evaluations,
        out: &out,
        wall_s: started.elapsed().as_secs_f64(),
        jobs,
    };
    searched.write()
}
