//! Where the controller's obstacle estimates come from, and the traits every source
//! implements (docs/design.md, "The tick"). A source reads the simulation at every tick
//! ([`SimulationReader`], as the ground truth does) or the frames of its cameras: a
//! [`FrameReader`] per camera turns each frame into a [`Reading`] on a worker thread, and
//! the source's [`Estimator`] makes the controller's estimate from each camera's newest
//! reading once it is due (the depth pipeline fuses several cameras there). The frame
//! pipeline only schedules the cameras: it knows no source.

pub(crate) mod cell;
pub(crate) mod ground_truth;
pub(crate) mod perception;
pub(crate) mod stick;

use std::any::Any;

use nalgebra::DVector;
use workcell_control::ObstacleEstimate;
use workcell_model::Model;
use workcell_sensor::Frame;
use workcell_sim::Simulation;

use crate::observer::{Observer, Seen};
use crate::stats::{HealthSample, Stopwatch};

/// An obstacle source that reads the simulation at every tick, with no camera between.
pub(crate) trait SimulationReader: Send {
    /// The estimate at `time` from `sim`, written into `out`.
    fn estimate(&mut self, sim: &Simulation, time: f64, out: &mut ObstacleEstimate);
}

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

/// What a reader made of a frame; it reaches the source's [`Estimator`] when it is due.
pub(crate) trait Reading: Send + Any {
    /// |estimated − true distance| of the frame, when both exist (the accuracy figures).
    fn error(&self) -> Option<f64>;

    /// The reading as observers see it.
    fn seen(&self) -> Seen<'_>;

    /// The camera's health as the reader judged it from this frame, if it judges it.
    fn health(&self) -> Option<HealthSample> {
        None
    }

    /// The controller's obstacle estimate from this reading alone at a tick whose measured
    /// joints are `q`, written into `out`.
    fn estimate(&mut self, model: &Model, q: &DVector<f64>, out: &mut ObstacleEstimate);

    /// The reading as its own type, for an estimator that combines several.
    fn as_any(&self) -> &dyn Any;
}

/// The tick an estimator is asked at.
pub(crate) struct EstimateTick<'a> {
    pub time: f64,
    pub model: &'a Model,
    /// The joints measured at this tick.
    pub q: &'a DVector<f64>,
    /// Some camera's newest reading changed at this tick.
    pub changed: bool,
}

/// Makes the controller's estimate from the newest due reading of each camera a source
/// reads.
pub(crate) trait Estimator: Send {
    /// Writes the estimate at `at` into `out` from `newest` (per camera the source reads, in
    /// its order; none before a camera's first reading is due). `out` stays as it was
    /// while there is nothing to estimate from. `fusing` times the work of combining
    /// several cameras; an error is an observer's.
    fn estimate(
        &mut self,
        at: &EstimateTick<'_>,
        newest: &mut [Option<Box<dyn Reading>>],
        out: &mut Option<ObstacleEstimate>,
        fusing: &mut Stopwatch,
        observer: &mut dyn Observer,
    ) -> Result<(), String>;
}

/// The estimate of the first camera with a reading, made again at every tick (a source that
/// reads one camera).
pub(crate) struct Newest;

impl Estimator for Newest {
    fn estimate(
        &mut self,
        at: &EstimateTick<'_>,
        newest: &mut [Option<Box<dyn Reading>>],
        out: &mut Option<ObstacleEstimate>,
        _fusing: &mut Stopwatch,
        _observer: &mut dyn Observer,
    ) -> Result<(), String> {
        if let Some(reading) = newest.iter_mut().find_map(|r| r.as_deref_mut()) {
            reading.estimate(at.model, at.q, out.get_or_insert_with(Default::default));
        }
        Ok(())
    }
}

/// How an obstacle source feeds the loop.
pub(crate) enum Feed {
    /// It gives no estimate.
    None,
    /// It reads the simulation itself at every tick.
    EveryTick(Box<dyn SimulationReader>),
    /// It reads the frames of the cameras with these indices as they are exposed; their
    /// readings reach the estimator after each camera's latency.
    Frames {
        readers: Vec<(usize, Box<dyn FrameReader>)>,
        estimator: Box<dyn Estimator>,
    },
}
