//! The model at one configuration: its EE pose, Jacobian, mass matrix and gravity torques,
//! and the JSON object of them.

use nalgebra::{DMatrix, DVector, Matrix6xX};
use serde_json::json;
use workcell_model::{Data, Model};

/// Parses `--q`; the error names the bad entry.
pub fn parse_q(text: &str, model: &Model) -> Result<DVector<f64>, String> {
    if text.trim().is_empty() && model.dof() == 0 {
        return Ok(DVector::zeros(0));
    }
    let values: Vec<f64> = text
        .split(',')
        .enumerate()
        .map(|(i, s)| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("--q: value {} ({s:?}) is not a finite number", i + 1))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != model.dof() {
        let names: Vec<&str> = model.joints().map(|j| j.name.as_str()).collect();
        return Err(format!(
            "--q: {} values given, but {} has {} joints ({})",
            values.len(),
            model.name,
            model.dof(),
            names.join(", ")
        ));
    }
    Ok(DVector::from_vec(values))
}

/// What `inspect` computes at one configuration.
pub struct Inspection {
    pub q: DVector<f64>,
    pub ee_pose: nalgebra::Matrix4<f64>,
    pub jacobian: Matrix6xX<f64>,
    pub mass: DMatrix<f64>,
    pub gravity: DVector<f64>,
}

/// The model at configuration `q`.
pub fn inspect(model: &Model, q: DVector<f64>) -> Inspection {
    let n = model.dof();
    let mut data = Data::new(model);
    model.forward_kinematics(&mut data, &q);
    let ee_pose = model.ee_pose(&data).to_homogeneous();
    let mut jacobian = Matrix6xX::zeros(n);
    model.ee_jacobian(&data, &mut jacobian);
    let mut mass = DMatrix::zeros(n, n);
    model.mass_matrix(&mut data, &q, &mut mass);
    let mut gravity = DVector::zeros(n);
    model.gravity_torques(&mut data, &q, &mut gravity);
    Inspection {
        q,
        ee_pose,
        jacobian,
        mass,
        gravity,
    }
}

fn rows<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::Storage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The JSON object `--json` prints.
pub fn to_json(model: &Model, report: &Inspection) -> serde_json::Value {
    let joints: Vec<&str> = model.joints().map(|j| j.name.as_str()).collect();
    let mimic_joints: Vec<serde_json::Value> = model
        .mimic_bodies()
        .iter()
        .filter_map(|b| {
            let (joint, mimic) = (b.joint.as_ref()?, b.mimic.as_ref()?);
            Some(json!({
                "name": joint.name,
                "follows": model.joint(mimic.master).name,
                "multiplier": mimic.multiplier,
                "offset": mimic.offset,
            }))
        })
        .collect();
    json!({
        "robot": model.name,
        "source": model.source.display().to_string(),
        "joints": joints,
        "mimic_joints": mimic_joints,
        "q": report.q.as_slice(),
        "ee_frame": model.frame(model.ee_frame()).name,
        "T_world_ee": rows(&report.ee_pose),
        "J_ee": rows(&report.jacobian),
        "M": rows(&report.mass),
        "g": report.gravity.as_slice(),
    })
}

/// A warning per joint of `q` outside its limits.
pub fn limit_warnings(model: &Model, q: &DVector<f64>) -> Vec<String> {
    model
        .joints()
        .enumerate()
        .filter(|(i, j)| q[*i] < j.lower || q[*i] > j.upper)
        .map(|(i, j)| {
            format!(
                "joint {} ({}) at {} is outside its limits [{}, {}]",
                i + 1,
                j.name,
                q[i],
                j.lower,
                j.upper
            )
        })
        .collect()
}
