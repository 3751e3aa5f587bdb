//! Everything a run is made of, built from the scene once: the controller, what the EE
//! follows, where the obstacle estimates come from, and the speed and separation plan. The
//! scene is validated before anything is built (as a camera configuration is checked before
//! the camera is made), so an assembly that exists can run. The loop, the observers'
//! [`Layout`] and `workcell check` all read this one value instead of re-deriving it from the
//! settings.

mod describe;
mod obstacles;
pub(crate) mod parameters;

use nalgebra::{DVector, Vector3};
use workcell_control::{
    CartesianImpedance, Controller, GravityCompensation, JointImpedance, ZeroTorque,
};
use workcell_model::{Data, Model};
use workcell_scene::{ControllerSettings, MotionScript, Scene};

use crate::observer::Layout;
use crate::ssm::SsmPlan;
use parameters::{impedance_gains, kinematic_control, reference_of, repulsion, safe_stop};

pub use obstacles::ObstacleSource;
pub(crate) use obstacles::cameras_read;

/// A scene's run, assembled.
pub struct Assembly {
    pub controller: Box<dyn Controller>,
    /// The posture the controller holds; the joint error is measured against it.
    pub posture: DVector<f64>,
    /// What the EE position error is measured against.
    pub ee_reference: EeReference,
    pub obstacles: ObstacleSource,
    /// Speed and separation monitoring (`None`: nothing to monitor).
    pub ssm: Option<SsmPlan>,
    /// What the run will show its observers.
    pub layout: Layout,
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

impl Assembly {
    /// Validates `scene` for a run and builds it: an error (with the section it concerns)
    /// when the speed and separation plan needs a stop test the robot cannot take.
    pub fn new(scene: &Scene) -> Result<Assembly, String> {
        let uses = scene.obstacle_use();
        // How old a camera's estimate may get, for the controller and the supervisor alike.
        let stale_after = scene.stale_after(uses.stale_after);
        let (posture, ee_reference) = task(scene);
        // The supervisor sees what the controller sees (a controller that sees nothing is
        // supervised on the ground truth, which the loop reads for the supervisor alone), and
        // a camera's estimate goes stale for it when it does for the controller.
        let ssm = SsmPlan::new(
            scene,
            &obstacles::cameras_read(scene),
            stale_after,
            ee_reference.end_time(),
        )?;
        let obstacles = obstacles::obstacle_source(scene)?;
        let layout = Layout {
            signals: matches!(
                scene.controller,
                ControllerSettings::RedundancyResolution(_)
            ),
            forces: matches!(scene.controller, ControllerSettings::CartesianImpedance(_))
                && uses.acted_on,
            ssm: ssm.is_some(),
            sensor_health: matches!(obstacles, ObstacleSource::Perception { .. }),
        };
        Ok(Assembly {
            controller: controller(scene, stale_after),
            posture,
            ee_reference,
            obstacles,
            ssm,
            layout,
        })
    }
}

/// The posture the controller holds and what its EE follows: a joint impedance's target (or
/// the initial posture) and the EE held where it puts it, or a scripted EE trajectory.
fn task(scene: &Scene) -> (DVector<f64>, EeReference) {
    let model = &scene.robot.model;
    let initial = scene.robot.initial_q.clone();
    let scripted = |script: &Option<MotionScript>| {
        script.as_ref().map_or_else(
            || held_ee(model, &initial),
            |s| EeReference::Scripted(s.clone()),
        )
    };
    match &scene.controller {
        ControllerSettings::JointImpedance { target, .. } => {
            let target = target
                .as_ref()
                .map_or(initial.clone(), |t| DVector::from_row_slice(t));
            let held = held_ee(model, &target);
            (target, held)
        }
        ControllerSettings::CartesianImpedance(c) => (initial.clone(), scripted(&c.trajectory)),
        ControllerSettings::RedundancyResolution(r) => (initial.clone(), scripted(&r.trajectory)),
        ControllerSettings::None | ControllerSettings::GravityCompensation => {
            let held = held_ee(model, &initial);
            (initial, held)
        }
    }
}

/// The controller of `scene`, its safe stop at estimates older than `stale_after` (s).
fn controller(scene: &Scene, stale_after: f64) -> Box<dyn Controller> {
    let model = &scene.robot.model;
    let initial = &scene.robot.initial_q;
    match &scene.controller {
        ControllerSettings::None => Box::new(ZeroTorque),
        ControllerSettings::GravityCompensation => Box::new(GravityCompensation::new(model)),
        ControllerSettings::JointImpedance {
            stiffness,
            damping,
            target,
        } => Box::new(JointImpedance::new(
            model,
            target
                .as_ref()
                .map_or(initial.clone(), |t| DVector::from_row_slice(t)),
            DVector::from_row_slice(stiffness),
            damping.as_ref().map(|d| DVector::from_row_slice(d)),
        )),
        ControllerSettings::CartesianImpedance(settings) => {
            let avoidance = &settings.avoidance;
            let mut controller = CartesianImpedance::with_safe_stop(
                model,
                initial.clone(),
                impedance_gains(settings),
                avoidance.enabled.then(|| repulsion(avoidance)),
                safe_stop(settings, stale_after),
            );
            if let Some(script) = &settings.trajectory {
                controller = controller.with_reference(reference_of(script));
            }
            Box::new(controller)
        }
        ControllerSettings::RedundancyResolution(settings) => {
            Box::new(kinematic_control(model, initial, settings, stale_after))
        }
    }
}

/// The EE position that `posture` gives, held.
fn held_ee(model: &Model, posture: &DVector<f64>) -> EeReference {
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, posture);
    EeReference::Held(model.ee_pose(&data).translation.vector)
}
