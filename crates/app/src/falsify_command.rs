//! `workcell falsify`: a search of a family's parameters for the draw that breaks a method,
//! its evaluations in Parquet, the best counterexamples as scene files and `falsify.md`
//! (docs/falsification.md).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use workcell_app::falsify::{self, Evaluation};
use workcell_app::run::run_scene;
use workcell_app::sweep::{self, Row};
use workcell_study::{
    Family, Method, Point, Robustness, Sampler, Search, SearchSettings, load_family,
};

#[derive(Debug, Args)]
pub struct FalsifyArgs {
    /// The family file (TOML, see docs/benchmarks.md).
    pub family: PathBuf,
    /// The method to break, by name.
    #[arg(long)]
    pub method: String,
    /// Runs the search may make.
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
    pub budget: u64,
    /// How points are proposed: `cross_entropy`, `random` or `halton`.
    #[arg(long, default_value = "cross_entropy", value_parser = parse_sampler)]
    pub sampler: Sampler,
    /// The search it is compared with, on the same budget and seed: `random`, `halton` or
    /// `none`.
    #[arg(long, default_value = "random")]
    pub baseline: String,
    /// Points per batch (a cross-entropy generation).
    #[arg(long, default_value_t = SearchSettings::DEFAULT_BATCH as u64,
          value_parser = clap::value_parser!(u64).range(2..=100_000))]
    pub batch: u64,
    /// The search's seed (the points; every run keeps draw 0's scene seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs at a time (default: the machine's cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// The output folder (default `out/falsify/<family>_<method>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Counterexamples written as scene files.
    #[arg(long, default_value_t = 3)]
    pub best: usize,
}

fn parse_sampler(name: &str) -> Result<Sampler, String> {
    Sampler::named(name)
        .ok_or_else(|| format!("`{name}` is not a sampler: cross_entropy, random or halton"))
}

pub fn run(args: &FalsifyArgs) -> Result<(), String> {
    let family = load_family(&args.family).map_err(|e| e.to_string())?;
    let method = family.method(&args.method).ok_or_else(|| {
        let known: Vec<&str> = family.methods.iter().map(|m| m.name.as_str()).collect();
        format!(
            "--method: {} has no method \"{}\" (it has: {})",
            family.source.display(),
            args.method,
            known.join(", ")
        )
    })?;
    let baseline = match args.baseline.as_str() {
        "none" => None,
        name => Some(parse_sampler(name).map_err(|e| format!("--baseline: {e}, or none"))?),
    };
    let space = family.space();
    if space.dimensions.is_empty() {
        return Err(format!(
            "{}: the family varies nothing (no [[vary]] or [[approach]]) to search",
            family.source.display()
        ));
    }
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out/falsify").join(format!("{}_{}", family.name, method.name))
    });
    for dir in [out.clone(), out.join("counterexamples"), out.join("plots")] {
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create the output folder {}: {e}", dir.display()))?;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = args.jobs.map_or(cores, |j| j as usize);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    let samplers: Vec<Sampler> = std::iter::once(args.sampler)
        .chain(baseline.filter(|b| *b != args.sampler))
        .collect();
    eprintln!(
        "falsify {} / {}: {} dimensions, {} runs per sampler ({}), batches of {}, {jobs} at a \
         time, robustness {}, into {}",
        family.name,
        method.name,
        space.dimensions.len(),
        args.budget,
        samplers
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        args.batch,
        family.robustness.as_str(),
        out.display()
    );
    let bar = ProgressBar::new(args.budget * samplers.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs, {msg}, ETA {eta}")
            .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let mut evaluations: Vec<Evaluation> = Vec::new();
    for &sampler in &samplers {
        let mut settings = SearchSettings::new(sampler, args.budget as usize, args.seed);
        settings.batch = args.batch as usize;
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
                        evaluate(&family, method, sampler, index, generation, point)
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
    let wall = started.elapsed().as_secs_f64();

    let table = falsify::table(&family, &space, &evaluations)?;
    let table_path = out.join("evaluations.parquet");
    sweep::write_table(&table_path, &table)?;
    let exported = export_counterexamples(&family, method, &evaluations, args, &out)?;
    let series: Vec<(&str, Vec<(u64, f64)>)> = samplers
        .iter()
        .map(|&s| (s.as_str(), falsify::running_best(&evaluations, s)))
        .collect();
    let plot = out.join("plots").join("progress.png");
    falsify::plot_progress(
        &plot,
        &format!("{} / {}: best robustness found", family.name, method.name),
        &series,
    )?;

    let mut text = format!(
        "# Falsification of `{}` on `{}`\n\n{}\n\nFamily file `{}`; robustness `{}` (negative is a \
         failure); {} runs per sampler in batches of {}, seed {}; {} dimensions searched: {}.\n\n\
         | sampler | runs | failures | first failure at run | best robustness | at run |\n\
         |---|---|---|---|---|---|\n",
        method.name,
        family.name,
        family.description,
        family.source.display(),
        family.robustness.as_str(),
        args.budget,
        args.batch,
        args.seed,
        space.dimensions.len(),
        space
            .dimensions
            .iter()
            .map(|d| format!("`{}`", d.name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut summary = String::new();
    for &sampler in &samplers {
        let mine: Vec<&Evaluation> = evaluations
            .iter()
            .filter(|e| e.sampler == sampler)
            .collect();
        let failures = mine
            .iter()
            .filter(|e| e.robustness.is_some_and(|r| r < 0.0))
            .count();
        let first = falsify::first_failure(&evaluations, sampler);
        let best = mine
            .iter()
            .filter_map(|e| e.robustness.map(|r| (r, e.index + 1)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let shown = |x: Option<u64>| x.map_or("-".to_string(), |x| x.to_string());
        let _ = writeln!(
            text,
            "| {} | {} | {failures} | {} | {} | {} |",
            sampler.as_str(),
            mine.len(),
            shown(first),
            best.map_or("-".to_string(), |b| format!("{:.4}", b.0)),
            shown(best.map(|b| b.1)),
        );
        let _ = writeln!(
            summary,
            "{}: {failures} failures in {} runs, the first at run {}, best robustness {}",
            sampler.as_str(),
            mine.len(),
            shown(first),
            best.map_or("-".to_string(), |b| format!("{:.6} (run {})", b.0, b.1)),
        );
    }
    let _ = write!(
        text,
        "\n![best robustness against runs](plots/progress.png)\n\n## Where it fails\n\n{}\n",
        falsify::failing_region(&evaluations)
    );
    if !exported.is_empty() {
        text.push_str(
            "\n## Counterexamples\n\nOrdinary scene files: `workcell run` on one repeats its run \
             exactly.\n\n| file | sampler | run | robustness |\n|---|---|---|---|\n",
        );
        for (evaluation, path) in &exported {
            let shown = path
                .strip_prefix(&out)
                .unwrap_or(path)
                .display()
                .to_string();
            let _ = writeln!(
                text,
                "| `{shown}` | {} | {} | {:.6} |",
                evaluation.sampler.as_str(),
                evaluation.index + 1,
                evaluation.robustness.unwrap_or(f64::NAN)
            );
        }
    }
    let _ = write!(
        text,
        "\n{} runs in {wall:.1} s on {jobs} thread{}; table `evaluations.parquet`.\n",
        evaluations.len(),
        if jobs == 1 { "" } else { "s" }
    );
    let report = out.join("falsify.md");
    std::fs::write(&report, &text)
        .map_err(|e| format!("cannot write {}: {e}", report.display()))?;
    print!("{summary}");
    eprintln!("report written to {}", report.display());
    Ok(())
}

/// Runs the point `point` of the family's space under `method`.
fn evaluate(
    family: &Family,
    method: &Method,
    sampler: Sampler,
    index: u64,
    generation: u64,
    point: &Point,
) -> Evaluation {
    let draw = family.draw_at(index, point);
    let (row, robustness) = match family.scene_of(&draw, method) {
        Err(errors) => (Row::of_error(&draw, &method.name, errors.to_string()), None),
        Ok(scene) => match run_scene(&scene, None) {
            Err(error) => (Row::of_error(&draw, &method.name, error.to_string()), None),
            Ok(metrics) => match falsify::robustness(family.robustness, &scene, &metrics) {
                Ok(r) => (Row::of_run(&draw, &method.name, &scene, &metrics), Some(r)),
                Err(why) => (Row::of_error(&draw, &method.name, why), None),
            },
        },
    };
    Evaluation {
        sampler,
        index,
        generation,
        point: point.clone(),
        draw,
        row,
        robustness,
    }
}

/// Writes the `best` lowest-robustness evaluations of the main sampler as scene files.
fn export_counterexamples<'e>(
    family: &Family,
    method: &Method,
    evaluations: &'e [Evaluation],
    args: &FalsifyArgs,
    out: &std::path::Path,
) -> Result<Vec<(&'e Evaluation, PathBuf)>, String> {
    let mut candidates: Vec<&Evaluation> = evaluations
        .iter()
        .filter(|e| e.sampler == args.sampler && e.robustness.is_some())
        .collect();
    candidates.sort_by(|a, b| {
        a.robustness
            .unwrap_or(f64::INFINITY)
            .total_cmp(&b.robustness.unwrap_or(f64::INFINITY))
            .then(a.index.cmp(&b.index))
    });
    let kind = match family.robustness {
        Robustness::Auto => {
            "auto (the SSM margin with the supervisor on, else the minimum distance)"
        }
        other => other.as_str(),
    };
    let mut written = Vec::new();
    for (k, evaluation) in candidates.into_iter().take(args.best).enumerate() {
        let scene = family
            .scene_text_of(&evaluation.draw, method)
            .map_err(|e| e.to_string())?;
        let path = out.join("counterexamples").join(format!(
            "{}_{}_{}.toml",
            family.name,
            method.name,
            k + 1
        ));
        let header = format!(
            "# Counterexample {} of the scenario family \"{}\" ({}), method \"{}\": run {} of the\n\
             # {} search (seed {}), robustness {} = {}. Written by `workcell falsify`;\n\
             # `workcell run` on this file repeats that run exactly.\n\n",
            k + 1,
            family.name,
            family.source.display(),
            method.name,
            evaluation.index + 1,
            evaluation.sampler.as_str(),
            args.seed,
            kind,
            evaluation.robustness.unwrap_or(f64::NAN),
        );
        std::fs::write(&path, header + &scene)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        written.push((evaluation, path));
    }
    Ok(written)
}
