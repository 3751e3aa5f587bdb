//! What `workcell check` says of a valid scene beyond its summary: the controller in one
//! line, and the settings that will not work as meant.

use crate::types::{Camera, ControllerSettings, InnerLoop, RedundancyStrategy, Scene, TaskSpace};

impl Scene {
    /// One line on the controller: its kind and the settings that matter most.
    pub fn describe_controller(&self) -> String {
        let scene = self;
        match &scene.controller {
            ControllerSettings::RedundancyResolution(r) => {
                let strategy = match &r.strategy {
                    RedundancyStrategy::Tracking => "tracking".to_string(),
                    RedundancyStrategy::GradientProjection { gain } => {
                        format!("gradient_projection (K0 {gain})")
                    }
                    RedundancyStrategy::MaciejewskiKlein(t) => format!(
                        "maciejewski_klein (d_m {} m, inner {} m, v_o {} m/s)",
                        t.threshold, t.inner, t.speed
                    ),
                    RedundancyStrategy::TaskTransition(t) => format!(
                        "task_transition (d_m {} m, inner {} m, v_o {} m/s)",
                        t.threshold, t.inner, t.speed
                    ),
                    RedundancyStrategy::ParallelSystem(p) => format!(
                        "parallel_system (elbow {}, d_o {} m, d_c {} m, v_max {} m/s)",
                        p.elbow_joint, p.influence, p.close, p.max_speed
                    ),
                };
                let inner = match &r.inner_loop {
                    InnerLoop::ComputedTorque { .. } => "computed torque",
                    InnerLoop::JointImpedance { .. } => "joint impedance",
                };
                let task = match r.task {
                    TaskSpace::Position => "position",
                    TaskSpace::Planar => "planar",
                    TaskSpace::Pose => "pose",
                };
                format!(
                    "redundancy_resolution: {strategy}; {task} task, K {} 1/s; {inner}",
                    r.task_gain,
                )
            }
            ControllerSettings::CartesianImpedance(c) => {
                let avoidance = &c.avoidance;
                let repulsion = if avoidance.enabled {
                    format!(
                        "repulsion {:?} up to {} N ({}), stop after {} s without perception",
                        avoidance.strategy,
                        avoidance.max_force,
                        if avoidance.whole_arm {
                            "whole arm"
                        } else {
                            "EE only"
                        },
                        rounded(scene.stale_after(c.stale_after))
                    )
                } else {
                    "no avoidance".to_string()
                };
                format!(
                    "cartesian_impedance: K {:?} N/m, {:?} N·m/rad, damping ratio {}; {repulsion}",
                    c.stiffness, c.rotational_stiffness, c.damping_ratio
                )
            }
            ControllerSettings::JointImpedance {
                stiffness, damping, ..
            } => format!(
                "joint_impedance: K {stiffness:?} N·m/rad, {}",
                if damping.is_some() {
                    "damping as given"
                } else {
                    "critically damped"
                }
            ),
            ControllerSettings::None => "none (no torque)".to_string(),
            ControllerSettings::GravityCompensation => "gravity_compensation".to_string(),
        }
    }

    /// What a valid scene sets that will not work as meant: a `stale_after` below the age the
    /// perception camera's newest frame reaches between two frames (the arm then stops and
    /// resumes with every frame).
    pub fn warnings(&self) -> Vec<String> {
        let scene = self;
        let mut warnings: Vec<String> = scene
            .robot
            .model
            .load_warnings()
            .iter()
            .map(|w| format!("warning: {w}"))
            .collect();
        warnings.extend(stale_warning(scene));
        warnings.extend(learning_warning(scene));
        warnings
    }
}

/// `x` without the last bits of rounding noise (0.433, not 0.43300000000000005).
fn rounded(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// A learned background takes whatever stands in view while it learns for the static cell:
/// the scene's moving obstacles and people could be among it.
fn learning_warning(scene: &Scene) -> Option<String> {
    if !scene.perception.background.learned() || scene.cameras.is_empty() {
        return None;
    }
    let movers: Vec<String> = scene
        .obstacles
        .iter()
        .filter(|o| !o.is_static)
        .map(|o| format!("obstacle \"{}\"", o.name))
        .chain(
            scene
                .people
                .iter()
                .map(|p| format!("person \"{}\"", p.name)),
        )
        .collect();
    (!movers.is_empty()).then(|| {
        format!(
            "warning: {}: the background is learned from the first {} s, and whatever stands in \
             view then becomes background, to be missed where it later moves away from the \
             camera; this scene has {} in the cell (mark fixtures `static = true` and use \
             background = \"declared\" to be safe)",
            scene.source.display(),
            rounded(scene.perception.background_learn_s),
            movers.join(", ")
        )
    })
}

/// A `stale_after` below what the perception camera can deliver.
fn stale_warning(scene: &Scene) -> Option<String> {
    let uses = scene.obstacle_use();
    let stale_after = (uses.acted_on && uses.source.from_camera())
        .then_some(uses.stale_after)
        .flatten();
    // The slowest of the cameras perception reads.
    let slowest = scene
        .perception
        .cameras
        .iter()
        .filter_map(|&c| scene.cameras.get(c))
        .max_by(|a, b| {
            let age = |c: &Camera| 1.0 / c.rate_hz + c.latency_ticks as f64 * scene.step;
            age(a).total_cmp(&age(b))
        });
    let (Some(limit), Some(camera)) = (stale_after, slowest) else {
        return None;
    };
    let latency = camera.latency_ticks as f64 * scene.step;
    let age = 1.0 / camera.rate_hz + latency;
    if limit >= age {
        return None;
    }
    Some(format!(
        "warning: {}: stale_after = {limit} s is below what camera \"{}\" can deliver: a \
         frame every {:.3} s plus {:.3} s latency leaves the newest estimate up to {:.3} s \
         old, so the arm stops before each frame arrives; leave stale_after out to use the \
         camera's limit ({:.3} s)",
        scene.source.display(),
        camera.name,
        1.0 / camera.rate_hz,
        latency,
        age,
        camera.stale_limit(scene.step)
    ))
}
