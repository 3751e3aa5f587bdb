//! The renderer and a plain per-pixel ray cast through the physics engine's BVH see the same
//! depth image of the benchmark cell.

use workcell_scene::load_scene;
use workcell_sensor::{CameraModel, render_ideal};
use workcell_sim::Simulation;

#[test]
fn the_renderer_matches_per_pixel_engine_ray_casts() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench_workcell.toml"
    );
    let scene = load_scene(path).expect("the benchmark scene loads");
    let mut sim = Simulation::new(&scene);
    // One step so that the engine's BVH holds every collider; the arm is held still.
    let model = scene.robot.model.clone();
    let mut data = workcell_model::Data::new(&model);
    let mut tau = nalgebra::DVector::zeros(model.dof());
    model.gravity_torques(&mut data, sim.q(), &mut tau);
    sim.step(&tau).unwrap();
    let camera = CameraModel::from_scene(&scene.cameras[0]);
    let frame = render_ideal(&camera, &sim.snapshot(), true);
    let origin = camera.pose * nalgebra::Point3::origin();
    let (mut compared, mut labels_agree) = (0, 0);
    for v in 0..frame.height {
        for u in 0..frame.width {
            let direction = camera.pose.rotation * camera.ray(u, v);
            let i = frame.index(u, v);
            match sim.cast_ray(&origin, &direction, 100.0) {
                Some((object, t)) => {
                    assert!(
                        (frame.depth[i] as f64 - t).abs() < 1e-5,
                        "pixel ({u}, {v}): {} vs {t}",
                        frame.depth[i]
                    );
                    labels_agree += usize::from(frame.label[i] == Some(object));
                    compared += 1;
                }
                None => assert_eq!(frame.label[i], None, "pixel ({u}, {v})"),
            }
        }
    }
    assert!(compared > 150_000, "{compared} pixels hit something");
    // Where two shapes meet the nearest is a tie; the labels agree almost everywhere.
    assert!(
        labels_agree as f64 > 0.999 * compared as f64,
        "{labels_agree} of {compared}"
    );
}
