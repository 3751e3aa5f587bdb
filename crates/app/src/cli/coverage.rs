//! `workcell coverage`: which part of the space about the robot the scene's cameras see, and
//! which none does (docs/perception.md, "Placing cameras").

use std::path::PathBuf;

use clap::Args;
use workcell_app::studies::plot::coverage_top_view;
use workcell_run::coverage::{CoverageSettings, OVER_RUN_INTERVAL, measure};

#[derive(Debug, Args)]
pub struct CoverageArgs {
    /// The scene file (TOML): its cameras, cell and robot posture.
    pub scene: PathBuf,
    /// Radius (m) of the cylinder about the robot's base.
    #[arg(long, default_value_t = CoverageSettings::default().radius)]
    pub radius: f64,
    /// Height (m) of the cylinder above the floor.
    #[arg(long, default_value_t = CoverageSettings::default().height)]
    pub height: f64,
    /// Grid spacing (m).
    #[arg(long, default_value_t = CoverageSettings::default().spacing)]
    pub spacing: f64,
    /// Write a top view of the unseen region as a PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Override a scene key, as `workcell run --set` does: `--set
    /// camera.kinect.position=[2,0,1.5]` (repeatable; see docs/scenes.md).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also run the scene and measure at the robot's posture every 0.1 s: which points
    /// some posture leaves unseen, and which every one does.
    #[arg(long)]
    pub over_run: bool,
}

pub fn run(args: &CoverageArgs) -> Result<(), String> {
    let scene = super::load(&args.scene, &args.settings)?;
    let settings = CoverageSettings {
        radius: args.radius,
        height: args.height,
        spacing: args.spacing,
    };
    let found = measure(&scene, &settings, args.over_run)
        .map_err(|e| format!("{}: {e}", args.scene.display()))?;
    let bands: Vec<(f64, f64)> = {
        let step = 0.5;
        let n = (settings.height / step).ceil() as usize;
        (0..n)
            .map(|k| {
                (
                    k as f64 * step,
                    ((k + 1) as f64 * step).min(settings.height),
                )
            })
            .collect()
    };
    if args.json {
        let cameras: serde_json::Map<String, serde_json::Value> = found
            .cameras
            .iter()
            .enumerate()
            .map(|(c, name)| (name.clone(), found.seen_by_camera(c).into()))
            .collect();
        let by_height: Vec<serde_json::Value> = bands
            .iter()
            .map(|&(low, high)| {
                serde_json::json!({ "from_m": low, "to_m": high, "unseen": found.unseen_between(low, high) })
            })
            .collect();
        let json = serde_json::json!({
            "scene": scene.name,
            "radius_m": settings.radius,
            "height_m": settings.height,
            "spacing_m": settings.spacing,
            "points": found.points.len(),
            "inside_robot": found.inside_robot,
            "seen_by_camera": cameras,
            "seen": found.seen(),
            "unseen": found.unseen(),
            "unseen_by_height": by_height,
            "over_run": found.over_run.as_ref().map(|o| serde_json::json!({
                "postures": o.postures,
                "interval_s": OVER_RUN_INTERVAL,
                "unseen_sometimes": o.unseen_sometimes(),
                "unseen_always": o.unseen_always(),
            })),
        });
        say!("{}", serde_json::to_string_pretty(&json).expect("JSON"));
    } else {
        say!(
            "coverage of scene \"{}\": a cylinder of radius {} m and height {} m about the \
             robot's base, grid {} m: {} points ({} inside the robot left out), the robot at \
             its initial posture",
            scene.name,
            settings.radius,
            settings.height,
            settings.spacing,
            found.points.len(),
            found.inside_robot
        );
        for (c, name) in found.cameras.iter().enumerate() {
            say!(
                "  {:<28} {:>6.1} %",
                format!("seen by {name}"),
                100.0 * found.seen_by_camera(c)
            );
        }
        say!(
            "  {:<28} {:>6.1} %",
            "seen by at least one",
            100.0 * found.seen()
        );
        say!("  {:<28} {:>6.1} %", "seen by none", 100.0 * found.unseen());
        for (low, high) in bands {
            say!(
                "    {:<26} {:>6.1} %",
                format!("unseen at {low:.1}-{high:.1} m"),
                100.0 * found.unseen_between(low, high)
            );
        }
        if let Some(run) = &found.over_run {
            say!(
                "  over the run ({} postures, every {OVER_RUN_INTERVAL} s):",
                run.postures
            );
            say!(
                "    {:<26} {:>6.1} %",
                "unseen at some time",
                100.0 * run.unseen_sometimes()
            );
            say!(
                "    {:<26} {:>6.1} %",
                "unseen throughout",
                100.0 * run.unseen_always()
            );
        }
    }
    if let Some(path) = &args.png {
        coverage_top_view(&found, &scene, path)?;
        if !args.json {
            say!(
                "top view of the unseen region written to {}",
                path.display()
            );
        }
    }
    Ok(())
}
