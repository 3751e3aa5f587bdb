//! `workcell bench-sensor`: how long one camera frame of a scene takes, against a plain
//! per-pixel ray cast through the physics engine ([`workcell_app::bench::bench_sensor`]).

use std::path::PathBuf;

use clap::Args;
use workcell_app::bench::{SensorBenchRequest, bench_sensor};

#[derive(Debug, Args)]
pub struct BenchSensorArgs {
    /// The scene file (TOML); its first camera is measured.
    #[arg(default_value = "scenes/bench_workcell.toml")]
    pub scene: PathBuf,
    /// Frames timed per variant (the median is printed).
    #[arg(long, default_value_t = 30, allow_negative_numbers = true,
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub frames: u32,
    /// Also write the noisy depth image as a 16-bit PNG (millimetres).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Override a scene key, as `workcell run --set` does: `--set robot.seen_as=meshes`
    /// (repeatable; see docs/scenes.md).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
}

pub fn run(args: &BenchSensorArgs) -> Result<(), String> {
    let request = SensorBenchRequest {
        scene: args.scene.clone(),
        frames: args.frames,
        png: args.png.clone(),
        settings: args.settings.clone(),
    };
    bench_sensor(&request, &mut |line| say!("{line}"))
}
