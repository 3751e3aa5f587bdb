//! `workcell check`: validate a scene file and summarise it.

use std::path::{Path, PathBuf};

use clap::Args;
use workcell_app::run::Assembly;
use workcell_scene::{
    ControllerSettings, InnerLoop, ObstacleSetting, RedundancyStrategy, Scene, TaskSpace,
    load_scene_with,
};

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set controller.stiffness=400` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
}

fn summary(scene: &Scene, assembly: &Assembly) -> String {
    let robot = &scene.robot;
    let base = robot.model.base_pose.translation.vector;
    let mut lines = vec![
        format!(
            "scene \"{}\" ({}): {} s in {} steps of {} ms, seed {}",
            scene.name,
            scene.source.display(),
            scene.duration(),
            scene.ticks,
            scene.step * 1e3,
            scene.seed
        ),
        format!(
            "  robot {} ({} joints) at [{:.3}, {:.3}, {:.3}]",
            robot.model.name,
            robot.model.dof(),
            base.x,
            base.y,
            base.z
        ),
    ];
    for c in &scene.cameras {
        lines.push(format!(
            "  camera {}: {}x{} at {} Hz, latency {} steps",
            c.name, c.intrinsics.width, c.intrinsics.height, c.rate_hz, c.latency_ticks
        ));
    }
    for o in &scene.obstacles {
        let motion = if o.motion.is_static() {
            "static"
        } else {
            "scripted"
        };
        lines.push(format!(
            "  obstacle {}: {} ({} parts, {motion})",
            o.name,
            o.kind,
            o.parts.len()
        ));
    }
    for p in &scene.people {
        lines.push(format!(
            "  person {}: {} m, {} reaches",
            p.name,
            p.stature,
            p.reaches.len()
        ));
    }
    lines.push(format!("  controller: {}", describe_controller(scene)));
    lines.push(format!(
        "  obstacle estimates: {}",
        assembly.obstacles.describe(scene)
    ));
    lines.push(format!("  EE: {}", assembly.ee_reference.describe()));
    if let Ok(Some(plan)) = &assembly.ssm {
        lines.push(format!("  SSM: {}", plan.describe()));
    }
    for e in &scene.expectations {
        lines.push(format!("  expect \"{}\": {:?}", e.name, e.check));
    }
    lines.join("\n")
}

/// One line on the controller: its kind and the settings that matter most.
fn describe_controller(scene: &Scene) -> String {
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

/// Loads a scene with `key=value` settings, or gives every error and their count as the
/// message.
pub fn load(path: &Path, settings: &[String]) -> Result<Scene, String> {
    load_scene_with(path, settings).map_err(|errors| {
        let count = errors.0.len();
        format!(
            "{errors}\n{count} error{} in {}",
            if count == 1 { "" } else { "s" },
            path.display()
        )
    })
}

/// `x` without the last bits of rounding noise (0.433, not 0.43300000000000005).
fn rounded(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// What a valid scene sets that will not work as meant: a `stale_after` below the age the
/// perception camera's newest frame reaches between two frames (the arm then stops and
/// resumes with every frame).
pub fn warnings(scene: &Scene) -> Vec<String> {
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
    let stale_after = match &scene.controller {
        ControllerSettings::CartesianImpedance(c) if c.avoidance.enabled => c.stale_after,
        ControllerSettings::RedundancyResolution(r)
            if r.obstacles != ObstacleSetting::GroundTruth =>
        {
            r.stale_after
        }
        _ => None,
    };
    // The slowest of the cameras perception reads.
    let slowest = scene
        .perception
        .cameras
        .iter()
        .filter_map(|&c| scene.cameras.get(c))
        .max_by(|a, b| {
            let age =
                |c: &workcell_scene::Camera| 1.0 / c.rate_hz + c.latency_ticks as f64 * scene.step;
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

pub fn run(args: &CheckArgs) -> Result<(), String> {
    let scene = load(&args.scene, &args.settings)?;
    let assembly = Assembly::new(&scene);
    if let Err(e) = &assembly.ssm {
        return Err(format!("{}: {e}", args.scene.display()));
    }
    say!("{}", summary(&scene, &assembly));
    // The summary first, then its warnings, also when both streams go to one file.
    let _ = std::io::Write::flush(&mut std::io::stdout());
    for warning in warnings(&scene) {
        eprintln!("{warning}");
    }
    say!("ok");
    Ok(())
}
