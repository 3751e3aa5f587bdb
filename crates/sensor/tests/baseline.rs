//! The renderer and a plain per-pixel ray cast through the physics engine's BVH see the same
//! depth image of the benchmark cell.

#[path = "common/bench_cell.rs"]
mod bench_cell;

use workcell_sensor::render_ideal;

#[test]
fn the_renderer_matches_per_pixel_engine_ray_casts() {
    let (sim, camera) = bench_cell::bench_cell();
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
                    labels_agree += usize::from(frame.label(i) == Some(object));
                    compared += 1;
                }
                None => assert_eq!(frame.label(i), None, "pixel ({u}, {v})"),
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
