//! Camera frames from exposure to delivery.
//!
//! A frame exposed at tick t is first needed when its reading is due, at t +
//! `latency_ticks`; a frame nobody reads is needed only for the recording. So the sensor
//! model and the reader of a frame run on a worker thread while the loop steps the physics
//! on, and the loop collects the result at a tick the scene fixes: the due tick, the
//! camera's next exposure, or the end of the run, whichever comes first. A run is therefore
//! the same, bit for bit, as one that developed every frame on the spot
//! (docs/design.md, "Invariants").

use std::collections::VecDeque;
use std::thread::Scope;

use nalgebra::DVector;
use workcell_control::ObstacleEstimate;
use workcell_model::{Data, Model, PosedCapsule};
use workcell_perception::{
    CameraView, ControlPoint, FusedOutput, FusionSettings, SelfFilter, fuse,
};
use workcell_scene::{Camera, Scene};
use workcell_sensor::{DepthSensor, Frame};
use workcell_sim::Simulation;

use super::RunError;
use super::darkroom::{Darkroom, Developed, Exposure};
use super::tally::{ErrorStats, HealthSample, HealthStats, Stopwatch};
use crate::record::Recorder;

/// Reads one camera's frames for the controller.
pub(crate) trait FrameReader: Send {
    /// The true distance that the frame's estimate is scored against, when only the
    /// simulation at exposure knows it (on the loop's thread).
    fn truth_at_exposure(&self, _sim: &Simulation) -> Option<f64> {
        None
    }

    /// Reads a captured frame exposed at `time` with the joints `q` measured then, on the
    /// frame's worker thread; `truth` is what [`FrameReader::truth_at_exposure`] gave.
    fn read(
        &mut self,
        frame: &Frame,
        q: &DVector<f64>,
        time: f64,
        truth: Option<f64>,
    ) -> Box<dyn Reading>;
}

/// What a reader made of a frame; it reaches the controller when it is due.
pub(crate) trait Reading: Send {
    /// |estimated − true distance| of the frame, when both exist (the accuracy figures).
    fn error(&self) -> Option<f64>;

    /// Logs the reading of a frame exposed at `time`.
    fn record(&self, recorder: &Recorder, time: f64) -> Result<(), String>;

    /// The controller's obstacle estimate at a tick whose measured joints are `q`, written
    /// into `out`.
    fn estimate(&mut self, model: &Model, q: &DVector<f64>, out: &mut ObstacleEstimate);

    /// The camera's health as the reader judged it from this frame, if it judges it.
    fn health(&self) -> Option<HealthSample> {
        None
    }

    /// The reading as the fusion of several cameras takes it, if it can be fused.
    fn view(&self) -> Option<CameraView<'_>> {
        None
    }
}

/// How the readings of several cameras become one estimate.
pub(crate) struct Fusion {
    pub control_points: Vec<ControlPoint>,
    pub settings: FusionSettings,
    /// Points inside the robot (its capsules, inflated by this filter) hold no obstacle.
    pub self_filter: SelfFilter,
    data: Data,
    capsules: Vec<PosedCapsule>,
}

impl Fusion {
    pub fn new(
        model: &Model,
        control_points: Vec<ControlPoint>,
        settings: FusionSettings,
        self_filter: SelfFilter,
    ) -> Self {
        Fusion {
            control_points,
            settings,
            self_filter,
            data: Data::new(model),
            capsules: Vec::new(),
        }
    }

    /// The fused estimate of `views`, with the robot at the measured joints `q`.
    fn fuse(&mut self, model: &Model, q: &DVector<f64>, views: &[CameraView<'_>]) -> FusedOutput {
        model.forward_kinematics(&mut self.data, q);
        model.posed_capsules(&self.data, &mut self.capsules);
        let (filter, capsules) = (&self.self_filter, &self.capsules);
        fuse(&self.control_points, views, &self.settings, |p| {
            filter.is_robot(capsules, p)
        })
    }
}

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
    darkroom: Darkroom<'scope>,
    /// Its frames are read (by the obstacle source's reader).
    read: bool,
    latency: u64,
    /// Frames per tick (rate × step).
    frames_per_tick: f64,
    next_frame: u64,
    /// The first tick whose exposure is recorded with its depth image.
    next_depth: u64,
    camera: &'scope Camera,
    /// Readings with the tick they are due at, in exposure order.
    in_flight: VecDeque<(u64, Box<dyn Reading>)>,
    /// The newest reading that is due.
    latest: Option<Box<dyn Reading>>,
}

/// What the pipeline counted and timed, for the metrics.
#[derive(Default)]
pub(crate) struct FrameStats {
    /// Frames captured (dropped ones not counted).
    pub captured: u64,
    pub sensing: Stopwatch,
    pub reading: Stopwatch,
    /// Fusing the cameras' newest readings, when several are read.
    pub fusing: Stopwatch,
    /// |estimated − true distance| over the frames that had both.
    pub error: ErrorStats,
    /// Each read camera's health over its frames, by camera index.
    pub health: std::collections::BTreeMap<usize, HealthStats>,
}

/// Every camera's frames, from exposure (at the ticks the camera's rate fixes) through
/// development beside the loop to delivery of their readings at exposure + latency.
pub(crate) struct FramePipeline<'scope, 'env> {
    scope: &'scope Scope<'scope, 'env>,
    recorder: Option<&'scope Recorder>,
    channels: Vec<Channel<'scope>>,
    /// Record depth images no more often than every this many ticks.
    depth_every: Option<u64>,
    /// With several cameras read: how their readings become one estimate (made again
    /// when a camera's newest reading changes).
    fusion: Option<Box<Fusion>>,
    pub stats: FrameStats,
}

impl<'scope, 'env> FramePipeline<'scope, 'env> {
    /// The pipeline of `scene`'s cameras (`sensors`), `readers` reading some cameras'
    /// frames (fused by `fusion` when more than one); frames develop on threads of `scope`.
    pub fn new(
        scope: &'scope Scope<'scope, 'env>,
        scene: &'scope Scene,
        sensors: &'scope [DepthSensor],
        mut readers: Vec<(usize, Box<dyn FrameReader>)>,
        fusion: Option<Box<Fusion>>,
        recorder: Option<&'scope Recorder>,
        depth_every: Option<u64>,
    ) -> Self {
        let channels = sensors
            .iter()
            .zip(&scene.cameras)
            .enumerate()
            .map(|(c, (sensor, camera))| {
                let reader = readers
                    .iter()
                    .position(|(camera, _)| *camera == c)
                    .map(|k| readers.swap_remove(k).1);
                Channel {
                    sensor,
                    read: reader.is_some(),
                    darkroom: Darkroom::new(reader),
                    latency: camera.latency_ticks,
                    frames_per_tick: camera.rate_hz * scene.step,
                    next_frame: 0,
                    next_depth: 0,
                    camera,
                    in_flight: VecDeque::new(),
                    latest: None,
                }
            })
            .collect();
        FramePipeline {
            scope,
            recorder,
            channels,
            depth_every,
            fusion,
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
        recording: &mut Stopwatch,
    ) -> Result<(), RunError> {
        for c in 0..self.channels.len() {
            let channel = &self.channels[c];
            // Frame k is exposed at tick ⌊k / (rate · step)⌋.
            if (channel.next_frame as f64 / channel.frames_per_tick).floor() as u64 != tick {
                continue;
            }
            // The camera's previous frame is finished first: its buffers are reused.
            self.collect(c, tick, true, recording)?;
            let channel = &mut self.channels[c];
            let truth = match &channel.darkroom {
                Darkroom::Idle {
                    reader: Some(reader),
                    ..
                } => reader.truth_at_exposure(sim),
                _ => None,
            };
            let exposure = Exposure {
                camera: c,
                tick,
                time,
                due: if channel.read {
                    tick + channel.latency
                } else {
                    u64::MAX
                },
                truth,
                record_depth: self.recorder.is_some()
                    && self.depth_every.is_some()
                    && tick >= channel.next_depth,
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
            self.collect(c, tick, false, recording)?;
        }
        Ok(())
    }

    /// Writes into `out` the estimate the controller has at `tick` (simulated time
    /// `time`), with the joints `q` measured then: the newest reading due by then, or with
    /// several cameras the fusion of each camera's newest, whose ages are recorded;
    /// `out` stays as it was until a reading has arrived. An error is the recording's.
    pub fn estimate(
        &mut self,
        tick: u64,
        time: f64,
        model: &Model,
        q: &DVector<f64>,
        out: &mut Option<ObstacleEstimate>,
    ) -> Result<(), String> {
        let mut changed = false;
        for channel in &mut self.channels {
            while channel
                .in_flight
                .front()
                .is_some_and(|(due, _)| *due <= tick)
            {
                channel.latest = channel.in_flight.pop_front().map(|(_, reading)| reading);
                changed = true;
            }
        }
        let Some(fusion) = &mut self.fusion else {
            if let Some(reading) = self
                .channels
                .iter_mut()
                .find_map(|channel| channel.latest.as_deref_mut())
            {
                reading.estimate(model, q, out.get_or_insert_with(Default::default));
            }
            return Ok(());
        };
        if changed {
            let (names, views): (Vec<&str>, Vec<CameraView<'_>>) = self
                .channels
                .iter()
                .filter_map(|channel| {
                    let view = channel.latest.as_ref()?.view()?;
                    Some((channel.camera.name.as_str(), view))
                })
                .unzip();
            let fused = self.stats.fusing.time(|| fusion.fuse(model, q, &views));
            if let Some(recorder) = self.recorder {
                let ages = names
                    .iter()
                    .zip(&fused.frame_times)
                    .map(|(name, frame_time)| (*name, time - frame_time));
                recorder.log_fusion_ages(time, time - fused.frame_time, ages)?;
            }
            // Only this pipeline writes `out`: it holds the fused estimate until the next.
            *out = Some(super::perceived::estimate_of(
                fused.frame_time,
                &fused.points,
                fused.stop,
            ));
        }
        Ok(())
    }

    /// Collects every frame still developing when the run ends at `tick`, so that it is
    /// counted and recorded too.
    pub fn finish(&mut self, tick: u64, recording: &mut Stopwatch) -> Result<(), RunError> {
        for c in 0..self.channels.len() {
            self.collect(c, tick, true, recording)?;
        }
        Ok(())
    }

    /// Takes in camera `c`'s frame if it is due at `tick` (any frame with `force`) and
    /// makes its darkroom idle again. A recording error names the tick of the exposure.
    fn collect(
        &mut self,
        c: usize,
        tick: u64,
        force: bool,
        recording: &mut Stopwatch,
    ) -> Result<(), RunError> {
        if let Some(mut done) = self.channels[c].darkroom.collect(tick, force) {
            let exposed = done.exposure.tick;
            self.take(&mut done, recording)
                .map_err(|message| RunError::Failed {
                    tick: exposed,
                    message,
                })?;
            self.channels[c].darkroom.give_back(done.frame, done.reader);
        }
        Ok(())
    }

    /// Takes in a developed frame: counts it, scores and records its reading and queues
    /// that for the controller, and records the depth image.
    fn take(&mut self, developed: &mut Developed, recording: &mut Stopwatch) -> Result<(), String> {
        let exposure = &developed.exposure;
        let (c, time) = (exposure.camera, exposure.time);
        self.stats.sensing.add(developed.sensor_s);
        if let Some(seconds) = developed.reader_s {
            self.stats.reading.add(seconds);
        }
        if !developed.captured {
            if self.channels[c].read {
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
            if let Some(recorder) = self.recorder {
                recording.time(|| reading.record(recorder, time))?;
            }
            self.channels[c]
                .in_flight
                .push_back((exposure.due, reading));
        }
        if let (Some(recorder), Some(interval), Some(png)) =
            (self.recorder, self.depth_every, developed.depth_png.take())
        {
            let png = png?;
            recording.time(|| recorder.log_encoded_frame(c, time, &developed.frame, png))?;
            self.channels[c].next_depth = exposure.tick + interval;
        }
        Ok(())
    }
}
