//! `workcell report`: a sweep folder's rows summed up per family and method in `report.md`,
//! and the worst draws written out as scene files ([`workcell_app::studies::report`];
//! docs/benchmarks.md, "Reports").

use std::path::PathBuf;

use super::whole_number;
use clap::Args;
use workcell_app::studies::report::{ReportRequest, report};

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The folder a sweep wrote its Parquet parts to (shards may share it).
    pub dir: PathBuf,
    /// Where `report.md` and `worst/` go (default: the sweep's folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// How many of the worst draws of each family and method to write out as scenes.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole_number(0usize, 10_000))]
    pub worst: usize,
}

pub fn run(args: &ReportArgs) -> Result<(), String> {
    let out = args.out.clone().unwrap_or_else(|| args.dir.clone());
    let text = report(&ReportRequest {
        dir: args.dir.clone(),
        out: out.clone(),
        worst: args.worst,
    })?;
    say!("{text}");
    eprintln!("report written to {}", out.join("report.md").display());
    Ok(())
}
