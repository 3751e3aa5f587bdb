//! The Kinect V2 as a sensor: the ideal frame plus the time-of-flight effects
//! (docs/sensor.md, "Effects (`[camera.noise]`)"), each switchable, all seeded.

use rayon::prelude::*;
use workcell_scene::{Camera, NoiseSettings, Snapshot, Stream, stream_seed};

use crate::camera::CameraModel;
use crate::draws::{Draw, NoiseStream, chance, unit};
use crate::render::{Frame, JITTER_PIXELS, JitterPass, jitter_limit, render_into, shape_of};
use crate::vector_units::widest;

/// arccos x for 0 ≤ x ≤ 1 within 2e-8 rad (Abramowitz & Stegun 4.4.46), several times
/// cheaper than the library's: one per pixel of every noisy frame.
#[inline]
pub(crate) fn acos_unit(x: f64) -> f64 {
    const A: [f64; 8] = [
        1.570_796_305_0,
        -0.214_598_801_6,
        0.088_978_987_4,
        -0.050_174_304_6,
        0.030_891_881_0,
        -0.017_088_125_6,
        0.006_670_090_1,
        -0.001_262_491_1,
    ];
    let x = x.clamp(0.0, 1.0);
    let poly = A.iter().rev().fold(0.0, |acc, a| acc * x + a);
    (1.0 - x).sqrt() * poly
}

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

/// Pixels whose draws are made together (a whole number of the stream's blocks side by
/// side), on the stack.
const DRAW_CHUNK: usize = 128;

/// Runs `f(v, row, scratch)` on every row of a `w`-wide image, with rayon jobs of at least
/// `jobs` rows (so `usize::MAX` keeps it on one core); `scratch` is a row-wide buffer each
/// job reuses.
fn each_row(
    image: &mut [f32],
    w: usize,
    jobs: usize,
    f: impl Fn(usize, &mut [f32], &mut [f32]) + Sync,
) {
    image
        .par_chunks_mut(w)
        .enumerate()
        .with_min_len(jobs)
        .for_each_init(
            || vec![0.0; w],
            |scratch, (v, row)| {
                widest(
                    #[inline(always)]
                    || f(v, row, scratch),
                )
            },
        );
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

impl DepthSensor {
    /// The sensor of a scene camera; `index` is its position in the scene's camera list.
    pub fn from_scene(camera: &Camera, scene_seed: u64, index: usize) -> Self {
        DepthSensor {
            camera: CameraModel::from_scene(camera),
            noise: camera.noise,
            seed: stream_seed(scene_seed, Stream::Camera(index)),
            parallel: true,
        }
    }

    /// This camera's noise stream: every pixel's draws from its own counter, the same
    /// whatever the thread count or the order pixels are processed in.
    fn stream(&self) -> NoiseStream {
        NoiseStream::new(self.seed)
    }

    /// Per pixel of `ideal` (a frame of this camera without noise, the cut-offs applied),
    /// whether this sensor's noise may leave it without a reading although the ideal frame
    /// has one: the axial noise, `sigmas` standard deviations of it, may take the depth
    /// (with the offset) out of the range; with the edge filter, make the 3 × 3
    /// neighbourhood jump by more than its threshold (a surface seen at a grazing angle far
    /// away, the edges of what the frame shows), or the neighbourhood holds a surface beyond
    /// the range, which the filter sees before the cut-off; or lateral noise may move the
    /// ray onto a neighbour without a reading. The neighbourhoods are widened by a pixel for
    /// flying pixels (a mixed depth from one pixel further) and by as far as lateral noise
    /// may move a ray. Random dropout is left out: it may strike anywhere.
    pub fn may_fall_silent(&self, ideal: &Frame, sigmas: f64) -> Vec<bool> {
        let (w, h) = (ideal.width, ideal.height);
        let noise = &self.noise;
        let (near, far) = self.camera.range;
        let jitter = if noise.lateral_mm > 0.0 {
            JITTER_PIXELS
        } else {
            0
        };
        let reach = if noise.edge_filter {
            1 + jitter + usize::from(noise.flying_pixels)
        } else {
            jitter
        };
        let offset = noise.offset_m;
        let spread: Vec<f64> = (0..w * h)
            .map(|i| {
                let z = ideal.depth[i] as f64;
                if z > 0.0 && noise.axial {
                    sigmas * axial_sigma(z, ideal.incidence(i) as f64)
                } else {
                    0.0
                }
            })
            .collect();
        let threshold = noise.edge_threshold_m;
        // Summaries of each pixel's neighbourhood (separable, so cheap): where they settle
        // the answer, the neighbours need not be looked at one by one.
        let silent: Vec<bool> = ideal.depth.iter().map(|&n| n <= 0.0).collect();
        let silent_near = window(&silent, w, h, jitter, false, |a, b| a | b);
        let summaries = noise.edge_filter.then(|| {
            let labelled: Vec<bool> = (0..w * h)
                .map(|j| silent[j] && ideal.label(j).is_some())
                .collect();
            let valid = |value: f32, or: f32| if value > 0.0 { value } else { or };
            let deepest: Vec<f32> = ideal
                .depth
                .iter()
                .map(|&n| valid(n, f32::NEG_INFINITY))
                .collect();
            let nearest: Vec<f32> = ideal
                .depth
                .iter()
                .map(|&n| valid(n, f32::INFINITY))
                .collect();
            (
                window(&labelled, w, h, reach, false, |a, b| a | b),
                window(&deepest, w, h, reach, f32::NEG_INFINITY, f32::max),
                window(&nearest, w, h, reach, f32::INFINITY, f32::min),
                window(&spread, w, h, reach, 0.0, f64::max),
            )
        });
        (0..w * h)
            .map(|i| {
                let z = ideal.depth[i] as f64;
                if z <= 0.0 {
                    return false;
                }
                let s = spread[i];
                if z + offset + s >= far || z + offset - s <= near {
                    return true;
                }
                // A neighbour without a reading within the jitter's reach.
                if silent_near[i] {
                    return true;
                }
                let Some((labelled, deepest, nearest, widest)) = &summaries else {
                    // Without the edge filter nothing else can silence the pixel.
                    return false;
                };
                if labelled[i] {
                    return true;
                }
                // No neighbour jumps further than the extremes do, nor spreads wider.
                let jump = (deepest[i] as f64 - z).max(z - nearest[i] as f64);
                if jump + (s + widest[i]) * (1.0 + 1e-12) <= threshold {
                    return false;
                }
                let (u, v) = (i % w, i / w);
                (v.saturating_sub(reach)..(v + reach + 1).min(h)).any(|r| {
                    (u.saturating_sub(reach)..(u + reach + 1).min(w)).any(|c| {
                        let j = r * w + c;
                        let n = ideal.depth[j] as f64;
                        // Silent neighbours are settled above.
                        n > 0.0 && jumps_beyond((n - z).abs(), s, spread[j], threshold)
                    })
                })
            })
            .collect()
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
        let stream = self.stream();
        if noise.frame_drop > 0.0
            && chance(stream.word(frame, Draw::FrameDrop, 0), noise.frame_drop)
        {
            return false;
        }
        let camera = &self.camera;
        if noise.lateral_mm > 0.0 {
            // Lateral noise: each ray leaves its pixel centre by a sub-pixel jitter whose
            // size on the surface is lateral_mm; it needs the ideal depth of the pixel.
            // At most two pixels, the margin the culling allows for.
            let [limit_x, limit_y] = jitter_limit(camera);
            let lateral = noise.lateral_mm * 1e-3;
            let w = camera.width();
            let jitter = |v: usize, depth: &[f64], offsets: &mut [[f64; 2]]| {
                widest(
                    #[inline(always)]
                    || {
                        let mut words = [0u32; DRAW_CHUNK];
                        let chunks = depth.chunks(DRAW_CHUNK).zip(offsets.chunks_mut(DRAW_CHUNK));
                        for (c, (depth, offsets)) in chunks.enumerate() {
                            let words = &mut words[..depth.len()];
                            stream.words(frame, Draw::Lateral, v * w + c * DRAW_CHUNK, words);
                            for ((z, offset), &word) in depth.iter().zip(offsets).zip(&*words) {
                                // Nothing hit (an infinite depth): the ray stays put.
                                let sigma = if z.is_finite() { lateral / z } else { 0.0 };
                                let (nx, ny) = stream.normal_pair(word);
                                *offset = [
                                    (nx * sigma).clamp(-limit_x, limit_x),
                                    (ny * sigma).clamp(-limit_y, limit_y),
                                ];
                            }
                        }
                    },
                )
            };
            render_into(
                camera,
                snapshot,
                self.parallel,
                Some(JitterPass {
                    draw: &jitter,
                    recast_everywhere: false,
                }),
                out,
            );
            self.apply_effects(out, frame);
        } else {
            render_into(camera, snapshot, self.parallel, None, out);
            self.apply_effects(out, frame);
        }
        true
    }

    /// Range, grazing and reflectivity cut-offs, axial noise, flying pixels, the edge
    /// filter, offset, dropout and quantisation, in the order the hardware produces them.
    /// Each pass works row by row (in parallel when allowed), each pixel with its own
    /// draws; a pass that is switched off draws nothing.
    fn apply_effects(&self, f: &mut Frame, frame: u64) {
        let noise = self.noise;
        let stream = self.stream();
        let (w, h) = (f.width, f.height);
        let jobs = if self.parallel { 1 } else { usize::MAX };
        let cos_grazing = noise.grazing_limit_deg.to_radians().cos() as f32;

        // Per pixel: cut-offs, axial noise, dropout (marked -1 and removed after the
        // neighbourhood effects, which must not see it as a surface).
        let reflective: Vec<bool> = f
            .rendered()
            .iter()
            .map(|c| c.reflectivity >= noise.min_reflectivity)
            .collect();
        let (depth, cos_incidence, hits) = f.depth_with_hits();
        each_row(
            depth,
            w,
            jobs,
            #[inline(always)]
            |v, row, sigma| {
                let span = v * w..(v + 1) * w;
                let (cos, hits) = (&cos_incidence[span.clone()], &hits[span]);
                // σ of every pixel first (a loop without branches), then the draws.
                if noise.axial {
                    for ((s, &z), &c) in sigma.iter_mut().zip(row.iter()).zip(cos) {
                        *s = axial_sigma(z as f64, acos_unit(c as f64)) as f32;
                    }
                }
                let (mut axial, mut dropout) = ([0u32; DRAW_CHUNK], [0u32; DRAW_CHUNK]);
                let chunks = (row.chunks_mut(DRAW_CHUNK))
                    .zip(cos.chunks(DRAW_CHUNK).zip(hits.chunks(DRAW_CHUNK)))
                    .zip(sigma.chunks(DRAW_CHUNK));
                for (c, ((row, (cos, hits)), sigma)) in chunks.enumerate() {
                    let first = v * w + c * DRAW_CHUNK;
                    let n = row.len();
                    if noise.axial {
                        stream.words(frame, Draw::Axial, first, &mut axial[..n]);
                    }
                    if noise.pixel_dropout > 0.0 {
                        stream.words(frame, Draw::Dropout, first, &mut dropout[..n]);
                    }
                    for (u, ((z, &cos), &hit)) in row.iter_mut().zip(cos).zip(hits).enumerate() {
                        let Some(k) = shape_of(hit) else {
                            continue;
                        };
                        if cos < cos_grazing || !reflective[k] {
                            *z = 0.0;
                            continue;
                        }
                        if noise.axial {
                            let zf = *z as f64;
                            *z = (zf + stream.normal(axial[u]) * sigma[u] as f64) as f32;
                        }
                        if noise.pixel_dropout > 0.0 && chance(dropout[u], noise.pixel_dropout) {
                            *z = -1.0;
                        }
                    }
                }
            },
        );

        // Offset, range cut-off and quantisation of one row.
        // The settings as values, so that the loop need not read them again at every pixel.
        let (near, far) = self.camera.range;
        let (offset, quantize) = (noise.offset_m, noise.quantize);
        let finish = move |row: &mut [f32]| {
            widest(
                #[inline(always)]
                || {
                    if quantize {
                        for z in row {
                            *z = finish_depth(*z, offset, near, far, true);
                        }
                    } else {
                        for z in row {
                            *z = finish_depth(*z, offset, near, far, false);
                        }
                    }
                },
            )
        };
        if noise.flying_pixels {
            // Taken out of the thread's slot while the rows run: a thread waiting for them
            // may render another frame meanwhile, and finds the slot empty.
            let mut source = SOURCE.take();
            source.clear();
            source.extend_from_slice(depth);
            {
                let source: &[f32] = &source;
                each_row(
                    depth,
                    w,
                    jobs,
                    #[inline(always)]
                    |v, row, other| {
                        let here = &source[v * w..(v + 1) * w];
                        let above = &source[v.saturating_sub(1) * w..][..w];
                        let below = &source[(v + 1).min(h - 1) * w..][..w];
                        widest_neighbours(here, above, below, other);
                        let jump = FLYING_JUMP as f32;
                        let (mut straddles, mut mixes) = ([0u32; DRAW_CHUNK], [0u32; DRAW_CHUNK]);
                        let chunks = (row.chunks_mut(DRAW_CHUNK))
                            .zip(here.chunks(DRAW_CHUNK).zip(other.chunks(DRAW_CHUNK)));
                        for (c, (row, (here, other))) in chunks.enumerate() {
                            let first = v * w + c * DRAW_CHUNK;
                            let mut drawn = false;
                            for (u, ((out, &z), &n)) in
                                row.iter_mut().zip(here).zip(other).enumerate()
                            {
                                // The pixel's footprint straddles both surfaces and returns
                                // a depth between them.
                                if z > 0.0 && (n - z).abs() > jump {
                                    if !drawn {
                                        let n = here.len();
                                        stream.words(
                                            frame,
                                            Draw::FlyingChance,
                                            first,
                                            &mut straddles[..n],
                                        );
                                        stream.words(
                                            frame,
                                            Draw::FlyingMix,
                                            first,
                                            &mut mixes[..n],
                                        );
                                        drawn = true;
                                    }
                                    if chance(straddles[u], FLYING_PROBABILITY) {
                                        *out = z + unit(mixes[u]) * (n - z);
                                    }
                                }
                            }
                        }
                        if !noise.edge_filter {
                            finish(row);
                        }
                    },
                );
            }
            SOURCE.set(source);
            if !noise.edge_filter {
                return;
            }
        }

        if noise.edge_filter {
            edge_filter(depth, w, h, noise.edge_threshold_m as f32, jobs);
        }
        depth.par_chunks_mut(w).with_min_len(jobs).for_each(finish);
    }
}

thread_local! {
    /// The depth image before the flying pixels, kept between frames: a fresh copy each
    /// frame would map fresh pages.
    static SOURCE: std::cell::Cell<Vec<f32>> = std::cell::Cell::default();
    /// The edge filter's row extremes, kept between frames for the same reason.
    static EXTREMES: std::cell::Cell<(Vec<f32>, Vec<f32>)> = std::cell::Cell::default();
}

/// Per pixel of row `here`: the valid 4-neighbour (left, right, `above`, `below`, the first
/// on ties) across the largest depth jump, or the pixel itself. The image border repeats the
/// pixel itself, a jump of 0.
#[inline(always)]
fn widest_neighbours(here: &[f32], above: &[f32], below: &[f32], out: &mut [f32]) {
    #[inline(always)]
    fn widest(z: f32, neighbours: [f32; 4]) -> f32 {
        let mut best = z;
        for n in neighbours {
            let wider = (n > 0.0) & ((n - z).abs() > (best - z).abs());
            best = if wider { n } else { best };
        }
        best
    }
    let w = here.len();
    if w < 3 {
        for (u, o) in out.iter_mut().enumerate() {
            let (left, right) = (here[u.saturating_sub(1)], here[(u + 1).min(w - 1)]);
            *o = widest(here[u], [left, right, above[u], below[u]]);
        }
        return;
    }
    // The interior as shifted slices, so that the loop vectorises.
    let interior = out[1..w - 1]
        .iter_mut()
        .zip(&here[1..w - 1])
        .zip(here[..w - 2].iter().zip(&here[2..]))
        .zip(above[1..w - 1].iter().zip(&below[1..w - 1]));
    for (((o, &z), (&left, &right)), (&up, &down)) in interior {
        *o = widest(z, [left, right, up, down]);
    }
    out[0] = widest(here[0], [here[0], here[1], above[0], below[0]]);
    out[w - 1] = widest(
        here[w - 1],
        [here[w - 2], here[w - 1], above[w - 1], below[w - 1]],
    );
}

/// Per pixel of a `w × h` image of `values`: `combine` over the square of pixels within
/// `radius` (clipped at the border), by rows and then by columns; `identity` combines to
/// the other value unchanged.
fn window<T: Copy>(
    values: &[T],
    w: usize,
    h: usize,
    radius: usize,
    identity: T,
    combine: impl Fn(T, T) -> T,
) -> Vec<T> {
    let mut across = vec![identity; w * h];
    for v in 0..h {
        for u in 0..w {
            let row = &values[v * w..(v + 1) * w];
            across[v * w + u] = row[u.saturating_sub(radius)..(u + radius + 1).min(w)]
                .iter()
                .fold(identity, |acc, &x| combine(acc, x));
        }
    }
    let mut out = vec![identity; w * h];
    for v in 0..h {
        for r in v.saturating_sub(radius)..(v + radius + 1).min(h) {
            for u in 0..w {
                out[v * w + u] = combine(out[v * w + u], across[r * w + u]);
            }
        }
    }
    out
}

/// Whether `jump + hypot(a, b) > threshold` (a, b ≥ 0), the same answer with the square
/// root taken only when it is needed: the sum is never below `jump`, so a larger jump
/// decides at once, and never above `jump + (a + b)` (the computed hypot is within an ulp
/// of the exact one, which a + b bounds; the 1e-12 covers the roundings), so a sum that
/// stays within the threshold decides too.
#[inline]
fn jumps_beyond(jump: f64, a: f64, b: f64, threshold: f64) -> bool {
    if jump > threshold {
        return true;
    }
    if jump + (a + b) * (1.0 + 1e-12) <= threshold {
        return false;
    }
    jump + a.hypot(b) > threshold
}

/// A depth after the flying pixels (and the edge filter): `offset` added to a reading, no
/// reading outside `[near, far]`, rounded to millimetres if `quantize`.
#[inline(always)]
fn finish_depth(z: f32, offset: f64, near: f64, far: f64, quantize: bool) -> f32 {
    let value = z as f64;
    let value = if value > 0.0 { value + offset } else { value };
    let value = if (value < near) | (value > far) {
        0.0
    } else {
        value
    };
    if quantize {
        round_to_millimetres(value)
    } else {
        value as f32
    }
}

/// `z` (m) rounded to whole millimetres (ties to even), without a libm call: adding
/// 1.5 · 2⁵² to a double leaves it rounded to an integer.
#[inline(always)]
fn round_to_millimetres(z: f64) -> f32 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let mm = z * 1000.0;
    (((mm + SHIFT) - SHIFT) / 1000.0) as f32
}

/// Drops every valid pixel whose valid 3 × 3 neighbours differ from it by more than
/// `threshold`: the largest difference is the neighbourhood's maximum less the pixel or the
/// pixel less its minimum, and both extremes are separable (rows of three, then columns).
fn edge_filter(depth: &mut [f32], w: usize, h: usize, threshold: f32, jobs: usize) {
    // Kept between frames, as the flying pixels' copy is.
    let (mut low, mut high) = EXTREMES.take();
    // Every value is written before it is read: only the length matters.
    low.resize(w * h, 0.0);
    high.resize(w * h, 0.0);
    let source: &[f32] = depth;
    low.par_chunks_mut(w)
        .zip(high.par_chunks_mut(w))
        .enumerate()
        .with_min_len(jobs)
        .for_each(|(v, (low, high))| {
            let row = &source[v * w..(v + 1) * w];
            widest(
                #[inline(always)]
                || row_extremes(row, low, high),
            );
        });
    {
        let (low, high): (&[f32], &[f32]) = (&low, &high);
        depth
            .par_chunks_mut(w)
            .enumerate()
            .with_min_len(jobs)
            .for_each(|(v, row)| {
                // The border repeats the row itself, which changes neither extreme.
                let (up, down) = (v.saturating_sub(1), (v + 1).min(h - 1));
                let span = |r: usize| r * w..(r + 1) * w;
                let (low_up, low_here, low_down) =
                    (&low[span(up)], &low[span(v)], &low[span(down)]);
                let (high_up, high_here, high_down) =
                    (&high[span(up)], &high[span(v)], &high[span(down)]);
                widest(
                    #[inline(always)]
                    || {
                        let lows = low_up.iter().zip(low_here).zip(low_down);
                        let highs = high_up.iter().zip(high_here).zip(high_down);
                        for (z, (((&l0, &l1), &l2), ((&g0, &g1), &g2))) in
                            row.iter_mut().zip(lows.zip(highs))
                        {
                            let lo = l0.min(l1).min(l2);
                            let hi = g0.max(g1).max(g2);
                            let edge = (*z > 0.0) & ((hi - *z > threshold) | (*z - lo > threshold));
                            *z = if edge { 0.0 } else { *z };
                        }
                    },
                );
            });
    }
    EXTREMES.set((low, high));
}

/// Per pixel of `row`: the smallest and largest valid (positive) depth among it and its left
/// and right neighbours (the border repeats the pixel itself); +∞ and −∞ where none is.
#[inline(always)]
fn row_extremes(row: &[f32], low: &mut [f32], high: &mut [f32]) {
    #[inline(always)]
    fn extremes(neighbours: [f32; 3]) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for n in neighbours {
            let valid = n > 0.0;
            lo = if valid & (n < lo) { n } else { lo };
            hi = if valid & (n > hi) { n } else { hi };
        }
        (lo, hi)
    }
    let w = row.len();
    if w < 3 {
        for u in 0..w {
            let neighbours = [row[u.saturating_sub(1)], row[u], row[(u + 1).min(w - 1)]];
            (low[u], high[u]) = extremes(neighbours);
        }
        return;
    }
    // The interior as shifted slices, so that the loop vectorises.
    let interior = (low[1..w - 1].iter_mut().zip(&mut high[1..w - 1]))
        .zip(row[..w - 2].iter().zip(&row[1..w - 1]).zip(&row[2..]));
    for ((lo, hi), ((&left, &here), &right)) in interior {
        (*lo, *hi) = extremes([left, here, right]);
    }
    (low[0], high[0]) = extremes([row[0], row[0], row[1]]);
    (low[w - 1], high[w - 1]) = extremes([row[w - 2], row[w - 1], row[w - 1]]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jump_test_answers_as_the_formula_does_also_at_the_threshold() {
        let values: [f64; 8] = [0.0, 1e-9, 1e-4, 3e-3, 0.01, 0.02, 0.049, 0.05];
        for &jump in &values {
            for &a in &values {
                for &b in &values {
                    let exact = jump + a.hypot(b);
                    for threshold in [exact, exact.next_up(), exact.next_down(), jump, 0.05] {
                        assert_eq!(
                            jumps_beyond(jump, a, b, threshold),
                            jump + a.hypot(b) > threshold,
                            "{jump} + hypot({a}, {b}) against {threshold}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_fast_arccosine_is_within_its_stated_error() {
        for k in 0..=10_000 {
            let x = k as f64 / 10_000.0;
            assert!((acos_unit(x) - x.acos()).abs() < 3e-8, "acos({x})");
        }
    }

    #[test]
    fn millimetre_rounding_matches_round() {
        for k in 0..20_000 {
            let z = 0.3 + k as f32 * 0.000_213_7;
            let mm = z as f64 * 1000.0;
            if (mm.fract() - 0.5).abs() < 1e-9 {
                continue; // a tie may round either way
            }
            assert_eq!(
                round_to_millimetres(z as f64),
                (mm.round() / 1000.0) as f32,
                "{z}"
            );
        }
    }
}
