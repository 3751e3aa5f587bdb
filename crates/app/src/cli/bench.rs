//! `workcell bench`: what sets the simulator's pace on this machine
//! ([`workcell_app::bench::bench`]; README, "Benchmarks").

use std::path::PathBuf;

use clap::Args;
use workcell_app::bench::{BenchRequest, bench};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scene file (TOML) measured; its first camera is the one timed.
    #[arg(default_value = "scenes/bench_workcell.toml")]
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    #[arg(long, default_value_t = 30, allow_negative_numbers = true,
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub frames: u32,
    /// Simulated seconds of each whole run.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, value_parser = positive_seconds)]
    pub seconds: f64,
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => Ok(v),
        _ => Err(format!("{text:?} is not a number of seconds in (0, 3600]")),
    }
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let request = BenchRequest {
        scene: args.scene.clone(),
        frames: args.frames,
        seconds: args.seconds,
    };
    bench(&request, &mut |line| say!("{line}"))
}
