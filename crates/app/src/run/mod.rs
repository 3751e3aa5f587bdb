//! The run loop (docs/design.md, "The tick"). A scene is assembled once
//! ([`assemble::Assembly`]); then every tick goes through the same stages: measure the
//! joints, expose camera frames (they develop beside the physics, see `frames`), take the
//! obstacle estimate that is due, let the controller compute its output, saturate the
//! torques, step the physics, tally, record, and let the observer see the tick. At the end
//! the tallies become the metrics, with the scene's `[[expect]]` checks.

pub mod assemble;
mod darkroom;
mod expect;
mod frames;
mod ground_truth;
mod parameters;
mod perceived;
mod pfl;
mod ssm;
mod stick;
mod tally;

use std::time::Instant;

use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use workcell_control::{
    ControlInput, ControlOutput, Controller, ObstacleEstimate, ReferencePhase, Signal, saturate,
};
use workcell_model::Model;
use workcell_safety::Verdict;
use workcell_scene::{Scene, Stream, stream_seed};
use workcell_sim::Simulation;

pub use assemble::{Assembly, EeReference, ObstacleSource};
pub use ssm::SsmPlan;

use assemble::{Feed, SimulationReader};
use ground_truth::GroundTruth;

use crate::metrics::Metrics;
use crate::record::Recorder;
use frames::FramePipeline;
use ssm::Supervision;
use tally::{Stopwatch, Tally};

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("tick {tick}: {message}")]
    Failed { tick: u64, message: String },
}

/// Watches a run from outside: progress reports and requests to stop early.
pub trait Observer {
    /// Called after every tick with the ticks done so far.
    fn after_tick(&mut self, _ticks_done: u64) {}
    /// Called after every tick with the controller's signals and the simulated time they
    /// were computed at (the tick's start).
    fn signals(&mut self, _time: f64, _signals: &[Signal]) {}
    /// Called after every tick with the robot's joint positions at its end (simulated
    /// time `time`).
    fn posture(&mut self, _time: f64, _q: &DVector<f64>) {}
    /// True when the run should end after the current tick (e.g. on Ctrl-C).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct Unobserved;

impl Observer for Unobserved {}

/// Runs `scene` to its end and returns its metrics (with the `[[expect]]` results),
/// logging to `recorder` at the scene's `[record]` rates when there is one.
pub fn run_scene(scene: &Scene, recorder: Option<&Recorder>) -> Result<Metrics, RunError> {
    run_scene_observed(scene, recorder, &mut Unobserved)
}

/// [`run_scene`], reporting to `observer` after every tick and ending early when it asks;
/// the metrics of an early end cover the ticks that ran and say `completed: false`.
pub fn run_scene_observed(
    scene: &Scene,
    recorder: Option<&Recorder>,
    observer: &mut dyn Observer,
) -> Result<Metrics, RunError> {
    run_assembled(scene, Assembly::new(scene), recorder, observer)
}

/// [`run_scene_observed`] with the scene already assembled (as the recorder was started
/// with it).
pub fn run_assembled(
    scene: &Scene,
    assembly: Assembly,
    recorder: Option<&Recorder>,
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
    let ssm = ssm.map_err(|message| RunError::Failed { tick: 0, message })?;
    let supervision = ssm
        .as_ref()
        .filter(|plan| plan.enabled)
        .map(|plan| Supervision::new(&scene.robot.model, scene.step, plan));
    let (every_tick, readers, fusion) = match obstacles.into_feed(scene) {
        Feed::None => (None, Vec::new(), None),
        Feed::EveryTick(source) => (Some(source), Vec::new(), None),
        Feed::Frames(readers, fusion) => (None, readers, fusion),
    };
    // A supervisor over a controller that sees no obstacles reads the ground truth itself.
    let supervised_truth = (supervision.is_some() && every_tick.is_none() && readers.is_empty())
        .then(|| (GroundTruth::default(), ObstacleEstimate::default()));
    let sensors = frames::sensors(scene);
    // Record every `record_every` ticks; depth images no more often than `depth_every`.
    let every =
        |rate: f64| (rate > 0.0).then(|| ((1.0 / (rate * scene.step)).round() as u64).max(1));
    let mut run = Run::new(
        scene,
        controller,
        every_tick,
        (supervision, supervised_truth),
        recorder,
        every(scene.record.rate_hz),
    );
    if let Some(recorder) = recorder {
        recorder
            .log_cell(&run.sim)
            .map_err(|message| RunError::Failed { tick: 0, message })?;
    }
    let mut tally = Tally::new(scene, posture, ee_reference, ssm);
    // Frames develop on worker threads of this scope while the loop steps on.
    let (ticks_done, stats) = std::thread::scope(|scope| -> Result<_, RunError> {
        let mut frames = FramePipeline::new(
            scope,
            scene,
            &sensors,
            readers,
            fusion,
            recorder,
            every(scene.record.depth_rate_hz),
        );
        let mut ticks_done = 0;
        for tick in 0..scene.ticks {
            run.tick(tick, &mut frames, &mut tally)?;
            ticks_done = tick + 1;
            observer.signals(scene.time_of(tick), &run.output.signals);
            observer.posture(scene.time_of(ticks_done), run.sim.q());
            observer.after_tick(ticks_done);
            if observer.stop_requested() {
                break;
            }
        }
        frames.finish(ticks_done, &mut run.recording)?;
        Ok((ticks_done, frames.stats))
    })?;
    let wall_time_s = wall.elapsed().as_secs_f64();
    Ok(tally.metrics(
        ticks_done,
        wall_time_s,
        &stats,
        (&run.physics, &run.control, &run.recording),
        run.supervision.as_ref().map_or(0, Supervision::stops),
    ))
}

/// The loop's state between ticks.
struct Run<'s> {
    scene: &'s Scene,
    model: &'s Model,
    sim: Simulation,
    controller: Box<dyn Controller>,
    /// The controller's output of the current tick (saturated after the control stage).
    output: ControlOutput,
    /// Encoder noise: its random stream and the position and velocity distributions.
    encoder: (ChaCha8Rng, Normal<f64>, Normal<f64>),
    q_measured: DVector<f64>,
    qd_measured: DVector<f64>,
    /// The obstacle source that reads the simulation at every tick, if it is not a camera's.
    every_tick: Option<Box<dyn SimulationReader>>,
    /// The latest obstacle estimate (none before the first arrives).
    estimate: Option<ObstacleEstimate>,
    /// Speed and separation monitoring acting on the robot, if enabled, and the ground
    /// truth it reads when the controller has no obstacle source.
    supervision: Option<Supervision>,
    supervised_truth: Option<(GroundTruth, ObstacleEstimate)>,
    recorder: Option<&'s Recorder>,
    record_every: Option<u64>,
    physics: Stopwatch,
    control: Stopwatch,
    recording: Stopwatch,
}

impl<'s> Run<'s> {
    fn new(
        scene: &'s Scene,
        controller: Box<dyn Controller>,
        every_tick: Option<Box<dyn SimulationReader>>,
        (supervision, supervised_truth): (
            Option<Supervision>,
            Option<(GroundTruth, ObstacleEstimate)>,
        ),
        recorder: Option<&'s Recorder>,
        record_every: Option<u64>,
    ) -> Self {
        let model = &scene.robot.model;
        let n = model.dof();
        let noise = scene.robot.encoder_noise;
        let normal = |std: f64| Normal::new(0.0, std).expect("checked by the loader");
        Run {
            scene,
            model,
            sim: Simulation::new(scene),
            controller,
            output: ControlOutput::new(n),
            encoder: (
                ChaCha8Rng::seed_from_u64(stream_seed(scene.seed, Stream::Encoders)),
                normal(noise.position_std),
                normal(noise.velocity_std),
            ),
            q_measured: DVector::zeros(n),
            qd_measured: DVector::zeros(n),
            every_tick,
            estimate: None,
            supervision,
            supervised_truth,
            recorder,
            record_every,
            physics: Stopwatch::default(),
            control: Stopwatch::default(),
            recording: Stopwatch::default(),
        }
    }

    /// One tick: the design's steps, in order.
    fn tick(
        &mut self,
        tick: u64,
        frames: &mut FramePipeline<'_, '_>,
        tally: &mut Tally<'_>,
    ) -> Result<(), RunError> {
        let time = self.scene.time_of(tick);
        self.measure();
        frames.expose(tick, time, &self.sim, &self.q_measured, &mut self.recording)?;
        self.estimate_obstacles(tick, time, frames)?;
        let verdict = self.supervise(time);
        let phase = verdict
            .as_ref()
            .map_or(ReferencePhase::real_time(time), ssm::phase_of);
        self.control(tick, time, phase)?;
        if let Some(verdict) = &verdict {
            self.protective_stop(verdict);
        }
        if let Some(ssm) = &mut tally.ssm {
            ssm.verdict(time, self.scene.step, verdict);
            ssm.judge(self.model, &self.sim);
        }
        tally.control(&self.output);
        tally.saturation(saturate(self.model, &mut self.output.torques), time);
        tally.before_step(&self.sim);
        self.physics
            .time(|| self.sim.step(&self.output.torques))
            .map_err(|e| RunError::Failed {
                tick,
                message: e.to_string(),
            })?;
        tally.step(&self.sim);
        if let Some(recorder) = self.recorder {
            for event in tally.pfl_onsets() {
                self.recording
                    .time(|| recorder.log_pfl(event))
                    .map_err(|message| RunError::Failed { tick, message })?;
            }
        }
        self.record(tick, tally)
    }

    /// The measured joint state: the simulation's with encoder noise.
    fn measure(&mut self) {
        let (rng, position, velocity) = &mut self.encoder;
        for i in 0..self.model.dof() {
            self.q_measured[i] = self.sim.q()[i] + position.sample(rng);
            self.qd_measured[i] = self.sim.qd()[i] + velocity.sample(rng);
        }
    }

    /// The obstacle estimate for this tick: from the simulation, or from the newest reading
    /// that is due, seen from the measured joints.
    fn estimate_obstacles(
        &mut self,
        tick: u64,
        time: f64,
        frames: &mut FramePipeline<'_, '_>,
    ) -> Result<(), RunError> {
        if let Some(source) = &mut self.every_tick {
            let estimate = self.estimate.get_or_insert_with(Default::default);
            source.estimate(&self.sim, time, estimate);
        } else {
            frames
                .estimate(tick, time, self.model, &self.q_measured, &mut self.estimate)
                .map_err(|message| RunError::Failed { tick, message })?;
        }
        Ok(())
    }

    /// The speed and separation supervisor's verdict for this tick, if it is on: from the
    /// estimate the controller sees, or the ground truth it reads for itself.
    fn supervise(&mut self, time: f64) -> Option<Verdict> {
        let supervision = self.supervision.as_mut()?;
        let seen = match &mut self.supervised_truth {
            Some((truth, estimate)) => {
                truth.estimate(&self.sim, time, estimate);
                Some(&*estimate)
            }
            None => self.estimate.as_ref(),
        };
        Some(supervision.supervise(self.model, &self.q_measured, &self.qd_measured, seen, time))
    }

    /// While `verdict` stops the robot, the brake's torques replace the controller's and
    /// the controller is told where the arm is held.
    fn protective_stop(&mut self, verdict: &Verdict) {
        let Some(supervision) = &mut self.supervision else {
            return;
        };
        supervision.act(
            verdict,
            &self.q_measured,
            &self.qd_measured,
            &mut self.output,
        );
        if verdict.stopped {
            self.controller.hold(&self.q_measured);
        }
    }

    /// The controller's output for the measured state, the estimate and the reference's
    /// phase.
    fn control(&mut self, tick: u64, time: f64, reference: ReferencePhase) -> Result<(), RunError> {
        let input = ControlInput {
            tick,
            time,
            q: &self.q_measured,
            qd: &self.qd_measured,
            obstacles: self.estimate.as_ref(),
            reference,
        };
        let (controller, output) = (&mut self.controller, &mut self.output);
        self.control
            .time(|| controller.step(&input, output))
            .map_err(|e| RunError::Failed {
                tick,
                message: format!("controller {}: {e}", controller.name()),
            })
    }

    /// Logs the state after the step, at the scene's recording rate.
    fn record(&mut self, tick: u64, tally: &Tally<'_>) -> Result<(), RunError> {
        let (Some(recorder), Some(interval)) = (self.recorder, self.record_every) else {
            return Ok(());
        };
        if !self.sim.tick().is_multiple_of(interval) {
            return Ok(());
        }
        let (sim, output) = (&self.sim, &self.output);
        self.recording
            .time(|| {
                recorder.log_state(sim, tally.ee_error(), output)?;
                let Some(ssm) = &tally.ssm else {
                    return Ok(());
                };
                let separations =
                    sim.scene()
                        .people
                        .iter()
                        .zip(&ssm.people)
                        .filter_map(|(person, s)| {
                            s.map(|s| (person.name.as_str(), s.separation, s.protective))
                        });
                recorder.log_ssm(ssm.judged_at, separations, ssm.verdict.as_ref())
            })
            .map_err(|message| RunError::Failed { tick, message })
    }
}
