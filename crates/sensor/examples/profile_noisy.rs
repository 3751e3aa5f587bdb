#[path = "../tests/common/bench_cell.rs"]
mod bench_cell;
use workcell_scene::NoiseSettings;
use workcell_sensor::{DepthSensor, Frame, render_ideal_into};
fn main() {
    let (sim, camera) = bench_cell::bench_cell();
    let snapshot = sim.snapshot();
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(300);
    let ideal = std::env::args().nth(2).is_some();
    let sensor = DepthSensor {
        camera: camera.clone(),
        noise: {
            let mut n = NoiseSettings::default();
            let v = std::env::var("NOISE").unwrap_or_default();
            if v.contains("L") {
                n.lateral_mm = 0.0
            }
            if v.contains("A") {
                n.axial = false
            }
            if v.contains("F") {
                n.flying_pixels = false
            }
            if v.contains("Q") {
                n.quantize = false
            }
            n
        },
        seed: 1,
        parallel: false,
    };
    let mut frame = Frame::default();
    let mut times = vec![];
    let mut check = 0u64;
    for k in 0..n {
        let t = std::time::Instant::now();
        if ideal {
            render_ideal_into(&camera, &snapshot, false, &mut frame);
        } else {
            sensor.capture_into(&snapshot, k as u64 % 7, &mut frame);
        }
        times.push(t.elapsed().as_secs_f64() * 1e3);
        check = check.wrapping_add(frame.depth.iter().map(|z| z.to_bits() as u64).sum::<u64>());
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "median {:.3} ms min {:.3} check {check}",
        times[n / 2],
        times[0]
    );
}
