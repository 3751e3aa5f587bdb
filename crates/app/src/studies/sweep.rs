//! Sweeps of a scenario family (docs/benchmarks.md, "Sweeps"): every (draw, method) row of
//! a shard, run headless in parallel, written as Parquet parts that a killed sweep resumes
//! from.
//!
//! A shard's rows are written as numbered part files, each complete when it appears (it is
//! written beside and renamed into place), so a sweep stopped at any moment leaves whole
//! rows only, and a resumed sweep skips the rows its parts hold.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use workcell_study::Family;

use super::manifest::Manifest;
use super::shard::Shard;
use super::table::{Row, batch, next_part, parts, read_batches, rows_of, write_part};
use super::{make_dirs, method_named, pool, run_draw};

/// A sweep to run.
#[derive(Debug, Clone)]
pub struct SweepRequest {
    /// Draws `0..runs`.
    pub runs: u64,
    /// The methods to run (every method of the family when empty).
    pub methods: Vec<String>,
    /// Runs at a time (`None`: the machine's cores).
    pub jobs: Option<u64>,
    /// The folder for the table's parts.
    pub out: PathBuf,
    pub shard: Shard,
    /// Skip the rows the folder's parts already hold (else such rows are an error).
    pub resume: bool,
    /// Also write each run's full metrics as JSON, to `<out>/metrics/`.
    pub metrics_json: bool,
    /// Write a part after this many rows (or [`PART_INTERVAL`] after the last part).
    pub part_rows: u64,
}

/// A part is written at the latest this long after the last one.
pub const PART_INTERVAL: Duration = Duration::from_secs(30);

/// What a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepDone {
    pub rows: u64,
    /// Rows that errored, touched or failed an `[[expect]]`.
    pub failures: u64,
    pub wall_s: f64,
    pub simulated_s: f64,
    pub jobs: usize,
    /// Where the parts went: `<out>/<stem>.part-*.parquet`.
    pub stem: String,
}

/// Runs `request`'s shard of `family`, with a progress bar on stderr.
pub fn sweep(family: &Family, request: &SweepRequest) -> Result<SweepDone, String> {
    let methods = chosen_methods(family, &request.methods)?;
    let (shard, out) = (request.shard, &request.out);
    make_dirs([out.as_path()])?;
    let mut settings = serde_json::Map::new();
    settings.insert("shards".into(), shard.count.into());
    claim(out, &Manifest::new("sweep", family, settings))?;
    if request.metrics_json {
        make_dirs([out.join("metrics").as_path()])?;
    }
    let stem = shard.stem(&family.name);
    let done = rows_done(out, &stem)?;
    if !done.is_empty() && !request.resume {
        return Err(format!(
            "{} already holds {} rows of {stem}: add --resume to continue that sweep, or give \
             another --out",
            out.display(),
            done.len()
        ));
    }
    // The rows to run, drawn lazily (a billion draws are never all in memory at once).
    let owned = (0..request.runs).filter(|&run| shard.owns(run));
    let todo = owned
        .flat_map(|run| methods.iter().map(move |m| (run, m.as_str())))
        .filter(|(run, m)| !done.contains(&(*run, m.to_string())));
    let draws = shard.runs_of(request.runs);
    let already = (done.iter())
        .filter(|(run, m)| *run < request.runs && shard.owns(*run) && methods.contains(m))
        .count() as u64;
    let to_run = draws * methods.len() as u64 - already;
    let (pool, jobs) = pool(request.jobs)?;
    eprintln!(
        "sweep {}: shard {}/{}, {draws} draws x {} methods, {to_run} rows to run ({} done), {jobs} at a time, into {}",
        family.name,
        shard.index,
        shard.count,
        methods.len(),
        done.len(),
        out.display()
    );
    let bar = ProgressBar::new(to_run);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} rows, {msg}, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let started = Instant::now();
    let mut parts = Parts {
        family,
        out,
        stem: &stem,
        next: next_part(out, &stem)?,
        pending: Vec::new(),
        last: Instant::now(),
    };
    let (sender, receiver) = mpsc::channel::<Row>();
    let (mut failures, mut written, mut simulated) = (0u64, 0u64, 0.0);
    let metrics_to = request.metrics_json.then_some(out.as_path());
    let outcome = std::thread::scope(|scope| -> Result<(), String> {
        scope.spawn(move || {
            pool.install(|| {
                todo.par_bridge()
                    .for_each_with(sender, |sender, (run, method)| {
                        // The receiver only goes away on an error, after which rows are moot.
                        let _ = sender.send(run_row(family, run, method, metrics_to));
                    });
            });
        });
        for row in receiver {
            failures += u64::from(row.failed());
            simulated += row.sim_time_s;
            written += 1;
            bar.set_message(format!("{failures} failed"));
            bar.inc(1);
            parts.pending.push(row);
            if parts.pending.len() as u64 >= request.part_rows
                || parts.last.elapsed() >= PART_INTERVAL
            {
                parts.write()?;
            }
        }
        parts.write()
    });
    bar.finish_and_clear();
    outcome?;
    Ok(SweepDone {
        rows: written,
        failures,
        wall_s: started.elapsed().as_secs_f64(),
        simulated_s: simulated,
        jobs,
        stem,
    })
}

/// Makes `dir` the folder of the study `manifest` describes: a new folder takes its manifest;
/// one that has a manifest must hold the same study; one with tables but no manifest (an
/// older workcell's) is refused.
pub fn claim(dir: &Path, manifest: &Manifest) -> Result<(), String> {
    match Manifest::read(dir)? {
        Some(found) => match found.refuses(manifest, dir) {
            Some(why) => Err(why),
            None => Ok(()),
        },
        None => {
            let tables = std::fs::read_dir(dir)
                .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
                .filter_map(Result::ok)
                .any(|e| e.path().extension().is_some_and(|x| x == "parquet"));
            if tables {
                return Err(format!(
                    "{} holds tables but no {} (written by an older workcell, or by hand): give \
                     another --out",
                    dir.display(),
                    super::manifest::FILE
                ));
            }
            manifest.write(dir)
        }
    }
}

/// The rows waiting to be written as the sweep's next part.
struct Parts<'a> {
    family: &'a Family,
    out: &'a Path,
    stem: &'a str,
    /// The next part's number.
    next: u64,
    pending: Vec<Row>,
    last: Instant,
}

impl Parts<'_> {
    /// Writes the pending rows, in (run, method) order, as the next part.
    fn write(&mut self) -> Result<(), String> {
        self.last = Instant::now();
        if self.pending.is_empty() {
            return Ok(());
        }
        self.pending
            .sort_by(|a, b| (a.run, &a.method).cmp(&(b.run, &b.method)));
        let batch = batch(self.family, &self.pending)?;
        write_part(self.out, self.stem, self.next, &batch)?;
        self.next += 1;
        self.pending.clear();
        Ok(())
    }
}

/// The methods `names` (every method of `family` when empty), each checked.
fn chosen_methods(family: &Family, names: &[String]) -> Result<Vec<String>, String> {
    if names.is_empty() {
        return Ok(family.methods.iter().map(|m| m.name.clone()).collect());
    }
    for (k, name) in names.iter().enumerate() {
        method_named(family, name, "--methods")?;
        if names[..k].contains(name) {
            return Err(format!(
                "--methods: \"{name}\" is given twice (each method runs once per draw)"
            ));
        }
    }
    Ok(names.to_vec())
}

/// One row: the draw's scene under the method, run headless; its metrics written to
/// `metrics_to/metrics/` when given.
fn run_row(family: &Family, run: u64, method: &str, metrics_to: Option<&Path>) -> Row {
    let draw = family.draw(run);
    let settings = family.method(method).expect("chosen from the family");
    let (scene, metrics) = match run_draw(family, &draw, settings) {
        Ok(ran) => ran,
        Err(error) => return Row::of_error(&draw, method, error),
    };
    if let Some(dir) = metrics_to {
        let path = dir
            .join("metrics")
            .join(format!("{}_{method}_{run}.json", family.name));
        if let Err(e) = std::fs::write(&path, metrics.to_json().to_string()) {
            return Row::of_error(
                &draw,
                method,
                format!("cannot write {}: {e}", path.display()),
            );
        }
    }
    Row::of_run(&draw, method, &scene, &metrics)
}

/// The (run, method) rows the parts of `stem` in `dir` already hold.
pub fn rows_done(dir: &Path, stem: &str) -> Result<BTreeSet<(u64, String)>, String> {
    let mut done = BTreeSet::new();
    for path in parts(dir, stem)? {
        for batch in read_batches(&path)? {
            let read = rows_of(&batch).map_err(|why| format!("{}: {why}", path.display()))?;
            done.extend(read.rows.into_iter().map(|row| (row.run, row.method)));
        }
    }
    Ok(done)
}
