//! `workcell falsify`: a search of a family's parameters for the draw that breaks a method
//! ([`workcell_app::studies::falsify`]; docs/falsification.md).

use std::path::PathBuf;

use clap::Args;
use workcell_app::signals::Signals;
use workcell_app::studies::falsify::{FalsifyRequest, falsify};
use workcell_study::{Sampler, SearchSettings, load_family};

use super::{Ending, whole_number, whole_number_from};

#[derive(Debug, Args)]
pub struct FalsifyArgs {
    /// The family file (TOML, see docs/benchmarks.md).
    pub family: PathBuf,
    /// The method to break, by name.
    #[arg(long)]
    pub method: String,
    /// Runs the search may make.
    #[arg(long, allow_negative_numbers = true, value_parser = whole_number(2u64, 1_000_000))]
    pub budget: u64,
    /// How points are proposed: `cross_entropy`, `random` or `halton`.
    #[arg(long, default_value = "cross_entropy", value_parser = parse_sampler)]
    pub sampler: Sampler,
    /// The search it is compared with, on the same budget and seed: `random`, `halton` or
    /// `none`.
    #[arg(long, default_value = "random")]
    pub baseline: String,
    /// Points per batch (a cross-entropy generation).
    #[arg(long, default_value_t = SearchSettings::DEFAULT_BATCH as u64, allow_negative_numbers = true,
          value_parser = whole_number(2u64, 100_000))]
    pub batch: u64,
    /// The search's seed (the points; every run keeps draw 0's scene seed).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = whole_number_from(0u64))]
    pub seed: u64,
    /// Runs at a time (default: the machine's cores).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_number(1u64, 1024))]
    pub jobs: Option<u64>,
    /// The output folder (default `out/falsify/<family>_<method>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the search the folder holds (after Ctrl-C, a kill or a crash), to the same
    /// end as one that ran through.
    #[arg(long)]
    pub resume: bool,
    /// Counterexamples written as scene files.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole_number(0usize, 10_000))]
    pub best: usize,
}

fn parse_sampler(name: &str) -> Result<Sampler, String> {
    Sampler::named(name)
        .ok_or_else(|| format!("`{name}` is not a sampler: cross_entropy, random or halton"))
}

pub fn run(args: &FalsifyArgs) -> Result<Ending, String> {
    let signals = Signals::install("stopping once the runs under way are done")?;
    let family = load_family(&args.family).map_err(|e| e.to_string())?;
    let baseline = match args.baseline.as_str() {
        "none" => None,
        name => Some(parse_sampler(name).map_err(|e| format!("--baseline: {e}, or none"))?),
    };
    let done = falsify(
        &family,
        &FalsifyRequest {
            method: args.method.clone(),
            budget: args.budget,
            sampler: args.sampler,
            baseline,
            batch: args.batch,
            seed: args.seed,
            jobs: args.jobs,
            out: args.out.clone(),
            best: args.best,
            resume: args.resume,
        },
        signals.interrupted(),
    );
    signals.finished();
    let done = done?;
    for line in &done.summary {
        say!("{line}");
    }
    eprintln!("report written to {}", done.report.display());
    Ok(if done.stopped {
        Ending::Interrupted
    } else {
        Ending::Passed
    })
}
