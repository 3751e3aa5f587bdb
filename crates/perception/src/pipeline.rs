//! The whole perception step for one depth frame, with its state between frames.

use nalgebra::{DVector, Point3, Vector3};
use workcell_model::{
    BodyId, Data, Model, PosedCapsule, closest_between_segments, closest_on_segment,
};
use workcell_sensor::{CameraModel, Frame};

use crate::background::{
    Background, BackgroundPixel, BackgroundSettings, Comparison, DeclaredBackground,
};
use crate::calibration::{
    CalibrationCheck, CalibrationEstimate, CalibrationSettings, RobotMeshes, calibration_estimate,
    calibration_estimate_on_meshes,
};
use crate::health::{FrameHealth, HealthMonitor, HealthSettings, SensorFault};
use crate::self_filter::capsule_bounds;
use crate::unknown::{PixelState, SampledImage, unknown_zone};
use crate::{
    Cloud, ConstantVelocityKalman, ContourRadius, DistanceEstimate, KalmanSettings, Occlusion,
    SelfFilter, SupervisedZone, gray_area_distance, occlusion_distance,
};

/// Everything perception is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceptionSettings {
    /// Use every `stride`-th pixel of every `stride`-th row.
    pub stride: usize,
    pub self_filter: SelfFilter,
    pub zone: SupervisedZone,
    pub kalman: KalmanSettings,
    pub contour: ContourRadius,
    /// Control points along every link (capsule ends and midpoints), not only the EE.
    pub whole_arm: bool,
    pub mode: DistanceMode,
    pub background: BackgroundSettings,
    pub unknown: UnknownPolicy,
    pub health: HealthSettings,
    pub calibration: CalibrationSettings,
    /// This camera is one of several whose estimates are fused ([`fuse`](crate::fuse)):
    /// under the conservative unknown policy the estimates come from readings alone and the
    /// unknown stretches of every zone are reported for the fusion to weigh against the
    /// other cameras (docs/perception.md, "Several cameras").
    pub fusion: bool,
}

/// What perception does with the parts of a zone the camera cannot see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UnknownPolicy {
    /// Nothing: unseen space is taken for free (the method of the papers).
    Off,
    /// Every unknown ray of a zone's footprint stands for an obstacle point where the ray
    /// enters the zone.
    Conservative,
    /// A zone whose footprint is unknown beyond this fraction stops the arm.
    Stop { fraction: f64 },
}

impl UnknownPolicy {
    /// The stop policy's fraction when none is given.
    pub const DEFAULT_STOP_FRACTION: f64 = 0.5;
}

/// Closer than this to the gray area (m) counts as inside it.
const GRAY_INSIDE: f64 = 0.01;

/// How a distance is made from what the camera sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistanceMode {
    /// The method of Nascimento et al. (seed 002): the nearest supported point in the zone,
    /// with the occlusion cases and the safety contour.
    OcclusionCases,
    /// The gray-area baseline: the nearest point of the space behind every visible point
    /// in the zone ([`gray_area_distance`]).
    GrayArea,
}

impl Default for PerceptionSettings {
    fn default() -> Self {
        PerceptionSettings {
            stride: 2,
            self_filter: SelfFilter::default(),
            zone: SupervisedZone::default(),
            kalman: KalmanSettings::default(),
            contour: ContourRadius::Fixed(0.15),
            whole_arm: false,
            mode: DistanceMode::OcclusionCases,
            background: BackgroundSettings::default(),
            unknown: UnknownPolicy::Conservative,
            health: HealthSettings::default(),
            calibration: CalibrationSettings::default(),
            fusion: false,
        }
    }
}

/// A point fixed to a robot body that perception watches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlPoint {
    pub body: BodyId,
    /// In the body's frame.
    pub offset: Point3<f64>,
}

/// The estimate for one control point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointEstimate {
    pub control_point: ControlPoint,
    /// The control point in the world at the measured joint angles.
    pub position: Point3<f64>,
    /// The filtered nearest obstacle point.
    pub obstacle: Point3<f64>,
    /// Its estimated velocity (m/s).
    pub velocity: Vector3<f64>,
    pub distance: DistanceEstimate,
    /// The nearest point is a stand-in for unknown space, not a reading (the conservative
    /// policy).
    pub unseen: bool,
}

/// Why perception asks the controller to stop the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PerceptionStop {
    /// The camera's image cannot be trusted (blinded or frozen).
    SensorFault(SensorFault),
    /// A zone is unknown beyond the stop policy's fraction.
    UnknownZone,
    /// The robot's image does not fit the believed camera pose.
    Calibration,
}

/// What one frame gave.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerceptionOutput {
    /// Simulated time the frame was exposed (s).
    pub frame_time: f64,
    /// Control points with an obstacle in their zone.
    pub points: Vec<PointEstimate>,
    /// Points back-projected; how many the self-filter removed, and how many lay on the
    /// background.
    pub cloud_points: usize,
    pub robot_points: usize,
    pub background_points: usize,
    /// True while the background is still being learned.
    pub learning: bool,
    pub health: FrameHealth,
    /// Per control point (in [`Perception::control_points`] order), the unknown fraction of
    /// its zone's footprint; empty when the unknown policy is off.
    pub unknown: Vec<f64>,
    /// This frame's calibration measurement, when the check made one.
    pub calibration: Option<CalibrationEstimate>,
    /// Whether the calibration check has found the believed pose wrong.
    pub calibration_fault: bool,
    pub stop: Option<PerceptionStop>,
    /// Every control point in the world at the measured joint angles (in
    /// [`Perception::control_points`] order).
    pub positions: Vec<Point3<f64>>,
    /// With [`PerceptionSettings::fusion`] and the conservative policy: per control point,
    /// the unknown stretches of its zone (world segments, from the camera's side) that are
    /// not in the robot's own shadow; empty otherwise.
    pub unknown_stretches: Vec<Vec<[Point3<f64>; 2]>>,
}

impl PerceptionOutput {
    /// The largest unknown fraction over the control points (0 when not measured).
    pub fn max_unknown(&self) -> f64 {
        self.unknown.iter().copied().fold(0.0, f64::max)
    }

    /// The estimate with the smallest distance.
    pub fn nearest(&self) -> Option<&PointEstimate> {
        self.points
            .iter()
            .min_by(|a, b| a.distance.distance.total_cmp(&b.distance.distance))
    }
}

/// The perception pipeline of one camera: model and settings, plus the state carried from
/// frame to frame (one Kalman track per control point).
pub struct Perception {
    pub settings: PerceptionSettings,
    model: Model,
    data: Data,
    /// The camera as perception believes it sits.
    camera: CameraModel,
    control_points: Vec<ControlPoint>,
    tracks: Vec<ConstantVelocityKalman>,
    background: Background,
    health: HealthMonitor,
    /// The start check's residuals so far, and its verdict once given.
    calibration_residuals: Vec<f64>,
    calibration_verdict: Option<bool>,
    /// The robot's meshes, when the camera sees them rather than the capsules: the
    /// calibration check compares with them.
    robot_meshes: Option<RobotMeshes>,
    /// Work buffers: the foreground cloud, the robot's readings, the sampled pixel states,
    /// one zone's stand-in points.
    cloud: Cloud,
    robot_readings: Vec<Point3<f64>>,
    image: SampledImage,
    entries: Vec<Point3<f64>>,
    capsules: Vec<PosedCapsule>,
}

/// The EE, or the ends and middle of every collision capsule (and the EE).
pub fn control_points(model: &Model, whole_arm: bool) -> Vec<ControlPoint> {
    let ee = model.frame(model.ee_frame());
    let mut points = vec![ControlPoint {
        body: ee.body,
        offset: Point3::from(ee.offset.translation.vector),
    }];
    if whole_arm {
        for c in model.capsules() {
            for offset in [c.a, nalgebra::center(&c.a, &c.b), c.b] {
                let point = ControlPoint {
                    body: c.body,
                    offset,
                };
                if !points
                    .iter()
                    .any(|p| p.body == point.body && (p.offset - offset).norm() < 1e-3)
                {
                    points.push(point);
                }
            }
        }
    }
    points
}

impl Perception {
    /// A pipeline without a declared background (it may still learn one).
    pub fn new(model: &Model, camera: CameraModel, settings: PerceptionSettings) -> Self {
        Self::with_background(model, camera, settings, Vec::new())
    }

    /// A pipeline with a declared background: the depth (m) per pixel of the static cell as
    /// seen through `camera`, 0 where nothing static is seen, and where its surfaces may
    /// fall silent ([`DeclaredBackground`]).
    pub fn with_background(
        model: &Model,
        camera: CameraModel,
        settings: PerceptionSettings,
        declared: impl Into<DeclaredBackground>,
    ) -> Self {
        let control_points = control_points(model, settings.whole_arm);
        let background = Background::new(
            camera.width(),
            camera.height(),
            declared,
            settings.background,
        );
        let image = SampledImage::new(&camera, settings.stride.max(1));
        Perception {
            settings,
            model: model.clone(),
            data: Data::new(model),
            camera,
            tracks: vec![ConstantVelocityKalman::new(settings.kalman); control_points.len()],
            control_points,
            background,
            health: HealthMonitor::default(),
            calibration_residuals: Vec::new(),
            calibration_verdict: None,
            robot_meshes: None,
            cloud: Cloud::default(),
            robot_readings: Vec::new(),
            image,
            entries: Vec::new(),
            capsules: Vec::new(),
        }
    }

    /// The robot's surface as the camera sees it is `meshes` (each in its body's frame),
    /// not its capsules: the calibration check compares the readings with them.
    pub fn compare_with_meshes(&mut self, meshes: RobotMeshes) {
        self.robot_meshes = Some(meshes);
    }

    /// The background model as it stands.
    pub fn background(&self) -> &Background {
        &self.background
    }

    pub fn control_points(&self) -> &[ControlPoint] {
        &self.control_points
    }

    /// The camera as this pipeline believes it.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The last frame's sampled pixels as this pipeline classified them (for the cell's
    /// occupancy, [`CellOccupancy`](crate::CellOccupancy)).
    pub fn sampled_image(&self) -> &SampledImage {
        &self.image
    }

    /// The last frame's foreground readings (world): what the self-filter and the
    /// background left.
    pub fn foreground(&self) -> &[Point3<f64>] {
        &self.cloud.points
    }

    /// Processes a frame exposed at `frame_time`, with the joint angles measured then.
    pub fn process(
        &mut self,
        frame: &Frame,
        q: &DVector<f64>,
        frame_time: f64,
    ) -> PerceptionOutput {
        let s = self.settings;
        self.model.forward_kinematics(&mut self.data, q);
        self.model.posed_capsules(&self.data, &mut self.capsules);
        let learning = self.background.learning();
        let counts = self.classify(frame, learning);
        if learning {
            self.background.end_frame();
        }
        let health = self.health.assess(
            &s.health,
            &frame.depth,
            counts.sampled,
            counts.valid,
            counts.known,
            counts.mismatched,
        );
        let (calibration, calibration_fault) = self.check_calibration();

        let radius = s.zone.diameter / 2.0;
        let origin = Point3::from(self.camera.pose.translation.vector);
        let mut points = Vec::new();
        let mut unknown = Vec::new();
        let mut positions = Vec::with_capacity(self.control_points.len());
        let mut unknown_stretches = Vec::new();
        for (point, track) in self.control_points.iter().zip(&mut self.tracks) {
            let position = self.data.body_pose(point.body) * point.offset;
            positions.push(position);
            self.entries.clear();
            if s.unknown != UnknownPolicy::Off {
                let conservative = s.unknown == UnknownPolicy::Conservative;
                // Fused, the stretches stand for the unknown space, not stand-in points.
                let entries = (conservative && !s.fusion).then_some(&mut self.entries);
                let mut stretches = Vec::new();
                let zone = unknown_zone(
                    &self.camera,
                    &self.image,
                    &position,
                    radius,
                    entries,
                    (conservative && s.fusion).then_some(&mut stretches),
                );
                if conservative && s.fusion {
                    unknown_stretches.push(stretches);
                }
                unknown.push(zone.fraction());
                // Nothing can stand inside the robot itself.
                let (filter, capsules) = (&s.self_filter, &self.capsules);
                self.entries.retain(|p| !filter.is_robot(capsules, p));
            }
            let candidates = self.cloud.points.iter().chain(&self.entries);
            let Some(nearest) = s.zone.nearest_among(&position, candidates) else {
                track.reset();
                continue;
            };
            let unseen = self.entries.contains(&nearest.point);
            if s.mode == DistanceMode::GrayArea {
                // The visible points of the zone cast their shadows; no filtering, no contour.
                let zone: Vec<Point3<f64>> = self
                    .cloud
                    .points
                    .iter()
                    .chain(&self.entries)
                    .filter(|p| (*p - position).norm() <= radius)
                    .copied()
                    .collect();
                let axis = self.camera.pose.rotation * Vector3::z();
                let far = self.camera.range.1;
                if let Some((d, occupied, source)) =
                    gray_area_distance(&position, &zone, &origin, &axis, far)
                {
                    // Inside a shadow the closest occupied point is the control point itself
                    // and gives no direction: point away from the visible point instead.
                    let obstacle = if d < GRAY_INSIDE { source } else { occupied };
                    points.push(PointEstimate {
                        control_point: *point,
                        position,
                        obstacle,
                        velocity: Vector3::zeros(),
                        distance: DistanceEstimate {
                            distance: d,
                            direct: nearest.distance,
                            case: Occlusion::InFront,
                            contour: 0.0,
                        },
                        unseen,
                    });
                }
                continue;
            }
            let obstacle = track.update(frame_time, &nearest.point);
            let velocity = track.velocity().unwrap_or_else(Vector3::zeros);
            let contour = s.contour.radius(Some(&velocity));
            points.push(PointEstimate {
                control_point: *point,
                position,
                obstacle,
                velocity,
                distance: occlusion_distance(&position, &obstacle, &self.camera.pose, contour),
                unseen,
            });
        }
        let stop = match (health.fault, s.unknown) {
            (Some(fault), _) if s.health.stop => Some(PerceptionStop::SensorFault(fault)),
            _ if calibration_fault => Some(PerceptionStop::Calibration),
            (_, UnknownPolicy::Stop { fraction }) if unknown.iter().any(|&u| u > fraction) => {
                Some(PerceptionStop::UnknownZone)
            }
            _ => None,
        };
        PerceptionOutput {
            frame_time,
            points,
            cloud_points: counts.valid,
            robot_points: counts.robot,
            background_points: counts.background,
            learning,
            health,
            unknown,
            calibration,
            calibration_fault,
            stop,
            positions,
            unknown_stretches,
        }
    }

    /// Sorts every sampled pixel of `frame`: no reading, robot, background or foreground
    /// (into the cloud); learns the background while `learning`.
    fn classify(&mut self, frame: &Frame, learning: bool) -> Counts {
        let s = self.settings;
        let stride = s.stride.max(1);
        assert_eq!(
            (frame.width, frame.height),
            (self.camera.width(), self.camera.height()),
            "the frame comes from this camera"
        );
        self.image.reset(frame.width, frame.height, stride);
        self.cloud.points.clear();
        self.cloud.pixels.clear();
        self.robot_readings.clear();
        // Most points are far from the arm: one box test first.
        let reach = s.self_filter.margin.max(if learning {
            s.background.learn_margin
        } else {
            0.0
        });
        let (lo, hi) = capsule_bounds(&self.capsules, reach);
        let learn_filter = SelfFilter {
            margin: s.background.learn_margin,
        };
        let origin = Point3::from(self.camera.pose.translation.vector);
        // A ball holding every capsule inflated to the silhouette-edge distance: a ray that
        // misses it passes no capsule near enough, and is not tested against each.
        let edge = s.self_filter.margin + ROBOT_EDGE;
        let robot_ball = bounding_ball(&self.capsules, edge);
        let mut counts = Counts::default();
        let columns = self.image.columns;
        for (row, v) in (0..frame.height).step_by(stride).enumerate() {
            for (column, u) in (0..frame.width).step_by(stride).enumerate() {
                let i = frame.index(u, v);
                // The pixel's place among the sampled ones.
                let k = row * columns + column;
                let z = frame.depth[i];
                counts.sampled += 1;
                let background = self.background.pixel(i);
                let length = self.camera.ray_length(u, v);
                if let BackgroundPixel::Surface(_) | BackgroundPixel::Marginal(_) = background {
                    counts.known += 1;
                }
                if z <= 0.0 {
                    // A silent pixel at the robot's silhouette (the edge filter and grazing
                    // angles drop those) is the robot's own shadow, not missing data.
                    let far = origin
                        + self.camera.pose.rotation * (self.camera.ray(u, v) * self.camera.range.1);
                    let near_robot = robot_ball.is_some_and(|(centre, radius)| {
                        (closest_on_segment(&centre, &origin, &far) - centre).norm() <= radius
                    });
                    if near_robot
                        && self.capsules.iter().any(|c| {
                            let (on_ray, on_axis) =
                                closest_between_segments(&origin, &far, &c.a, &c.b);
                            let r = c.radius + edge;
                            (on_ray - on_axis).norm_squared() <= r * r
                        })
                    {
                        self.image.set_at(k, PixelState::Robot, 0.0);
                        continue;
                    }
                    let (state, range) = match background {
                        BackgroundPixel::NeverValid => (PixelState::Silent, 0.0),
                        // A surface that does not always read: its silence is the noise,
                        // not missing data.
                        BackgroundPixel::Marginal(_) => (PixelState::Silent, 0.0),
                        BackgroundPixel::Surface(b) => {
                            counts.mismatched += 1;
                            (PixelState::Blind, b as f64 * length)
                        }
                        BackgroundPixel::Unknown => (PixelState::Blind, 0.0),
                    };
                    self.image.set_at(k, state, range as f32);
                    continue;
                }
                counts.valid += 1;
                let p = self.camera.back_project_pixel(u, v, z as f64);
                let range = (z as f64 * length) as f32;
                let near_robot = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
                if learning {
                    let robot = near_robot && learn_filter.is_robot(&self.capsules, &p);
                    self.background.learn(i, z, robot);
                }
                if near_robot && s.self_filter.is_robot(&self.capsules, &p) {
                    counts.robot += 1;
                    self.robot_readings.push(p);
                    self.image.set_at(k, PixelState::Robot, range);
                    continue;
                }
                let comparison = self.background.compare(i, z);
                self.background.observe(i, z, comparison);
                match comparison {
                    Comparison::Background => {
                        counts.background += 1;
                        self.image.set_at(k, PixelState::Background, range);
                    }
                    Comparison::Behind => {
                        counts.background += 1;
                        counts.mismatched += 1;
                        self.image.set_at(k, PixelState::Background, range);
                    }
                    Comparison::InFront | Comparison::NoBackground => {
                        self.cloud.points.push(p);
                        self.cloud.pixels.push(i);
                        self.image.set_at(k, PixelState::Foreground, range);
                    }
                }
            }
        }
        counts
    }

    /// This frame's calibration measurement (when the check wants one) and whether the
    /// believed pose is found wrong.
    fn check_calibration(&mut self) -> (Option<CalibrationEstimate>, bool) {
        let c = self.settings.calibration;
        let measure = match c.mode {
            CalibrationCheck::Off => false,
            CalibrationCheck::Start => self.calibration_verdict.is_none(),
            CalibrationCheck::Continuous => true,
        };
        let estimate = if measure {
            // The robot's readings and the foreground near it: with a pose error some of
            // the robot's image escapes the self-filter.
            self.robot_readings.extend_from_slice(&self.cloud.points);
            match &self.robot_meshes {
                Some(meshes) => calibration_estimate_on_meshes(
                    &c,
                    meshes,
                    self.data.body_poses(),
                    &self.capsules,
                    &self.robot_readings,
                ),
                None => calibration_estimate(&c, &self.capsules, &self.robot_readings),
            }
        } else {
            None
        };
        let fault = match c.mode {
            CalibrationCheck::Off => false,
            CalibrationCheck::Continuous => estimate.is_some_and(|e| e.residual > c.threshold),
            // Until the verdict, a frame that fails stops the arm at once.
            CalibrationCheck::Start => match (&estimate, self.calibration_verdict) {
                (_, Some(verdict)) => verdict,
                (Some(e), None) => {
                    self.calibration_residuals.push(e.residual);
                    if self.calibration_residuals.len() >= c.start_frames.max(1) {
                        let mut r = self.calibration_residuals.clone();
                        r.sort_by(f64::total_cmp);
                        self.calibration_verdict = Some(r[r.len() / 2] > c.threshold);
                    }
                    self.calibration_verdict.unwrap_or(e.residual > c.threshold)
                }
                (None, None) => false,
            },
        };
        (estimate, fault)
    }
}

/// A ball (centre, radius) holding every one of `capsules` inflated by `inflation`, with a
/// millimetre to spare for rounding; `None` without capsules.
fn bounding_ball(capsules: &[PosedCapsule], inflation: f64) -> Option<(Point3<f64>, f64)> {
    if capsules.is_empty() {
        return None;
    }
    let (lo, hi) = capsule_bounds(capsules, 0.0);
    let centre = Point3::from((lo + hi) / 2.0);
    let radius = capsules
        .iter()
        .map(|c| (c.a - centre).norm().max((c.b - centre).norm()) + c.radius)
        .fold(0.0, f64::max);
    Some((centre, radius + inflation + 1e-3))
}

/// How far beyond the self-filter's capsules (m) a pixel without a reading still counts as
/// the robot's silhouette edge.
const ROBOT_EDGE: f64 = 0.0;

/// A frame's pixel counts.
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    sampled: usize,
    valid: usize,
    robot: usize,
    background: usize,
    /// Pixels with a known background surface, and those of them without a reading or
    /// reading behind it.
    known: usize,
    mismatched: usize,
}
