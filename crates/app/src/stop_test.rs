//! `workcell stop-test`: stopping times and distances of a robot at a posture, measured in
//! the simulator as ISO 10218-1 Annex B asks (docs/safety.md, "Stop test").

use std::path::Path;

use clap::Args;
use nalgebra::{DVector, Matrix6xX};
use serde::Serialize;
use workcell_control::saturate;
use workcell_model::Data;
use workcell_scene::{Scene, parse_scene};
use workcell_sim::Simulation;

#[derive(Debug, Args)]
pub struct StopTestArgs {
    /// A scene file (its robot, posture and payload), or a robot of assets/robots/
    /// (iiwa14, baxter_right_arm, anthro7, planar3) at its zero posture.
    pub target: String,
    /// Override a scene key, e.g. `--set robot.q=[...]` (repeatable; scene files only).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// The fractions of each joint's speed limit tested.
const SPEEDS: [f64; 3] = [0.33, 0.66, 1.0];
/// A joint counts as stopped below this speed (rad/s or m/s).
const STOPPED: f64 = 0.01;
/// The longest a stop may take before the test gives up (s).
const GIVE_UP: f64 = 5.0;
/// The braking law asks every joint to stand within `BRAKE_STEPS` steps, q̈ = −q̇ / (BRAKE_STEPS ·
/// step), through the inverse dynamics (so the joints do not pull on each other), clamped to
/// the effort limits: at speed the limits decide how hard it brakes.
const BRAKE_STEPS: f64 = 2.0;

/// One stop: a joint moving at a fraction of its limit, then braked.
#[derive(Debug, Clone, Serialize)]
pub struct StopRow {
    pub joint: String,
    pub speed_fraction: f64,
    /// The joint's speed when the stop was commanded (rad/s or m/s).
    pub speed: f64,
    /// Time until every joint moves slower than 0.01 (s); `None` when it did not stop
    /// within 5 s.
    pub stopping_time_s: Option<f64>,
    /// How far the joint went after the stop was commanded (deg, or m for a prismatic
    /// joint), and how far the EE went (m).
    pub stopping_angle: f64,
    pub ee_travel_m: f64,
}

/// The robot's scene: the file, or a scene holding only the named robot.
fn scene_of(args: &StopTestArgs) -> Result<Scene, String> {
    if args.target.ends_with(".toml") {
        return crate::check::load(Path::new(&args.target), &args.settings);
    }
    if !args.settings.is_empty() {
        return Err("--set applies to a scene file, not to a robot name".to_string());
    }
    // The robot's own error, rather than one about a scene nobody wrote.
    workcell_model::Model::from_robot_name(&args.target).map_err(|e| e.to_string())?;
    let text = format!(
        "[scene]\nname = \"stop_test\"\nduration = 1.0\nfloor = false\n[robot]\nmodel = {:?}\n",
        args.target
    );
    parse_scene(&text, Path::new(&args.target)).map_err(|e| e.to_string())
}

/// The stop test of `scene`'s robot at its initial posture: for the three joints that move
/// the EE most there, each at 33, 66 and 100 % of its speed limit, every joint braking as
/// hard as its effort limit allows (a category-1 stop) until all stand.
pub fn stop_test(scene: &Scene) -> Result<Vec<StopRow>, String> {
    let mut robot_only = scene.clone();
    robot_only.obstacles.clear();
    robot_only.people.clear();
    let model = &scene.robot.model;
    let n = model.dof();
    let q0 = scene.robot.initial_q.clone();
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &q0);
    let mut jacobian = Matrix6xX::zeros(n);
    model.ee_jacobian(&data, &mut jacobian);
    let mut joints: Vec<usize> = (0..n).collect();
    joints.sort_by(|&a, &b| {
        let lever = |j: usize| jacobian.fixed_view::<3, 1>(0, j).norm();
        lever(b).total_cmp(&lever(a))
    });
    joints.truncate(3);
    joints.sort_unstable();
    let start_ee = model.ee_pose(&data).translation.vector;
    let mut rows = Vec::new();
    for &j in &joints {
        let joint = model.joint(j);
        if !joint.velocity_limit.is_finite() {
            return Err(format!(
                "joint {} of {} has no velocity limit to test at",
                joint.name, model.name
            ));
        }
        for fraction in SPEEDS {
            let speed = fraction * joint.velocity_limit;
            let mut sim = Simulation::new(&robot_only);
            let mut qd = DVector::zeros(n);
            qd[j] = speed;
            sim.set_state(&q0, &qd);
            let mut tau = DVector::zeros(n);
            let mut deceleration = DVector::zeros(n);
            let mut stopped_at = None;
            while sim.time() < GIVE_UP {
                if sim.qd().iter().all(|v| v.abs() < STOPPED) {
                    stopped_at = Some(sim.time());
                    break;
                }
                deceleration.copy_from(sim.qd());
                deceleration /= -BRAKE_STEPS * scene.step;
                model.inverse_dynamics(&mut data, sim.q(), sim.qd(), &deceleration, &mut tau);
                saturate(model, &mut tau);
                sim.step(&tau).map_err(|e| e.to_string())?;
            }
            model.forward_kinematics(&mut data, sim.q());
            let travel = (sim.q()[j] - q0[j]).abs();
            rows.push(StopRow {
                joint: joint.name.clone(),
                speed_fraction: fraction,
                speed,
                stopping_time_s: stopped_at,
                stopping_angle: if joint.kind.is_rotational() {
                    travel.to_degrees()
                } else {
                    travel
                },
                ee_travel_m: (model.ee_pose(&data).translation.vector - start_ee).norm(),
            });
        }
    }
    Ok(rows)
}

pub fn run(args: &StopTestArgs) -> Result<(), String> {
    let scene = scene_of(args)?;
    let rows = stop_test(&scene)?;
    if args.json {
        let json = serde_json::json!({
            "robot": scene.robot.model.name,
            "posture": scene.robot.initial_q.as_slice(),
            "rows": rows,
        });
        say!("{json}");
        return Ok(());
    }
    say!(
        "stop test of {} at q = {:?} (category-1 stop, every joint braking within its effort limit)",
        scene.robot.model.name,
        scene.robot.initial_q.as_slice()
    );
    say!(
        "{:<16} {:>7} {:>10} {:>10} {:>12} {:>11}",
        "joint",
        "speed",
        "at (/s)",
        "time (s)",
        "angle (deg)",
        "EE (m)"
    );
    for r in &rows {
        say!(
            "{:<16} {:>6.0}% {:>10.3} {:>10} {:>12.2} {:>11.4}",
            r.joint,
            r.speed_fraction * 100.0,
            r.speed,
            r.stopping_time_s
                .map_or("> 5".to_string(), |t| format!("{t:.3}")),
            r.stopping_angle,
            r.ee_travel_m
        );
    }
    Ok(())
}
