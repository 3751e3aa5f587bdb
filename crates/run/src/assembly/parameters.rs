//! The scene's settings as the parameters of the control and perception crates. The scene
//! types hold the file format's defaults (docs/scenes.md, "Sections"); the test below
//! checks that a scene which sets nothing gives exactly the crates' own defaults.

use nalgebra::{DVector, Vector3};
use workcell_control::{
    EeTask, FuzzyBlend, ImpedanceGains, JointTracking, KinematicControl, KinematicSettings,
    ParallelSystem, RedundancyMethod, Reference, Repulsion, SafeStop, Strategy, Transition,
};
use workcell_model::linalg::Damping;
use workcell_model::{Data, Model};
use workcell_perception::{
    BackgroundSettings, CalibrationCheck, CalibrationSettings, ContourRadius, DistanceMode,
    HealthSettings, HsvBand, KalmanSettings, PerceptionSettings, SelfFilter, StickDetector,
    SupervisedZone, UnknownPolicy,
};
use workcell_scene::{
    AvoidanceSettings, AvoidanceStrategy, CalibrationSetting, CartesianSettings, InnerLoop,
    MotionScript, ObstacleSetting, ParallelSettings, PerceptionConfig, RedundancySettings,
    RedundancyStrategy, StickConfig, TaskSpace, TransitionSettings, UnknownSetting,
};

/// The EE reference a script gives the controller: pose, linear and angular velocity.
pub(crate) fn reference_of(script: &MotionScript) -> Reference {
    let script = script.clone();
    Box::new(move |t| {
        let v = script.velocity_at(t);
        (script.pose_at(t), v.linear, v.angular)
    })
}

/// The gains of `kind = "cartesian_impedance"`.
pub(crate) fn impedance_gains(c: &CartesianSettings) -> ImpedanceGains {
    ImpedanceGains {
        stiffness: c.stiffness.into(),
        rotational_stiffness: c.rotational_stiffness.into(),
        damping_ratio: c.damping_ratio,
        null_stiffness: c.null_stiffness,
    }
}

/// The safe stop of `kind = "cartesian_impedance"`.
/// `stale_after` is the scene's resolved limit ([`workcell_scene::Scene::stale_after`]).
pub(crate) fn safe_stop(c: &CartesianSettings, stale_after: f64) -> SafeStop {
    SafeStop {
        stale_after,
        stiffness: c.stop_stiffness,
    }
}

/// The repulsion law of `[controller.avoidance]`.
pub(crate) fn repulsion(avoidance: &AvoidanceSettings) -> Repulsion {
    Repulsion {
        max_force: avoidance.max_force,
        alpha: avoidance.alpha,
        rho: avoidance.rho,
        strategy: match avoidance.strategy {
            AvoidanceStrategy::Distancing => Strategy::Distancing,
            AvoidanceStrategy::Dodging => Strategy::Dodging,
            AvoidanceStrategy::Combined { beta1, beta2 } => Strategy::Combined { beta1, beta2 },
        },
    }
}

pub(crate) fn transition_of(t: &TransitionSettings) -> Transition {
    Transition {
        threshold: t.threshold,
        inner: t.inner,
        speed: t.speed,
        max_gain: t.max_gain,
    }
}

/// A [`KinematicControl`] from `kind = "redundancy_resolution"` settings.
pub(crate) fn kinematic_control(
    model: &Model,
    initial: &DVector<f64>,
    settings: &RedundancySettings,
    stale_after: f64,
) -> KinematicControl {
    let method = match &settings.strategy {
        RedundancyStrategy::Tracking => RedundancyMethod::Tracking,
        RedundancyStrategy::GradientProjection { gain } => {
            RedundancyMethod::GradientProjection { gain: *gain }
        }
        RedundancyStrategy::MaciejewskiKlein(t) => {
            RedundancyMethod::MaciejewskiKlein(transition_of(t))
        }
        RedundancyStrategy::TaskTransition(t) => RedundancyMethod::TaskTransition(transition_of(t)),
        RedundancyStrategy::ParallelSystem(p) => RedundancyMethod::ParallelSystem(ParallelSystem {
            influence: p.influence,
            close: p.close,
            max_speed: p.max_speed,
            restore_gain: p.restore_gain,
            elbow: model.joint_body(
                model
                    .joint_index(&p.elbow_joint)
                    .expect("checked by the loader"),
            ),
            blend: fuzzy_blend(p),
            rate_filter: p.rate_filter,
        }),
    };
    let tracking = match &settings.inner_loop {
        InnerLoop::ComputedTorque { kp, kd } => JointTracking::ComputedTorque {
            kp: DVector::from_row_slice(kp),
            kd: DVector::from_row_slice(kd),
        },
        InnerLoop::JointImpedance { stiffness, damping } => JointTracking::impedance(
            model,
            initial,
            DVector::from_row_slice(stiffness),
            damping.as_ref().map(|d| DVector::from_row_slice(d)),
        ),
    };
    let kinematic = KinematicSettings {
        task: match settings.task {
            TaskSpace::Position => EeTask::Position,
            TaskSpace::Planar => EeTask::Plane(motion_plane(model, initial)),
            TaskSpace::Pose => EeTask::Pose,
        },
        task_gain: settings.task_gain,
        method,
        tracking,
        damping: pseudo_inverse_damping(settings),
        limit_margin: settings.limit_margin,
        max_acceleration: settings.max_acceleration,
        soft_min: settings.soft_min,
        stale_after: (settings.obstacles != ObstacleSetting::GroundTruth).then_some(stale_after),
    };
    KinematicControl::new(
        model,
        initial.clone(),
        kinematic,
        settings.trajectory.as_ref().map(reference_of),
    )
}

/// The fuzzy blend of `[controller.parallel]`.
fn fuzzy_blend(p: &ParallelSettings) -> FuzzyBlend {
    FuzzyBlend {
        near: p.near,
        far: p.far,
        rate: p.rate,
        near_receding: p.near_receding,
        far_approaching: p.far_approaching,
    }
}

/// The damping of the strategies' pseudo-inverses.
fn pseudo_inverse_damping(settings: &RedundancySettings) -> Damping {
    Damping {
        threshold: settings.singular_threshold,
        max_damping: settings.max_damping,
    }
}

/// A planar arm's plane of motion at `posture`: two orthonormal directions normal to the
/// first joint's axis.
fn motion_plane(model: &Model, posture: &DVector<f64>) -> [Vector3<f64>; 2] {
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, posture);
    let normal = model.joint_axis_world(&data, 0).0.normalize();
    let seed = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let first = (seed - normal * normal.dot(&seed)).normalize();
    [first, normal.cross(&first)]
}

/// The pipeline settings of `[perception]`; `whole_arm` puts control points along every
/// link, not only at the EE.
/// The pipeline of `[perception]` on a camera of `rate_hz` frames per second, `noisy` when
/// its frames differ even of a still cell (then identical frames mean a frozen camera).
pub(crate) fn perception_settings(
    p: &PerceptionConfig,
    whole_arm: bool,
    rate_hz: f64,
    noisy: bool,
) -> PerceptionSettings {
    PerceptionSettings {
        stride: p.stride,
        self_filter: SelfFilter {
            margin: p.self_filter_margin,
        },
        zone: SupervisedZone {
            diameter: p.zone_diameter,
            cluster_radius: p.cluster_radius,
            cluster_min: p.cluster_min,
        },
        kalman: KalmanSettings {
            acceleration_density: p.acceleration_density,
            measurement_std: p.measurement_std,
            ..KalmanSettings::default()
        },
        contour: if p.adaptive_contour {
            ContourRadius::Adaptive {
                base: p.contour_radius,
                horizon: p.contour_horizon,
                max: p.contour_max,
            }
        } else {
            ContourRadius::Fixed(p.contour_radius)
        },
        whole_arm,
        mode: if p.gray_area {
            DistanceMode::GrayArea
        } else {
            DistanceMode::OcclusionCases
        },
        background: BackgroundSettings {
            learn_frames: if p.background.learned() {
                ((p.background_learn_s * rate_hz).round() as usize).max(1)
            } else {
                0
            },
            tolerance: p.background_tolerance,
            sigma_factor: p.background_sigma_factor,
            ..BackgroundSettings::default()
        },
        unknown: match p.unknown {
            UnknownSetting::Off => UnknownPolicy::Off,
            UnknownSetting::Conservative => UnknownPolicy::Conservative,
            UnknownSetting::Stop => UnknownPolicy::Stop {
                fraction: p.unknown_stop_fraction,
            },
        },
        health: HealthSettings {
            mismatch_limit: p.mismatch_limit,
            frozen_frames: if noisy { p.frozen_frames } else { 0 },
            stop: p.sensor_fault_stop,
        },
        calibration: CalibrationSettings {
            mode: match p.calibration_check {
                CalibrationSetting::Off => CalibrationCheck::Off,
                CalibrationSetting::Start => CalibrationCheck::Start,
                CalibrationSetting::Continuous => CalibrationCheck::Continuous,
            },
            threshold: p.calibration_threshold,
            ..CalibrationSettings::default()
        },
        // Set by the run's assembly when it reads several cameras.
        fusion: false,
    }
}

/// The stick detector of `[perception.stick]`.
pub(crate) fn stick_detector(s: &StickConfig) -> StickDetector {
    StickDetector {
        band: HsvBand {
            hue: (s.hue[0], s.hue[1]),
            min_saturation: s.min_saturation,
            min_value: s.min_value,
        },
        endpoint_radius: s.support_radius,
        endpoint_min_points: s.min_support,
        radius: s.radius,
        ..StickDetector::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use workcell_scene::Camera;

    /// The scene format's defaults are the crates' defaults: a scene that sets nothing
    /// assembles into exactly the parameters the control and perception crates default to.
    #[test]
    fn a_default_scene_assembles_into_the_crates_defaults() {
        let p = PerceptionConfig::default();
        assert_eq!(
            perception_settings(&p, false, Camera::DEFAULT_RATE_HZ, true),
            PerceptionSettings::default()
        );
        assert_eq!(stick_detector(&p.stick), StickDetector::default());
        assert_eq!(
            repulsion(&AvoidanceSettings::default()),
            Repulsion::default()
        );
        assert_eq!(
            transition_of(&TransitionSettings::default()),
            Transition::default()
        );
        let cartesian = CartesianSettings::default();
        assert_eq!(impedance_gains(&cartesian), ImpedanceGains::default());
        assert_eq!(
            safe_stop(&cartesian, Camera::MIN_STALE_LIMIT),
            SafeStop::default()
        );
        let model = Model::from_robot_name("planar3").expect("a robot of the assets");
        let parallel = ParallelSettings::defaults_for(&model).expect("planar3 has joints");
        assert_eq!(fuzzy_blend(&parallel), FuzzyBlend::default());
        let redundancy = RedundancySettings::new(RedundancyStrategy::Tracking, 3);
        assert_eq!(pseudo_inverse_damping(&redundancy), Damping::default());
    }
}
