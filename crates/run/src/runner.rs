//! The entry points of a run: a scene assembled, its loop ticked to the end (or until the
//! observer asks to stop), and its tallies made the metrics.

use std::time::Instant;

use workcell_control::ObstacleEstimate;
use workcell_scene::Scene;

use crate::assembly::Assembly;
use crate::error::RunError;
use crate::frames::{self, FramePipeline};
use crate::metrics::Metrics;
use crate::observer::{Observed, Observer};
use crate::sources::Feed;
use crate::sources::ground_truth::GroundTruth;
use crate::ssm::Supervision;
use crate::stats::LoopTimes;
use crate::tally::Tally;
use crate::tick::{Run, Supervised};

/// Runs `scene` to its end, unobserved, and returns its metrics (with the `[[expect]]`
/// results).
pub fn run_scene(scene: &Scene) -> Result<Metrics, RunError> {
    run_observed(scene, &mut ())
}

/// [`run_scene`], shown to `observer` and ending early when it asks; the metrics of an
/// early end cover the ticks that ran and say `completed: false`.
pub fn run_observed(scene: &Scene, observer: &mut dyn Observer) -> Result<Metrics, RunError> {
    let assembly = Assembly::new(scene).map_err(RunError::Invalid)?;
    run_assembled(scene, assembly, observer)
}

/// [`run_observed`] with the scene already assembled (as its observer was laid out from
/// the assembly).
pub fn run_assembled(
    scene: &Scene,
    assembly: Assembly,
    observer: &mut dyn Observer,
) -> Result<Metrics, RunError> {
    let wall = Instant::now();
    let Assembly {
        controller,
        posture,
        ee_reference,
        obstacles,
        ssm,
        ..
    } = assembly;
    let supervision = (ssm.as_ref().filter(|plan| plan.enabled))
        .map(|plan| Supervision::new(&scene.robot.model, scene.step, plan));
    let (every_tick, readers, estimator) = match obstacles.into_feed(scene) {
        Feed::None => (None, Vec::new(), None),
        Feed::EveryTick(source) => (Some(source), Vec::new(), None),
        Feed::Frames { readers, estimator } => (None, readers, Some(estimator)),
    };
    // A supervisor over a controller that sees no obstacles reads the ground truth itself.
    let supervised = supervision.map(|supervision| Supervised {
        truth: (every_tick.is_none() && readers.is_empty())
            .then(|| (GroundTruth::default(), ObstacleEstimate::default())),
        supervision,
    });
    let sensors = frames::sensors(scene);
    let mut run = Run::new(scene, controller, every_tick, supervised);
    observer
        .started(&run.sim)
        .map_err(|message| RunError::Failed { tick: 0, message })?;
    let mut observed = Observed {
        observer,
        time: Default::default(),
    };
    let mut tally = Tally::new(scene, posture, ee_reference, ssm);
    // Frames develop on worker threads of this scope while the loop steps on.
    let (ticks_done, stats) = std::thread::scope(|scope| -> Result<_, RunError> {
        let mut frames = FramePipeline::new(scope, scene, &sensors, readers, estimator);
        let mut ticks_done = 0;
        for tick in 0..scene.ticks {
            run.tick(tick, &mut frames, &mut tally, &mut observed)?;
            ticks_done = tick + 1;
            observed.observer.after_tick(&run.progress(ticks_done));
            if observed.observer.stop_requested() {
                break;
            }
        }
        frames.finish(ticks_done, &mut observed)?;
        Ok((ticks_done, frames.stats))
    })?;
    let times = LoopTimes {
        physics: run.physics,
        control: run.control,
        observers: observed.time,
    };
    let stops = run.supervised.as_ref().map_or(0, |s| s.supervision.stops());
    Ok(tally.metrics(
        ticks_done,
        wall.elapsed().as_secs_f64(),
        &stats,
        &times,
        stops,
    ))
}
