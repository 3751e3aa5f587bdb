//! `[controller]`: the controller by kind, with its sub-tables (`[controller.avoidance]`,
//! `[controller.trajectory]`, and the redundancy-resolution strategies'
//! `[controller.gradient]`, `[controller.transition]`, `[controller.parallel]`).

use nalgebra::{DVector, UnitQuaternion, Vector3};
use workcell_model::Model;

use super::motion::waypoint_list;
use crate::reader::Table;
use crate::types::{
    AvoidanceSettings, AvoidanceStrategy, CartesianSettings, ControllerSettings, InnerLoop,
    ObstacleSetting, ParallelSettings, RedundancySettings, RedundancyStrategy, RobotSetup,
    TaskSpace, TransitionSettings,
};

/// `[controller]` (gravity compensation when absent), with the camera a controller that
/// takes its obstacles from one needs (`cameras`: the names of every `[[camera]]` table).
pub(super) fn section(
    root: &Table<'_, '_>,
    robot: Option<&RobotSetup>,
    cameras: &[String],
) -> Option<ControllerSettings> {
    let Some(t) = root.opt_table("controller", "[controller]") else {
        return Some(ControllerSettings::GravityCompensation);
    };
    let ee_start = robot.map(RobotSetup::ee_start);
    let c = controller(&t, robot.map(|r| &r.model), ee_start);
    if let Some(settings) = &c {
        let uses = settings.obstacle_use();
        if uses.acted_on && uses.source.from_camera() && cameras.is_empty() {
            match settings {
                ControllerSettings::CartesianImpedance(_) => t.error(
                    &t.span(),
                    "avoidance needs a [[camera]] for perception to see obstacles \
                     (or set [controller.avoidance] enabled = false)",
                ),
                _ => t.error(
                    &t.raw("obstacles").map_or(t.span(), |v| v.1),
                    "obstacles from a camera need a [[camera]] (or obstacles = \"ground_truth\")",
                ),
            }
        }
    }
    t.finish();
    c
}

/// `ee_start`: the EE position and orientation at the initial posture, where a scripted
/// EE trajectory starts from.
fn controller(
    t: &Table<'_, '_>,
    model: Option<&Model>,
    ee_start: Option<(Vector3<f64>, UnitQuaternion<f64>)>,
) -> Option<ControllerSettings> {
    let dof = model.map(|m| m.dof());
    #[derive(Clone, Copy)]
    enum Kind {
        None,
        Gravity,
        JointImpedance,
        CartesianImpedance,
        RedundancyResolution,
    }
    let kind = t.kind_choice(
        "kind",
        Some(Kind::Gravity),
        &[
            ("none", Kind::None),
            ("gravity_compensation", Kind::Gravity),
            ("joint_impedance", Kind::JointImpedance),
            ("cartesian_impedance", Kind::CartesianImpedance),
            ("redundancy_resolution", Kind::RedundancyResolution),
        ],
    )?;
    Some(match kind {
        Kind::None => ControllerSettings::None,
        Kind::Gravity => ControllerSettings::GravityCompensation,
        Kind::JointImpedance => {
            // Read every key before giving up, so each problem is reported once.
            let stiffness = t.per_joint("stiffness", dof);
            let damping = t.per_joint("damping", dof);
            let target = match t.opt_numbers("target") {
                Some((v, span)) => match dof {
                    Some(n) if v.len() != n => {
                        t.error(
                            &span,
                            format!(
                                "`target` has {} values but the robot has {n} joints",
                                v.len()
                            ),
                        );
                        None
                    }
                    _ => Some(Some(v)),
                },
                None => Some(None),
            };
            let (stiffness, damping, target) = (stiffness?, damping?, target?);
            let Some(stiffness) = stiffness else {
                t.error(
                    &t.span(),
                    "missing required key `stiffness` (N·m/rad, one number or one per joint)",
                );
                return None;
            };
            ControllerSettings::JointImpedance {
                stiffness,
                damping,
                target,
            }
        }
        Kind::RedundancyResolution => {
            ControllerSettings::RedundancyResolution(redundancy(t, model, ee_start)?)
        }
        Kind::CartesianImpedance => ControllerSettings::CartesianImpedance(cartesian(t, ee_start)?),
    })
}

/// `kind = "cartesian_impedance"`; `ee_start` is where a scripted EE trajectory starts.
fn cartesian(
    t: &Table<'_, '_>,
    ee_start: Option<(Vector3<f64>, UnitQuaternion<f64>)>,
) -> Option<CartesianSettings> {
    let d = CartesianSettings::default();
    // Every key is read before any `?`.
    let stiffness = t.per_axis("stiffness", d.stiffness);
    let rotational_stiffness = t.per_axis("rotational_stiffness", d.rotational_stiffness);
    let damping_ratio = t.positive("damping_ratio", Some(d.damping_ratio));
    let null_stiffness = t.non_negative("null_stiffness", d.null_stiffness);
    let trajectory = t.sub_table("trajectory", "[controller.trajectory]", |m| {
        waypoint_list(m, ee_start)
    });
    let stale_after = optional_positive(t, "stale_after");
    let stop_stiffness = t.positive("stop_stiffness", Some(d.stop_stiffness));
    let avoidance = t
        .sub_table("avoidance", "[controller.avoidance]", avoidance)
        .map(|a| a.unwrap_or(d.avoidance));
    Some(CartesianSettings {
        stiffness: stiffness?,
        rotational_stiffness: rotational_stiffness?,
        damping_ratio: damping_ratio?,
        null_stiffness: null_stiffness?,
        avoidance: avoidance?,
        stale_after: stale_after?,
        stop_stiffness: stop_stiffness?,
        trajectory: trajectory?,
    })
}

/// `[controller.avoidance]`.
fn avoidance(t: &Table<'_, '_>) -> Option<AvoidanceSettings> {
    #[derive(Clone, Copy)]
    enum Kind {
        Distancing,
        Dodging,
        Combined,
    }
    let d = AvoidanceSettings::default();
    let strategy = t.choice(
        "strategy",
        Some(match d.strategy {
            AvoidanceStrategy::Distancing => Kind::Distancing,
            AvoidanceStrategy::Dodging => Kind::Dodging,
            AvoidanceStrategy::Combined { .. } => Kind::Combined,
        }),
        &[
            ("distancing", Kind::Distancing),
            ("dodging", Kind::Dodging),
            ("combined", Kind::Combined),
        ],
    );
    let (beta1, beta2) = AvoidanceStrategy::DEFAULT_BETAS;
    let beta1 = t.non_negative("beta1", beta1);
    let beta2 = t.non_negative("beta2", beta2);
    // Every key is read before any `?`, so none is reported as unknown after an error.
    let enabled = t.bool_or("enabled", d.enabled);
    let max_force = t.non_negative("max_force", d.max_force);
    let alpha = t.positive("alpha", Some(d.alpha));
    let rho = t.positive("rho", Some(d.rho));
    let whole_arm = t.bool_or("whole_arm", d.whole_arm);
    let settings = AvoidanceSettings {
        enabled,
        strategy: match strategy? {
            Kind::Distancing => AvoidanceStrategy::Distancing,
            Kind::Dodging => AvoidanceStrategy::Dodging,
            Kind::Combined => AvoidanceStrategy::Combined {
                beta1: beta1?,
                beta2: beta2?,
            },
        },
        max_force: max_force?,
        alpha: alpha?,
        rho: rho?,
        whole_arm,
    };
    Some(settings)
}

/// `kind = "redundancy_resolution"`.
fn redundancy(
    t: &Table<'_, '_>,
    model: Option<&Model>,
    ee_start: Option<(Vector3<f64>, UnitQuaternion<f64>)>,
) -> Option<RedundancySettings> {
    #[derive(Clone, Copy)]
    enum Kind {
        Tracking,
        Gradient,
        MaciejewskiKlein,
        TaskTransition,
        Parallel,
    }
    let dof = model.map(|m| m.dof());
    let d = RedundancySettings::new(RedundancyStrategy::Tracking, dof.unwrap_or(0));
    // Every key is read before any `?`.
    let kind = t.choice(
        "strategy",
        None,
        &[
            ("tracking", Kind::Tracking),
            ("gradient_projection", Kind::Gradient),
            ("maciejewski_klein", Kind::MaciejewskiKlein),
            ("task_transition", Kind::TaskTransition),
            ("parallel_system", Kind::Parallel),
        ],
    );
    let task = t.choice(
        "task",
        Some(d.task),
        &[
            ("position", TaskSpace::Position),
            ("planar", TaskSpace::Planar),
            ("pose", TaskSpace::Pose),
        ],
    );
    let task_gain = t.positive("task_gain", Some(d.task_gain));
    let obstacles = t.choice(
        "obstacles",
        Some(d.obstacles),
        &[
            ("ground_truth", ObstacleSetting::GroundTruth),
            ("perception", ObstacleSetting::Perception),
            ("stick", ObstacleSetting::Stick),
        ],
    );
    let inner = t.choice(
        "inner_loop",
        Some(match d.inner_loop {
            InnerLoop::ComputedTorque { .. } => Inner::ComputedTorque,
            InnerLoop::JointImpedance { .. } => Inner::Impedance,
        }),
        &[
            ("computed_torque", Inner::ComputedTorque),
            ("joint_impedance", Inner::Impedance),
        ],
    );
    let kp = t.per_joint("kp", dof);
    let kd = t.per_joint("kd", dof);
    let stiffness = t.per_joint("stiffness", dof);
    let damping = t.per_joint("damping", dof);
    let limit_margin = t.non_negative("limit_margin", d.limit_margin);
    let soft_min = t.non_negative("soft_min", d.soft_min);
    let max_acceleration = t.positive("max_acceleration", Some(d.max_acceleration));
    let singular_threshold = t.non_negative("singular_threshold", d.singular_threshold);
    let max_damping = t.non_negative("max_damping", d.max_damping);
    let stale_after = optional_positive(t, "stale_after");
    let trajectory = t.sub_table("trajectory", "[controller.trajectory]", |m| {
        waypoint_list(m, ee_start)
    });
    let gradient = t.sub_table("gradient", "[controller.gradient]", |g| {
        g.non_negative("gain", RedundancyStrategy::DEFAULT_GRADIENT_GAIN)
    });
    let transition = t.sub_table("transition", "[controller.transition]", transition);
    let parallel = t.sub_table("parallel", "[controller.parallel]", |p| parallel(p, model));
    let (kind, task, task_gain, obstacles, inner) = (kind?, task?, task_gain?, obstacles?, inner?);
    if let (TaskSpace::Planar, Some(model)) = (task, model)
        && let Some(joint) = non_planar_joint(model)
    {
        let span = t.raw("task").map_or(t.span(), |v| v.1);
        t.error(
            &span,
            format!(
                "`task` = \"planar\" needs a planar arm, but joint `{joint}` does not move in the \
                 plane normal to the first joint's axis"
            ),
        );
        return None;
    }
    let inner_loop = inner_loop(t, inner, (kp?, kd?, stiffness?, damping?), dof.unwrap_or(1))?;
    let (gradient, transition, parallel) = (gradient?, transition?, parallel?);
    let transition = transition.unwrap_or_default();
    let strategy = match kind {
        Kind::Tracking => RedundancyStrategy::Tracking,
        Kind::Gradient => RedundancyStrategy::GradientProjection {
            gain: gradient.unwrap_or(RedundancyStrategy::DEFAULT_GRADIENT_GAIN),
        },
        Kind::MaciejewskiKlein => RedundancyStrategy::MaciejewskiKlein(transition),
        Kind::TaskTransition => RedundancyStrategy::TaskTransition(transition),
        Kind::Parallel => match parallel.or_else(|| model.and_then(ParallelSettings::defaults_for))
        {
            Some(p) => RedundancyStrategy::ParallelSystem(p),
            None => return None,
        },
    };
    Some(RedundancySettings {
        strategy,
        task,
        task_gain,
        obstacles,
        inner_loop,
        limit_margin: limit_margin?,
        max_acceleration: max_acceleration?,
        soft_min: soft_min?,
        singular_threshold: singular_threshold?,
        max_damping: max_damping?,
        stale_after: stale_after?,
        trajectory: trajectory?,
    })
}

/// The inner loop `inner_loop` names.
#[derive(Clone, Copy)]
enum Inner {
    ComputedTorque,
    Impedance,
}

/// `kp`, `kd`, `stiffness` and `damping` per joint, each when given.
type PerJointGains = (
    Option<Vec<f64>>,
    Option<Vec<f64>>,
    Option<Vec<f64>>,
    Option<Vec<f64>>,
);

/// `[controller.transition]`: the task transition's distances, speed and gain.
fn transition(tr: &Table<'_, '_>) -> Option<TransitionSettings> {
    let d = TransitionSettings::default();
    let threshold = tr.positive("threshold", Some(d.threshold));
    let inner = tr.positive("inner", Some(d.inner));
    let speed = tr.positive("speed", Some(d.speed));
    let max_gain = tr.positive("max_gain", Some(d.max_gain));
    let (threshold, inner) = (threshold?, inner?);
    if inner >= threshold {
        let span = tr.raw("inner").map_or(tr.span(), |v| v.1);
        tr.error(
            &span,
            format!("`inner` = {inner} must be below `threshold` = {threshold}"),
        );
        return None;
    }
    Some(TransitionSettings {
        threshold,
        inner,
        speed: speed?,
        max_gain: max_gain?,
    })
}

/// The inner loop's gains, each only for the loop it belongs to: `kp` and `kd` per joint for
/// computed torque, `stiffness` and `damping` for joint impedance (defaults for `n` joints).
fn inner_loop(
    t: &Table<'_, '_>,
    inner: Inner,
    (kp, kd, stiffness, damping): PerJointGains,
    n: usize,
) -> Option<InnerLoop> {
    // Gains of the other inner loop would be ignored: say so instead. (The strategy tables
    // are named after their strategies and may stay when `--set` switches strategy.)
    let misplaced = |key: &str, present: bool, applies: &str| {
        if present {
            let span = t.raw(key).map_or(t.span(), |v| v.1);
            t.error(&span, format!("`{key}` applies to {applies} only"));
        }
        present
    };
    let computed = matches!(inner, Inner::ComputedTorque);
    let mut wrong = false;
    wrong |= misplaced(
        "kp",
        !computed && kp.is_some(),
        "inner_loop = \"computed_torque\"",
    );
    wrong |= misplaced(
        "kd",
        !computed && kd.is_some(),
        "inner_loop = \"computed_torque\"",
    );
    wrong |= misplaced(
        "stiffness",
        computed && stiffness.is_some(),
        "inner_loop = \"joint_impedance\"",
    );
    wrong |= misplaced(
        "damping",
        computed && damping.is_some(),
        "inner_loop = \"joint_impedance\"",
    );
    if wrong {
        return None;
    }
    Some(match inner {
        Inner::ComputedTorque => InnerLoop::ComputedTorque {
            kp: kp.unwrap_or_else(|| vec![InnerLoop::DEFAULT_KP; n]),
            kd: kd.unwrap_or_else(|| vec![InnerLoop::DEFAULT_KD; n]),
        },
        Inner::Impedance => InnerLoop::JointImpedance {
            stiffness: stiffness.unwrap_or_else(|| vec![InnerLoop::DEFAULT_STIFFNESS; n]),
            damping,
        },
    })
}

/// The first joint that breaks a planar arm (revolute axes parallel to the first joint's,
/// prismatic axes across it), if any.
fn non_planar_joint(model: &Model) -> Option<String> {
    let mut data = workcell_model::Data::new(model);
    model.forward_kinematics(&mut data, &DVector::zeros(model.dof()));
    let normal = model.joint_axis_world(&data, 0).0;
    (1..model.dof())
        .find(|&i| {
            let axis = model.joint_axis_world(&data, i).0;
            if model.joint(i).kind.is_rotational() {
                axis.cross(&normal).norm() > 1e-9
            } else {
                axis.dot(&normal).abs() > 1e-9
            }
        })
        .map(|i| model.joint(i).name.clone())
}

/// `[controller.parallel]`.
fn parallel(p: &Table<'_, '_>, model: Option<&Model>) -> Option<ParallelSettings> {
    let d = model.and_then(ParallelSettings::defaults_for);
    let get = |key: &str, default: Option<f64>| p.positive(key, default);
    let influence = get("influence", d.as_ref().map(|d| d.influence));
    let close = get("close", d.as_ref().map(|d| d.close));
    let max_speed = get("max_speed", d.as_ref().map(|d| d.max_speed));
    let restore_gain = get("restore_gain", d.as_ref().map(|d| d.restore_gain));
    let near = get("near", d.as_ref().map(|d| d.near));
    let far = get("far", d.as_ref().map(|d| d.far));
    let rate = get("rate", d.as_ref().map(|d| d.rate));
    let near_receding = p.in_range(
        "near_receding",
        d.as_ref().map(|d| d.near_receding),
        0.0,
        1.0,
    );
    let far_approaching = p.in_range(
        "far_approaching",
        d.as_ref().map(|d| d.far_approaching),
        0.0,
        1.0,
    );
    let rate_filter = get("rate_filter", d.as_ref().map(|d| d.rate_filter));
    let elbow_joint = match p.opt_str("elbow") {
        Some((name, span)) => match model {
            Some(m) if m.joint_index(name).is_none() => {
                let names: Vec<&str> = m.joints().map(|j| j.name.as_str()).collect();
                p.error(
                    &span,
                    format!(
                        "`elbow` = \"{name}\" is not a joint of the robot; its joints: {}",
                        names.join(", ")
                    ),
                );
                None
            }
            _ => Some(name.to_string()),
        },
        None => d.as_ref().map(|d| d.elbow_joint.clone()),
    };
    let (near, far, close, influence) = (near?, far?, close?, influence?);
    if far <= near {
        p.error(
            &p.span(),
            format!("`far` = {far} must be above `near` = {near}"),
        );
        return None;
    }
    if influence <= close {
        p.error(
            &p.span(),
            format!("`influence` = {influence} must be above `close` = {close}"),
        );
        return None;
    }
    Some(ParallelSettings {
        influence,
        close,
        max_speed: max_speed?,
        restore_gain: restore_gain?,
        elbow_joint: elbow_joint?,
        near,
        far,
        rate: rate?,
        near_receding: near_receding?,
        far_approaching: far_approaching?,
        rate_filter: rate_filter?,
    })
}

/// An optional positive number: `Some(None)` when absent, `None` when in error.
fn optional_positive(t: &Table<'_, '_>, key: &str) -> Option<Option<f64>> {
    if t.contains(key) {
        t.positive(key, None).map(Some)
    } else {
        Some(None)
    }
}
