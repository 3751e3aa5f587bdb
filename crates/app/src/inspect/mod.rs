//! A robot model at a glance (`workcell inspect`): its joints, capsules and bodies, and at a
//! configuration its EE pose, Jacobian, mass matrix and gravity torques, as tables or as
//! JSON for other tools.

mod at;
mod text;

use nalgebra::DVector;
use workcell_model::Model;

pub use at::{Inspection, inspect, limit_warnings, parse_q, to_json};
use text::to_text;

/// What to inspect: a robot of assets/robots/ or a URDF path, the folders searched for its
/// `package://` meshes, the joint positions (comma-separated; all zero when absent) and
/// whether to give JSON.
pub struct InspectRequest<'a> {
    pub robot: &'a str,
    pub package_path: &'a [std::path::PathBuf],
    pub q: Option<&'a str>,
    pub json: bool,
}

/// The robot's description as tables or one JSON line, and the warnings about it (its
/// loading, joints outside their limits).
pub struct Described {
    pub text: String,
    pub warnings: Vec<String>,
}

/// Loads the robot of `request` and describes it at its configuration.
pub fn describe(request: &InspectRequest<'_>) -> Result<Described, String> {
    let model = Model::from_robot_name_with_packages(request.robot, request.package_path)
        .map_err(|e| e.to_string())?;
    let mut warnings: Vec<String> = model.load_warnings().to_vec();
    let q = match request.q {
        Some(text) => parse_q(text, &model)?,
        None => DVector::zeros(model.dof()),
    };
    warnings.extend(limit_warnings(&model, &q));
    let inspection = inspect(&model, q);
    let text = if request.json {
        format!("{}\n", to_json(&model, &inspection))
    } else {
        to_text(&model, &inspection)
    };
    Ok(Described { text, warnings })
}
