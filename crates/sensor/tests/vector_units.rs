//! The AVX2 versions of the renderer's and the noise model's loops give the same frames as
//! the portable ones, to the bit. Its own test binary: the switch is process-wide.

#[path = "common/bench_cell.rs"]
mod bench_cell;

use workcell_scene::NoiseSettings;
use workcell_sensor::{
    DepthSensor, Frame, allow_wide_vector_units, render_ideal, wide_vector_units,
};

#[test]
fn wide_and_narrow_vector_units_give_the_same_frames() {
    let (sim, camera) = bench_cell::bench_cell();
    let snapshot = sim.snapshot();
    // Every effect on, with the jitter, dropout and offset the defaults leave off.
    let sensor = DepthSensor {
        camera: camera.clone(),
        noise: NoiseSettings {
            edge_filter: true,
            pixel_dropout: 0.01,
            offset_m: 0.01,
            ..NoiseSettings::default()
        },
        seed: 11,
        parallel: true,
    };
    let frames = |allow: bool| -> (Frame, Frame, Frame) {
        allow_wide_vector_units(allow);
        let ideal = render_ideal(&camera, &snapshot, true);
        let noisy = sensor.capture(&snapshot, 5).expect("no frame drops");
        let default = DepthSensor {
            noise: NoiseSettings::default(),
            ..sensor.clone()
        }
        .capture(&snapshot, 6)
        .expect("no frame drops");
        (ideal, noisy, default)
    };
    let wide = frames(true);
    let used_wide = wide_vector_units();
    let narrow = frames(false);
    assert!(!wide_vector_units());
    allow_wide_vector_units(true);
    for (name, a, b) in [
        ("ideal", &wide.0, &narrow.0),
        ("every effect", &wide.1, &narrow.1),
        ("default noise", &wide.2, &narrow.2),
    ] {
        let bits = |f: &Frame| -> Vec<(u32, u32)> {
            f.depth
                .iter()
                .zip(&f.cos_incidence)
                .map(|(z, c)| (z.to_bits(), c.to_bits()))
                .collect()
        };
        assert_eq!(bits(a), bits(b), "{name}: the frames differ");
        assert!(a.labels().eq(b.labels()), "{name}: the labels differ");
    }
    // On a CPU without AVX2 both runs were narrow, and the test shows nothing more.
    println!("wide vector units used: {used_wide}");
}
