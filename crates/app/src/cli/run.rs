//! `workcell run`: run a scene headless, print a summary, write the metrics.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use workcell_run::Observer;
use workcell_run::observer::Progress;
use workcell_run::output::{Outputs, RecordTo, run_into};
use workcell_scene::Scene;

use workcell_app::signals::Signals;

use super::{Ending, whole_number_from};

/// Progress on the terminal (nothing when stderr is not one) and the stop request.
struct Terminal<'s> {
    bar: ProgressBar,
    step: f64,
    started: Instant,
    signals: &'s Signals,
}

impl<'s> Terminal<'s> {
    fn new(ticks: u64, step: f64, signals: &'s Signals) -> Terminal<'s> {
        let bar = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(ticks), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{bar:32} {msg}")
                    .expect("a valid template")
                    .progress_chars("█▌ "),
            );
            bar
        } else {
            ProgressBar::hidden()
        };
        Terminal {
            bar,
            step,
            started: Instant::now(),
            signals,
        }
    }
}

impl Observer for Terminal<'_> {
    fn after_tick(&mut self, progress: &Progress<'_>) {
        let ticks_done = progress.ticks_done;
        if self.bar.is_hidden() || !ticks_done.is_multiple_of(16) {
            return;
        }
        let sim = ticks_done as f64 * self.step;
        let wall = self.started.elapsed().as_secs_f64();
        let total = self.bar.length().unwrap_or(0) as f64 * self.step;
        self.bar.set_position(ticks_done);
        self.bar.set_message(format!(
            "{sim:.2} / {total:.2} s simulated, {:.1}× real time",
            sim / wall.max(1e-9)
        ));
    }

    fn stop_requested(&self) -> bool {
        self.signals.interrupted().load(Ordering::Relaxed)
    }
}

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
    #[arg(long, allow_negative_numbers = true, value_parser = whole_number_from(0u64))]
    pub seed: Option<u64>,
    /// Run length in seconds, instead of the scene's (a whole number of steps).
    #[arg(long, allow_negative_numbers = true)]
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

/// Runs the scene: passed, a check failed, or stopped by Ctrl-C or SIGTERM.
pub fn run(args: &RunArgs) -> Result<Ending, String> {
    let signals = Signals::install("stopping after this tick")?;
    let mut scene = super::load(&args.scene, &args.settings)?;
    if let Some(seed) = args.seed {
        scene.seed = seed;
    }
    if let Some(duration) = args.duration {
        scene.ticks = if duration > 0.0 {
            Scene::ticks_for(duration, scene.step)
        } else {
            Err(format!("duration {duration} s must be > 0"))
        }
        .map_err(|e| format!("--duration {duration}: {e}"))?;
    }
    for warning in scene.robot.model.load_warnings() {
        eprintln!("warning: {warning}");
    }
    let outputs = Outputs {
        recording: if args.no_record {
            None
        } else if args.spawn {
            Some(RecordTo::Viewer)
        } else {
            Some(RecordTo::File(args.out.clone().unwrap_or_else(|| {
                PathBuf::from("out").join(format!("{}.rrd", scene.name))
            })))
        },
        metrics: args.metrics.clone(),
    };
    let mut terminal = Terminal::new(scene.ticks, scene.step, &signals);
    terminal.bar.enable_steady_tick(Duration::from_millis(250));
    let bar = terminal.bar.clone();
    let result = run_into(&scene, &args.scene, &outputs, &mut terminal, &mut |line| {
        bar.finish_and_clear();
        say!("{line}");
    });
    terminal.bar.finish_and_clear();
    signals.finished();
    let metrics = result?;
    Ok(if !metrics.completed {
        Ending::Interrupted
    } else if metrics.passed() {
        Ending::Passed
    } else {
        Ending::CheckFailed
    })
}
