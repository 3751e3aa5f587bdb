//! The Kinect V2 as a sensor: the ideal frame plus the time-of-flight effects of
//! `kinect_v2.md`, each switchable, all seeded.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use workcell_scene::{Camera, NoiseSettings, Snapshot};

use crate::camera::CameraModel;
use crate::render::{Candidate, Frame, candidates, jitter_limit, render_into, shape_of};

/// Axial noise σ_z(z, θ) in metres (Fankhauser et al. 2015): z in metres, θ the incidence
/// angle in radians.
pub fn axial_sigma(z: f64, theta: f64) -> f64 {
    let grazing = theta * theta / (std::f64::consts::FRAC_PI_2 - theta).powi(2);
    (1.5 - 0.5 * z + 0.3 * z * z + 0.1 * z * z.sqrt() * grazing) * 1e-3
}

/// Depth jump (m) between neighbours above which a pixel straddles an edge and may return a
/// mixed depth.
const FLYING_JUMP: f64 = 0.05;
/// Chance that a pixel at such an edge returns a mixed depth.
const FLYING_PROBABILITY: f64 = 0.5;

/// Runs `f(v, row)` on every row of a `w`-wide image, with rayon jobs of at least `jobs`
/// rows (so `usize::MAX` keeps it on one core).
fn each_row(image: &mut [f32], w: usize, jobs: usize, f: impl Fn(usize, &mut [f32]) + Sync) {
    image
        .par_chunks_mut(w)
        .enumerate()
        .with_min_len(jobs)
        .for_each(|(v, row)| f(v, row));
}

/// A simulated depth camera: geometry, effects and its random streams.
#[derive(Debug, Clone)]
pub struct DepthSensor {
    pub camera: CameraModel,
    pub noise: NoiseSettings,
    /// Seed of this camera's streams (derive it from the scene seed and the camera index).
    pub seed: u64,
    /// Use both cores (rayon) for rendering.
    pub parallel: bool,
}

/// A 64-bit mix (SplitMix64 finaliser) to derive independent stream seeds.
fn mix(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

impl DepthSensor {
    /// The sensor of a scene camera; `index` is its position in the scene's camera list.
    pub fn from_scene(camera: &Camera, scene_seed: u64, index: usize) -> Self {
        DepthSensor {
            camera: CameraModel::from_scene(camera),
            noise: camera.noise,
            seed: mix(scene_seed ^ mix(index as u64 + 1)),
            parallel: true,
        }
    }

    /// The random stream for one row of one frame: the same numbers whatever the thread
    /// count or the order rows are processed in.
    fn stream(&self, frame: u64, row: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(mix(self.seed ^ mix(frame.wrapping_mul(0x1_0000) ^ row)))
    }

    /// Captures frame number `frame` of `snapshot`; `None` when the frame is dropped.
    pub fn capture(&self, snapshot: &Snapshot, frame: u64) -> Option<Frame> {
        let mut out = Frame::default();
        self.capture_into(snapshot, frame, &mut out).then_some(out)
    }

    /// [`DepthSensor::capture`] into an existing frame, reusing its memory; false (and the
    /// frame left as it was) when the frame is dropped.
    pub fn capture_into(&self, snapshot: &Snapshot, frame: u64, out: &mut Frame) -> bool {
        let noise = &self.noise;
        if noise.frame_drop > 0.0 {
            let mut rng = self.stream(frame, u64::MAX);
            if rng.random::<f64>() < noise.frame_drop {
                return false;
            }
        }
        let camera = &self.camera;
        if noise.lateral_mm > 0.0 {
            // Lateral noise: each ray leaves its pixel centre by a sub-pixel jitter whose
            // size on the surface is lateral_mm; it needs the ideal depth of the pixel.
            // At most two pixels, the margin the culling allows for.
            let limit = jitter_limit(camera);
            let jitter = |v: usize, depth: &[f64], offsets: &mut [[f64; 2]]| {
                let mut rng = self.stream(frame, v as u64);
                for (z, offset) in depth.iter().zip(offsets.iter_mut()) {
                    let draw: [f64; 2] = [rng.sample(StandardNormal), rng.sample(StandardNormal)];
                    if z.is_finite() {
                        let sigma = noise.lateral_mm * 1e-3 / z;
                        *offset = [
                            (draw[0] * sigma).clamp(-limit[0], limit[0]),
                            (draw[1] * sigma).clamp(-limit[1], limit[1]),
                        ];
                    }
                }
            };
            let list = candidates(camera, snapshot, 2);
            render_into(
                camera,
                &list,
                snapshot.tick,
                self.parallel,
                Some(&jitter),
                out,
            );
            self.apply_effects(out, &list, frame);
        } else {
            let list = candidates(camera, snapshot, 0);
            render_into(camera, &list, snapshot.tick, self.parallel, None, out);
            self.apply_effects(out, &list, frame);
        }
        true
    }

    /// Range, grazing and reflectivity cut-offs, axial noise, flying pixels, the edge
    /// filter, offset, dropout and quantisation, in the order the hardware produces them.
    /// Each pass works row by row (in parallel when allowed) with one random stream per
    /// row and pass; a pass that is switched off draws nothing.
    fn apply_effects(&self, f: &mut Frame, list: &[Candidate], frame: u64) {
        let noise = self.noise;
        let (w, h) = (f.width, f.height);
        let jobs = if self.parallel { 1 } else { usize::MAX };
        let cos_grazing = noise.grazing_limit_deg.to_radians().cos() as f32;
        let (depth, cos_incidence, hits) = f.depth_with_hits();

        // Per pixel: cut-offs, axial noise, dropout (marked -1 and removed after the
        // neighbourhood effects, which must not see it as a surface).
        each_row(depth, w, jobs, |v, row| {
            let mut rng = self.stream(frame, (h + v) as u64);
            for (u, z) in row.iter_mut().enumerate() {
                let i = v * w + u;
                let Some(k) = shape_of(hits[i]) else {
                    continue;
                };
                if cos_incidence[i] < cos_grazing || list[k].reflectivity < noise.min_reflectivity {
                    *z = 0.0;
                    continue;
                }
                if noise.axial {
                    let zf = *z as f64;
                    let theta = (cos_incidence[i] as f64).acos();
                    let draw: f64 = rng.sample(StandardNormal);
                    *z = (zf + draw * axial_sigma(zf, theta)) as f32;
                }
                if noise.pixel_dropout > 0.0 && rng.random::<f64>() < noise.pixel_dropout {
                    *z = -1.0;
                }
            }
        });

        if noise.flying_pixels {
            let source = depth.to_vec();
            each_row(depth, w, jobs, |v, row| {
                let mut rng = self.stream(frame, (2 * h + v) as u64);
                for (u, out) in row.iter_mut().enumerate() {
                    let i = v * w + u;
                    let z = source[i];
                    if z <= 0.0 {
                        continue;
                    }
                    // The valid 4-neighbour across the largest jump: the pixel's
                    // footprint straddles both surfaces and returns a depth between them.
                    let neighbours = [
                        (u > 0).then(|| i - 1),
                        (u + 1 < w).then(|| i + 1),
                        (v > 0).then(|| i - w),
                        (v + 1 < h).then(|| i + w),
                    ];
                    let other = neighbours
                        .into_iter()
                        .flatten()
                        .map(|j| source[j])
                        .filter(|&n| n > 0.0 && (n - z).abs() > FLYING_JUMP as f32)
                        .max_by(|a, b| (a - z).abs().total_cmp(&(b - z).abs()));
                    if let Some(n) = other
                        && rng.random::<f64>() < FLYING_PROBABILITY
                    {
                        let weight: f32 = rng.random();
                        *out = z + weight * (n - z);
                    }
                }
            });
        }

        if noise.edge_filter {
            let threshold = noise.edge_threshold_m as f32;
            let source = depth.to_vec();
            each_row(depth, w, jobs, |v, row| {
                for (u, out) in row.iter_mut().enumerate() {
                    let z = source[v * w + u];
                    if z <= 0.0 {
                        continue;
                    }
                    let mut jump: f32 = 0.0;
                    for vv in v.saturating_sub(1)..(v + 2).min(h) {
                        for uu in u.saturating_sub(1)..(u + 2).min(w) {
                            let n = source[vv * w + uu];
                            if n > 0.0 {
                                jump = jump.max((n - z).abs());
                            }
                        }
                    }
                    if jump > threshold {
                        *out = 0.0;
                    }
                }
            });
        }

        let (near, far) = self.camera.range;
        let offset = noise.offset_m;
        depth
            .par_iter_mut()
            .with_min_len(jobs.min(w * h))
            .for_each(|z| {
                let mut value = *z as f64;
                if value > 0.0 {
                    value += offset;
                }
                if value < near || value > far {
                    value = 0.0;
                }
                if noise.quantize {
                    value = (value * 1000.0).round() / 1000.0;
                }
                *z = value as f32;
            });
    }
}
