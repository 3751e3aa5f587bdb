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

/// Frames captured side by side on the thread pool, each spreading its own rows over the
/// pool too (as a run's frames develop), come out as they do one at a time: a thread that
/// waits for its rows and meanwhile renders another frame's must not find its own work
/// buffers in use.
#[test]
fn frames_rendered_within_each_other_match_frames_rendered_alone() {
    let (sim, camera) = bench_cell::bench_cell();
    let snapshot = sim.snapshot();
    let sensor = DepthSensor {
        camera,
        noise: NoiseSettings::default(),
        seed: 3,
        parallel: true,
    };
    let alone: Vec<Vec<u32>> = (0..64)
        .map(|k| {
            let frame = sensor.capture(&snapshot, k).expect("no frame drops");
            frame.depth.iter().map(|z| z.to_bits()).collect()
        })
        .collect();
    // Four threads hand frames to the pool at once, as runs side by side hand it theirs: a
    // pool thread waiting inside one frame's rows may pick up another thread's frame.
    let nested: Vec<Vec<u32>> = std::thread::scope(|threads| {
        let handles: Vec<_> = (0..4u64)
            .map(|t| {
                let (sensor, snapshot) = (&sensor, &snapshot);
                threads.spawn(move || {
                    (0..16u64)
                        .map(|i| {
                            let k = t * 16 + i;
                            let frame = rayon::scope(|_| sensor.capture(snapshot, k))
                                .expect("no frame drops");
                            frame
                                .depth
                                .iter()
                                .map(|z| z.to_bits())
                                .collect::<Vec<u32>>()
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("no panic"))
            .collect()
    });
    assert!(alone == nested, "frames rendered side by side differ");
}
