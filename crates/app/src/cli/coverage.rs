//! `workcell coverage`: which part of the space about the robot the scene's cameras see, and
//! which none does (docs/perception.md, "Placing cameras").

use std::path::PathBuf;

use clap::Args;
use workcell_app::studies::plot::coverage_top_view;
use workcell_run::coverage::{CoverageSettings, measure};

#[derive(Debug, Args)]
pub struct CoverageArgs {
    /// The scene file (TOML): its cameras, cell and robot posture.
    pub scene: PathBuf,
    /// Radius (m) of the cylinder about the robot's base.
    #[arg(long, default_value_t = CoverageSettings::default().radius, allow_negative_numbers = true)]
    pub radius: f64,
    /// Height (m) of the cylinder above the floor.
    #[arg(long, default_value_t = CoverageSettings::default().height, allow_negative_numbers = true)]
    pub height: f64,
    /// Grid spacing (m).
    #[arg(long, default_value_t = CoverageSettings::default().spacing, allow_negative_numbers = true)]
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
    /// Also the S_p envelope: the space within this reach (m) of the robot along its task
    /// (the scene is run), and the fraction of it some camera sees, per height band;
    /// without a value the scene's S_p for a walking person and the longest stop.
    #[arg(long, value_name = "METRES", num_args = 0..=1, default_missing_value = "auto")]
    pub envelope: Option<String>,
}

pub fn run(args: &CoverageArgs) -> Result<(), String> {
    let scene = super::load(&args.scene, &args.settings)?;
    let settings = CoverageSettings {
        radius: args.radius,
        height: args.height,
        spacing: args.spacing,
    };
    let envelope = match args.envelope.as_deref() {
        None => None,
        Some("auto") => Some(
            workcell_run::coverage::protective_envelope(&scene)
                .map_err(|e| format!("{}: {e}", args.scene.display()))?,
        ),
        Some(text) => Some(text.parse::<f64>().map_err(|_| {
            format!("--envelope takes a number of metres (or no value for the scene's S_p), not {text:?}")
        })?),
    };
    let found = measure(&scene, &settings, args.over_run, envelope)
        .map_err(|e| format!("{}: {e}", args.scene.display()))?;
    if args.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&found.to_json(&scene.name)).expect("JSON")
        );
    } else {
        super::print(&found.table(&scene.name));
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
