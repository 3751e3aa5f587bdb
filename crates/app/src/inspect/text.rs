//! The tables `workcell inspect` prints by default.

use std::fmt::Write as _;

use workcell_model::Model;

use super::at::Inspection;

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

/// The tables printed by default.
pub(super) fn to_text(model: &Model, report: &Inspection) -> String {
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
