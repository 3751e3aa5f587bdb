//! `workcell run`: run a scene headless, print a summary, write the metrics.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use std::io::Write as _;

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use workcell_app::output::{create_file, same_file};
use workcell_app::record::{Recorder, Sink};
use workcell_app::run::{Assembly, Observer, run_assembled};
use workcell_scene::Scene;

use crate::Outcome;

/// Ctrl-C and SIGTERM (what `kill`, `timeout`, CI cancellation and container stops send),
/// installed before any output is created. The first asks the run to stop after its tick,
/// so that the recording and the metrics are complete; a second waits a bounded time for
/// them to be written, then exits.
struct Signals {
    interrupted: Arc<AtomicBool>,
    /// Set once the outputs are complete.
    finished: Arc<AtomicBool>,
}

/// How long a second signal waits for the outputs to be finished before exiting.
const FINISH_WAIT: Duration = Duration::from_secs(5);

impl Signals {
    fn install() -> Result<Signals, String> {
        let interrupted = Arc::new(AtomicBool::new(false));
        let finished = Arc::new(AtomicBool::new(false));
        let (stop, done) = (interrupted.clone(), finished.clone());
        ctrlc::set_handler(move || {
            if !stop.swap(true, Ordering::SeqCst) {
                eprintln!(
                    "\ninterrupted: stopping after this tick (again: finish the outputs and exit)"
                );
                return;
            }
            eprintln!("\ninterrupted again: finishing the outputs, then exiting");
            let waited = Instant::now();
            while !done.load(Ordering::SeqCst) && waited.elapsed() < FINISH_WAIT {
                std::thread::sleep(Duration::from_millis(20));
            }
            std::process::exit(EXIT_INTERRUPTED.into());
        })
        .map_err(|e| format!("cannot handle Ctrl-C and SIGTERM: {e}"))?;
        Ok(Signals {
            interrupted,
            finished,
        })
    }
}

/// Progress on the terminal (nothing when stderr is not one) and the stop request.
struct Terminal {
    bar: ProgressBar,
    step: f64,
    started: Instant,
    interrupted: Arc<AtomicBool>,
}

impl Terminal {
    fn new(ticks: u64, step: f64, signals: &Signals) -> Terminal {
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
            interrupted: signals.interrupted.clone(),
        }
    }
}

impl Observer for Terminal {
    fn after_tick(&mut self, ticks_done: u64) {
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
        self.interrupted.load(Ordering::Relaxed)
    }
}

/// Exit code of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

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
pub fn run(args: &RunArgs) -> Result<Outcome, String> {
    let signals = Signals::install()?;
    let mut scene = crate::check::load(&args.scene, &args.settings)?;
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
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}.rrd", scene.name)));
    let recording = !args.no_record && !args.spawn;
    for (path, what) in [(Some(&out), "--out"), (args.metrics.as_ref(), "--metrics")] {
        let Some(path) = path.filter(|_| what != "--out" || recording) else {
            continue;
        };
        if same_file(path, &args.scene) {
            return Err(format!(
                "{what} {}: that is the scene file, which the run would overwrite",
                path.display()
            ));
        }
    }
    if recording
        && args
            .metrics
            .as_ref()
            .is_some_and(|m| m == &out || same_file(m, &out))
    {
        return Err(format!(
            "--metrics {}: the recording goes there too; give them different files",
            out.display()
        ));
    }
    // Every output is opened before the first tick: a path that cannot be written fails
    // now, not after the run.
    for warning in scene.robot.model.load_warnings() {
        eprintln!("warning: {warning}");
    }
    let assembly = Assembly::new(&scene);
    if let Err(e) = &assembly.ssm {
        return Err(format!("{}: {e}", args.scene.display()));
    }
    let metrics_file = args.metrics.as_deref().map(create_file).transpose()?;
    let recorder = if args.no_record {
        None
    } else if args.spawn {
        Some(Recorder::start(&scene, &assembly, Sink::Viewer)?)
    } else {
        Some(Recorder::start(&scene, &assembly, Sink::File(&out))?)
    };
    let mut terminal = Terminal::new(scene.ticks, scene.step, &signals);
    terminal.bar.enable_steady_tick(Duration::from_millis(250));
    let result = run_assembled(&scene, assembly, recorder.as_ref(), &mut terminal);
    terminal.bar.finish_and_clear();
    // Whatever happened, what was recorded is flushed into a valid file.
    if let Some(recorder) = recorder {
        recorder.finish()?;
        if recording {
            say!("recording written to {}", out.display());
        }
    }
    let metrics = match result {
        Ok(metrics) => metrics,
        Err(e) => {
            // No metrics to write: leave no empty file behind.
            if let Some(path) = &args.metrics {
                let _ = std::fs::remove_file(path);
            }
            signals.finished.store(true, Ordering::SeqCst);
            return Err(format!("{}: {e}", args.scene.display()));
        }
    };
    say!("{}", metrics.summary());
    if let (Some(mut file), Some(path)) = (metrics_file, &args.metrics) {
        let text = serde_json::to_string_pretty(&metrics.to_json()).expect("metrics serialise");
        file.write_all((text + "\n").as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        say!("metrics written to {}", path.display());
    }
    signals.finished.store(true, Ordering::SeqCst);
    Ok(if !metrics.completed {
        Outcome::Interrupted
    } else if metrics.passed() {
        Outcome::Passed
    } else {
        Outcome::CheckFailed
    })
}
