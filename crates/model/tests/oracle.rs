//! The iiwa14 model against reference values computed by an independent rigid-body library
//! (Pinocchio) from the same kinematics and inertials: FK, EE Jacobian, M, g, C q̇ + g, RNEA
//! and link origins, to 1e-9 for every sample.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3};
use serde_json::Value;
use workcell_model::{Data, Model};

const TOLERANCE: f64 = 1e-9;

fn vector(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(vector).collect()
}

fn assert_close(what: &str, sample: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= TOLERANCE,
        "{sample}: {what}: got {got:.15}, oracle {want:.15} (diff {:.3e})",
        (got - want).abs()
    );
}

fn oracle() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/iiwa14_oracle.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("oracle file")).expect("json")
}

fn check_sample(model: &Model, data: &mut Data, sample: &Value, label: &str) {
    let n = model.dof();
    let q = DVector::from_vec(vector(&sample["q"]));
    let v = DVector::from_vec(vector(&sample["v"]));
    let a = DVector::from_vec(vector(&sample["a"]));

    model.forward_kinematics(data, &q);
    let t = model.ee_pose(data).to_homogeneous();
    for (r, row) in matrix(&sample["T_world_ee"]).iter().enumerate() {
        for (c, want) in row.iter().enumerate() {
            assert_close(&format!("T_world_ee[{r}][{c}]"), label, t[(r, c)], *want);
        }
    }
    for (link, origin) in sample["link_origins_world"].as_object().expect("object") {
        let frame = model
            .frame_id(link)
            .unwrap_or_else(|| panic!("no frame {link}"));
        let p = model.frame_pose(data, frame).translation.vector;
        for (k, want) in vector(origin).iter().enumerate() {
            assert_close(&format!("origin of {link}[{k}]"), label, p[k], *want);
        }
    }

    let mut jacobian = Matrix6xX::zeros(n);
    model.ee_jacobian(data, &mut jacobian);
    for (r, row) in matrix(&sample["J_ee_lwa"]).iter().enumerate() {
        for (c, want) in row.iter().enumerate() {
            assert_close(&format!("J_ee[{r}][{c}]"), label, jacobian[(r, c)], *want);
        }
    }
    // The point Jacobian at the EE origin is the same thing.
    let ee_origin = Point3::from(model.ee_pose(data).translation.vector);
    let ee_body = model.frame(model.ee_frame()).body;
    let mut point_jacobian = Matrix6xX::zeros(n);
    model.point_jacobian(data, ee_body, &ee_origin, &mut point_jacobian);
    assert!((point_jacobian - &jacobian).amax() < 1e-15);

    let mut mass = DMatrix::zeros(n, n);
    model.mass_matrix(data, &q, &mut mass);
    for (r, row) in matrix(&sample["M"]).iter().enumerate() {
        for (c, want) in row.iter().enumerate() {
            assert_close(&format!("M[{r}][{c}]"), label, mass[(r, c)], *want);
        }
    }

    let mut tau = DVector::zeros(n);
    model.gravity_torques(data, &q, &mut tau);
    for (k, want) in vector(&sample["g"]).iter().enumerate() {
        assert_close(&format!("g[{k}]"), label, tau[k], *want);
    }
    model.nonlinear_effects(data, &q, &v, &mut tau);
    for (k, want) in vector(&sample["nle"]).iter().enumerate() {
        assert_close(&format!("nle[{k}]"), label, tau[k], *want);
    }
    model.inverse_dynamics(data, &q, &v, &a, &mut tau);
    for (k, want) in vector(&sample["tau_rnea"]).iter().enumerate() {
        assert_close(&format!("tau_rnea[{k}]"), label, tau[k], *want);
    }
}

#[test]
fn iiwa14_matches_the_oracle_for_every_sample() {
    let oracle = oracle();
    let model = Model::from_robot_name("iiwa14").expect("iiwa14 loads");
    let names: Vec<String> = model.joints().map(|j| j.name.clone()).collect();
    let want: Vec<String> = oracle["meta"]["joint_order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, want);
    assert_eq!(model.frame(model.ee_frame()).name, "iiwa_link_ee");
    let mut data = Data::new(&model);
    let samples = oracle["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 20);
    for (i, sample) in samples.iter().enumerate() {
        check_sample(&model, &mut data, sample, &format!("sample {i}"));
    }
    for sample in oracle["extra_samples"].as_array().unwrap() {
        let label = sample["name"].as_str().unwrap_or("extra").to_string();
        check_sample(&model, &mut data, sample, &label);
    }
}

#[test]
fn iiwa14_heights_and_mass_match_the_data_sheet() {
    let model = Model::from_robot_name("iiwa14").unwrap();
    let mut data = Data::new(&model);
    model.forward_kinematics(&mut data, &DVector::zeros(7));
    let height = |name: &str| {
        model
            .frame_pose(&data, model.frame_id(name).unwrap())
            .translation
            .vector
            .z
    };
    for (link, z) in [
        ("iiwa_link_2", 0.360),
        ("iiwa_link_4", 0.780),
        ("iiwa_link_6", 1.180),
        ("iiwa_link_ee", 1.306),
    ] {
        assert!(
            (height(link) - z).abs() < 1e-12,
            "{link} at {}",
            height(link)
        );
    }
    assert!((model.moving_mass() - 25.61).abs() < 1e-12);
}
