//! The depth-image pipeline of Nascimento et al. (seed 002) as the reader of its cameras'
//! frames: its estimate per control point, scored at the EE against the ground truth at
//! exposure; with several cameras, their newest readings fused into one estimate
//! (docs/perception.md, "Several cameras").

use std::any::Any;
use std::sync::Arc;

use nalgebra::{DVector, Point3};
use workcell_control::{ControlPointEstimate, ObstacleEstimate, ObstacleKind, SafeStopReason};
use workcell_model::{Data, Model, PosedCapsule};
use workcell_perception::{
    CameraView, ControlPoint, FusionSettings, Perception, PerceptionOutput, PerceptionStop,
    PointEstimate, SampledImage, SelfFilter, fuse,
};
use workcell_sensor::{CameraModel, Frame};
use workcell_sim::Simulation;

use super::{EstimateTick, Estimator, FrameReader, Reading};
use crate::observer::{Observer, Seen};
use crate::stats::{HealthSample, Stopwatch};

/// Perception reading a camera's frames (it keeps its Kalman tracks from frame to frame).
pub(crate) struct PerceptionReader {
    pipeline: Box<Perception>,
    /// The EE control point, whose estimate is compared with the ground truth.
    ee_point: ControlPoint,
    /// With several cameras: the camera as the pipeline believes it, shared by every
    /// reading, which also keeps its frame's depth image for the fusion; and its name, which
    /// its readings are recorded under.
    fused: Option<(Arc<CameraModel>, Arc<str>)>,
    /// Each reading keeps its frame's sampled image and foreground for the cell's
    /// occupancy.
    keep_cell: bool,
}

impl PerceptionReader {
    /// The reader of `pipeline` on the camera called `camera`.
    pub fn new(pipeline: Box<Perception>, camera: &str) -> Self {
        let ee_point = pipeline.control_points()[0];
        let fused = pipeline
            .settings
            .fusion
            .then(|| (Arc::new(pipeline.camera().clone()), Arc::from(camera)));
        PerceptionReader {
            pipeline,
            ee_point,
            fused,
            keep_cell: false,
        }
    }

    /// The reader, its readings keeping what the cell's occupancy needs.
    pub fn keeping_cell(mut self) -> Self {
        self.keep_cell = true;
        self
    }
}

impl FrameReader for PerceptionReader {
    /// The ground-truth obstacle distance of the EE control point.
    fn truth_at_exposure(&self, sim: &Simulation) -> Option<f64> {
        let point = sim.link_pose(self.ee_point.body) * self.ee_point.offset;
        sim.obstacle_distance(&point).map(|(d, _)| d)
    }

    fn read(
        &mut self,
        frame: &Frame,
        q: &DVector<f64>,
        time: f64,
        truth: Option<f64>,
    ) -> Box<dyn Reading> {
        let output = self.pipeline.process(frame, q, time);
        // Accuracy: the EE's estimated distance (the direct one, before any safety
        // contour) against the ground truth from the same EE point at exposure, when it
        // comes from a reading (not a stand-in for unknown space).
        let error = output
            .points
            .iter()
            .find(|p| p.control_point == self.ee_point && !p.unseen)
            .zip(truth)
            .map(|(ee, truth)| (ee.distance.direct - truth).abs());
        let cell = self.keep_cell.then(|| {
            (
                self.pipeline.sampled_image().without_rays(),
                self.pipeline.foreground().to_vec(),
            )
        });
        Box::new(Perceived {
            estimate: estimate_of(output.frame_time, &output.points, output.stop),
            cell,
            view: self
                .fused
                .as_ref()
                .map(|(camera, name)| (camera.clone(), frame.depth.clone(), name.clone())),
            output,
            error,
        })
    }
}

impl Perceived {
    /// The frame's sampled image and foreground for the cell's occupancy, when the reading
    /// kept them and the camera can be trusted (not blinded, frozen or miscalibrated).
    pub(super) fn cell(&self) -> Option<(&SampledImage, &[Point3<f64>])> {
        if self.output.health.fault.is_some() || self.output.calibration_fault {
            return None;
        }
        let (image, foreground) = self.cell.as_ref()?;
        Some((image, foreground))
    }

    /// The reading as the fusion of several cameras takes it, if it was made for one.
    fn view(&self) -> Option<CameraView<'_>> {
        let (camera, depth, _) = self.view.as_ref()?;
        Some(CameraView {
            output: &self.output,
            camera,
            depth,
        })
    }
}

/// What perception made of one frame.
pub(super) struct Perceived {
    output: PerceptionOutput,
    /// The controller's view of it.
    estimate: ObstacleEstimate,
    error: Option<f64>,
    /// For the fusion of several cameras: the believed camera, the frame's depth and the
    /// camera's name.
    view: Option<(Arc<CameraModel>, Vec<f32>, Arc<str>)>,
    /// For the cell's occupancy: the frame's sampled image and foreground readings.
    cell: Option<(SampledImage, Vec<Point3<f64>>)>,
}

impl Reading for Perceived {
    fn error(&self) -> Option<f64> {
        self.error
    }

    fn seen(&self) -> Seen<'_> {
        Seen::Perception {
            output: &self.output,
            camera: self.view.as_ref().map(|(_, _, name)| &**name),
        }
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn health(&self) -> Option<HealthSample> {
        let o = &self.output;
        Some(HealthSample {
            valid_fraction: o.health.valid_fraction,
            background_mismatch: o.health.background_mismatch,
            fault: o.health.fault.map(|f| f.as_str()),
            unknown_max: o.max_unknown(),
            calibration: o.calibration.map(|c| (c.residual, c.offset.norm())),
            calibration_fault: o.calibration_fault,
        })
    }

    /// The estimate as perception made it at exposure (its points move with their bodies),
    /// copied into `out`'s memory.
    fn estimate(&mut self, _model: &Model, _q: &DVector<f64>, out: &mut ObstacleEstimate) {
        out.frame_time = self.estimate.frame_time;
        out.points.clone_from(&self.estimate.points);
        out.stop = self.estimate.stop;
    }
}

/// How the readings of several cameras become one estimate: made again whenever a camera's
/// newest reading changes, from every camera's newest.
pub(crate) struct Fusion {
    control_points: Vec<ControlPoint>,
    settings: FusionSettings,
    /// Points inside the robot (its capsules, inflated by this filter) hold no obstacle.
    self_filter: SelfFilter,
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
}

impl Estimator for Fusion {
    /// The fusion of the cameras' newest readings, with the robot at the measured joints;
    /// the ages of the fused estimate and of each camera's reading go to the observer.
    fn estimate(
        &mut self,
        at: &EstimateTick<'_>,
        newest: &mut [Option<Box<dyn Reading>>],
        out: &mut Option<ObstacleEstimate>,
        fusing: &mut Stopwatch,
        observer: &mut dyn Observer,
    ) -> Result<(), String> {
        if !at.changed {
            return Ok(());
        }
        let (names, views): (Vec<&str>, Vec<CameraView<'_>>) = newest
            .iter()
            .filter_map(|reading| {
                let perceived = reading.as_deref()?.as_any().downcast_ref::<Perceived>()?;
                let (_, _, name) = perceived.view.as_ref()?;
                Some((&**name, perceived.view()?))
            })
            .unzip();
        let fused = fusing.time(|| {
            at.model.forward_kinematics(&mut self.data, at.q);
            at.model.posed_capsules(&self.data, &mut self.capsules);
            let (filter, capsules) = (&self.self_filter, &self.capsules);
            fuse(&self.control_points, &views, &self.settings, |p| {
                filter.is_robot(capsules, p)
            })
        });
        if observer.interest().events {
            let ages: Vec<(&str, f64)> = names
                .iter()
                .zip(&fused.frame_times)
                .map(|(name, frame_time)| (*name, at.time - frame_time))
                .collect();
            observer.fusion(at.time, at.time - fused.frame_time, &ages)?;
        }
        // Only the fusion writes `out`: it holds the fused estimate until the next.
        *out = Some(estimate_of(fused.frame_time, &fused.points, fused.stop));
        Ok(())
    }
}

/// The controller's view of perception's estimates from a frame exposed at `frame_time`
/// (one camera's or several cameras' fused).
fn estimate_of(
    frame_time: f64,
    points: &[PointEstimate],
    stop: Option<PerceptionStop>,
) -> ObstacleEstimate {
    ObstacleEstimate {
        frame_time,
        points: points
            .iter()
            .map(|p| ControlPointEstimate {
                body: p.control_point.body,
                offset: p.control_point.offset,
                obstacle: p.obstacle,
                distance: p.distance.distance,
                obstacle_velocity: p.velocity,
                kind: ObstacleKind::Unknown,
            })
            .collect(),
        stop: stop.map(|stop| match stop {
            PerceptionStop::SensorFault(_) => SafeStopReason::SensorFault,
            PerceptionStop::UnknownZone => SafeStopReason::UnknownZone,
            PerceptionStop::Calibration => SafeStopReason::Calibration,
        }),
        cell: Vec::new(),
    }
}
