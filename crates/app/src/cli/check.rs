//! `workcell check`: validate a scene file, summarise it as assembled, and warn about
//! settings that will not work as meant.

use std::path::PathBuf;

use clap::Args;
use workcell_run::Assembly;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set controller.stiffness=400` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
}

pub fn run(args: &CheckArgs) -> Result<(), String> {
    let scene = super::load(&args.scene, &args.settings)?;
    let assembly = Assembly::new(&scene).map_err(|e| format!("{}: {e}", args.scene.display()))?;
    say!("{}", assembly.summary(&scene));
    // The summary first, then its warnings, also when both streams go to one file.
    let _ = std::io::Write::flush(&mut std::io::stdout());
    for warning in scene.warnings() {
        eprintln!("{warning}");
    }
    say!("ok");
    Ok(())
}
