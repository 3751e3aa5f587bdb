//! Rendering a snapshot into a depth frame: per pixel the first surface along the ray.
//!
//! Shapes are culled by their image-space bounds, then tested exactly only on the pixels
//! they can cover. The image is processed in bands of rows: each band is cast and shaded
//! while it sits in cache, and bands run in parallel when allowed.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use workcell_scene::{ObjectId, Snapshot};

use crate::camera::CameraModel;
use crate::shapes::Prepared;

/// Low bits of a pixel's hit word that hold the face entered (see `Prepared::hit`).
const FACE_BITS: u32 = 3;

/// The shape index in a pixel's hit word.
pub(crate) fn shape_of(hit: u32) -> Option<usize> {
    (hit >> FACE_BITS).checked_sub(1).map(|k| k as usize)
}

/// Rows per band (the unit of parallel work).
pub(crate) const BAND_ROWS: usize = 8;

/// One rendered frame. Images are row-major, `width × height`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// The tick the scene was captured at.
    pub tick: u64,
    pub width: usize,
    pub height: usize,
    /// Depth z in metres; 0 where there is no reading.
    pub depth: Vec<f32>,
    /// Surface normal in the optical frame (zero where nothing was hit).
    pub normal: Vec<[f32; 3]>,
    /// Cosine of the angle between the surface normal and the reverse viewing ray (1 head-on,
    /// 0 grazing or nothing hit); [`Frame::incidence`] gives the angle.
    pub cos_incidence: Vec<f32>,
    /// Registered colour image, RGB.
    pub colour: Vec<[u8; 3]>,
    /// Per pixel 0 where nothing was hit, else (1 + the index of the shape hit in
    /// `objects`) << FACE_BITS | the face entered.
    hit: Vec<u32>,
    /// What each rendered shape belongs to.
    objects: Vec<ObjectId>,
}

impl Frame {
    /// What pixel `i` saw (ground truth, also where the sensor gives no reading; shapes
    /// wholly beyond the far range are not rendered at all).
    pub fn label(&self, i: usize) -> Option<ObjectId> {
        self.hit_shape(i).map(|k| self.objects[k])
    }

    /// [`Frame::label`] of every pixel, row-major.
    pub fn labels(&self) -> impl Iterator<Item = Option<ObjectId>> + '_ {
        (0..self.hit.len()).map(|i| self.label(i))
    }

    /// Angle (rad) between the surface normal and the reverse viewing ray at pixel `i`.
    pub fn incidence(&self, i: usize) -> f32 {
        self.cos_incidence[i].acos()
    }

    /// Index of the shape pixel `i` hit, in the order of the rendered shapes.
    pub(crate) fn hit_shape(&self, i: usize) -> Option<usize> {
        shape_of(self.hit[i])
    }

    /// The depth image to change, with the incidence cosines and hit words beside it.
    pub(crate) fn depth_with_hits(&mut self) -> (&mut [f32], &[f32], &[u32]) {
        (&mut self.depth, &self.cos_incidence, &self.hit)
    }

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

    /// Sizes the buffers for a `width × height` image (keeping their memory).
    fn prepare(&mut self, width: usize, height: usize, tick: u64, objects: &[Candidate]) {
        let n = width * height;
        (self.width, self.height, self.tick) = (width, height, tick);
        self.depth.resize(n, 0.0);
        self.normal.resize(n, [0.0; 3]);
        self.cos_incidence.resize(n, 0.0);
        self.colour.resize(n, [0; 3]);
        self.hit.resize(n, 0);
        self.objects.clear();
        self.objects.extend(objects.iter().map(|c| c.object));
    }
}

/// A shape in camera coordinates with the pixel rectangle it can cover.
pub(crate) struct Candidate {
    pub shape: Prepared,
    pub object: ObjectId,
    /// RGB in 0..255.
    pub colour: [f32; 3],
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
            colour: posed.colour.map(|c| (c * 255.0) as f32),
            reflectivity: posed.reflectivity,
            columns,
            rows,
        });
    }
    out
}

/// Sub-pixel offsets of the rays of one row, in normalised image coordinates, drawn from
/// that row's ideal depths (`f64::INFINITY` where nothing was hit).
pub(crate) type Jitter<'a> = dyn Fn(usize, &[f64], &mut [[f64; 2]]) + Sync + 'a;

/// Renders `candidates` into `frame` (reusing its memory). With `jitter`, each band is first
/// cast along the pixel rays, then along the jittered rays the jitter draws from those
/// depths, and shaded from the jittered hits.
pub(crate) fn render_into(
    camera: &CameraModel,
    candidates: &[Candidate],
    tick: u64,
    parallel: bool,
    jitter: Option<&Jitter<'_>>,
    frame: &mut Frame,
) {
    let (w, h) = (camera.width(), camera.height());
    frame.prepare(w, h, tick, candidates);
    let chunk = BAND_ROWS * w;
    let band = |(index, ((((depth, normal), cos), colour), hit)): (usize, BandOut<'_>)| {
        let rows = index * BAND_ROWS..((index + 1) * BAND_ROWS).min(h);
        let out = BandSlices {
            depth,
            normal,
            cos,
            colour,
            hit,
        };
        render_band(camera, candidates, rows, jitter, out);
    };
    frame
        .depth
        .par_chunks_mut(chunk)
        .zip(frame.normal.par_chunks_mut(chunk))
        .zip(frame.cos_incidence.par_chunks_mut(chunk))
        .zip(frame.colour.par_chunks_mut(chunk))
        .zip(frame.hit.par_chunks_mut(chunk))
        .enumerate()
        .with_min_len(if parallel { 1 } else { usize::MAX })
        .for_each(band);
}

/// One band's output slices as the zipped parallel iterator hands them out.
type BandOut<'a> = (
    (
        ((&'a mut [f32], &'a mut [[f32; 3]]), &'a mut [f32]),
        &'a mut [[u8; 3]],
    ),
    &'a mut [u32],
);

/// The output rows of one band.
struct BandSlices<'a> {
    depth: &'a mut [f32],
    normal: &'a mut [[f32; 3]],
    cos: &'a mut [f32],
    colour: &'a mut [[u8; 3]],
    hit: &'a mut [u32],
}

/// Where the rays of a band come from.
trait Rays {
    /// The ray of pixel (u, v), scaled so that its z is 1.
    fn ray(&self, u: usize, v: usize) -> Vector3<f64>;
    /// 1 / |ray|, for the incidence angle.
    fn inverse_length(&self, u: usize, v: usize, ray: &Vector3<f64>) -> f64;
}

/// Through the pixel centres.
struct PixelRays<'a>(&'a CameraModel);

impl Rays for PixelRays<'_> {
    #[inline]
    fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        self.0.ray(u, v)
    }
    #[inline]
    fn inverse_length(&self, u: usize, v: usize, _: &Vector3<f64>) -> f64 {
        self.0.inverse_ray_length(u, v)
    }
}

/// Off the pixel centres by per-pixel offsets (of a band starting at `first_row`).
struct JitteredRays<'a> {
    camera: &'a CameraModel,
    offsets: &'a [[f64; 2]],
    first_row: usize,
}

impl Rays for JitteredRays<'_> {
    #[inline]
    fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        let [dx, dy] = self.offsets[(v - self.first_row) * self.camera.width() + u];
        self.camera.ray(u, v) + Vector3::new(dx, dy, 0.0)
    }
    #[inline]
    fn inverse_length(&self, _: usize, _: usize, ray: &Vector3<f64>) -> f64 {
        1.0 / ray.norm()
    }
}

fn render_band(
    camera: &CameraModel,
    candidates: &[Candidate],
    rows: std::ops::Range<usize>,
    jitter: Option<&Jitter<'_>>,
    out: BandSlices<'_>,
) {
    let w = camera.width();
    let n = rows.len() * w;
    let mut depth = vec![f64::INFINITY; n];
    let mut hit = vec![0u32; n];
    let pixel_rays = PixelRays(camera);
    cast_band(candidates, &rows, w, &pixel_rays, &mut depth, &mut hit);
    let Some(jitter) = jitter else {
        return shade_band(candidates, &rows, w, &pixel_rays, &depth, &hit, out);
    };
    let mut offsets = vec![[0.0f64; 2]; n];
    for (r, v) in rows.clone().enumerate() {
        let span = r * w..(r + 1) * w;
        jitter(v, &depth[span.clone()], &mut offsets[span]);
    }
    let jittered = JitteredRays {
        camera,
        offsets: &offsets,
        first_row: rows.start,
    };
    depth.fill(f64::INFINITY);
    hit.fill(0);
    cast_band(candidates, &rows, w, &jittered, &mut depth, &mut hit);
    shade_band(candidates, &rows, w, &jittered, &depth, &hit, out);
}

/// Nearest hit per pixel of the band: the ray parameter (= depth) and the hit word.
fn cast_band(
    candidates: &[Candidate],
    rows: &std::ops::Range<usize>,
    w: usize,
    rays: &impl Rays,
    depth: &mut [f64],
    hit: &mut [u32],
) {
    for (k, c) in candidates.iter().enumerate() {
        let code = (k as u32 + 1) << FACE_BITS;
        for v in rows.start.max(c.rows.start)..rows.end.min(c.rows.end) {
            let span = (v - rows.start) * w + c.columns.start..(v - rows.start) * w + c.columns.end;
            let pixels = depth[span.clone()].iter_mut().zip(&mut hit[span]);
            for (u, (nearest, word)) in c.columns.clone().zip(pixels) {
                if let Some((t, face)) = c.shape.hit(&rays.ray(u, v))
                    && t < *nearest
                {
                    *nearest = t;
                    *word = code | face;
                }
            }
        }
    }
}

/// Normals, incidence and Lambertian colour (light at the camera) of the band's hits.
fn shade_band(
    candidates: &[Candidate],
    rows: &std::ops::Range<usize>,
    w: usize,
    rays: &impl Rays,
    depth: &[f64],
    hit: &[u32],
    out: BandSlices<'_>,
) {
    for (r, v) in rows.clone().enumerate() {
        for u in 0..w {
            let i = r * w + u;
            out.hit[i] = hit[i];
            let Some(k) = shape_of(hit[i]) else {
                out.depth[i] = 0.0;
                out.normal[i] = [0.0; 3];
                out.cos[i] = 0.0;
                out.colour[i] = [0; 3];
                continue;
            };
            let c = &candidates[k];
            let d = rays.ray(u, v);
            let t = depth[i];
            let face = hit[i] & ((1 << FACE_BITS) - 1);
            let normal = c.shape.normal(&Point3::from(d * t), face);
            let cos = (-normal.dot(&d) * rays.inverse_length(u, v, &d)).clamp(0.0, 1.0);
            out.depth[i] = t as f32;
            out.normal[i] = [normal.x as f32, normal.y as f32, normal.z as f32];
            out.cos[i] = cos as f32;
            let light = 0.25 + 0.75 * cos as f32;
            // Rounded to the nearest level (the values are not negative).
            out.colour[i] = c.colour.map(|x| (x * light + 0.5).min(255.0) as u8);
        }
    }
}

/// The ideal frame of `snapshot`: exact depth of the first surface on every pixel ray
/// (no range limits, no noise).
pub fn render_ideal(camera: &CameraModel, snapshot: &Snapshot, parallel: bool) -> Frame {
    let mut frame = Frame::default();
    render_ideal_into(camera, snapshot, parallel, &mut frame);
    frame
}

/// [`render_ideal`] into an existing frame, reusing its memory (for a camera that renders
/// every frame of a run).
pub fn render_ideal_into(
    camera: &CameraModel,
    snapshot: &Snapshot,
    parallel: bool,
    frame: &mut Frame,
) {
    let list = candidates(camera, snapshot, 0);
    render_into(camera, &list, snapshot.tick, parallel, None, frame);
}
