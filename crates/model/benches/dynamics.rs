//! Speed of the model algorithms on the iiwa14 at a random state.
//!
//! Reference figures for the same robot from an independent C++ rigid-body library on this
//! machine class: RNEA 0.83 µs, CRBA 0.41 µs, all joint Jacobians 0.28 µs, gravity
//! 0.49 µs, FK 0.28 µs. Run with `cargo bench -p workcell-model`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use workcell_model::{Data, Model};

fn iiwa14_state() -> (Model, DVector<f64>, DVector<f64>, DVector<f64>) {
    let model = Model::from_robot_name("iiwa14").expect("iiwa14");
    let q = DVector::from_vec(vec![0.3, -0.8, 1.1, -1.4, 0.5, 0.9, -0.7]);
    let qd = DVector::from_vec(vec![0.5, -1.0, 0.8, 1.2, -0.4, 0.6, 1.5]);
    let qdd = DVector::from_vec(vec![2.0, -3.0, 1.0, 4.0, -2.5, 3.5, -1.0]);
    (model, q, qd, qdd)
}

fn benches(c: &mut Criterion) {
    let (model, q, qd, qdd) = iiwa14_state();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut tau = DVector::zeros(n);
    let mut mass = DMatrix::zeros(n, n);
    let mut jacobian = Matrix6xX::zeros(n);
    let ee = model.ee_frame();

    c.bench_function("iiwa14/fk_all_links", |b| {
        b.iter(|| model.forward_kinematics(&mut data, black_box(&q)))
    });
    c.bench_function("iiwa14/fk_and_ee_jacobian", |b| {
        b.iter(|| {
            model.forward_kinematics(&mut data, black_box(&q));
            model.frame_jacobian(&data, ee, &mut jacobian);
        })
    });
    model.forward_kinematics(&mut data, &q);
    c.bench_function("iiwa14/ee_jacobian_after_fk", |b| {
        b.iter(|| model.frame_jacobian(black_box(&data), ee, &mut jacobian))
    });
    c.bench_function("iiwa14/ee_jdot_qdot_after_fk", |b| {
        b.iter(|| black_box(model.frame_jdot_qdot(&mut data, black_box(&qd), ee)))
    });
    c.bench_function("iiwa14/rnea", |b| {
        b.iter(|| {
            model.inverse_dynamics(
                &mut data,
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
                &mut tau,
            )
        })
    });
    c.bench_function("iiwa14/crba", |b| {
        b.iter(|| model.mass_matrix(&mut data, black_box(&q), &mut mass))
    });
    c.bench_function("iiwa14/gravity", |b| {
        b.iter(|| model.gravity_torques(&mut data, black_box(&q), &mut tau))
    });
    c.bench_function("iiwa14/coriolis", |b| {
        b.iter(|| model.coriolis_torques(&mut data, black_box(&q), black_box(&qd), &mut tau))
    });
}

criterion_group! {
    name = model_benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(model_benches);
