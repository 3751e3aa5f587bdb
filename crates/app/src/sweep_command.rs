//! `workcell sweep`: every (draw, method) of a scenario family's shard, run headless in
//! parallel, one row each in Parquet parts (docs/benchmarks.md, "Sweeps").

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use workcell_app::run::run_scene;
use workcell_app::sweep::{self, Row, Shard};
use workcell_study::{Family, load_family};

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The family file (TOML, see docs/benchmarks.md).
    pub family: PathBuf,
    /// Draws 0..RUNS, instead of the family's `runs`.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub runs: Option<u64>,
    /// The methods to run, by name, comma-separated (default: every method of the family).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Runs at a time (default: the machine's cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// The folder for the table's parts (default `out/sweeps/<family name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// This process's share, `i/n`: the draws whose index leaves i when divided by n
    /// (default: a Slurm job array's or a Kubernetes Indexed Job's task, else everything).
    #[arg(long)]
    pub shard: Option<String>,
    /// The shard count of a Kubernetes Indexed Job (its completions), when
    /// `JOB_COMPLETION_INDEX` gives the shard.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub shard_count: Option<u64>,
    /// Continue a sweep: skip the rows the folder's parts already hold.
    #[arg(long)]
    pub resume: bool,
    /// Also write each run's full metrics as JSON, to `<out>/metrics/`.
    #[arg(long)]
    pub metrics_json: bool,
    /// Write a part after this many rows (or 30 s after the last part, whichever comes
    /// first): a job killed mid-sweep loses at most the rows since.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub part_rows: u64,
}

/// A part is written at the latest this long after the last one.
const PART_INTERVAL: Duration = Duration::from_secs(30);

pub fn run(args: &SweepArgs) -> Result<(), String> {
    let family = load_family(&args.family).map_err(|e| e.to_string())?;
    let methods = chosen_methods(&family, &args.methods)?;
    let shard = match &args.shard {
        Some(text) => Shard::parse(text)?,
        None => Shard::from_environment(|name| std::env::var(name).ok(), args.shard_count)?
            .unwrap_or(Shard::WHOLE),
    };
    let runs = args.runs.unwrap_or(family.runs);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/sweeps").join(&family.name));
    std::fs::create_dir_all(&out)
        .map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    if args.metrics_json {
        std::fs::create_dir_all(out.join("metrics"))
            .map_err(|e| format!("cannot create {}: {e}", out.join("metrics").display()))?;
    }
    let stem = shard.stem(&family.name);
    let done = sweep::rows_done(&out, &stem)?;
    if !done.is_empty() && !args.resume {
        return Err(format!(
            "{} already holds {} rows of {stem}: add --resume to continue that sweep, or give \
             another --out",
            out.display(),
            done.len()
        ));
    }
    let todo: Vec<(u64, &str)> = (0..runs)
        .filter(|&run| shard.owns(run))
        .flat_map(|run| methods.iter().map(move |m| (run, m.as_str())))
        .filter(|(run, m)| !done.contains(&(*run, m.to_string())))
        .collect();
    let mut part = sweep::parts(&out, &stem)?.len();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.map_or(cores, |j| j as usize);
    eprintln!(
        "sweep {}: shard {}/{}, {} draws x {} methods, {} rows to run ({} done), {jobs} at a time, into {}",
        family.name,
        shard.index,
        shard.count,
        (0..runs).filter(|&r| shard.owns(r)).count(),
        methods.len(),
        todo.len(),
        done.len(),
        out.display()
    );
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} rows, {msg}, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    let started = Instant::now();
    let (sender, receiver) = mpsc::channel::<Row>();
    let (mut failures, mut written, mut simulated) = (0u64, 0u64, 0.0);
    let mut pending: Vec<Row> = Vec::new();
    let mut last_part = Instant::now();
    let write = |rows: &mut Vec<Row>, part: &mut usize| -> Result<(), String> {
        if rows.is_empty() {
            return Ok(());
        }
        rows.sort_by(|a, b| (a.run, &a.method).cmp(&(b.run, &b.method)));
        let batch = sweep::batch(&family, rows)?;
        sweep::write_part(&out, &stem, *part, &batch)?;
        *part += 1;
        rows.clear();
        Ok(())
    };
    let outcome = std::thread::scope(|scope| -> Result<(), String> {
        let family = &family;
        let (out, metrics_json) = (&out, args.metrics_json);
        scope.spawn(move || {
            pool.install(|| {
                todo.par_iter()
                    .for_each_with(sender, |sender, &(run, method)| {
                        let row = run_row(family, run, method, metrics_json.then_some(out));
                        // The receiver only goes away on an error, after which rows are moot.
                        let _ = sender.send(row);
                    });
            });
        });
        for row in receiver {
            failures += u64::from(row.failed());
            simulated += row.sim_time_s;
            written += 1;
            bar.set_message(format!("{failures} failed"));
            bar.inc(1);
            pending.push(row);
            if pending.len() as u64 >= args.part_rows || last_part.elapsed() >= PART_INTERVAL {
                write(&mut pending, &mut part)?;
                last_part = Instant::now();
            }
        }
        write(&mut pending, &mut part)
    });
    bar.finish_and_clear();
    outcome?;
    let wall = started.elapsed().as_secs_f64();
    println!(
        "sweep {}: {written} rows in {wall:.1} s ({failures} failed: an error, a contact or a \
         failed [[expect]]), {:.0} runs per hour, {:.1} simulated s per wall s on {jobs} \
         thread{}; table: {}/{stem}.part-*.parquet",
        family.name,
        written as f64 / wall.max(1e-9) * 3600.0,
        simulated / wall.max(1e-9),
        if jobs == 1 { "" } else { "s" },
        out.display()
    );
    Ok(())
}

fn chosen_methods(family: &Family, names: &[String]) -> Result<Vec<String>, String> {
    if names.is_empty() {
        return Ok(family.methods.iter().map(|m| m.name.clone()).collect());
    }
    let known: Vec<&str> = family.methods.iter().map(|m| m.name.as_str()).collect();
    for name in names {
        if family.method(name).is_none() {
            return Err(format!(
                "--methods: {} has no method \"{name}\" (it has: {})",
                family.source.display(),
                known.join(", ")
            ));
        }
    }
    Ok(names.to_vec())
}

/// One row: the draw's scene under the method, run headless.
fn run_row(family: &Family, run: u64, method: &str, metrics_to: Option<&PathBuf>) -> Row {
    let draw = family.draw(run);
    let method_settings = family.method(method).expect("chosen from the family");
    let scene = match family.scene_of(&draw, method_settings) {
        Ok(scene) => scene,
        Err(errors) => return Row::of_error(&draw, method, errors.to_string()),
    };
    match run_scene(&scene, None) {
        Ok(metrics) => {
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
        Err(error) => Row::of_error(&draw, method, error.to_string()),
    }
}
