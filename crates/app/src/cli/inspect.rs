//! `workcell inspect`: a robot model at a glance ([`workcell_app::inspect`]).

use clap::Args;
use workcell_app::inspect::{InspectRequest, describe};

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// A robot in assets/robots/ (iiwa14, baxter_right_arm, anthro7, planar3, panda) or a
    /// path to a URDF file.
    pub robot: String,
    /// A folder to look for `package://` meshes in, before ROS_PACKAGE_PATH and the URDF's
    /// own folders (repeatable; searched in the order given).
    #[arg(long = "package-path", value_name = "DIR")]
    pub package_path: Vec<std::path::PathBuf>,
    /// Joint positions, comma-separated, one per joint (rad or m); default all zero.
    #[arg(long, value_name = "q1,q2,...", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Print one JSON object (joints, ee_frame, T_world_ee, J_ee, M, g) instead of tables.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &InspectArgs) -> Result<(), String> {
    let described = describe(&InspectRequest {
        robot: &args.robot,
        package_path: &args.package_path,
        q: args.q.as_deref(),
        json: args.json,
    })?;
    for warning in &described.warnings {
        eprintln!("warning: {warning}");
    }
    super::print(&described.text);
    Ok(())
}
