//! A camera's darkroom: where one frame at a time is developed (the sensor model, then
//! the frame's reader, then the PNG of a recorded depth image), on the spot or on the
//! camera's worker thread beside the loop, and handed back with its buffers.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::Scope;
use std::time::Instant;

use nalgebra::DVector;
use workcell_scene::{CameraFaultKind, Snapshot};
use workcell_sensor::{DepthSensor, Frame};
use workcell_sim::Simulation;

use crate::sources::{FrameReader, Reading};

/// An exposure: when it happened and what its reading needs from that moment.
pub(crate) struct Exposure {
    pub camera: usize,
    pub tick: u64,
    pub time: f64,
    /// The tick the reading must reach the controller at; `u64::MAX` when nothing reads the
    /// frame.
    pub due: u64,
    /// What [`FrameReader::truth_at_exposure`] gave.
    pub truth: Option<f64>,
    /// An observer takes the frame's depth image (then it is encoded with the frame).
    pub encode_depth: bool,
    /// The scene's camera fault at this exposure, if any.
    pub fault: Option<CameraFaultKind>,
}

/// A developed frame, with the reader and frame buffer handed back for the next one.
pub(crate) struct Developed {
    pub exposure: Exposure,
    /// False when the sensor dropped the frame (then `frame` holds an older image).
    pub captured: bool,
    pub frame: Frame,
    pub reader: Option<Box<dyn FrameReader>>,
    pub reading: Option<Box<dyn Reading>>,
    /// The encoded depth image, when the frame was captured and an observer takes it.
    pub depth_png: Option<Result<Vec<u8>, String>>,
    /// Seconds spent in the sensor model and in the reader.
    pub sensor_s: f64,
    pub reader_s: Option<f64>,
}

/// Renders frame `index` of `sensor` from `snapshot` into `frame` and lets `reader` read
/// it, with the joints `q` measured at exposure.
fn develop(
    sensor: &DepthSensor,
    snapshot: &Snapshot,
    index: u64,
    mut frame: Frame,
    mut reader: Option<Box<dyn FrameReader>>,
    q: &DVector<f64>,
    exposure: Exposure,
) -> Developed {
    let start = Instant::now();
    let captured = match exposure.fault {
        None => sensor.capture_into(snapshot, index, &mut frame),
        Some(CameraFaultKind::Covered) => {
            // A covered lens returns nothing anywhere.
            let captured = sensor.capture_into(snapshot, index, &mut frame);
            frame.depth.fill(0.0);
            captured
        }
        // A frozen camera sends its last frame again (the buffer still holds it); before
        // its first frame there is nothing to send.
        Some(CameraFaultKind::Frozen) => !frame.depth.is_empty(),
    };
    let sensor_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let reading = match (&mut reader, captured) {
        (Some(reader), true) => Some(reader.read(&frame, q, exposure.time, exposure.truth)),
        _ => None,
    };
    let reader_s = reading.is_some().then(|| start.elapsed().as_secs_f64());
    let depth_png = (captured && exposure.encode_depth)
        .then(|| frame.depth_png().map_err(|e| format!("depth image: {e}")));
    Developed {
        exposure,
        captured,
        frame,
        reader,
        reading,
        depth_png,
        sensor_s,
        reader_s,
    }
}

/// Runs `work` on a thread of rayon's pool. The sensor model's passes then split their rows
/// from inside the pool, with that thread taking its share, instead of each pass being
/// handed to the pool from outside and waited for (measured: 15–20 % more frames per
/// second in a run with an ideal camera).
fn in_pool<T: Send>(work: impl FnOnce() -> T + Send) -> T {
    rayon::scope(|_| work())
}

/// One exposure for a camera's worker thread to develop.
struct Job {
    snapshot: Snapshot,
    index: u64,
    frame: Frame,
    reader: Option<Box<dyn FrameReader>>,
    q: DVector<f64>,
    exposure: Exposure,
}

/// A camera's worker thread: made at the first frame developed beside the loop and kept
/// for the run (a thread per frame cost a thread's creation each time), it waits for its
/// next job without spinning.
struct Worker {
    jobs: SyncSender<Job>,
    developed: Receiver<Developed>,
}

impl Worker {
    /// A thread of `scope` that develops `sensor`'s frames as they come, until the darkroom
    /// is dropped.
    fn start<'scope>(scope: &'scope Scope<'scope, '_>, sensor: &'scope DepthSensor) -> Worker {
        let (jobs, incoming) = sync_channel::<Job>(1);
        let (finished, developed) = sync_channel(1);
        scope.spawn(move || {
            for job in incoming {
                let Job {
                    snapshot,
                    index,
                    frame,
                    reader,
                    q,
                    exposure,
                } = job;
                let done =
                    in_pool(|| develop(sensor, &snapshot, index, frame, reader, &q, exposure));
                if finished.send(done).is_err() {
                    break;
                }
            }
        });
        Worker { jobs, developed }
    }
}

/// A camera's frame being developed, or the buffers waiting for its next exposure.
// One per camera: the size of the idle state does not matter.
#[allow(clippy::large_enum_variant)]
enum State {
    Idle {
        frame: Frame,
        reader: Option<Box<dyn FrameReader>>,
    },
    /// On the worker thread, with the tick its output is due at.
    Developing { due: u64 },
    /// Developed on the spot: its output was due at once.
    Developed(Box<Developed>),
    /// Only while a frame is handed from one state to the other.
    Empty,
}

/// Where a camera's frames are developed, one at a time.
pub(crate) struct Darkroom {
    state: State,
    /// The camera's worker thread, once a frame has been developed beside the loop.
    worker: Option<Worker>,
}

impl Darkroom {
    /// A darkroom whose frames `reader` reads (none: they are only counted and recorded).
    pub fn new(reader: Option<Box<dyn FrameReader>>) -> Self {
        Darkroom {
            state: State::Idle {
                frame: Frame::default(),
                reader,
            },
            worker: None,
        }
    }

    /// Starts developing frame `index` of `sensor` from `snapshot`, with the joints `q`
    /// measured at exposure. A frame whose output is due at once is developed on the spot,
    /// as is every frame of a run inside rayon's pool; any other on the camera's worker
    /// thread (a thread of `scope`, made for the first such frame). Either way the sensor
    /// model spreads its rows over rayon's threads, which share the cores with the loop.
    /// The darkroom must be idle; `sensor` must be the same at every exposure.
    pub fn expose<'scope>(
        &mut self,
        scope: &'scope Scope<'scope, '_>,
        sensor: &'scope DepthSensor,
        snapshot: Snapshot,
        index: u64,
        q: &DVector<f64>,
        exposure: Exposure,
    ) {
        let State::Idle { frame, reader } = std::mem::replace(&mut self.state, State::Empty) else {
            panic!("a camera exposes again before its last frame was collected");
        };
        let due = exposure.due;
        // Inside rayon's pool (runs in parallel, say) a frame is developed on the spot too:
        // a pool thread waiting for a frame whose work waits in that same pool could wait
        // for ever, and the other runs keep the cores busy anyway.
        self.state = if due <= exposure.tick || rayon::current_thread_index().is_some() {
            let developed =
                in_pool(|| develop(sensor, &snapshot, index, frame, reader, q, exposure));
            State::Developed(Box::new(developed))
        } else {
            let worker = self
                .worker
                .get_or_insert_with(|| Worker::start(scope, sensor));
            let job = Job {
                snapshot,
                index,
                frame,
                reader,
                q: q.clone(),
                exposure,
            };
            if worker.jobs.send(job).is_err() {
                panic!("a camera's worker thread has stopped");
            }
            State::Developing { due }
        };
    }

    /// The frame in development, once it is finished, if one is in development and either
    /// `force` is set or its output is due at `tick`. `give_back` then returns the buffers.
    pub fn collect(&mut self, tick: u64, force: bool) -> Option<Developed> {
        match self.state {
            State::Developing { due } if force || due <= tick => {}
            State::Developed(_) => {}
            _ => return None,
        }
        match std::mem::replace(&mut self.state, State::Empty) {
            // A worker that panicked sends nothing; the scope raises its panic when it ends.
            State::Developing { .. } => Some(
                (self.worker.as_ref())
                    .and_then(|worker| worker.developed.recv().ok())
                    .unwrap_or_else(|| panic!("a camera's worker thread has stopped")),
            ),
            State::Developed(developed) => Some(*developed),
            _ => unreachable!("matched above"),
        }
    }

    /// What the idle darkroom's reader wants to know of the simulation at exposure.
    pub fn truth_at_exposure(&self, sim: &Simulation) -> Option<f64> {
        match &self.state {
            State::Idle {
                reader: Some(reader),
                ..
            } => reader.truth_at_exposure(sim),
            _ => None,
        }
    }

    /// Makes the darkroom idle again with the buffers of a collected frame.
    pub fn give_back(&mut self, frame: Frame, reader: Option<Box<dyn FrameReader>>) {
        self.state = State::Idle { frame, reader };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::Assembly;
    use crate::sources::Feed;
    use workcell_control::ObstacleEstimate;
    use workcell_scene::load_scene;

    fn exposure(tick: u64, time: f64, due: u64) -> Exposure {
        Exposure {
            camera: 0,
            tick,
            time,
            due,
            truth: None,
            encode_depth: false,
            fault: None,
        }
    }

    /// Frames developed on a worker thread, collected when due, equal frames developed on
    /// the spot: the same images and the same readings, frame after frame, with the
    /// buffers and the reader's state handed back in between.
    #[test]
    fn frames_developed_beside_the_loop_equal_frames_developed_on_the_spot() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/s002_occluded_box.toml"
        );
        let scene = load_scene(path).expect("the scene loads");
        let sensor = DepthSensor::from_scene(&scene.cameras[0], scene.seed, 0);
        let reader = || {
            let assembly = Assembly::new(&scene).expect("assembles");
            let Feed::Frames { mut readers, .. } = assembly.obstacles.into_feed(&scene) else {
                panic!("perception reads the camera's frames, unfused");
            };
            let (camera, reader) = readers.pop().expect("one reader");
            assert_eq!(camera, 0);
            Some(reader)
        };
        let mut sim = Simulation::new(&scene);
        let model = &scene.robot.model;
        let mut data = workcell_model::Data::new(model);
        let mut hold = DVector::zeros(model.dof());
        let mut step = |sim: &mut Simulation| {
            model.gravity_torques(&mut data, &sim.q().clone(), &mut hold);
            sim.step(&hold).expect("steps");
        };
        // The box comes within the zone of the arm's control points from about 2 s on.
        for _ in 0..2500 {
            step(&mut sim);
        }
        let mut seen = 0;
        std::thread::scope(|scope| {
            let mut on_the_spot = Darkroom::new(reader());
            let mut beside = Darkroom::new(reader());
            for index in 0..4u64 {
                let tick = sim.tick();
                let q = sim.q().clone();
                let time = sim.time();
                on_the_spot.expose(
                    scope,
                    &sensor,
                    sim.snapshot(),
                    index,
                    &q,
                    exposure(tick, time, tick),
                );
                beside.expose(
                    scope,
                    &sensor,
                    sim.snapshot(),
                    index,
                    &q,
                    exposure(tick, time, tick + 33),
                );
                let mut spot = on_the_spot.collect(tick, false).expect("developed at once");
                assert!(beside.collect(tick + 32, false).is_none(), "not due yet");
                let mut later = beside.collect(tick + 33, false).expect("due");
                assert!(spot.captured && later.captured);
                assert_eq!(spot.frame, later.frame, "frame {index}");
                let estimate = |developed: &mut Developed| {
                    let mut estimate = ObstacleEstimate::default();
                    let reading = developed.reading.as_mut().expect("read");
                    reading.estimate(model, &q, &mut estimate);
                    estimate
                };
                let (a, b) = (estimate(&mut spot), estimate(&mut later));
                assert_eq!(a, b, "frame {index}");
                seen += a.points.len();
                on_the_spot.give_back(spot.frame, spot.reader);
                beside.give_back(later.frame, later.reader);
                for _ in 0..33 {
                    step(&mut sim);
                }
            }
        });
        assert!(seen > 0, "the box is seen");
    }
}
