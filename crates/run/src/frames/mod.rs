//! Camera frames from exposure to delivery.
//!
//! A frame exposed at tick t is first needed when its reading is due, at t +
//! `latency_ticks`; a frame nobody reads is needed only by an observer. So the sensor
//! model and the reader of a frame run on a worker thread while the loop steps the physics
//! on, and the loop collects the result at a tick the scene fixes: the due tick, the
//! camera's next exposure, or the end of the run, whichever comes first. A run is therefore
//! the same, bit for bit, as one that developed every frame on the spot
//! (docs/design.md, "Invariants"). The pipeline schedules cameras only: what a reading
//! means is its source's business.

mod darkroom;

use std::collections::VecDeque;
use std::thread::Scope;

use nalgebra::DVector;
use workcell_control::ObstacleEstimate;
use workcell_model::Model;
use workcell_scene::{Camera, Scene};
use workcell_sensor::DepthSensor;
use workcell_sim::Simulation;

use crate::error::RunError;
use crate::observer::{Observed, Observer};
use crate::sources::{EstimateTick, Estimator, FrameReader, Reading};
use crate::stats::FrameStats;
use darkroom::{Darkroom, Developed, Exposure};

/// The scene's cameras as sensors, each with its own random streams.
pub(crate) fn sensors(scene: &Scene) -> Vec<DepthSensor> {
    scene
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| DepthSensor::from_scene(c, scene.seed, i))
        .collect()
}

/// One camera of the pipeline.
struct Channel<'scope> {
    sensor: &'scope DepthSensor,
    darkroom: Darkroom,
    /// Its place among the cameras whose frames are read (their newest readings), if
    /// they are read.
    read: Option<usize>,
    latency: u64,
    /// Frames per tick (rate × step).
    frames_per_tick: f64,
    next_frame: u64,
    /// The first tick whose exposure is observed with its depth image.
    next_depth: u64,
    camera: &'scope Camera,
    /// Readings with the tick they are due at, in exposure order.
    in_flight: VecDeque<(u64, Box<dyn Reading>)>,
}

/// Every camera's frames, from exposure (at the ticks the camera's rate fixes) through
/// development beside the loop to delivery of their readings at exposure + latency.
pub(crate) struct FramePipeline<'scope, 'env> {
    scope: &'scope Scope<'scope, 'env>,
    channels: Vec<Channel<'scope>>,
    /// Per camera read, in the scene's camera order: its newest reading that is due.
    newest: Vec<Option<Box<dyn Reading>>>,
    /// Makes the controller's estimate from the newest readings.
    estimator: Option<Box<dyn Estimator>>,
    pub stats: FrameStats,
}

impl<'scope, 'env> FramePipeline<'scope, 'env> {
    /// The pipeline of `scene`'s cameras (`sensors`), `readers` reading some cameras'
    /// frames for `estimator`; frames develop on threads of `scope`.
    pub fn new(
        scope: &'scope Scope<'scope, 'env>,
        scene: &'scope Scene,
        sensors: &'scope [DepthSensor],
        mut readers: Vec<(usize, Box<dyn FrameReader>)>,
        estimator: Option<Box<dyn Estimator>>,
    ) -> Self {
        let mut read = 0;
        let channels = sensors
            .iter()
            .zip(&scene.cameras)
            .enumerate()
            .map(|(c, (sensor, camera))| {
                let reader = readers
                    .iter()
                    .position(|(camera, _)| *camera == c)
                    .map(|k| readers.swap_remove(k).1);
                let place = reader.is_some().then(|| {
                    read += 1;
                    read - 1
                });
                Channel {
                    sensor,
                    read: place,
                    darkroom: Darkroom::new(reader),
                    latency: camera.latency_ticks,
                    frames_per_tick: camera.rate_hz * scene.step,
                    next_frame: 0,
                    next_depth: 0,
                    camera,
                    in_flight: VecDeque::new(),
                }
            })
            .collect();
        FramePipeline {
            scope,
            channels,
            newest: (0..read).map(|_| None).collect(),
            estimator,
            stats: FrameStats::default(),
        }
    }

    /// Exposes the frames due at `tick` (at `time`, with the joints `q` measured then),
    /// then collects the frames whose readings are due now (with no latency, the ones just
    /// exposed). A camera's previous frame is collected before its next exposure.
    pub fn expose(
        &mut self,
        tick: u64,
        time: f64,
        sim: &Simulation,
        q: &DVector<f64>,
        observer: &mut Observed<'_>,
    ) -> Result<(), RunError> {
        let depth_every = observer.observer.interest().depth_every;
        for c in 0..self.channels.len() {
            let channel = &self.channels[c];
            // Frame k is exposed at tick ⌊k / (rate · step)⌋.
            if (channel.next_frame as f64 / channel.frames_per_tick).floor() as u64 != tick {
                continue;
            }
            // The camera's previous frame is finished first: its buffers are reused.
            self.collect(c, tick, true, observer)?;
            let channel = &mut self.channels[c];
            let exposure = Exposure {
                camera: c,
                tick,
                time,
                due: match channel.read {
                    Some(_) => tick + channel.latency,
                    None => u64::MAX,
                },
                truth: channel.darkroom.truth_at_exposure(sim),
                encode_depth: depth_every.is_some() && tick >= channel.next_depth,
                fault: channel.camera.fault_at(time),
            };
            let index = channel.next_frame;
            channel.darkroom.expose(
                self.scope,
                channel.sensor,
                sim.snapshot(),
                index,
                q,
                exposure,
            );
            channel.next_frame += 1;
        }
        for c in 0..self.channels.len() {
            self.collect(c, tick, false, observer)?;
        }
        Ok(())
    }

    /// Writes into `out` the estimate the controller has at `tick` (simulated time
    /// `time`), with the joints `q` measured then: the source's estimate from each camera's
    /// newest reading due by then; `out` stays as it was until a reading has arrived. An
    /// error is the observer's.
    pub fn estimate(
        &mut self,
        tick: u64,
        time: f64,
        model: &Model,
        q: &DVector<f64>,
        out: &mut Option<ObstacleEstimate>,
        observer: &mut dyn Observer,
    ) -> Result<(), String> {
        let mut changed = false;
        for channel in &mut self.channels {
            let Some(place) = channel.read else {
                continue;
            };
            while channel
                .in_flight
                .front()
                .is_some_and(|(due, _)| *due <= tick)
            {
                self.newest[place] = channel.in_flight.pop_front().map(|(_, reading)| reading);
                changed = true;
            }
        }
        let Some(estimator) = &mut self.estimator else {
            return Ok(());
        };
        let at = EstimateTick {
            time,
            model,
            q,
            changed,
        };
        estimator.estimate(&at, &mut self.newest, out, &mut self.stats.fusing, observer)
    }

    /// Collects every frame still developing when the run ends at `tick`, so that it is
    /// counted and observed too.
    pub fn finish(&mut self, tick: u64, observer: &mut Observed<'_>) -> Result<(), RunError> {
        for c in 0..self.channels.len() {
            self.collect(c, tick, true, observer)?;
        }
        Ok(())
    }

    /// Takes in camera `c`'s frame if it is due at `tick` (any frame with `force`) and
    /// makes its darkroom idle again. An observer's error names the tick of the exposure.
    fn collect(
        &mut self,
        c: usize,
        tick: u64,
        force: bool,
        observer: &mut Observed<'_>,
    ) -> Result<(), RunError> {
        if let Some(mut done) = self.channels[c].darkroom.collect(tick, force) {
            let exposed = done.exposure.tick;
            self.take(&mut done, observer)
                .map_err(|message| RunError::Failed {
                    tick: exposed,
                    message,
                })?;
            self.channels[c].darkroom.give_back(done.frame, done.reader);
        }
        Ok(())
    }

    /// Takes in a developed frame: counts it, scores its reading, shows it to the observer
    /// and queues it for the estimator, and shows the depth image.
    fn take(
        &mut self,
        developed: &mut Developed,
        observer: &mut Observed<'_>,
    ) -> Result<(), String> {
        let exposure = &developed.exposure;
        let (c, time) = (exposure.camera, exposure.time);
        self.stats.sensing.add(developed.sensor_s);
        if let Some(seconds) = developed.reader_s {
            self.stats.reading.add(seconds);
        }
        let channel = &mut self.channels[c];
        if !developed.captured {
            if channel.read.is_some() {
                self.stats.health.entry(c).or_default().dropped += 1;
            }
            return Ok(());
        }
        self.stats.captured += 1;
        if let Some(reading) = developed.reading.take() {
            if let Some(error) = reading.error() {
                self.stats.error.add(error);
            }
            if let Some(sample) = reading.health() {
                self.stats.health.entry(c).or_default().add(time, &sample);
            }
            observer.reading(time, reading.seen())?;
            channel.in_flight.push_back((exposure.due, reading));
        }
        if let (Some(interval), Some(png)) = (
            observer.observer.interest().depth_every,
            developed.depth_png.take(),
        ) {
            observer.depth_image(c, time, &developed.frame, png?)?;
            channel.next_depth = exposure.tick + interval;
        }
        Ok(())
    }
}
