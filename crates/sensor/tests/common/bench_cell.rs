//! The benchmark cell (scenes/bench_workcell.toml) as a world and its camera, shared by the
//! baseline test and the benchmark.

use workcell_scene::load_scene;
use workcell_sensor::CameraModel;
use workcell_sim::Simulation;

/// The cell after one step (so that the engine's BVH holds every collider; the arm is held
/// still by gravity compensation), and its camera.
pub fn bench_cell() -> (Simulation, CameraModel) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench_workcell.toml"
    );
    let scene = load_scene(path).expect("the benchmark scene loads");
    let mut sim = Simulation::new(&scene);
    let model = scene.robot.model.clone();
    let mut data = workcell_model::Data::new(&model);
    let mut tau = nalgebra::DVector::zeros(model.dof());
    model.gravity_torques(&mut data, sim.q(), &mut tau);
    sim.step(&tau).expect("holding torques are finite");
    (sim, CameraModel::from_scene(&scene.cameras[0]))
}
