//! `workcell run`: run a scene headless, print a summary, write the metrics.

use std::path::PathBuf;

use clap::Args;
use workcell_app::record::{Recorder, Sink};
use workcell_app::run::run_scene;

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Write the metrics as JSON to this file (see docs/metrics.md).
    #[arg(long)]
    pub metrics: Option<PathBuf>,
    /// Override a scene key, validated like the file: `--set controller.stiffness=400`,
    /// `--set camera.kinect.noise.axial=false` (repeatable; see docs/scenes.md).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
    /// Seed of every random stream, instead of the scene's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run length in seconds, instead of the scene's (a whole number of steps).
    #[arg(long)]
    pub duration: Option<f64>,
    /// The recording file (default `out/<scene name>.rrd`).
    #[arg(long, conflicts_with_all = ["no_record", "spawn"])]
    pub out: Option<PathBuf>,
    /// Record nothing.
    #[arg(long)]
    pub no_record: bool,
    /// Stream the recording to a Rerun viewer (started if none runs) instead of a file.
    #[arg(long, conflicts_with = "no_record")]
    pub spawn: bool,
}

/// Runs the scene; `Ok(false)` when an `[[expect]]` check failed.
pub fn run(args: &RunArgs) -> Result<bool, String> {
    let mut scene = crate::check::load(&args.scene, &args.settings)?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    if let Some(duration) = args.duration {
        let ticks = (duration / scene.step).round();
        if !(duration > 0.0
            && ticks >= 1.0
            && (ticks * scene.step - duration).abs() <= 1e-9 * duration)
        {
            return Err(format!(
                "--duration {duration}: must be > 0 and a whole number of {} s steps",
                scene.step
            ));
        }
        scene.ticks = ticks as u64;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}.rrd", scene.name)));
    let recorder = if args.no_record {
        None
    } else if args.spawn {
        Some(Recorder::start(&scene, Sink::Viewer)?)
    } else {
        Some(Recorder::start(&scene, Sink::File(&out))?)
    };
    let result = run_scene(&scene, recorder.as_ref());
    // Whatever happened, what was recorded is flushed into a valid file.
    if let Some(recorder) = recorder {
        recorder.finish()?;
        if !args.spawn {
            println!("recording written to {}", out.display());
        }
    }
    let metrics = result.map_err(|e| format!("{}: {e}", args.scene.display()))?;
    println!("{}", metrics.summary());
    if let Some(path) = &args.metrics {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let text = serde_json::to_string_pretty(&metrics.to_json()).expect("metrics serialise");
        std::fs::write(path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))?;
        println!("metrics written to {}", path.display());
    }
    Ok(metrics.passed())
}
