//! A run written into its outputs (a recording, the metrics), each checked and opened
//! before the first tick.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use workcell_scene::Scene;

use crate::assembly::Assembly;
use crate::files::{create_file, same_file};
use crate::metrics::Metrics;
use crate::observer::{Observer, Watched};
use crate::record::{Recorder, Sink};
use crate::runner::run_assembled;

/// Where a run's recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordTo {
    File(PathBuf),
    /// A Rerun viewer (spawned if none is running).
    Viewer,
}

/// Where a run's outputs go.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The recording (none: nothing recorded).
    pub recording: Option<RecordTo>,
    /// The metrics as JSON (docs/metrics.md).
    pub metrics: Option<PathBuf>,
}

impl Outputs {
    /// Refuses outputs that would overwrite the scene file `scene_file` or each other.
    fn check(&self, scene_file: &Path) -> Result<(), String> {
        let file = match &self.recording {
            Some(RecordTo::File(path)) => Some(path),
            _ => None,
        };
        for (path, what) in [(file, "--out"), (self.metrics.as_ref(), "--metrics")] {
            if let Some(path) = path.filter(|p| same_file(p, scene_file)) {
                return Err(format!(
                    "{what} {}: that is the scene file, which the run would overwrite",
                    path.display()
                ));
            }
        }
        if let (Some(out), Some(metrics)) = (file, &self.metrics)
            && (metrics == out || same_file(metrics, out))
        {
            return Err(format!(
                "--metrics {}: the recording goes there too; give them different files",
                out.display()
            ));
        }
        Ok(())
    }
}

/// Runs `scene` (read from `scene_file`) into `outputs`, watched by `progress`: the outputs
/// are checked and opened before the first tick (a path that cannot be written fails now,
/// not after the run), the recording is flushed into a valid file however the run ends,
/// and the metrics are written when it ran. `say` gets the lines for the user (what was
/// written where, the summary). An error names the scene file.
pub fn run_into(
    scene: &Scene,
    scene_file: &Path,
    outputs: &Outputs,
    progress: &mut dyn Observer,
    say: &mut dyn FnMut(String),
) -> Result<Metrics, String> {
    outputs.check(scene_file)?;
    let in_file = |e: &dyn std::fmt::Display| format!("{}: {e}", scene_file.display());
    let assembly = Assembly::new(scene).map_err(|e| in_file(&e))?;
    let metrics_file = outputs.metrics.as_deref().map(create_file).transpose()?;
    let mut recorder = match &outputs.recording {
        None => None,
        Some(RecordTo::Viewer) => Some(Recorder::start(scene, &assembly.layout, Sink::Viewer)?),
        Some(RecordTo::File(path)) => {
            Some(Recorder::start(scene, &assembly.layout, Sink::File(path))?)
        }
    };
    let result = match &mut recorder {
        Some(recorder) => {
            let mut watched = Watched {
                recording: recorder,
                progress,
            };
            run_assembled(scene, assembly, &mut watched)
        }
        None => run_assembled(scene, assembly, progress),
    };
    if let Some(recorder) = recorder {
        recorder.finish()?;
        if let Some(RecordTo::File(path)) = &outputs.recording {
            say(format!("recording written to {}", path.display()));
        }
    }
    let metrics = match result {
        Ok(metrics) => metrics,
        Err(e) => {
            // No metrics to write: leave no empty file behind.
            if let Some(path) = &outputs.metrics {
                let _ = std::fs::remove_file(path);
            }
            return Err(in_file(&e));
        }
    };
    say(metrics.summary());
    if let (Some(mut file), Some(path)) = (metrics_file, &outputs.metrics) {
        let text = serde_json::to_string_pretty(&metrics.to_json()).expect("metrics serialise");
        file.write_all((text + "\n").as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        say(format!("metrics written to {}", path.display()));
    }
    Ok(metrics)
}
