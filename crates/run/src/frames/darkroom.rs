//! A camera's darkroom: where one frame at a time is developed (the sensor model, then
//! the frame's reader, then the PNG of a recorded depth image), on the spot or on a worker
//! thread beside the loop, and handed back with its buffers.

use std::thread::{Scope, ScopedJoinHandle};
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

/// A camera's frame being developed, or the buffers waiting for its next exposure.
// One per camera: the size of the idle state does not matter.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Darkroom<'scope> {
    Idle {
        frame: Frame,
        reader: Option<Box<dyn FrameReader>>,
    },
    /// On a worker thread, with the tick its output is due at.
    Developing {
        due: u64,
        work: ScopedJoinHandle<'scope, Developed>,
    },
    /// Developed on the spot: its output was due at once.
    Developed(Box<Developed>),
    /// Only while a frame is handed from one state to the other.
    Empty,
}

impl<'scope> Darkroom<'scope> {
    /// A darkroom whose frames `reader` reads (none: they are only counted and recorded).
    pub fn new(reader: Option<Box<dyn FrameReader>>) -> Self {
        Darkroom::Idle {
            frame: Frame::default(),
            reader,
        }
    }

    /// Starts developing frame `index` of `sensor` from `snapshot`, with the joints `q`
    /// measured at exposure. A frame whose output is due at once is developed on the spot,
    /// as is every frame of a run inside rayon's pool; any other on a thread of `scope`.
    /// Either way the sensor model spreads its rows over rayon's threads, which share the
    /// cores with the loop. The darkroom must be idle.
    pub fn expose<'env>(
        &mut self,
        scope: &'scope Scope<'scope, 'env>,
        sensor: &'scope DepthSensor,
        snapshot: Snapshot,
        index: u64,
        q: &DVector<f64>,
        exposure: Exposure,
    ) {
        let Darkroom::Idle { frame, reader } = std::mem::replace(self, Darkroom::Empty) else {
            panic!("a camera exposes again before its last frame was collected");
        };
        let due = exposure.due;
        // Inside rayon's pool (runs in parallel, say) a frame is developed on the spot too:
        // a pool thread waiting for a frame whose work waits in that same pool could wait
        // for ever, and the other runs keep the cores busy anyway.
        *self = if due <= exposure.tick || rayon::current_thread_index().is_some() {
            let developed =
                in_pool(|| develop(sensor, &snapshot, index, frame, reader, q, exposure));
            Darkroom::Developed(Box::new(developed))
        } else {
            let q = q.clone();
            let work = scope.spawn(move || {
                in_pool(|| develop(sensor, &snapshot, index, frame, reader, &q, exposure))
            });
            Darkroom::Developing { due, work }
        };
    }

    /// The frame in development, once it is finished, if one is in development and either
    /// `force` is set or its output is due at `tick`. `give_back` then returns the buffers.
    pub fn collect(&mut self, tick: u64, force: bool) -> Option<Developed> {
        match self {
            Darkroom::Developing { due, .. } if force || *due <= tick => {}
            Darkroom::Developed(_) => {}
            _ => return None,
        }
        match std::mem::replace(self, Darkroom::Empty) {
            Darkroom::Developing { work, .. } => Some(
                work.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            ),
            Darkroom::Developed(developed) => Some(*developed),
            _ => unreachable!("matched above"),
        }
    }

    /// What the idle darkroom's reader wants to know of the simulation at exposure.
    pub fn truth_at_exposure(&self, sim: &Simulation) -> Option<f64> {
        match self {
            Darkroom::Idle {
                reader: Some(reader),
                ..
            } => reader.truth_at_exposure(sim),
            _ => None,
        }
    }

    /// Makes the darkroom idle again with the buffers of a collected frame.
    pub fn give_back(&mut self, frame: Frame, reader: Option<Box<dyn FrameReader>>) {
        *self = Darkroom::Idle { frame, reader };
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
