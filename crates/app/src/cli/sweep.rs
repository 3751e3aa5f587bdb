//! `workcell sweep`: every (draw, method) of a scenario family's shard, run headless in
//! parallel, one row each in Parquet parts ([`workcell_app::studies::sweep`];
//! docs/benchmarks.md, "Sweeps").

use std::path::PathBuf;

use super::{whole_number, whole_number_from};
use clap::Args;
use workcell_app::studies::shard::Shard;
use workcell_app::studies::sweep::{SweepRequest, sweep};
use workcell_study::load_family;

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The family file (TOML, see docs/benchmarks.md).
    pub family: PathBuf,
    /// Draws 0..RUNS, instead of the family's `runs`.
    #[arg(long, allow_negative_numbers = true,
          value_parser = whole_number(1, workcell_study::Family::MAX_RUNS))]
    pub runs: Option<u64>,
    /// The methods to run, by name, comma-separated (default: every method of the family).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Runs at a time (default: the machine's cores).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_number(1u64, 1024))]
    pub jobs: Option<u64>,
    /// The folder for the table's parts (default `out/sweeps/<family name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// This process's share, `i/n`: the draws whose index leaves i when divided by n
    /// (default: a Slurm job array's or a Kubernetes Indexed Job's task, else everything).
    #[arg(long, allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// The shard count of a Kubernetes Indexed Job (its completions), when
    /// `JOB_COMPLETION_INDEX` gives the shard.
    #[arg(long, allow_negative_numbers = true, value_parser = whole_number_from(1u64))]
    pub shard_count: Option<u64>,
    /// Continue a sweep: skip the rows the folder's parts already hold.
    #[arg(long)]
    pub resume: bool,
    /// Also write each run's full metrics as JSON, to `<out>/metrics/`.
    #[arg(long)]
    pub metrics_json: bool,
    /// Write a part after this many rows (or 30 s after the last part, whichever comes
    /// first): a job killed mid-sweep loses at most the rows since.
    #[arg(long, default_value_t = 64, allow_negative_numbers = true, value_parser = whole_number(1u64, 1_000_000))]
    pub part_rows: u64,
}

pub fn run(args: &SweepArgs) -> Result<(), String> {
    let family = load_family(&args.family).map_err(|e| e.to_string())?;
    let shard = match &args.shard {
        Some(text) => Shard::parse(text)?,
        None => Shard::from_environment(|name| std::env::var(name).ok(), args.shard_count)?
            .unwrap_or(Shard::WHOLE),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/sweeps").join(&family.name));
    let done = sweep(
        &family,
        &SweepRequest {
            runs: args.runs.unwrap_or(family.runs),
            methods: args.methods.clone(),
            jobs: args.jobs,
            out: out.clone(),
            shard,
            resume: args.resume,
            metrics_json: args.metrics_json,
            part_rows: args.part_rows,
        },
    )?;
    let wall = done.wall_s.max(1e-9);
    say!(
        "sweep {}: {} rows in {:.1} s ({} failed: an error, a contact or a failed [[expect]]), \
         {:.0} runs per hour, {:.1} simulated s per wall s on {} thread{}; table: {}/{}.part-*.parquet",
        family.name,
        done.rows,
        done.wall_s,
        done.failures,
        done.rows as f64 / wall * 3600.0,
        done.simulated_s / wall,
        done.jobs,
        if done.jobs == 1 { "" } else { "s" },
        out.display(),
        done.stem
    );
    Ok(())
}
