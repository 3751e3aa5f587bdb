//! What a run shows to whoever watches it: an [`Observer`] the loop calls at fixed points of
//! the tick, in the shape of rapier's `EventHandler` (every method does nothing unless an
//! observer says otherwise, and `()` observes nothing). The recorder is one observer, a
//! progress bar another; the loop names neither.
//!
//! An observer says once, through its [`Interest`], which of the recording events it takes
//! and how often, so that the loop encodes depth images and times the observer's work only
//! when someone takes them.

use nalgebra::DVector;
use workcell_control::ControlOutput;
use workcell_perception::{CellOccupancy, PerceptionOutput, Stick, Tracker};
use workcell_safety::Verdict;
use workcell_sensor::Frame;
use workcell_sim::Simulation;

use crate::metrics::PflEvent;
use crate::stats::Stopwatch;

/// Which of a run's recording events an observer takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Interest {
    /// [`Observer::state`] every this many ticks (`None`: never).
    pub state_every: Option<u64>,
    /// Depth images ([`Observer::depth_image`]) no more often than every this many ticks
    /// (`None`: never).
    pub depth_every: Option<u64>,
    /// Readings, fusions and contact scores ([`Observer::reading`], [`Observer::fusion`],
    /// [`Observer::pfl`]).
    pub events: bool,
}

impl Interest {
    /// Whether any recording event is taken.
    pub fn any(&self) -> bool {
        self.state_every.is_some() || self.depth_every.is_some() || self.events
    }
}

/// What the run will show, computed once by the assembly so that an observer can lay out
/// its views before the first tick (the recorder's blueprint).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Layout {
    /// The controller reports signals (plotted and summarised).
    pub signals: bool,
    /// The controller superposes Cartesian forces on the arm (shown as arrows).
    pub forces: bool,
    /// Speed and separation monitoring is measured.
    pub ssm: bool,
    /// The depth pipeline reads a camera and judges its health.
    pub sensor_health: bool,
}

/// What a camera's reader made of a frame, as an observer sees it.
#[derive(Debug, Clone, Copy)]
pub enum Seen<'a> {
    /// The depth pipeline's output; with several cameras fused, the camera's name.
    Perception {
        output: &'a PerceptionOutput,
        camera: Option<&'a str>,
    },
    /// The stick detector's stick (after its hold), or none.
    Stick(Option<&'a Stick>),
}

/// One person's separation from the robot at a tick, on the ground truth: S and S_p of the
/// pair of robot point and body part with the smallest margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonSeparation {
    pub separation: f64,
    pub protective: f64,
}

/// Speed and separation monitoring at a tick, as an observer sees it.
#[derive(Debug, Clone, Copy)]
pub struct SsmState<'a> {
    /// The time the ground truth was judged at (s).
    pub judged_at: f64,
    /// Per person of the scene, their separation (none when not measured at this tick).
    pub people: &'a [Option<PersonSeparation>],
    /// The supervisor's verdict, when it acts.
    pub verdict: Option<&'a Verdict>,
}

/// The state after a tick's physics step.
#[derive(Clone, Copy)]
pub struct TickState<'a> {
    pub sim: &'a Simulation,
    /// The controller's output of the tick, saturated (or the brake's).
    pub output: &'a ControlOutput,
    /// The EE position error after the step (m).
    pub ee_error: f64,
    pub ssm: Option<SsmState<'a>>,
}

/// Watches a run. Every method has a default that does nothing; the recording methods
/// return an error that ends the run.
pub trait Observer {
    /// Which recording events this observer takes (none by default).
    fn interest(&self) -> Interest {
        Interest::default()
    }

    /// The world as built, before the first tick.
    fn started(&mut self, _sim: &Simulation) -> Result<(), String> {
        Ok(())
    }

    /// The state after the step of a tick that [`Interest::state_every`] selects.
    fn state(&mut self, _state: &TickState<'_>) -> Result<(), String> {
        Ok(())
    }

    /// A captured frame of camera `camera` (its index in the scene) exposed at `time`, with
    /// its depth image encoded as a 16-bit PNG of millimetres, at most as often as
    /// [`Interest::depth_every`] allows.
    fn depth_image(
        &mut self,
        _camera: usize,
        _time: f64,
        _frame: &Frame,
        _png: Vec<u8>,
    ) -> Result<(), String> {
        Ok(())
    }

    /// What a reader made of a frame exposed at `time`.
    fn reading(&mut self, _time: f64, _seen: Seen<'_>) -> Result<(), String> {
        Ok(())
    }

    /// Several cameras' newest readings fused at `time`: the fused estimate's age (its
    /// oldest frame's) and each camera's newest frame's, in seconds.
    fn fusion(&mut self, _time: f64, _fused_age: f64, _ages: &[(&str, f64)]) -> Result<(), String> {
        Ok(())
    }

    /// The cell's occupancy and tracks after the frames of `time` (docs/perception.md,
    /// "Cell occupancy").
    fn cell(
        &mut self,
        _time: f64,
        _occupancy: &CellOccupancy,
        _tracks: &Tracker,
    ) -> Result<(), String> {
        Ok(())
    }

    /// A contact with a person that began at the last step, scored.
    fn pfl(&mut self, _event: &PflEvent) -> Result<(), String> {
        Ok(())
    }

    /// After every tick: the ticks done so far, the simulated time the tick started at, the
    /// controller's output of the tick and the joint positions at its end.
    fn after_tick(&mut self, _progress: &Progress<'_>) {}

    /// True when the run should end after the current tick (e.g. on Ctrl-C).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Where a run has got to, after a tick.
#[derive(Clone, Copy)]
pub struct Progress<'a> {
    pub ticks_done: u64,
    /// The simulated time the tick started at, and the time at its end (s).
    pub started_at: f64,
    pub ended_at: f64,
    pub output: &'a ControlOutput,
    /// The robot's joint positions at the end of the tick.
    pub q: &'a DVector<f64>,
}

/// Observes nothing.
impl Observer for () {}

/// A recording observer watched by another for progress: the recording events go to
/// `recording`, every tick's progress to both, and either may ask the run to stop.
pub struct Watched<'a> {
    pub recording: &'a mut dyn Observer,
    pub progress: &'a mut dyn Observer,
}

impl Observer for Watched<'_> {
    fn interest(&self) -> Interest {
        self.recording.interest()
    }

    fn started(&mut self, sim: &Simulation) -> Result<(), String> {
        self.recording.started(sim)
    }

    fn state(&mut self, state: &TickState<'_>) -> Result<(), String> {
        self.recording.state(state)
    }

    fn depth_image(
        &mut self,
        camera: usize,
        time: f64,
        frame: &Frame,
        png: Vec<u8>,
    ) -> Result<(), String> {
        self.recording.depth_image(camera, time, frame, png)
    }

    fn reading(&mut self, time: f64, seen: Seen<'_>) -> Result<(), String> {
        self.recording.reading(time, seen)
    }

    fn fusion(&mut self, time: f64, fused_age: f64, ages: &[(&str, f64)]) -> Result<(), String> {
        self.recording.fusion(time, fused_age, ages)
    }

    fn cell(
        &mut self,
        time: f64,
        occupancy: &CellOccupancy,
        tracks: &Tracker,
    ) -> Result<(), String> {
        self.recording.cell(time, occupancy, tracks)
    }

    fn pfl(&mut self, event: &PflEvent) -> Result<(), String> {
        self.recording.pfl(event)
    }

    fn after_tick(&mut self, progress: &Progress<'_>) {
        self.recording.after_tick(progress);
        self.progress.after_tick(progress);
    }

    fn stop_requested(&self) -> bool {
        self.recording.stop_requested() || self.progress.stop_requested()
    }
}

/// The observer as the loop calls it for recording events: only for the events it takes
/// (the caller asks [`Observer::interest`]), with the time its work takes.
pub(crate) struct Observed<'o> {
    pub observer: &'o mut dyn Observer,
    pub time: Stopwatch,
}

impl Observed<'_> {
    /// A reading, shown when the observer takes events.
    pub fn reading(&mut self, time: f64, seen: Seen<'_>) -> Result<(), String> {
        if !self.observer.interest().events {
            return Ok(());
        }
        let observer = &mut *self.observer;
        self.time.time(|| observer.reading(time, seen))
    }

    /// A depth image, already encoded.
    pub fn depth_image(
        &mut self,
        camera: usize,
        time: f64,
        frame: &Frame,
        png: Vec<u8>,
    ) -> Result<(), String> {
        let observer = &mut *self.observer;
        self.time
            .time(|| observer.depth_image(camera, time, frame, png))
    }

    /// A contact scored.
    pub fn pfl(&mut self, event: &PflEvent) -> Result<(), String> {
        let observer = &mut *self.observer;
        self.time.time(|| observer.pfl(event))
    }

    /// The state after a tick's step.
    pub fn state(&mut self, state: &TickState<'_>) -> Result<(), String> {
        let observer = &mut *self.observer;
        self.time.time(|| observer.state(state))
    }
}
