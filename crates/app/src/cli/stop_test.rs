//! `workcell stop-test`: the stop test of `workcell_run::stopping` at a scene's posture, as a
//! table or JSON (docs/safety.md, "Stop test").

use std::path::Path;

use clap::Args;
use workcell_run::stopping::annex_b_stop_test;
use workcell_scene::{Scene, parse_scene};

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

/// The robot's scene: the file, or a scene holding only the named robot.
fn scene_of(args: &StopTestArgs) -> Result<Scene, String> {
    if args.target.ends_with(".toml") {
        return super::load(Path::new(&args.target), &args.settings);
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
    // The scene stands in the current folder, so a relative URDF path is read from there.
    parse_scene(&text, Path::new("stop_test.toml")).map_err(|e| e.to_string())
}

/// A posture to the nearest 0.001 rad, for reading.
fn rounded(posture: &[f64]) -> Vec<f64> {
    posture
        .iter()
        .map(|x| (x * 1000.0).round() / 1000.0)
        .collect()
}

pub fn run(args: &StopTestArgs) -> Result<(), String> {
    let scene = scene_of(args)?;
    let rows = annex_b_stop_test(&scene)?;
    if args.json {
        let json = serde_json::json!({
            "robot": scene.robot.model.name,
            "posture": scene.robot.initial_q.as_slice(),
            "rows": rows,
        });
        say!("{json}");
        return Ok(());
    }
    let b = &scene.robot.braking;
    let scene_posture = scene.robot.initial_q.as_slice();
    let mut last_posture: Option<&Vec<f64>> = None;
    say!(
        "stop test of {} at q = {:?}: reaction {:.3} s, brakes engage in {:.3} s (docs/safety.md, \"Braking\")",
        scene.robot.model.name,
        scene.robot.initial_q.as_slice(),
        b.reaction_time,
        b.brake_engagement
    );
    say!(
        "{:<16} {:>8} {:>6} {:>4} {:>7} {:>10} {:>9} {:>10} {:>12} {:>11}",
        "joint",
        "load (kg)",
        "ext.",
        "cat.",
        "speed",
        "at (/s)",
        "EE (m/s)",
        "time (s)",
        "angle (deg)",
        "EE (m)"
    );
    for r in &rows {
        // Each change of posture is announced (the first is the scene's, in the title).
        if last_posture.is_some_and(|p| p != &r.posture)
            || (last_posture.is_none() && r.posture.as_slice() != scene_posture)
        {
            say!("  at q = {:?}", rounded(&r.posture));
        }
        last_posture = Some(&r.posture);
        say!(
            "{:<16} {:>8.2} {:>6} {:>4} {:>6.0}% {:>10.3} {:>9.3} {:>10} {:>12.2} {:>11.4}",
            r.joint,
            r.payload_kg,
            r.extension
                .map_or("-".to_string(), |e| format!("{:.0}%", e * 100.0)),
            r.category,
            r.speed_fraction * 100.0,
            r.speed,
            r.ee_speed_m_s,
            r.stopping_time_s
                .map_or("> 5".to_string(), |t| format!("{t:.3}")),
            r.stopping_angle,
            r.ee_travel_m
        );
    }
    Ok(())
}
