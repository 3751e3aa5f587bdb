//! `workcell inspect`: a robot model at a glance, as a table or as JSON for other tools.

use std::fmt::Write as _;

use clap::Args;
use nalgebra::{DMatrix, DVector, Matrix6xX};
use serde_json::json;
use workcell_model::{Data, Model};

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

/// Parses `--q`; the error names the bad entry.
fn parse_q(text: &str, model: &Model) -> Result<DVector<f64>, String> {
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
struct Report {
    q: DVector<f64>,
    ee_pose: nalgebra::Matrix4<f64>,
    jacobian: Matrix6xX<f64>,
    mass: DMatrix<f64>,
    gravity: DVector<f64>,
}

fn evaluate(model: &Model, q: DVector<f64>) -> Report {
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
    Report {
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

fn to_json(model: &Model, report: &Report) -> serde_json::Value {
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

/// A number with at most four decimals and no trailing zeros; `-` for no limit.
fn limit(v: f64) -> String {
    if v.is_infinite() {
        return "-".to_string();
    }
    let text = format!("{v:.4}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn write_matrix<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::Storage<f64, R, C>>(
    out: &mut String,
    title: &str,
    m: &nalgebra::Matrix<f64, R, C, S>,
) {
    let _ = writeln!(out, "{title}");
    for r in 0..m.nrows() {
        let _ = write!(out, "  ");
        for c in 0..m.ncols() {
            // Round-off below the printed precision shows as 0, not -0.
            let v = m[(r, c)];
            let v = if v.abs() < 5e-6 { 0.0 } else { v };
            let _ = write!(out, "{v:>11.5}");
        }
        let _ = writeln!(out);
    }
}

fn to_text(model: &Model, report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "robot {} ({}): {} joints, {} bodies, end effector \"{}\"",
        model.name,
        model.source.display(),
        model.dof(),
        model.body_count(),
        model.frame(model.ee_frame()).name
    );
    let _ = writeln!(out, "\njoints");
    let _ = writeln!(
        out,
        "  {:>2}  {:<24} {:<10} {:>9} {:>9} {:>9} {:>9}",
        "#", "name", "type", "lower", "upper", "max vel", "max eff"
    );
    for (i, j) in model.joints().enumerate() {
        let _ = writeln!(
            out,
            "  {:>2}  {:<24} {:<10} {:>9} {:>9} {:>9} {:>9}",
            i + 1,
            j.name,
            j.kind.urdf_name(),
            limit(j.lower),
            limit(j.upper),
            limit(j.velocity_limit),
            limit(j.effort_limit)
        );
    }
    if model.has_mimic_joints() {
        let _ = writeln!(
            out,
            "\nmimic joints (not degrees of freedom: q = multiplier · q_master + offset)"
        );
        let _ = writeln!(
            out,
            "  {:<24} {:<10} {:<24} {:>10} {:>9}",
            "name", "type", "follows", "multiplier", "offset"
        );
        for body in model.mimic_bodies() {
            let (Some(joint), Some(mimic)) = (&body.joint, &body.mimic) else {
                continue;
            };
            let _ = writeln!(
                out,
                "  {:<24} {:<10} {:<24} {:>10} {:>9}",
                joint.name,
                joint.kind.urdf_name(),
                model.joint(mimic.master).name,
                limit(mimic.multiplier),
                limit(mimic.offset)
            );
        }
    }
    let _ = writeln!(out, "\ncollision capsules (body frame)");
    let _ = writeln!(
        out,
        "  {:<24} {:>9} {:>9}  fitted to (capsules' / geometry's volume)",
        "link", "radius", "length"
    );
    for c in model.capsules() {
        let fitted = c.fit.as_ref().map_or("as declared".to_string(), |f| {
            let ratio = f
                .volume_ratio
                .map_or("open mesh, no volume".to_string(), |r| format!("{r:.2}"));
            let (k, n) = f.part;
            if n > 1 {
                format!("{} ({ratio} for all {n}; capsule {k} of {n})", f.geometry)
            } else {
                format!("{} ({ratio})", f.geometry)
            }
        });
        let _ = writeln!(
            out,
            "  {:<24} {:>9.4} {:>9.4}  {fitted}",
            c.link,
            c.radius,
            (c.b - c.a).norm()
        );
    }
    let _ = writeln!(out, "\nbodies (links merged by fixed joints)");
    for (index, body) in model.bodies().iter().enumerate() {
        let links: Vec<&str> = model
            .frames()
            .iter()
            .filter(|f| f.body.0 == index)
            .map(|f| f.name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "  {:<24} {:>8.3} kg   links: {}",
            body.name,
            body.inertia.mass,
            links.join(", ")
        );
    }
    let _ = writeln!(
        out,
        "  total mass {:.3} kg, moving mass {:.3} kg",
        model.total_mass(),
        model.moving_mass()
    );
    let q: Vec<String> = report.q.iter().map(|v| format!("{v:.4}")).collect();
    let _ = writeln!(out, "\nat q = [{}]", q.join(", "));
    write_matrix(&mut out, "T_world_ee", &report.ee_pose);
    write_matrix(&mut out, "J_ee (rows vx vy vz wx wy wz)", &report.jacobian);
    write_matrix(&mut out, "M (kg m^2)", &report.mass);
    write_matrix(
        &mut out,
        "g (N m, holding torque)",
        &report.gravity.transpose(),
    );
    out
}

pub fn run(args: &InspectArgs) -> Result<(), String> {
    let model = Model::from_robot_name_with_packages(&args.robot, &args.package_path)
        .map_err(|e| e.to_string())?;
    for warning in model.load_warnings() {
        eprintln!("warning: {warning}");
    }
    let q = match &args.q {
        Some(text) => parse_q(text, &model)?,
        None => DVector::zeros(model.dof()),
    };
    for (i, j) in model.joints().enumerate() {
        if q[i] < j.lower || q[i] > j.upper {
            eprintln!(
                "warning: joint {} ({}) at {} is outside its limits [{}, {}]",
                i + 1,
                j.name,
                q[i],
                j.lower,
                j.upper
            );
        }
    }
    let report = evaluate(&model, q);
    if args.json {
        say!("{}", to_json(&model, &report));
    } else {
        print!("{}", to_text(&model, &report));
    }
    Ok(())
}
