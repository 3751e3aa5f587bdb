//! Mimic joints: a model whose joints follow others agrees, algorithm by algorithm, with
//! the same robot whose followers are free coordinates set to `multiplier · q + offset`.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3};
use workcell_model::{BodyId, Data, Model, ModelError};

const GRIPPER: &str = include_str!("data/gripper.urdf");

/// The gripper arm and its twin without `<mimic>` (every joint a coordinate).
fn models() -> (Model, Model) {
    let mimic = Model::from_urdf_str(GRIPPER, "gripper.urdf").expect("gripper loads");
    let free_text: String = GRIPPER
        .lines()
        .filter(|l| !l.contains("<mimic"))
        .collect::<Vec<_>>()
        .join("\n");
    let free = Model::from_urdf_str(&free_text, "gripper_free.urdf").expect("twin loads");
    (mimic, free)
}

/// G: the twin's coordinates as a linear function of the mimic model's (plus `offset`).
fn coupling() -> (DMatrix<f64>, DVector<f64>) {
    // Twin order: shoulder, wrist, finger_left, finger_right, thumb.
    let mut g = DMatrix::zeros(5, 3);
    g[(0, 0)] = 1.0;
    g[(1, 1)] = 1.0;
    g[(2, 2)] = 1.0;
    g[(3, 2)] = -1.0;
    g[(4, 1)] = 0.5;
    let offset = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, 0.1]);
    (g, offset)
}

fn samples() -> Vec<(DVector<f64>, DVector<f64>, DVector<f64>)> {
    (0..6)
        .map(|k| {
            let t = k as f64;
            (
                DVector::from_vec(vec![
                    0.7 * (t + 0.3).sin(),
                    0.9 * (1.7 * t).cos(),
                    0.004 * t,
                ]),
                DVector::from_vec(vec![0.5 - 0.2 * t, 1.1 * (t).sin(), 0.03 * (t).cos()]),
                DVector::from_vec(vec![(2.0 * t).cos(), -0.4 * t, 0.1 * (3.0 * t).sin()]),
            )
        })
        .collect()
}

#[test]
fn mimic_joints_are_not_degrees_of_freedom() {
    let (model, free) = models();
    assert_eq!(model.dof(), 3);
    assert_eq!(free.dof(), 5);
    assert_eq!(model.body_count(), free.body_count());
    let names: Vec<&str> = model.joints().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["shoulder", "wrist", "finger_left"]);
    let mimics: Vec<(&str, usize, f64, f64)> = model
        .mimic_bodies()
        .iter()
        .map(|b| {
            let m = b.mimic.expect("a mimic body");
            (
                b.joint.as_ref().unwrap().name.as_str(),
                m.master,
                m.multiplier,
                m.offset,
            )
        })
        .collect();
    assert_eq!(
        mimics,
        [("finger_right", 2, -1.0, 0.0), ("thumb", 1, 0.5, 0.1)]
    );
    // The fingers are not the end effector: the hand is.
    assert_eq!(model.frame(model.ee_frame()).name, "hand");
}

#[test]
fn kinematics_agree_with_the_twin_at_the_coupled_coordinates() {
    let (model, free) = models();
    let (g, offset) = coupling();
    let (mut data, mut free_data) = (Data::new(&model), Data::new(&free));
    let mut jacobian = Matrix6xX::zeros(3);
    let mut free_jacobian = Matrix6xX::zeros(5);
    for (q, qd, _) in samples() {
        let q_free = &g * &q + &offset;
        let qd_free = &g * &qd;
        model.forward_kinematics(&mut data, &q);
        free.forward_kinematics(&mut free_data, &q_free);
        for link in ["upper", "hand", "left_finger", "right_finger", "thumb_link"] {
            let (a, b) = (
                model.body_of_link(link).unwrap(),
                free.body_of_link(link).unwrap(),
            );
            let (pa, pb) = (data.body_pose(a), free_data.body_pose(b));
            assert!(
                (pa.translation.vector - pb.translation.vector).amax() < 1e-14,
                "{link}"
            );
            assert!(
                (pa.rotation.matrix() - pb.rotation.matrix()).amax() < 1e-14,
                "{link}"
            );
            let point = pa * Point3::new(0.01, 0.02, 0.03);
            model.point_jacobian(&data, a, &point, &mut jacobian);
            free.point_jacobian(&free_data, b, &point, &mut free_jacobian);
            let expected = &free_jacobian * &g;
            assert!(
                (&jacobian - &expected).amax() < 1e-13,
                "{link}: J = J_free G"
            );
            let v = model.point_velocity(&data, a, &point, &qd);
            let v_free = free.point_velocity(&free_data, b, &point, &qd_free);
            assert!((v - v_free).amax() < 1e-13, "{link}: point velocity");
            let jdqd = model.point_jdot_qdot(&mut data, &qd, a, &point);
            let jdqd_free = free.point_jdot_qdot(&mut free_data, &qd_free, b, &point);
            assert!((jdqd - jdqd_free).amax() < 1e-12, "{link}: J̇q̇");
        }
    }
}

#[test]
fn the_jacobian_of_a_following_link_matches_finite_differences() {
    let (model, _) = models();
    let mut data = Data::new(&model);
    let body = model.body_of_link("thumb_link").unwrap();
    let local = Point3::new(0.0, 0.01, 0.03);
    let mut jacobian = Matrix6xX::zeros(3);
    let (q, _, _) = samples()[2].clone();
    model.forward_kinematics(&mut data, &q);
    let point = data.body_pose(body) * local;
    model.point_jacobian(&data, body, &point, &mut jacobian);
    let h = 1e-6;
    for c in 0..3 {
        let mut shifted = |dq: f64| {
            let mut q2 = q.clone();
            q2[c] += dq;
            model.forward_kinematics(&mut data, &q2);
            data.body_pose(body) * local
        };
        let column = (shifted(h) - shifted(-h)) / (2.0 * h);
        let analytic = jacobian.fixed_view::<3, 1>(0, c);
        assert!((column - analytic).amax() < 1e-8, "column {c}");
    }
    let _ = BodyId(0);
}

#[test]
fn dynamics_are_the_twins_projected_onto_the_coordinates() {
    let (model, free) = models();
    let (g, offset) = coupling();
    let (mut data, mut free_data) = (Data::new(&model), Data::new(&free));
    let (mut mass, mut free_mass) = (DMatrix::zeros(3, 3), DMatrix::zeros(5, 5));
    let (mut tau, mut free_tau) = (DVector::zeros(3), DVector::zeros(5));
    for (q, qd, qdd) in samples() {
        let q_free = &g * &q + &offset;
        model.mass_matrix(&mut data, &q, &mut mass);
        free.mass_matrix(&mut free_data, &q_free, &mut free_mass);
        let expected = g.transpose() * &free_mass * &g;
        assert!((&mass - &expected).amax() < 1e-13, "M = Gᵀ M_free G");
        assert!((&mass - mass.transpose()).amax() == 0.0, "M is symmetric");
        assert!(mass.clone().cholesky().is_some(), "M is positive definite");

        // τ = Gᵀ τ_free holds because q̈_free = G q̈ (G is constant, no G-dot term).
        model.inverse_dynamics(&mut data, &q, &qd, &qdd, &mut tau);
        free.inverse_dynamics(
            &mut free_data,
            &q_free,
            &(&g * &qd),
            &(&g * &qdd),
            &mut free_tau,
        );
        assert!(
            (&tau - g.transpose() * &free_tau).amax() < 1e-12,
            "inverse dynamics"
        );

        model.gravity_torques(&mut data, &q, &mut tau);
        free.gravity_torques(&mut free_data, &q_free, &mut free_tau);
        assert!(
            (&tau - g.transpose() * &free_tau).amax() < 1e-12,
            "gravity torques"
        );

        // The equations of motion close: M q̈ + C q̇ + g is what RNEA gives.
        let mut bias = DVector::zeros(3);
        model.nonlinear_effects(&mut data, &q, &qd, &mut bias);
        model.inverse_dynamics(&mut data, &q, &qd, &qdd, &mut tau);
        assert!(
            (&tau - (&mass * &qdd + &bias)).amax() < 1e-12,
            "M q̈ + h = τ"
        );
    }
}

fn load_error(text: &str) -> String {
    match Model::from_urdf_str(text, "bad.urdf") {
        Err(e @ ModelError::Invalid { .. }) => e.to_string(),
        Err(other) => panic!("expected an invalid-element error, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn bad_mimic_joints_are_refused_with_their_place() {
    let unknown = GRIPPER.replace(
        "<mimic joint=\"finger_left\"",
        "<mimic joint=\"finger_middle\"",
    );
    let message = load_error(&unknown);
    assert!(
        message.starts_with("bad.urdf:69:5:")
            && message.contains("joint \"finger_right\"")
            && message.contains("<mimic joint=\"finger_middle\">: that joint is not declared"),
        "{message}"
    );

    let chained = GRIPPER.replace("<mimic joint=\"wrist\"", "<mimic joint=\"finger_right\"");
    let message = load_error(&chained);
    assert!(
        message.contains("joint \"thumb\"") && message.contains("which mimics another joint"),
        "{message}"
    );

    let itself = GRIPPER.replace("<mimic joint=\"wrist\"", "<mimic joint=\"thumb\"");
    assert!(load_error(&itself).contains("<mimic> names the joint itself"));

    let fixed = GRIPPER.replace(
        "<joint name=\"thumb\" type=\"revolute\">",
        "<joint name=\"thumb\" type=\"fixed\">",
    );
    assert!(load_error(&fixed).contains("a fixed joint cannot <mimic> another"));

    // Following a fixed joint: there is nothing to follow.
    let fixed_master = GRIPPER.replace(
        "<joint name=\"finger_left\" type=\"prismatic\">",
        "<joint name=\"finger_left\" type=\"fixed\">",
    );
    let message = load_error(&fixed_master);
    assert!(
        message.contains("joint \"finger_right\"")
            && message.contains("<mimic joint=\"finger_left\">: that joint is fixed"),
        "{message}"
    );

    // A joint of its own below a mimic joint would move a body the model places after the
    // mimic bodies: refused at that joint.
    let below = GRIPPER.replace(
        "</robot>",
        r#"  <joint name="fingertip" type="revolute">
    <parent link="right_finger"/>
    <child link="tip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="tip">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
</robot>"#,
    );
    let message = load_error(&below);
    assert!(
        message.contains("joint \"fingertip\"")
            && message.contains("is carried by the mimic joint \"finger_right\""),
        "{message}"
    );
}

#[test]
fn a_mimic_multiplier_or_offset_beyond_its_bound_is_refused_at_the_mimic() {
    // 1e150 loaded and ran; 1e6 diverged with a message about another joint.
    for (multiplier, offset) in [("1e150", "0"), ("1e6", "0"), ("-101", "0"), ("1", "1e7")] {
        let text = GRIPPER.replace(
            "<mimic joint=\"finger_left\" multiplier=\"-1\"/>",
            &format!(
                "<mimic joint=\"finger_left\" multiplier=\"{multiplier}\" offset=\"{offset}\"/>"
            ),
        );
        let message = load_error(&text);
        assert!(
            message.starts_with("bad.urdf:69:5:")
                && message.contains("joint \"finger_right\"")
                && message.contains("at most 100 times as fast"),
            "{multiplier}, {offset}: {message}"
        );
    }
    // At the bound it loads.
    let text = GRIPPER.replace(
        "<mimic joint=\"finger_left\" multiplier=\"-1\"/>",
        "<mimic joint=\"finger_left\" multiplier=\"-100\"/>",
    );
    Model::from_urdf_str(&text, "bad.urdf").expect("a multiplier of 100 loads");
}
