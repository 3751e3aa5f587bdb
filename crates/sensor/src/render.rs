//! Rendering a snapshot into a depth frame: per pixel the first surface along the ray.
//!
//! Shapes are culled by their image-space bounds, then tested exactly only on the pixels
//! they can cover, one row band at a time (bands run in parallel when allowed).

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use workcell_scene::{ObjectId, Snapshot};

use crate::camera::CameraModel;
use crate::shapes::Prepared;

/// Rows per parallel work item.
const BAND_ROWS: usize = 8;

/// One rendered frame. Images are row-major, `width × height`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The tick the scene was captured at.
    pub tick: u64,
    pub width: usize,
    pub height: usize,
    /// Depth z in metres; 0 where there is no reading.
    pub depth: Vec<f32>,
    /// Surface normal in the optical frame (zero where nothing was hit).
    pub normal: Vec<[f32; 3]>,
    /// Angle between the surface normal and the reverse viewing ray (rad; 0 head-on).
    pub incidence: Vec<f32>,
    /// What each pixel saw (ground truth, also where the sensor gives no reading; shapes
    /// wholly beyond the far range are not rendered at all).
    pub label: Vec<Option<ObjectId>>,
    /// Registered colour image, RGB.
    pub colour: Vec<[u8; 3]>,
}

impl Frame {
    /// The sensor's output format: depth in whole millimetres, 0 = no reading.
    pub fn depth_mm(&self) -> Vec<u16> {
        self.depth
            .iter()
            .map(|&z| (z * 1000.0).round().clamp(0.0, u16::MAX as f32) as u16)
            .collect()
    }

    /// Writes the millimetre depth image as a 16-bit greyscale PNG (0 = no reading).
    pub fn write_depth_png(&self, path: &std::path::Path) -> Result<(), image::ImageError> {
        let image = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(
            self.width as u32,
            self.height as u32,
            self.depth_mm(),
        )
        .expect("one depth value per pixel");
        image.save_with_format(path, image::ImageFormat::Png)
    }

    /// Index of pixel (u, v).
    pub fn index(&self, u: usize, v: usize) -> usize {
        v * self.width + u
    }
}

/// A shape in camera coordinates with the pixel rectangle it can cover.
pub(crate) struct Candidate {
    pub shape: Prepared,
    pub object: ObjectId,
    pub colour: [f64; 3],
    pub reflectivity: f64,
    pub columns: std::ops::Range<usize>,
    pub rows: std::ops::Range<usize>,
}

/// Prepares the snapshot's shapes for `camera` and culls those it cannot see; `margin`
/// widens every rectangle by that many pixels (for jittered rays).
pub(crate) fn candidates(
    camera: &CameraModel,
    snapshot: &Snapshot,
    margin: usize,
) -> Vec<Candidate> {
    let (w, h) = (camera.width(), camera.height());
    let mut out = Vec::with_capacity(snapshot.shapes.len());
    for posed in &snapshot.shapes {
        let shape = Prepared::new(posed, &camera.pose);
        let b = shape.bounds();
        if b.max.z <= 0.0 || b.min.z > camera.range.1 {
            continue; // behind the camera, or beyond the range where it could only occlude nothing
        }
        let (columns, rows) = if b.min.z <= 1e-6 {
            (0..w, 0..h)
        } else {
            // x/z and y/z over a box in front of the camera are extreme at its corners.
            let ratios = |lo: f64, hi: f64| {
                let r = [lo / b.min.z, lo / b.max.z, hi / b.min.z, hi / b.max.z];
                (
                    r.iter().copied().fold(f64::INFINITY, f64::min),
                    r.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            };
            let (x0, x1) = ratios(b.min.x, b.max.x);
            let (y0, y1) = ratios(b.min.y, b.max.y);
            (
                camera.columns_covering(x0, x1),
                camera.rows_covering(y0, y1),
            )
        };
        let widen = |r: std::ops::Range<usize>, n: usize| {
            if r.is_empty() {
                r
            } else {
                r.start.saturating_sub(margin)..(r.end + margin).min(n)
            }
        };
        let (columns, rows) = (widen(columns, w), widen(rows, h));
        if columns.is_empty() || rows.is_empty() {
            continue;
        }
        out.push(Candidate {
            shape,
            object: posed.object,
            colour: posed.colour,
            reflectivity: posed.reflectivity,
            columns,
            rows,
        });
    }
    out
}

/// Per-pixel nearest hit: depth (the ray parameter) and the candidate index.
pub(crate) struct HitBuffer {
    pub depth: Vec<f64>,
    pub shape: Vec<u32>,
}

pub(crate) const NO_SHAPE: u32 = u32::MAX;

/// Casts every pixel's ray (through `ray_of`) against the candidates covering it.
pub(crate) fn cast<F>(
    camera: &CameraModel,
    candidates: &[Candidate],
    parallel: bool,
    ray_of: &F,
) -> HitBuffer
where
    F: Fn(usize, usize) -> Vector3<f64> + Sync,
{
    let (w, h) = (camera.width(), camera.height());
    let mut depth = vec![f64::INFINITY; w * h];
    let mut shape = vec![NO_SHAPE; w * h];
    let band = |(band_index, (depth, shape)): (usize, (&mut [f64], &mut [u32]))| {
        let first_row = band_index * BAND_ROWS;
        let rows = first_row..(first_row + BAND_ROWS).min(h);
        for (k, c) in candidates.iter().enumerate() {
            let start = rows.start.max(c.rows.start);
            let end = rows.end.min(c.rows.end);
            for v in start..end {
                let row = (v - first_row) * w;
                for u in c.columns.clone() {
                    let d = ray_of(u, v);
                    if let Some(t) = c.shape.hit(&d)
                        && t < depth[row + u]
                    {
                        depth[row + u] = t;
                        shape[row + u] = k as u32;
                    }
                }
            }
        }
    };
    depth
        .par_chunks_mut(BAND_ROWS * w)
        .zip(shape.par_chunks_mut(BAND_ROWS * w))
        .enumerate()
        .with_min_len(jobs_of_at_least(parallel))
        .for_each(band);
    HitBuffer { depth, shape }
}

/// Turns hits into a frame: normals, incidence, labels and Lambertian colour with a light at
/// the camera. `ray_of` must be the one the hits were cast with. Depth is ideal here.
fn shade<F>(
    camera: &CameraModel,
    candidates: &[Candidate],
    hits: &HitBuffer,
    tick: u64,
    parallel: bool,
    ray_of: &F,
) -> Frame
where
    F: Fn(usize, usize) -> Vector3<f64> + Sync,
{
    let (w, h) = (camera.width(), camera.height());
    let n = w * h;
    let mut frame = Frame {
        tick,
        width: w,
        height: h,
        depth: vec![0.0; n],
        normal: vec![[0.0; 3]; n],
        incidence: vec![0.0; n],
        label: vec![None; n],
        colour: vec![[0; 3]; n],
    };
    let shade_row = |v: usize,
                     depth: &mut [f32],
                     normals: &mut [[f32; 3]],
                     incidence: &mut [f32],
                     labels: &mut [Option<ObjectId>],
                     colours: &mut [[u8; 3]]| {
        for u in 0..w {
            let i = v * w + u;
            let k = hits.shape[i];
            if k == NO_SHAPE {
                continue;
            }
            let c = &candidates[k as usize];
            let d = ray_of(u, v);
            let t = hits.depth[i];
            let p = Point3::from(d * t);
            let normal = c.shape.normal(&p);
            let cos = (-normal.dot(&d) / d.norm()).clamp(0.0, 1.0);
            depth[u] = t as f32;
            normals[u] = [normal.x as f32, normal.y as f32, normal.z as f32];
            incidence[u] = (cos as f32).acos();
            labels[u] = Some(c.object);
            let light = 0.25 + 0.75 * cos;
            colours[u] = c
                .colour
                .map(|x| (x * light * 255.0).round().clamp(0.0, 255.0) as u8);
        }
    };
    let rows = frame
        .depth
        .par_chunks_mut(w)
        .zip(frame.normal.par_chunks_mut(w))
        .zip(frame.incidence.par_chunks_mut(w))
        .zip(frame.label.par_chunks_mut(w))
        .zip(frame.colour.par_chunks_mut(w))
        .enumerate();
    rows.with_min_len(jobs_of_at_least(parallel))
        .for_each(|(v, ((((d, n), i), l), c))| shade_row(v, d, n, i, l, c));
    frame
}

/// Work items per rayon job: one job for everything keeps a frame on one core.
fn jobs_of_at_least(parallel: bool) -> usize {
    if parallel { 1 } else { usize::MAX }
}

/// Casts and shades: the frame, and the hits it was made from (candidate per pixel).
pub(crate) fn render<F>(
    camera: &CameraModel,
    candidates: &[Candidate],
    tick: u64,
    parallel: bool,
    ray_of: &F,
) -> (Frame, HitBuffer)
where
    F: Fn(usize, usize) -> Vector3<f64> + Sync,
{
    let hits = cast(camera, candidates, parallel, ray_of);
    let frame = shade(camera, candidates, &hits, tick, parallel, ray_of);
    (frame, hits)
}

/// The ideal frame of `snapshot`: exact depth of the first surface on every pixel ray
/// (no range limits, no noise).
pub fn render_ideal(camera: &CameraModel, snapshot: &Snapshot, parallel: bool) -> Frame {
    let list = candidates(camera, snapshot, 0);
    let ray_of = |u: usize, v: usize| camera.ray(u, v);
    render(camera, &list, snapshot.tick, parallel, &ray_of).0
}
