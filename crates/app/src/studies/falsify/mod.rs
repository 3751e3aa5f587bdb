//! Falsification (docs/falsification.md): a search of a family's parameters for the draw
//! that breaks a method, beside a baseline search on the same budget; its evaluations in
//! Parquet, the best counterexamples as scene files, the progress plot and `falsify.md`.

mod evaluate;
mod parts;
mod region;
mod request;
mod robustness;
mod write;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use workcell_study::{Family, Method, Point, Sampler, Search, SearchSettings, Space};

use super::manifest::Manifest;
use super::sweep::claim;
use super::{make_dirs, method_named, pool};
use evaluate::evaluate;

pub use evaluate::Evaluation;
pub use region::{failing_region, first_failure, running_best};
pub use request::{FalsifyDone, FalsifyRequest};
pub use robustness::{resolved, robustness};

/// Runs the search of `request` on `family`, with a progress bar on stderr, and writes its
/// outputs: each batch's evaluations as a part as soon as it is done, so that a search
/// stopped (by `stop`, set on Ctrl-C, or by a kill) keeps every batch it finished and
/// `--resume` continues it to the same end as one that ran through.
pub fn falsify(
    family: &Family,
    request: &FalsifyRequest,
    stop: &AtomicBool,
) -> Result<FalsifyDone, String> {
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
    make_dirs([out.as_path()])?;
    claim(&out, &Manifest::new("falsify", family, request.settings()))?;
    let done = parts::read(&out, family)?;
    if !done.is_empty() && !request.resume {
        return Err(format!(
            "{} already holds {} evaluations of this search: add --resume to continue it, or \
             give another --out",
            out.display(),
            done.len()
        ));
    }
    make_dirs([
        out.join("counterexamples").as_path(),
        out.join("plots").as_path(),
    ])?;
    let (pool, jobs) = pool(request.jobs)?;
    let samplers: Vec<Sampler> = std::iter::once(request.sampler)
        .chain(request.baseline.filter(|b| *b != request.sampler))
        .collect();
    eprintln!(
        "falsify {} / {}: {} dimensions, {} runs per sampler ({}), batches of {}, {jobs} at a \
         time, robustness {}, into {}{}",
        family.name,
        method.name,
        space.dimensions.len(),
        request.budget,
        (samplers.iter())
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        request.batch,
        family.robustness.as_str(),
        out.display(),
        if done.is_empty() {
            String::new()
        } else {
            format!(" ({} evaluations done)", done.len())
        }
    );
    let bar = ProgressBar::new(request.budget * samplers.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {msg}, ETA {eta}")
            .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let searching = Searching {
        family,
        method,
        request,
        space: &space,
        pool: &pool,
        out: &out,
        stop,
        bar: &bar,
    };
    let (evaluations, stopped) = searching.run(&samplers, done)?;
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
        stopped,
    };
    searched.write()
}

/// A search under way.
struct Searching<'a> {
    family: &'a Family,
    method: &'a Method,
    request: &'a FalsifyRequest,
    space: &'a Space,
    pool: &'a rayon::ThreadPool,
    out: &'a std::path::Path,
    stop: &'a AtomicBool,
    bar: &'a ProgressBar,
}

impl Searching<'_> {
    /// Every sampler's search in turn, from the evaluations `done` before; the evaluations,
    /// and whether `stop` ended the search early.
    fn run(
        &self,
        samplers: &[Sampler],
        mut done: Vec<Evaluation>,
    ) -> Result<(Vec<Evaluation>, bool), String> {
        let request = self.request;
        let mut evaluations: Vec<Evaluation> = Vec::new();
        for &sampler in samplers {
            let mut settings = SearchSettings::new(sampler, request.budget as usize, request.seed);
            settings.batch = request.batch as usize;
            let mut search = Search::new(self.space.clone(), settings);
            let mut best = f64::INFINITY;
            loop {
                let points = search.ask();
                if points.is_empty() {
                    break;
                }
                let generation = search.generation();
                let first = evaluations.iter().filter(|e| e.sampler == sampler).count() as u64;
                // A batch done before is taken back as it was (its points are the same: the
                // search is seeded), a new one is run and written at once.
                let batch = match replayed(&mut done, sampler, first, &points)? {
                    Some(batch) => batch,
                    None if self.stop.load(Ordering::SeqCst) => return Ok((evaluations, true)),
                    None => match self.batch(sampler, first, generation, &points)? {
                        Some(batch) => batch,
                        None => return Ok((evaluations, true)),
                    },
                };
                let robustness: Vec<f64> = (batch.iter())
                    .map(|e| e.robustness.unwrap_or(f64::NAN))
                    .collect();
                search.tell(&points, &robustness);
                for r in robustness.iter().filter(|r| !r.is_nan()) {
                    best = best.min(*r);
                }
                self.bar.inc(batch.len() as u64);
                self.bar
                    .set_message(format!("{}: best {best:.4}", sampler.as_str()));
                evaluations.extend(batch);
            }
        }
        Ok((evaluations, false))
    }

    /// Runs one batch of points in parallel and writes it as a part; `None` when `stop`
    /// was set before every point had run (the batch is dropped: a resumed search runs it
    /// again).
    fn batch(
        &self,
        sampler: Sampler,
        first: u64,
        generation: u64,
        points: &[Point],
    ) -> Result<Option<Vec<Evaluation>>, String> {
        let (family, method) = (self.family, self.method);
        let batch: Vec<Option<Evaluation>> = self.pool.install(|| {
            (points.par_iter().enumerate())
                .map(|(k, point)| {
                    let index = first + k as u64;
                    (!self.stop.load(Ordering::SeqCst))
                        .then(|| evaluate(family, method, sampler, (index, generation), point))
                })
                .collect()
        });
        let Some(batch) = batch.into_iter().collect::<Option<Vec<Evaluation>>>() else {
            return Ok(None);
        };
        parts::write(self.out, family, self.space, &batch)?;
        Ok(Some(batch))
    }
}

/// The evaluations of `sampler` from `first` on that `done` holds for `points`, taken out of
/// it; `None` when it holds none. A stored batch whose points differ is not this search's.
fn replayed(
    done: &mut Vec<Evaluation>,
    sampler: Sampler,
    first: u64,
    points: &[Point],
) -> Result<Option<Vec<Evaluation>>, String> {
    let wanted = first..first + points.len() as u64;
    let (mut batch, rest): (Vec<Evaluation>, Vec<Evaluation>) = std::mem::take(done)
        .into_iter()
        .partition(|e| e.sampler == sampler && wanted.contains(&e.index));
    *done = rest;
    if batch.is_empty() {
        return Ok(None);
    }
    batch.sort_by_key(|e| e.index);
    let same = batch.len() == points.len()
        && batch.iter().zip(points).all(|(e, p)| {
            e.point.len() == p.len()
                && e.point
                    .iter()
                    .zip(p)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        });
    if !same {
        return Err(format!(
            "the stored evaluations {}-{} of the {} search are not the points this search \
             asks for: the folder is not this search's",
            wanted.start + 1,
            wanted.end,
            sampler.as_str()
        ));
    }
    Ok(Some(batch))
}
