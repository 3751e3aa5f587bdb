//! Rendering a snapshot into a depth frame: per pixel the first surface along the ray.
//!
//! Shapes are culled by their image-space bounds; on every row of pixels, each is then
//! tested exactly only on the columns its silhouette covers (a box face's rows in closed
//! form). The image is processed in bands of rows: each band is cast and shaded while it
//! sits in cache, and bands run in parallel when allowed.
//!
//! During a cast a pixel holds one `f64`: the depth of its nearest hit with the low
//! [`CODE_BITS`] bits replaced by 1 + the index of the primitive hit. Positive doubles order
//! like their bits, so a single comparison keeps the nearest hit and its primitive together;
//! the truncation moves a depth by less than 2⁻³² of itself (1 nm at 4 m).

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use workcell_scene::{ObjectId, Snapshot};

use crate::camera::CameraModel;
use crate::shapes::{Prepared, RowCast, Silhouette};

/// Low bits of a cast depth that name the primitive hit (see the module notes).
const CODE_BITS: u32 = 20;
const CODE_MASK: u64 = (1 << CODE_BITS) - 1;
/// Primitives beyond this many in one frame are not rendered.
const MAX_PRIMITIVES: usize = (1 << CODE_BITS) - 2;

/// The primitive index in a pixel's hit word.
pub(crate) fn shape_of(hit: u32) -> Option<usize> {
    hit.checked_sub(1).map(|k| k as usize)
}

/// Depth `t` of a hit on the primitive with `code` (1 + its index), as a cast pixel holds it.
#[inline(always)]
fn pack(t: f64, code: u64) -> f64 {
    f64::from_bits((t.to_bits() & !CODE_MASK) | code)
}

/// The depth and hit word (0: nothing hit) of a cast pixel.
#[inline(always)]
fn unpack(packed: f64) -> (f64, u32) {
    let bits = packed.to_bits();
    (f64::from_bits(bits & !CODE_MASK), (bits & CODE_MASK) as u32)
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
    /// Per pixel 0 where nothing was hit, else 1 + the index of the primitive hit in
    /// `objects`.
    hit: Vec<u32>,
    /// What each rendered primitive belongs to.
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

    /// Index of the primitive pixel `i` hit, in the order of the rendered primitives.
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

/// A primitive in camera coordinates with the pixels it can cover: a rectangle, and within
/// it, row by row, its silhouette.
pub(crate) struct Candidate {
    pub shape: Prepared,
    pub silhouette: Silhouette,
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
    let mut primitives = Vec::with_capacity(3);
    for posed in &snapshot.shapes {
        primitives.clear();
        Prepared::push_all(posed, &camera.pose, &mut primitives);
        for shape in primitives.drain(..) {
            let b = shape.bounds();
            if b.max.z <= 0.0 || b.min.z > camera.range.1 || out.len() >= MAX_PRIMITIVES {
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
                silhouette: shape.silhouette(),
                shape,
                object: posed.object,
                colour: posed.colour.map(|c| (c * 255.0) as f32),
                reflectivity: posed.reflectivity,
                columns,
                rows,
            });
        }
    }
    out
}

/// Sub-pixel offsets of the rays of one row, in normalised image coordinates, drawn from
/// that row's ideal depths (`f64::INFINITY` where nothing was hit).
pub(crate) type Jitter<'a> = dyn Fn(usize, &[f64], &mut [[f64; 2]]) + Sync + 'a;

/// How far (in normalised coordinates, x and y) a jittered ray may leave its pixel centre:
/// two pixels.
pub(crate) fn jitter_limit(camera: &CameraModel) -> [f64; 2] {
    [2.0 / camera.intrinsics.fx, 2.0 / camera.intrinsics.fy]
}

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
    /// The columns of row `v` whose rays can meet `candidate`.
    fn columns(&self, candidate: &Candidate, v: usize) -> std::ops::Range<usize>;
    /// When ray x depends on the column only and y on the row: x of every column and y of
    /// every row.
    fn separable(&self) -> Option<(&[f64], &[f64])>;
    /// 1 / |ray| of every pixel of row `v`, when tabulated.
    fn inverse_lengths(&self, v: usize) -> Option<&[f64]>;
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
    fn columns(&self, candidate: &Candidate, v: usize) -> std::ops::Range<usize> {
        let (y0, y1) = self.0.row_extent(v);
        silhouette_columns(self.0, candidate, y0, y1, 0.0)
    }
    fn separable(&self) -> Option<(&[f64], &[f64])> {
        self.0.separable_rays()
    }
    fn inverse_lengths(&self, v: usize) -> Option<&[f64]> {
        Some(self.0.inverse_ray_lengths(v))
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
    fn columns(&self, candidate: &Candidate, v: usize) -> std::ops::Range<usize> {
        let (y0, y1) = self.camera.row_extent(v);
        let [mx, my] = jitter_limit(self.camera);
        silhouette_columns(self.camera, candidate, y0 - my, y1 + my, mx)
    }
    fn separable(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    fn inverse_lengths(&self, _: usize) -> Option<&[f64]> {
        None
    }
}

/// The columns of `candidate`'s rectangle whose rays, moved by up to `margin` in x, can
/// reach its silhouette between heights `y0` and `y1`.
fn silhouette_columns(
    camera: &CameraModel,
    candidate: &Candidate,
    y0: f64,
    y1: f64,
    margin: f64,
) -> std::ops::Range<usize> {
    let Some((lo, hi)) = candidate.silhouette.x_extent(y0, y1) else {
        return 0..0;
    };
    let span = camera.columns_covering(lo - margin, hi + margin);
    // One more column each side against rounding in the silhouette.
    let span = span.start.saturating_sub(1)..(span.end + 1).min(camera.width());
    span.start.max(candidate.columns.start)..span.end.min(candidate.columns.end)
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
    let mut cast = vec![f64::INFINITY; n];
    let pixel_rays = PixelRays(camera);
    cast_band(camera, candidates, &rows, &pixel_rays, &mut cast);
    let Some(jitter) = jitter else {
        return shade_band(candidates, &rows, w, &pixel_rays, &cast, out);
    };
    let mut offsets = vec![[0.0f64; 2]; n];
    let mut depths = vec![0.0; w];
    for (r, v) in rows.clone().enumerate() {
        let span = r * w..(r + 1) * w;
        for (z, &packed) in depths.iter_mut().zip(&cast[span.clone()]) {
            *z = unpack(packed).0;
        }
        jitter(v, &depths, &mut offsets[span]);
    }
    let jittered = JitteredRays {
        camera,
        offsets: &offsets,
        first_row: rows.start,
    };
    cast.fill(f64::INFINITY);
    cast_band(camera, candidates, &rows, &jittered, &mut cast);
    shade_band(candidates, &rows, w, &jittered, &cast, out);
}

/// Nearest hit per pixel of the band, packed (see the module notes).
fn cast_band(
    camera: &CameraModel,
    candidates: &[Candidate],
    rows: &std::ops::Range<usize>,
    rays: &impl Rays,
    cast: &mut [f64],
) {
    let w = camera.width();
    let centres = rays.separable();
    for (k, c) in candidates.iter().enumerate() {
        let code = k as u64 + 1;
        for v in rows.start.max(c.rows.start)..rows.end.min(c.rows.end) {
            let columns = rays.columns(c, v);
            if columns.is_empty() {
                continue;
            }
            let row = &mut cast[(v - rows.start) * w..(v - rows.start + 1) * w];
            let row_cast = centres.and_then(|(xs, ys)| Some((xs, c.shape.row(ys[v])?)));
            let Some((xs, row_cast)) = row_cast else {
                for u in columns {
                    if let Some(t) = c.shape.hit(&rays.ray(u, v)) {
                        let t = pack(t, code);
                        if t < row[u] {
                            row[u] = t;
                        }
                    }
                }
                continue;
            };
            let (xs, row) = (&xs[columns.clone()], &mut row[columns]);
            match row_cast {
                RowCast::Face(face) => nearest_along_row(xs, row, code, |x| face.depth(x)),
                RowCast::Sphere(sphere) => nearest_along_row(xs, row, code, |x| sphere.depth(x)),
                RowCast::Capsule(capsule) => nearest_along_row(xs, row, code, |x| capsule.depth(x)),
            }
        }
    }
}

/// Keeps in `row` the nearer of its hits and those of `depth` (+∞ on a miss) at the rays
/// of abscissae `xs`.
#[inline(always)]
fn nearest_along_row(xs: &[f64], row: &mut [f64], code: u64, depth: impl Fn(f64) -> f64) {
    for (x, nearest) in xs.iter().zip(row) {
        let t = pack(depth(*x), code);
        // A miss packs to NaN, which never compares less; a select, not a branch.
        *nearest = if t < *nearest { t } else { *nearest };
    }
}

/// Normals, incidence and Lambertian colour (light at the camera) of the band's hits, a
/// run of pixels on the same primitive at a time (a flat face's in closed form).
fn shade_band(
    candidates: &[Candidate],
    rows: &std::ops::Range<usize>,
    w: usize,
    rays: &impl Rays,
    cast: &[f64],
    out: BandSlices<'_>,
) {
    for (r, v) in rows.clone().enumerate() {
        let row = r * w..(r + 1) * w;
        for ((&packed, depth), hit) in cast[row.clone()]
            .iter()
            .zip(&mut out.depth[row.clone()])
            .zip(&mut out.hit[row.clone()])
        {
            let (t, word) = unpack(packed);
            *hit = word;
            *depth = if word == 0 { 0.0 } else { t as f32 };
        }
        let flat_row = rays.separable().map(|(xs, ys)| (xs, ys[v]));
        let mut u = 0;
        while u < w {
            let i = r * w + u;
            let word = out.hit[i];
            let run = out.hit[i..row.end]
                .iter()
                .position(|&h| h != word)
                .unwrap_or(row.end - i);
            let pixels = i..i + run;
            let columns = u..u + run;
            u += run;
            let Some(c) = shape_of(word).map(|k| &candidates[k]) else {
                out.normal[pixels.clone()].fill([0.0; 3]);
                out.cos[pixels.clone()].fill(0.0);
                out.colour[pixels].fill([0; 3]);
                continue;
            };
            let inverse_lengths = rays.inverse_lengths(v);
            if let (Some(face), Some((xs, y)), Some(inverse_lengths)) =
                (c.shape.as_face(), flat_row, inverse_lengths)
            {
                // −n · d is linear along the row.
                let n = face.normal();
                let (slope, base) = (-n.x, -(n.y * y + n.z));
                out.normal[pixels.clone()].fill([n.x as f32, n.y as f32, n.z as f32]);
                for (((cos, colour), x), inverse) in out.cos[pixels.clone()]
                    .iter_mut()
                    .zip(&mut out.colour[pixels])
                    .zip(&xs[columns.clone()])
                    .zip(&inverse_lengths[columns])
                {
                    *cos = ((slope * x + base) * inverse).clamp(0.0, 1.0) as f32;
                    *colour = shade(&c.colour, *cos);
                }
                continue;
            }
            for (u, i) in columns.zip(pixels) {
                let d = rays.ray(u, v);
                let t = unpack(cast[i]).0;
                let normal = c.shape.normal(&Point3::from(d * t));
                let cos = (-normal.dot(&d) * rays.inverse_length(u, v, &d)).clamp(0.0, 1.0) as f32;
                out.normal[i] = [normal.x as f32, normal.y as f32, normal.z as f32];
                out.cos[i] = cos;
                out.colour[i] = shade(&c.colour, cos);
            }
        }
    }
}

/// Lambertian colour under a light at the camera, with a quarter of ambient light: `colour`
/// (0..255) at incidence cosine `cos` (0..1), rounded to the nearest level.
#[inline(always)]
fn shade(colour: &[f32; 3], cos: f32) -> [u8; 3] {
    let light = 0.25 + 0.75 * cos;
    colour.map(|x| round_to_level(x * light))
}

/// The nearest integer to `x` in 0..=255 (ties to even), without a float-to-integer
/// conversion (which does not vectorise): adding 1.5 · 2²³ leaves round(x) in the low bits
/// of the sum's mantissa.
#[inline(always)]
fn round_to_level(x: f32) -> u8 {
    const SHIFT: f32 = 12_582_912.0;
    ((x.clamp(0.0, 255.0) + SHIFT).to_bits() & 0xFF) as u8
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
