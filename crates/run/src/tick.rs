//! One tick of the loop (docs/design.md, "The tick"): measure the joints, expose camera
//! frames (they develop beside the physics, see `frames`), take the obstacle estimate that
//! is due, let the supervisor judge, let the controller compute its output, saturate the
//! torques, step the physics, tally, and show the observer what is due.

use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use workcell_control::{
    ControlInput, ControlOutput, Controller, ObstacleEstimate, ReferencePhase, saturate,
};
use workcell_model::Model;
use workcell_safety::Verdict;
use workcell_scene::{Scene, Stream, stream_seed};
use workcell_sim::Simulation;

use crate::error::RunError;
use crate::frames::FramePipeline;
use crate::observer::{Observed, Progress, TickState};
use crate::sources::SimulationReader;
use crate::sources::ground_truth::GroundTruth;
use crate::ssm::{Supervision, phase_of};
use crate::stats::Stopwatch;
use crate::tally::Tally;

/// Gaussian noise on the measured joint state, from its own random stream.
struct EncoderNoise {
    rng: ChaCha8Rng,
    position: Normal<f64>,
    velocity: Normal<f64>,
}

impl EncoderNoise {
    fn of(scene: &Scene) -> Self {
        let noise = scene.robot.encoder_noise;
        let normal = |std: f64| Normal::new(0.0, std).expect("checked by the loader");
        EncoderNoise {
            rng: ChaCha8Rng::seed_from_u64(stream_seed(scene.seed, Stream::Encoders)),
            position: normal(noise.position_std),
            velocity: normal(noise.velocity_std),
        }
    }
}

/// Speed and separation monitoring acting on the robot, and the ground truth it reads
/// when the controller has no obstacle source.
pub(crate) struct Supervised {
    pub supervision: Supervision,
    pub truth: Option<(GroundTruth, ObstacleEstimate)>,
}

/// The loop's state between ticks.
pub(crate) struct Run<'s> {
    scene: &'s Scene,
    model: &'s Model,
    pub sim: Simulation,
    controller: Box<dyn Controller>,
    /// The controller's output of the current tick (saturated after the control stage).
    output: ControlOutput,
    encoder: EncoderNoise,
    q_measured: DVector<f64>,
    qd_measured: DVector<f64>,
    /// The obstacle source that reads the simulation at every tick, if it is not a camera's.
    every_tick: Option<Box<dyn SimulationReader>>,
    /// The latest obstacle estimate (none before the first arrives).
    estimate: Option<ObstacleEstimate>,
    pub supervised: Option<Supervised>,
    pub physics: Stopwatch,
    pub control: Stopwatch,
}

impl<'s> Run<'s> {
    pub fn new(
        scene: &'s Scene,
        controller: Box<dyn Controller>,
        every_tick: Option<Box<dyn SimulationReader>>,
        supervised: Option<Supervised>,
    ) -> Self {
        let model = &scene.robot.model;
        let n = model.dof();
        Run {
            scene,
            model,
            sim: Simulation::new(scene),
            controller,
            output: ControlOutput::new(n),
            encoder: EncoderNoise::of(scene),
            q_measured: DVector::zeros(n),
            qd_measured: DVector::zeros(n),
            every_tick,
            estimate: None,
            supervised,
            physics: Stopwatch::default(),
            control: Stopwatch::default(),
        }
    }

    /// Where the run has got to after `ticks_done` ticks.
    pub fn progress(&self, ticks_done: u64) -> Progress<'_> {
        Progress {
            ticks_done,
            started_at: self.scene.time_of(ticks_done - 1),
            ended_at: self.scene.time_of(ticks_done),
            output: &self.output,
            q: self.sim.q(),
        }
    }

    /// One tick: the design's steps, in order.
    pub fn tick(
        &mut self,
        tick: u64,
        frames: &mut FramePipeline<'_, '_>,
        tally: &mut Tally<'_>,
        observed: &mut Observed<'_>,
    ) -> Result<(), RunError> {
        let time = self.scene.time_of(tick);
        self.measure();
        frames.expose(tick, time, &self.sim, &self.q_measured, observed)?;
        self.estimate_obstacles(tick, time, frames, observed)?;
        let verdict = self.supervise(time);
        let phase = verdict
            .as_ref()
            .map_or(ReferencePhase::real_time(time), phase_of);
        self.control(tick, time, phase)?;
        if let Some(verdict) = &verdict {
            self.protective_stop(verdict);
        }
        if let Some(ssm) = &mut tally.ssm {
            let unseen =
                (self.supervised.as_ref()).is_some_and(|s| s.supervision.limited_by_unseen());
            ssm.verdict(time, self.scene.step, verdict, unseen);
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
        self.observe(tally, observed)
            .map_err(|message| RunError::Failed { tick, message })
    }

    /// The measured joint state: the simulation's with encoder noise.
    fn measure(&mut self) {
        let noise = &mut self.encoder;
        for i in 0..self.model.dof() {
            self.q_measured[i] = self.sim.q()[i] + noise.position.sample(&mut noise.rng);
            self.qd_measured[i] = self.sim.qd()[i] + noise.velocity.sample(&mut noise.rng);
        }
    }

    /// The obstacle estimate for this tick: from the simulation, or from the newest readings
    /// that are due, seen from the measured joints.
    fn estimate_obstacles(
        &mut self,
        tick: u64,
        time: f64,
        frames: &mut FramePipeline<'_, '_>,
        observed: &mut Observed<'_>,
    ) -> Result<(), RunError> {
        if let Some(source) = &mut self.every_tick {
            let estimate = self.estimate.get_or_insert_with(Default::default);
            source.estimate(&self.sim, time, estimate);
            return Ok(());
        }
        frames
            .estimate(
                tick,
                time,
                self.model,
                &self.q_measured,
                &mut self.estimate,
                &mut *observed.observer,
            )
            .map_err(|message| RunError::Failed { tick, message })
    }

    /// The speed and separation supervisor's verdict for this tick, if it is on: from the
    /// estimate the controller sees, or the ground truth it reads for itself.
    fn supervise(&mut self, time: f64) -> Option<Verdict> {
        let supervised = self.supervised.as_mut()?;
        let seen = match &mut supervised.truth {
            Some((truth, estimate)) => {
                truth.estimate(&self.sim, time, estimate);
                Some(&*estimate)
            }
            None => self.estimate.as_ref(),
        };
        Some(supervised.supervision.supervise(
            self.model,
            &self.q_measured,
            &self.qd_measured,
            seen,
            time,
        ))
    }

    /// While `verdict` stops the robot, the brake's torques replace the controller's and
    /// the controller is told where the arm is held.
    fn protective_stop(&mut self, verdict: &Verdict) {
        let Some(supervised) = &mut self.supervised else {
            return;
        };
        supervised.supervision.act(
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

    /// Shows the observer the contacts with people that began at this step and, at its
    /// rate, the state after the step.
    fn observe(&mut self, tally: &Tally<'_>, observed: &mut Observed<'_>) -> Result<(), String> {
        let interest = observed.observer.interest();
        if interest.events {
            for event in tally.pfl_onsets() {
                observed.pfl(event)?;
            }
        }
        let Some(interval) = interest.state_every else {
            return Ok(());
        };
        if !self.sim.tick().is_multiple_of(interval) {
            return Ok(());
        }
        let state = TickState {
            sim: &self.sim,
            output: &self.output,
            ee_error: tally.ee_error(),
            ssm: tally.ssm.as_ref().map(|s| s.state()),
        };
        observed.state(&state)
    }
}
