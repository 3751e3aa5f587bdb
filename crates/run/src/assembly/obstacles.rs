//! The obstacle source a scene's controller reads, built once: the ground truth, the depth
//! pipeline on each of its cameras (their estimates fused when several), or the stick
//! detector. A new source is a variant here and a reader of its own in `crate::sources`.

use workcell_model::Pose;
use workcell_perception::{
    DeclaredBackground, FusionSettings, MonitoredVolume, Perception, RobotMeshes, StickDetector,
};
use workcell_scene::{
    BackgroundSource, CalibrationSetting, EstimateSource, Intrinsics, NoiseSettings, RobotSurface,
    Scene, Snapshot, SsmSource, UnknownSetting,
};
use workcell_sensor::{CameraModel, DepthSensor};
use workcell_sim::static_snapshot;

use super::parameters::{perception_settings, stick_detector};
use crate::shared::Kept;
use crate::sources::cell::{CellEstimator, monitored_volume};
use crate::sources::ground_truth::GroundTruth;
use crate::sources::perception::{Fusion, PerceptionReader};
use crate::sources::stick::StickReader;
use crate::sources::{Feed, FrameReader, Newest};

/// Where the controller's obstacle estimates come from.
pub enum ObstacleSource {
    /// Nowhere: the controller takes no estimate.
    None,
    /// The simulation's exact geometry, at every tick.
    GroundTruth,
    /// The depth-image pipeline of Nascimento et al. on the frames of one camera or more
    /// (their estimates fused).
    Perception {
        pipelines: Vec<(usize, Box<Perception>)>,
        /// The cell's occupancy over this volume, for the supervisor (`[ssm] source =
        /// "cell"`, or a `[perception.cell]` given).
        cell: Option<MonitoredVolume>,
    },
    /// The stick detector of Wang et al. on a camera's colour image; a frame that misses
    /// the stick keeps the last detection for `hold` seconds.
    Stick {
        camera: usize,
        detector: StickDetector,
        /// The camera model perception believes (its calibrated pose).
        believed: Box<CameraModel>,
        hold: f64,
    },
}

impl ObstacleSource {
    /// The cameras whose frames are read.
    pub fn cameras(&self) -> Vec<usize> {
        match self {
            ObstacleSource::None | ObstacleSource::GroundTruth => Vec::new(),
            ObstacleSource::Perception { pipelines, .. } => {
                pipelines.iter().map(|(c, _)| *c).collect()
            }
            ObstacleSource::Stick { camera, .. } => vec![*camera],
        }
    }

    /// One line for summaries.
    pub fn describe(&self, scene: &Scene) -> String {
        let camera = |c: &usize| {
            let camera = &scene.cameras[*c];
            format!(
                "camera {} ({} ticks late)",
                camera.name, camera.latency_ticks
            )
        };
        match self {
            ObstacleSource::None => "none".to_string(),
            ObstacleSource::GroundTruth => "ground truth (the simulation's geometry)".to_string(),
            ObstacleSource::Perception { pipelines, .. } => {
                let points = pipelines[0].1.control_points().len();
                let cameras: Vec<String> = pipelines.iter().map(|(c, _)| camera(c)).collect();
                let p = &scene.perception;
                let unknown = match p.unknown {
                    UnknownSetting::Conservative => "conservative".to_string(),
                    UnknownSetting::Stop => format!("stop above {}", p.unknown_stop_fraction),
                    UnknownSetting::Off => "free".to_string(),
                };
                let background = match p.background {
                    BackgroundSource::Declared => "declared",
                    BackgroundSource::Learned => "learned",
                    BackgroundSource::Both => "declared and learned",
                    BackgroundSource::Off => "none",
                };
                let calibration = match p.calibration_check {
                    CalibrationSetting::Start => "at the start",
                    CalibrationSetting::Continuous => "on every frame",
                    CalibrationSetting::Off => "off",
                };
                format!(
                    "the depth perception pipeline on {}{}, {points} control point{}; \
                     background {background}, unknown space {unknown}, calibration check \
                     {calibration}, sensor faults {}",
                    cameras.join(" and "),
                    if cameras.len() > 1 { ", fused" } else { "" },
                    if points == 1 { "" } else { "s" },
                    if p.sensor_fault_stop {
                        "stop the arm"
                    } else {
                        "reported"
                    }
                )
            }
            ObstacleSource::Stick {
                camera: c, hold, ..
            } => format!(
                "the stick detector on {}, holding a missed stick {hold} s",
                camera(c)
            ),
        }
    }

    /// What feeds the loop from this source.
    pub(crate) fn into_feed(self, scene: &Scene) -> Feed {
        match self {
            ObstacleSource::None => Feed::None,
            ObstacleSource::GroundTruth => Feed::EveryTick(Box::new(GroundTruth::default())),
            ObstacleSource::Perception { pipelines, cell } => {
                let mut estimator: Box<dyn crate::sources::Estimator> = if pipelines.len() > 1 {
                    Box::new(fusion(scene, &pipelines[0].1))
                } else {
                    Box::new(Newest)
                };
                if let Some(volume) = cell {
                    let cameras = pipelines.iter().map(|(_, p)| p.camera().clone()).collect();
                    estimator = Box::new(CellEstimator::new(scene, volume, cameras, estimator));
                }
                let readers = pipelines
                    .into_iter()
                    .map(|(camera, pipeline)| {
                        let name = &scene.cameras[camera].name;
                        let reader = PerceptionReader::new(pipeline, name);
                        let reader: Box<dyn FrameReader> = if cell.is_some() {
                            Box::new(reader.keeping_cell())
                        } else {
                            Box::new(reader)
                        };
                        (camera, reader)
                    })
                    .collect();
                Feed::Frames { readers, estimator }
            }
            ObstacleSource::Stick {
                camera,
                detector,
                believed,
                hold,
            } => Feed::Frames {
                readers: vec![(
                    camera,
                    Box::new(StickReader::new(scene, detector, *believed, hold)),
                )],
                estimator: Box::new(Newest),
            },
        }
    }
}

/// The fusion of several cameras' pipelines, which share `first`'s control points and
/// self-filter.
fn fusion(scene: &Scene, first: &Perception) -> Fusion {
    let p = &scene.perception;
    Fusion::new(
        &scene.robot.model,
        first.control_points().to_vec(),
        FusionSettings {
            stop_fraction: (p.unknown == UnknownSetting::Stop).then_some(p.unknown_stop_fraction),
            ..FusionSettings::default()
        },
        first.settings.self_filter,
    )
}

/// The source `scene`'s controller reads, built: `None` when it reads cameras the scene
/// does not have; an error when the cell's monitored volume cannot be made.
pub(crate) fn obstacle_source(scene: &Scene) -> Result<ObstacleSource, String> {
    Ok(match scene.obstacle_use().source {
        EstimateSource::None => ObstacleSource::None,
        EstimateSource::GroundTruth => ObstacleSource::GroundTruth,
        EstimateSource::Perception { whole_arm } => perception_source(scene, whole_arm)?,
        EstimateSource::Stick => stick_source(scene),
    })
}

/// The cameras whose frames `scene`'s obstacle source reads (without building it).
pub(crate) fn cameras_read(scene: &Scene) -> Vec<usize> {
    let cameras = &scene.perception.cameras;
    match scene.obstacle_use().source {
        EstimateSource::None | EstimateSource::GroundTruth => Vec::new(),
        EstimateSource::Perception { .. } => cameras.clone(),
        EstimateSource::Stick => cameras.first().copied().into_iter().collect(),
    }
}

/// The first `[perception]` camera and the camera model perception believes (the scene
/// camera at its calibrated pose); `None` in a scene without cameras.
fn believed_camera(scene: &Scene) -> Option<(usize, CameraModel)> {
    let index = *scene.perception.cameras.first()?;
    Some((index, believed_model(scene, index)))
}

/// Camera `index` of the scene as perception believes it (at its calibrated pose).
fn believed_model(scene: &Scene, index: usize) -> CameraModel {
    let camera = &scene.cameras[index];
    CameraModel::from_scene(camera).with_pose(camera.believed_pose)
}

/// The depth pipeline of `[perception]` on each of its cameras (none without a camera);
/// with several, each reports for the fusion; and the cell's occupancy over them when the
/// supervisor measures from the whole cell or the scene declares a monitored volume.
fn perception_source(scene: &Scene, whole_arm: bool) -> Result<ObstacleSource, String> {
    let cameras = &scene.perception.cameras;
    if cameras.is_empty() {
        return Ok(ObstacleSource::None);
    }
    let cell = (scene.ssm.source == SsmSource::Cell || scene.perception.cell.is_some())
        .then(|| monitored_volume(scene))
        .transpose()?;
    // The cameras see the meshes: the calibration check compares with them (their trees
    // built once for every camera).
    let robot_meshes = (scene.robot.seen_as == RobotSurface::Meshes).then(|| {
        let meshes: Vec<_> = scene
            .robot
            .visual_meshes
            .iter()
            .map(|m| (m.body, m.mesh.clone()))
            .collect();
        RobotMeshes::new(&meshes)
    });
    let pipelines = cameras
        .iter()
        .map(|&camera| {
            let believed = believed_model(scene, camera);
            let c = &scene.cameras[camera];
            let n = &c.noise;
            let noisy = n.axial || n.lateral_mm > 0.0 || n.pixel_dropout > 0.0;
            let mut settings = perception_settings(&scene.perception, whole_arm, c.rate_hz, noisy);
            settings.fusion = cameras.len() > 1;
            let declared = if scene.perception.background.declared() {
                declared_background(scene, camera)
            } else {
                DeclaredBackground::default()
            };
            let mut pipeline =
                Perception::with_background(&scene.robot.model, believed, settings, declared);
            if let Some(meshes) = &robot_meshes {
                pipeline.compare_with_meshes(meshes.clone());
            }
            (camera, Box::new(pipeline))
        })
        .collect();
    Ok(ObstacleSource::Perception { pipelines, cell })
}

/// The declared background of camera `index`: the static cell (the floor and the `static`
/// obstacles) rendered through the pose perception believes, with the sensor's cut-offs
/// (range, grazing, reflectivity) but no noise. Per pixel the depth (m), or -1 where the
/// static cell gives no reading (nothing static there, or a surface out of range, too dark
/// or seen at a grazing angle); and where the camera's noise may leave a surface of it
/// without a reading (within as many standard deviations of the axial noise as the
/// background's tolerance allows: docs/perception.md, "Background model").
fn declared_background(scene: &Scene, index: usize) -> DeclaredBackground {
    let camera = &scene.cameras[index];
    let inputs = BackgroundInputs {
        intrinsics: camera.intrinsics,
        believed_pose: camera.believed_pose,
        range: camera.range,
        noise: camera.noise,
        cell: static_snapshot(scene),
        sigmas: scene.perception.background_sigma_factor,
    };
    // Half a megapixel of rendering and neighbourhood summaries: a sweep's draws share it.
    DECLARED_BACKGROUNDS
        .get_or_make(inputs, BackgroundInputs::render)
        .as_ref()
        .clone()
}

/// Everything a declared background depends on.
#[derive(PartialEq)]
struct BackgroundInputs {
    intrinsics: Intrinsics,
    believed_pose: Pose,
    range: (f64, f64),
    noise: NoiseSettings,
    /// The static cell.
    cell: Snapshot,
    /// `[perception] background_sigma_factor`.
    sigmas: f64,
}

/// Declared backgrounds made so far (about a megabyte each).
static DECLARED_BACKGROUNDS: Kept<BackgroundInputs, DeclaredBackground> = Kept::new(8);

impl BackgroundInputs {
    fn render(&self) -> DeclaredBackground {
        let model = CameraModel::new(self.intrinsics, self.believed_pose, self.range);
        let ideal = DepthSensor {
            camera: model.clone(),
            noise: self.noise.without_noise(),
            seed: 0,
            parallel: true,
        };
        let Some(frame) = ideal.capture(&self.cell, 0) else {
            return DeclaredBackground::default();
        };
        let noisy = DepthSensor {
            camera: model,
            noise: self.noise,
            seed: 0,
            parallel: true,
        };
        DeclaredBackground {
            may_fall_silent: noisy.may_fall_silent(&frame, self.sigmas),
            // Where no static surface gives a reading, none is expected: silence there is
            // not missing data (a cell without a floor looks into the void).
            depth: frame
                .depth
                .iter()
                .map(|&z| if z > 0.0 { z } else { -1.0 })
                .collect(),
        }
    }
}

/// The stick detector of `[perception.stick]` on the `[perception]` camera.
fn stick_source(scene: &Scene) -> ObstacleSource {
    let Some((camera, believed)) = believed_camera(scene) else {
        return ObstacleSource::None;
    };
    ObstacleSource::Stick {
        camera,
        detector: stick_detector(&scene.perception.stick),
        believed: Box::new(believed),
        hold: scene.perception.stick.hold,
    }
}
