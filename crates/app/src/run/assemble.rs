//! Everything a run is made of, built from the scene once: the controller, what the EE
//! follows, and where the obstacle estimates come from. The loop, the recorder and
//! `workcell check` all read this one value instead of re-deriving it from the settings.
//! A new obstacle source is a variant of [`ObstacleSource`] here and a reader of its own:
//! a [`FrameReader`] of a camera's frames (as in `perceived.rs`) or a [`SimulationReader`]
//! of the simulation at every tick (as in `ground_truth.rs`).

use nalgebra::{DVector, Vector3};
use workcell_control::{
    CartesianImpedance, Controller, GravityCompensation, JointImpedance, ObstacleEstimate,
    ZeroTorque,
};
use workcell_model::{Data, Model};
use workcell_perception::{
    DeclaredBackground, FusionSettings, Perception, RobotMeshes, StickDetector,
};
use workcell_scene::{
    BackgroundSource, CalibrationSetting, ControllerSettings, MotionScript, ObstacleSetting,
    RobotSurface, Scene, UnknownSetting,
};
use workcell_sensor::{CameraModel, DepthSensor};
use workcell_sim::{Simulation, static_snapshot};

use super::frames::{FrameReader, Fusion};
use super::ground_truth::GroundTruth;
use super::parameters::{
    impedance_gains, kinematic_control, perception_settings, reference_of, repulsion, safe_stop,
    stick_detector,
};
use super::perceived::PerceptionReader;
use super::ssm::SsmPlan;
use super::stick::StickReader;

/// A scene's run, assembled.
pub struct Assembly {
    pub controller: Box<dyn Controller>,
    /// The posture the controller holds; the joint error is measured against it.
    pub posture: DVector<f64>,
    /// What the EE position error is measured against.
    pub ee_reference: EeReference,
    pub obstacles: ObstacleSource,
    /// The controller superposes Cartesian forces on the arm (recorded as arrows).
    pub applies_forces: bool,
    /// The controller reports signals (plotted and summarised).
    pub reports_signals: bool,
    /// Speed and separation monitoring (`Ok(None)`: nothing to monitor), or why its plan
    /// cannot be made.
    pub ssm: Result<Option<SsmPlan>, String>,
}

/// What the EE follows.
#[derive(Debug, Clone)]
pub enum EeReference {
    /// A fixed position (world): where the held posture puts the EE.
    Held(Vector3<f64>),
    /// A scripted EE trajectory (world).
    Scripted(MotionScript),
}

impl EeReference {
    /// The reference position at time `t`.
    pub fn position_at(&self, t: f64) -> Vector3<f64> {
        match self {
            EeReference::Held(position) => *position,
            EeReference::Scripted(script) => script.pose_at(t).translation.vector,
        }
    }

    /// When a scripted trajectory reaches its last waypoint (s of its own time).
    pub fn end_time(&self) -> Option<f64> {
        match self {
            EeReference::Held(_) => None,
            EeReference::Scripted(script) => script.waypoints().last().map(|w| w.time),
        }
    }

    /// One line for summaries.
    pub fn describe(&self) -> String {
        match self {
            EeReference::Held(p) => {
                format!("holds the EE at [{:.3}, {:.3}, {:.3}]", p.x, p.y, p.z)
            }
            EeReference::Scripted(script) => format!(
                "follows a scripted EE trajectory of {} waypoints",
                script.waypoints().len()
            ),
        }
    }
}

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
            ObstacleSource::Perception { pipelines } => pipelines.iter().map(|(c, _)| *c).collect(),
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
            ObstacleSource::Perception { pipelines } => {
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
            ObstacleSource::Perception { pipelines } => {
                let fusion = (pipelines.len() > 1).then(|| {
                    let first = &pipelines[0].1;
                    let p = &scene.perception;
                    Box::new(Fusion::new(
                        &scene.robot.model,
                        first.control_points().to_vec(),
                        FusionSettings {
                            stop_fraction: (p.unknown == UnknownSetting::Stop)
                                .then_some(p.unknown_stop_fraction),
                            ..FusionSettings::default()
                        },
                        first.settings.self_filter,
                    ))
                });
                let readers = pipelines
                    .into_iter()
                    .map(|(camera, pipeline)| {
                        let name = &scene.cameras[camera].name;
                        let reader: Box<dyn FrameReader> =
                            Box::new(PerceptionReader::new(pipeline, name));
                        (camera, reader)
                    })
                    .collect();
                Feed::Frames(readers, fusion)
            }
            ObstacleSource::Stick {
                camera,
                detector,
                believed,
                hold,
            } => Feed::Frames(
                vec![(
                    camera,
                    Box::new(StickReader::new(scene, detector, *believed, hold)),
                )],
                None,
            ),
        }
    }
}

/// How an obstacle source feeds the loop.
pub(crate) enum Feed {
    /// It gives no estimate.
    None,
    /// It reads the simulation itself at every tick.
    EveryTick(Box<dyn SimulationReader>),
    /// It reads the frames of the cameras with these indices as they are exposed; their
    /// readings reach the controller after each camera's latency, fused when several.
    Frames(Vec<(usize, Box<dyn FrameReader>)>, Option<Box<Fusion>>),
}

/// An obstacle source that reads the simulation at every tick, with no camera between.
pub(crate) trait SimulationReader: Send {
    /// The estimate at `time` from `sim`, written into `out`.
    fn estimate(&mut self, sim: &Simulation, time: f64, out: &mut ObstacleEstimate);
}

impl Assembly {
    /// Builds the run of `scene`.
    pub fn new(scene: &Scene) -> Assembly {
        let model = &scene.robot.model;
        let initial = scene.robot.initial_q.clone();
        let mut assembly = Assembly {
            controller: Box::new(ZeroTorque),
            ee_reference: held_ee(model, &initial),
            posture: initial.clone(),
            obstacles: ObstacleSource::None,
            applies_forces: false,
            reports_signals: false,
            ssm: Ok(None),
        };
        let scripted = |script: &Option<MotionScript>| {
            script.as_ref().map_or_else(
                || held_ee(model, &initial),
                |s| EeReference::Scripted(s.clone()),
            )
        };
        // How old a camera's estimate may get, for the controller and the supervisor alike.
        let mut stale_after = scene.stale_after(None);
        match &scene.controller {
            ControllerSettings::None => {}
            ControllerSettings::GravityCompensation => {
                assembly.controller = Box::new(GravityCompensation::new(model));
            }
            ControllerSettings::JointImpedance {
                stiffness,
                damping,
                target,
            } => {
                let target = target
                    .as_ref()
                    .map_or(initial.clone(), |t| DVector::from_row_slice(t));
                assembly.controller = Box::new(JointImpedance::new(
                    model,
                    target.clone(),
                    DVector::from_row_slice(stiffness),
                    damping.as_ref().map(|d| DVector::from_row_slice(d)),
                ));
                assembly.ee_reference = held_ee(model, &target);
                assembly.posture = target;
            }
            ControllerSettings::CartesianImpedance(settings) => {
                stale_after = scene.stale_after(settings.stale_after);
                let avoidance = &settings.avoidance;
                let repulsion = avoidance.enabled.then(|| repulsion(avoidance));
                let mut controller = CartesianImpedance::with_safe_stop(
                    model,
                    initial.clone(),
                    impedance_gains(settings),
                    repulsion,
                    safe_stop(settings, stale_after),
                );
                if let Some(script) = &settings.trajectory {
                    controller = controller.with_reference(reference_of(script));
                }
                assembly.controller = Box::new(controller);
                assembly.ee_reference = scripted(&settings.trajectory);
                // Perception watches even when the controller does not avoid, so that a
                // run without avoidance still reports how well the obstacle was seen.
                assembly.obstacles = perception_source(scene, avoidance.whole_arm);
                assembly.applies_forces = avoidance.enabled;
            }
            ControllerSettings::RedundancyResolution(settings) => {
                stale_after = scene.stale_after(settings.stale_after);
                assembly.controller =
                    Box::new(kinematic_control(model, &initial, settings, stale_after));
                assembly.ee_reference = scripted(&settings.trajectory);
                assembly.obstacles = match settings.obstacles {
                    ObstacleSetting::GroundTruth => ObstacleSource::GroundTruth,
                    ObstacleSetting::Perception => perception_source(scene, true),
                    ObstacleSetting::Stick => stick_source(scene),
                };
                assembly.reports_signals = true;
            }
        }
        // The supervisor sees what the controller sees (a controller that sees nothing is
        // supervised on the ground truth, which the loop reads for the supervisor alone), and
        // a camera's estimate goes stale for it when it does for the controller.
        assembly.ssm = SsmPlan::new(
            scene,
            &assembly.obstacles.cameras(),
            stale_after,
            assembly.ee_reference.end_time(),
        );
        assembly
    }
}

/// The EE position that `posture` gives, held.
fn held_ee(model: &Model, posture: &DVector<f64>) -> EeReference {
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, posture);
    EeReference::Held(model.ee_pose(&data).translation.vector)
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
/// with several, each reports for the fusion.
fn perception_source(scene: &Scene, whole_arm: bool) -> ObstacleSource {
    let cameras = &scene.perception.cameras;
    if cameras.is_empty() {
        return ObstacleSource::None;
    }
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
    ObstacleSource::Perception { pipelines }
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
    let model = CameraModel::from_scene(camera).with_pose(camera.believed_pose);
    let ideal = DepthSensor {
        camera: model.clone(),
        noise: camera.noise.without_noise(),
        seed: 0,
        parallel: true,
    };
    let Some(frame) = ideal.capture(&static_snapshot(scene), 0) else {
        return DeclaredBackground::default();
    };
    let noisy = DepthSensor {
        camera: model,
        noise: camera.noise,
        seed: 0,
        parallel: true,
    };
    let sigmas = scene.perception.background_sigma_factor;
    DeclaredBackground {
        may_fall_silent: noisy.may_fall_silent(&frame, sigmas),
        // Where no static surface gives a reading, none is expected: silence there is not
        // missing data (a cell without a floor looks into the void).
        depth: frame
            .depth
            .iter()
            .map(|&z| if z > 0.0 { z } else { -1.0 })
            .collect(),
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
