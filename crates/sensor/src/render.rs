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

use nalgebra::Vector3;
use rayon::prelude::*;
use workcell_scene::{Intrinsics, ObjectId, PosedMesh, Snapshot};

use crate::camera::{CameraModel, undistort};
use crate::mesh_tree::{MeshTree, MeshView};
use crate::shapes::{NEAR_CLIP, Prepared, ProjectedPolygon, RowCast, Silhouette, Triangle};
use crate::vector_units::widest;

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
const BAND_ROWS: usize = 8;
/// Rows per band with jittered rays: each band also casts JITTER_PIXELS rows above and
/// below it along the pixel rays, which taller bands spread over more rows.
const JITTERED_BAND_ROWS: usize = 32;

/// One rendered frame. Images are row-major, `width × height`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// The tick the scene was captured at.
    pub tick: u64,
    pub width: usize,
    pub height: usize,
    /// Depth z in metres; 0 where there is no reading.
    pub depth: Vec<f32>,
    /// Cosine of the angle between the surface normal and the reverse viewing ray (1 head-on,
    /// 0 grazing or nothing hit); [`Frame::incidence`] gives the angle.
    pub cos_incidence: Vec<f32>,
    /// Per pixel 0 where nothing was hit, else 1 + the index of the primitive hit in
    /// `rendered`.
    hit: Vec<u32>,
    /// The rendered primitives in the optical frame, with what each belongs to and its
    /// colour, and the camera's intrinsics (for the normals, computed when asked).
    rendered: Vec<Candidate>,
    /// Working lists kept for their memory (not part of what the frame shows).
    scratch: Scratch,
    intrinsics: Option<Intrinsics>,
}

impl Frame {
    /// What pixel `i` saw (ground truth, also where the sensor gives no reading; shapes
    /// wholly beyond the far range are not rendered at all).
    pub fn label(&self, i: usize) -> Option<ObjectId> {
        self.hit_shape(i).map(|k| self.rendered[k].object)
    }

    /// [`Frame::label`] of every pixel, row-major.
    pub fn labels(&self) -> impl Iterator<Item = Option<ObjectId>> + '_ {
        (0..self.hit.len()).map(|i| self.label(i))
    }

    /// Unit surface normal in the optical frame at pixel `i` (zero where nothing was hit):
    /// that of the surface the pixel saw, where its ray through the pixel centre meets it
    /// (where that ray just misses it, as a jittered ray can at an outline, at the point of
    /// the surface nearest the ray).
    pub fn normal(&self, i: usize) -> [f32; 3] {
        let (Some(k), Some(intrinsics)) = (self.hit_shape(i), &self.intrinsics) else {
            return [0.0; 3];
        };
        let (x, y) = undistort(intrinsics, (i % self.width) as f64, (i / self.width) as f64);
        let n = self.rendered[k].shape.normal_seen(&Vector3::new(x, y, 1.0));
        [n.x as f32, n.y as f32, n.z as f32]
    }

    /// The registered colour image at pixel `i`, RGB: the colour of what the pixel saw,
    /// shaded by a light at the camera (a quarter ambient, three quarters Lambertian);
    /// black where nothing was hit.
    pub fn colour(&self, i: usize) -> [u8; 3] {
        match self.hit_shape(i) {
            Some(k) => shade(&self.rendered[k].colour, self.cos_incidence[i]),
            None => [0; 3],
        }
    }

    /// [`Frame::colour`] of every pixel, row-major.
    pub fn colour_image(&self) -> Vec<[u8; 3]> {
        (0..self.hit.len()).map(|i| self.colour(i)).collect()
    }

    /// How many primitives the frame was cast against: shapes' parts, mesh triangles, and
    /// one per mesh cast through its tree (docs/sensor.md, "Meshes").
    pub fn primitive_count(&self) -> usize {
        self.rendered.len()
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
        // Rounded half away from zero with no libm call: in f64, x + ½ is exact wherever it
        // decides the result (a tiny x stays below 1, a huge one saturates), and the cast
        // truncates and saturates (negatives and NaN to 0).
        self.depth
            .iter()
            .map(|&z| ((z * 1000.0) as f64 + 0.5) as u16)
            .collect()
    }

    /// The millimetre depth image as a 16-bit greyscale PNG, lossless (0 = no reading):
    /// how recordings and `bench-sensor --png` store depth.
    pub fn depth_png(&self) -> Result<Vec<u8>, image::ImageError> {
        let image = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(
            self.width as u32,
            self.height as u32,
            self.depth_mm(),
        )
        .expect("one depth value per pixel");
        let mut png = Vec::new();
        image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
        Ok(png)
    }

    /// Index of pixel (u, v).
    pub fn index(&self, u: usize, v: usize) -> usize {
        v * self.width + u
    }

    /// The primitives rendered into this frame.
    pub(crate) fn rendered(&self) -> &[Candidate] {
        &self.rendered
    }

    /// Prepares `snapshot`'s shapes for `camera` as the primitives to render (see
    /// [`candidates`]) and sizes the buffers for a `width × height` image, keeping their
    /// memory.
    pub(crate) fn prepare(
        &mut self,
        camera: &CameraModel,
        snapshot: &Snapshot,
        margin: usize,
        parallel: bool,
    ) {
        let (width, height) = (camera.width(), camera.height());
        self.intrinsics = Some(camera.intrinsics);
        let n = width * height;
        (self.width, self.height, self.tick) = (width, height, snapshot.tick);
        self.depth.resize(n, 0.0);
        self.cos_incidence.resize(n, 0.0);
        self.hit.resize(n, 0);
        candidates(
            camera,
            snapshot,
            margin,
            parallel,
            &mut self.rendered,
            &mut self.scratch.job_lists,
        );
    }
}

/// A primitive in camera coordinates with the pixels it can cover: a rectangle, and within
/// it, row by row, its silhouette.
#[derive(Debug, Clone, PartialEq)]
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

/// Prepares the snapshot's shapes for `camera` into `out` (reusing its memory) and culls
/// those it cannot see; `margin` widens every rectangle by that many pixels (for jittered
/// rays). With `parallel`, mesh triangles are prepared on the worker threads, each job into
/// one of `job_lists` (reused, so that a frame maps no fresh memory); the list is the same,
/// in the same order, either way.
pub(crate) fn candidates(
    camera: &CameraModel,
    snapshot: &Snapshot,
    margin: usize,
    parallel: bool,
    out: &mut Vec<Candidate>,
    job_lists: &mut Vec<Vec<Candidate>>,
) {
    out.clear();
    let mut primitives = Vec::with_capacity(3);
    for posed in &snapshot.shapes {
        primitives.clear();
        Prepared::push_all(posed, &camera.pose, &mut primitives);
        out.extend(primitives.drain(..).filter_map(|shape| {
            candidate(
                camera,
                margin,
                shape,
                posed.object,
                posed.colour,
                posed.reflectivity,
            )
        }));
    }
    // Meshes: a large one is a primitive cast through its tree; of the others, each
    // triangle that turns its outer side to the camera is a primitive of its own
    // (docs/sensor.md, "Meshes").
    let mut meshes = Vec::with_capacity(snapshot.meshes.len());
    for posed in &snapshot.meshes {
        if let Some(record) = MeshTree::of(&posed.mesh) {
            let view = MeshView::new(record, &posed.pose, &camera.pose);
            let shape = Prepared::Mesh(view.clone());
            let colour = posed.colour;
            let Some(seen) = candidate(
                camera,
                margin,
                shape,
                posed.object,
                colour,
                posed.reflectivity,
            ) else {
                // Behind the camera, beyond its range or outside the image: so is every
                // triangle.
                continue;
            };
            let pixels = seen.columns.len() * seen.rows.len();
            if view.tree_is_cheaper(pixels, camera.intrinsics.fy) {
                out.push(seen);
                continue;
            }
        }
        meshes.push(posed);
    }
    // In parallel only with threads to share it: collecting in parallel costs a copy.
    if !(parallel && rayon::current_num_threads() > 1) {
        for posed in meshes {
            let corners = projected_vertices(camera, posed);
            let triangles = &posed.mesh.triangles;
            out.extend(mesh_candidates(camera, margin, posed, &corners, triangles));
        }
    } else {
        let corners: Vec<_> = meshes
            .par_iter()
            .map(|posed| projected_vertices(camera, posed))
            .collect();
        // Jobs of up to TRIANGLES_PER_JOB triangles of one mesh, in order.
        let jobs: Vec<(usize, &[[u32; 3]])> = meshes
            .iter()
            .enumerate()
            .flat_map(|(m, posed)| {
                posed
                    .mesh
                    .triangles
                    .chunks(TRIANGLES_PER_JOB)
                    .map(move |chunk| (m, chunk))
            })
            .collect();
        if job_lists.len() < jobs.len() {
            job_lists.resize_with(jobs.len(), Vec::new);
        }
        jobs.par_iter()
            .zip(job_lists.par_iter_mut())
            .for_each(|(&(m, triangles), list)| {
                list.extend(mesh_candidates(
                    camera,
                    margin,
                    meshes[m],
                    &corners[m],
                    triangles,
                ))
            });
        for list in job_lists.iter_mut() {
            out.append(list);
        }
    }
    out.truncate(MAX_PRIMITIVES);
}

/// Each vertex of `posed` in the camera frame and its projection onto the image plane
/// (meaningful in front of the near clipping plane), shared by the triangles around it.
fn projected_vertices(camera: &CameraModel, posed: &PosedMesh) -> Vec<(Vector3<f64>, [f64; 2])> {
    let in_camera = camera.pose.inverse() * posed.pose;
    posed
        .mesh
        .vertices
        .iter()
        .map(|v| {
            let p = (in_camera * v).coords;
            (p, [p.x / p.z, p.y / p.z])
        })
        .collect()
}

/// The candidates among `triangles` of `posed`, whose vertices `corners` has prepared.
fn mesh_candidates<'a>(
    camera: &'a CameraModel,
    margin: usize,
    posed: &'a PosedMesh,
    corners: &'a [(Vector3<f64>, [f64; 2])],
    triangles: &'a [[u32; 3]],
) -> impl Iterator<Item = Candidate> + 'a {
    triangles.iter().filter_map(move |t| {
        let [a, b, c] = t.map(|i| corners[i as usize]);
        let triangle = Triangle::facing_camera(a.0, b.0, c.0)?;
        if a.0.z.min(b.0.z).min(c.0.z) < NEAR_CLIP {
            // Partly behind the camera: bounds and silhouette from the clipped triangle.
            return candidate(
                camera,
                margin,
                Prepared::Triangle(triangle),
                posed.object,
                posed.colour,
                posed.reflectivity,
            );
        }
        triangle_candidate(camera, margin, triangle, [a, b, c], posed)
    })
}

/// A mesh triangle wholly in front of the camera as a candidate, from its corners in the
/// camera frame and their projections (the same silhouette as [`candidate`] finds, a tighter
/// rectangle), unless it lies wholly beyond the range or outside the image.
#[inline]
fn triangle_candidate(
    camera: &CameraModel,
    margin: usize,
    triangle: Triangle,
    corners: [(Vector3<f64>, [f64; 2]); 3],
    posed: &PosedMesh,
) -> Option<Candidate> {
    let [(a, pa), (b, pb), (c, pc)] = corners;
    if a.z.min(b.z).min(c.z) > camera.range.1 {
        return None;
    }
    let (w, h) = (camera.width(), camera.height());
    // Widened for jittered rays even where no pixel centre is covered: a jittered ray may
    // still meet it.
    let widen = |r: std::ops::Range<usize>, n: usize| {
        r.start.saturating_sub(margin)..(r.end.max(r.start) + margin).min(n)
    };
    let x = [pa[0].min(pb[0]).min(pc[0]), pa[0].max(pb[0]).max(pc[0])];
    let y = [pa[1].min(pb[1]).min(pc[1]), pa[1].max(pb[1]).max(pc[1])];
    // The pixels whose centres it can cover, or (with distortion) whose rays it can meet.
    let (columns, rows) = camera.pixels_within(x, y).unwrap_or_else(|| {
        (
            camera.columns_covering(x[0], x[1]),
            camera.rows_covering(y[0], y[1]),
        )
    });
    let (columns, rows) = (widen(columns, w), widen(rows, h));
    if columns.is_empty() || rows.is_empty() {
        return None;
    }
    Some(Candidate {
        silhouette: Silhouette::Polygon(ProjectedPolygon::triangle([pa, pb, pc])),
        shape: Prepared::Triangle(triangle),
        object: posed.object,
        colour: posed.colour.map(|c| (c * 255.0) as f32),
        reflectivity: posed.reflectivity,
        columns,
        rows,
    })
}

/// Mesh triangles prepared per parallel job.
const TRIANGLES_PER_JOB: usize = 1024;

/// `shape` with the pixels it can cover, unless it lies behind the camera, wholly beyond its
/// range (where it could only occlude nothing) or outside the image.
#[inline]
fn candidate(
    camera: &CameraModel,
    margin: usize,
    shape: Prepared,
    object: ObjectId,
    colour: [f64; 3],
    reflectivity: f64,
) -> Option<Candidate> {
    let (w, h) = (camera.width(), camera.height());
    let b = shape.bounds();
    if b.max.z <= 0.0 || b.min.z > camera.range.1 {
        return None;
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
        return None;
    }
    Some(Candidate {
        silhouette: shape.silhouette(),
        shape,
        object,
        colour: colour.map(|c| (c * 255.0) as f32),
        reflectivity,
        columns,
        rows,
    })
}

/// Sub-pixel offsets of the rays of one row, in normalised image coordinates, drawn from
/// that row's ideal depths (`f64::INFINITY` where nothing was hit).
pub(crate) type Jitter<'a> = dyn Fn(usize, &[f64], &mut [[f64; 2]]) + Sync + 'a;

/// How far (in normalised coordinates, x and y) a jittered ray may leave its pixel centre:
/// JITTER_PIXELS pixels.
pub(crate) fn jitter_limit(camera: &CameraModel) -> [f64; 2] {
    let reach = JITTER_PIXELS as f64;
    [reach / camera.intrinsics.fx, reach / camera.intrinsics.fy]
}

/// How a frame's rays are jittered.
#[derive(Clone, Copy)]
pub(crate) struct JitterPass<'a> {
    /// Draws the offsets of a row from its ideal depths.
    pub draw: &'a Jitter<'a>,
    /// Cast every jittered ray against every primitive that may cover it, not only where a
    /// pixel's neighbourhood saw different primitives (for tests).
    pub recast_everywhere: bool,
}

/// Renders `candidates` into `frame` (reusing its memory). With `jitter`, each band is first
/// cast along the pixel rays, then along the jittered rays the jitter draws from those
/// depths, and shaded from the jittered hits.
pub(crate) fn render_into(
    camera: &CameraModel,
    snapshot: &Snapshot,
    parallel: bool,
    jitter: Option<JitterPass<'_>>,
    frame: &mut Frame,
) {
    let (w, h) = (camera.width(), camera.height());
    let margin = if jitter.is_some() { JITTER_PIXELS } else { 0 };
    frame.prepare(camera, snapshot, margin, parallel);
    let band_rows = if jitter.is_some() {
        JITTERED_BAND_ROWS
    } else {
        BAND_ROWS
    };
    frame
        .scratch
        .bands
        .fill(&frame.rendered, band_rows, margin, h);
    let (candidates, bands) = (&frame.rendered, &frame.scratch.bands);
    let chunk = band_rows * w;
    let band = |(index, ((depth, cos), hit)): (usize, BandOut<'_>)| {
        let rows = index * band_rows..((index + 1) * band_rows).min(h);
        let out = BandSlices { depth, cos, hit };
        render_band(camera, candidates, bands.band(index), rows, jitter, out);
    };
    frame
        .depth
        .par_chunks_mut(chunk)
        .zip(frame.cos_incidence.par_chunks_mut(chunk))
        .zip(frame.hit.par_chunks_mut(chunk))
        .enumerate()
        .with_min_len(if parallel { 1 } else { usize::MAX })
        .for_each(band);
}

/// A frame's working lists, kept between frames for their memory. Two frames that show the
/// same are equal whatever their working lists hold.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Which candidates each band of rows tests.
    bands: BandLists,
    /// Per parallel job of mesh triangles, its candidates before they join the frame's list
    /// (empty between frames).
    job_lists: Vec<Vec<Candidate>>,
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Per band of rows, the candidates whose rows meet it (or the rows around it that its
/// jittered rays can reach): a band tests only those, not every primitive of the frame.
#[derive(Debug, Clone, Default)]
struct BandLists {
    /// Band b's candidates are `members[starts[b]..starts[b + 1]]`, in ascending order.
    starts: Vec<usize>,
    members: Vec<u32>,
}

impl BandLists {
    /// Lists `candidates` for bands of `band_rows` rows of an image `height` rows high,
    /// each band reaching `reach` rows beyond its own.
    fn fill(&mut self, candidates: &[Candidate], band_rows: usize, reach: usize, height: usize) {
        let bands = height.div_ceil(band_rows);
        let of = |c: &Candidate| {
            let first = c.rows.start.saturating_sub(reach) / band_rows;
            let last = ((c.rows.end - 1 + reach) / band_rows).min(bands - 1);
            first..=last
        };
        self.starts.clear();
        self.starts.resize(bands + 1, 0);
        for c in candidates {
            for b in of(c) {
                self.starts[b + 1] += 1;
            }
        }
        for b in 0..bands {
            self.starts[b + 1] += self.starts[b];
        }
        self.members.clear();
        self.members.resize(self.starts[bands], 0);
        // Filled in candidate order, each band from its start onwards.
        let mut next = self.starts[..bands].to_vec();
        for (k, c) in candidates.iter().enumerate() {
            for b in of(c) {
                self.members[next[b]] = k as u32;
                next[b] += 1;
            }
        }
    }

    /// The candidates band `b` tests.
    fn band(&self, b: usize) -> &[u32] {
        &self.members[self.starts[b]..self.starts[b + 1]]
    }
}

/// One band's output slices as the zipped parallel iterator hands them out.
type BandOut<'a> = ((&'a mut [f32], &'a mut [f32]), &'a mut [u32]);

/// The output rows of one band.
struct BandSlices<'a> {
    depth: &'a mut [f32],
    cos: &'a mut [f32],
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
    /// When every ray has its own x and y: those of row `v`.
    fn row_rays(&self, v: usize) -> Option<(&[f64], &[f64])>;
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
    fn row_rays(&self, _: usize) -> Option<(&[f64], &[f64])> {
        None
    }
}

/// Off the pixel centres: x and y of every ray of a band starting at `first_row`.
struct JitteredRays<'a> {
    camera: &'a CameraModel,
    xs: &'a [f64],
    ys: &'a [f64],
    first_row: usize,
}

impl Rays for JitteredRays<'_> {
    #[inline]
    fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        let i = (v - self.first_row) * self.camera.width() + u;
        Vector3::new(self.xs[i], self.ys[i], 1.0)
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
    fn row_rays(&self, v: usize) -> Option<(&[f64], &[f64])> {
        let w = self.camera.width();
        let row = (v - self.first_row) * w..(v - self.first_row + 1) * w;
        Some((&self.xs[row.clone()], &self.ys[row]))
    }
}

/// The columns of `candidate`'s rectangle whose rays, moved by up to `margin` in x, can
/// reach its silhouette between heights `y0` and `y1`.
#[inline(always)]
fn silhouette_columns(
    camera: &CameraModel,
    candidate: &Candidate,
    y0: f64,
    y1: f64,
    margin: f64,
) -> std::ops::Range<usize> {
    if matches!(candidate.shape, Prepared::Triangle(_))
        && candidate.columns.len() <= NARROW_TRIANGLE_COLUMNS
    {
        // Most mesh triangles cover a few pixels: their rectangle is tested whole, cheaper
        // than finding the span of each row.
        return candidate.columns.clone();
    }
    match candidate.silhouette.x_extent(y0, y1) {
        Some((lo, hi)) => extent_columns(camera, candidate, lo - margin, hi + margin),
        None => 0..0,
    }
}

/// The columns of `candidate`'s rectangle whose rays can have x within `[lo, hi]`.
#[inline(always)]
fn extent_columns(
    camera: &CameraModel,
    candidate: &Candidate,
    lo: f64,
    hi: f64,
) -> std::ops::Range<usize> {
    let span = camera.columns_covering(lo, hi);
    // One more column each side against rounding in the silhouette.
    let span = span.start.saturating_sub(1)..(span.end + 1).min(camera.width());
    span.start.max(candidate.columns.start)..span.end.min(candidate.columns.end)
}

fn render_band(
    camera: &CameraModel,
    candidates: &[Candidate],
    listed: &[u32],
    rows: std::ops::Range<usize>,
    jitter: Option<JitterPass<'_>>,
    out: BandSlices<'_>,
) {
    // Taken out of the thread's slot while in use (a slot found empty starts afresh), so
    // that nothing run meanwhile on this thread can find it borrowed.
    let mut buffers = BUFFERS.take();
    widest(
        #[inline(always)]
        || {
            let Some(jitter) = jitter else {
                let w = camera.width();
                let pixel_rays = PixelRays(camera);
                let cast = refill(&mut buffers.cast, rows.len() * w, f64::INFINITY);
                cast_band(camera, candidates, listed, &rows, &pixel_rays, cast);
                return shade_band(candidates, &rows, w, &pixel_rays, cast, out);
            };
            render_jittered_band(camera, candidates, listed, rows, jitter, out, &mut buffers);
        },
    );
    BUFFERS.set(buffers);
}

/// A band's work buffers, kept per thread so that a frame allocates nothing: large
/// allocations freed after every band would each map fresh pages.
#[derive(Default)]
struct BandBuffers {
    ideal: Vec<f64>,
    cast: Vec<f64>,
    offsets: Vec<[f64; 2]>,
    depths: Vec<f64>,
    uniform: Vec<bool>,
    masks: NeighbourhoodMasks,
    /// x and y of the jittered rays.
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Per pixel of a row: cast against every primitive that may cover it.
    recast: Vec<bool>,
    /// Per row: the primitives that may cover it and the columns where.
    spans: Vec<(usize, std::ops::Range<usize>)>,
}

/// The work buffers of [`uniform_neighbourhoods`].
#[derive(Default)]
struct NeighbourhoodMasks {
    words: Vec<u32>,
    across: Vec<u8>,
    right: Vec<u8>,
    down: Vec<u8>,
}

thread_local! {
    static BUFFERS: std::cell::Cell<BandBuffers> = std::cell::Cell::default();
}

/// `buffer` holding `n` copies of `value`, its memory kept.
#[inline(always)]
fn refill<T: Copy>(buffer: &mut Vec<T>, n: usize, value: T) -> &mut [T] {
    buffer.clear();
    buffer.resize(n, value);
    buffer
}

/// A band whose rays are jittered: the ideal cast (with the rows around the band that a
/// jittered ray can reach), the offsets drawn from its depths, the jittered cast, shading.
#[inline(always)]
fn render_jittered_band(
    camera: &CameraModel,
    candidates: &[Candidate],
    listed: &[u32],
    rows: std::ops::Range<usize>,
    jitter: JitterPass<'_>,
    out: BandSlices<'_>,
    buffers: &mut BandBuffers,
) {
    let w = camera.width();
    let pixel_rays = PixelRays(camera);
    // The ideal cast of the band and of JITTER_PIXELS rows around it.
    let halo =
        rows.start.saturating_sub(JITTER_PIXELS)..(rows.end + JITTER_PIXELS).min(camera.height());
    let BandBuffers {
        ideal,
        cast,
        offsets,
        depths,
        uniform,
        masks,
        xs,
        ys,
        recast,
        spans,
    } = buffers;
    let ideal = refill(ideal, halo.len() * w, f64::INFINITY);
    cast_band(camera, candidates, listed, &halo, &pixel_rays, ideal);
    let first = (rows.start - halo.start) * w;
    let band_ideal = &ideal[first..first + rows.len() * w];

    let offsets = refill(offsets, band_ideal.len(), [0.0; 2]);
    let depths = refill(depths, w, 0.0);
    for (r, v) in rows.clone().enumerate() {
        let span = r * w..(r + 1) * w;
        for (z, &packed) in depths.iter_mut().zip(&band_ideal[span.clone()]) {
            *z = unpack(packed).0;
        }
        (jitter.draw)(v, depths, &mut offsets[span]);
    }
    let (xs, ys) = (
        refill(xs, offsets.len(), 0.0),
        refill(ys, offsets.len(), 0.0),
    );
    for (r, v) in rows.clone().enumerate() {
        let span = r * w..(r + 1) * w;
        let centres = &camera.rays()[v * w..(v + 1) * w];
        for (((x, y), [dx, dy]), [cx, cy]) in xs[span.clone()]
            .iter_mut()
            .zip(&mut ys[span.clone()])
            .zip(&offsets[span])
            .zip(centres)
        {
            (*x, *y) = (cx + dx, cy + dy);
        }
    }
    let jittered = JitteredRays {
        camera,
        xs,
        ys,
        first_row: rows.start,
    };
    let uniform = refill(uniform, band_ideal.len(), false);
    if !jitter.recast_everywhere {
        uniform_neighbourhoods(camera, ideal, &halo, &rows, uniform, masks);
    }
    let cast = refill(cast, band_ideal.len(), f64::INFINITY);
    spans.clear();
    for (r, v) in rows.clone().enumerate() {
        let row = r * w..(r + 1) * w;
        let (cast, uniform) = (&mut cast[row.clone()], &uniform[row.clone()]);
        let ideal = &band_ideal[row.clone()];
        let (xs, ys) = (&jittered.xs[row.clone()], &jittered.ys[row]);
        // Where every pixel ray within reach saw the same primitive (or nothing), the
        // jittered ray lies among them and, the primitive being convex, meets it: runs of
        // pixels that saw the same primitive are tested against it alone.
        recast.clear();
        recast.extend(uniform.iter().map(|&uniform| !uniform));
        let mut u = 0;
        while u < w {
            let word = unpack(ideal[u]).1;
            let end = ideal[u..]
                .iter()
                .position(|&packed| unpack(packed).1 != word)
                .map_or(w, |n| u + n);
            let run = u..end;
            u = end;
            let Some(k) = shape_of(word) else {
                continue;
            };
            let shape = &candidates[k].shape;
            let (xs, ys) = (&xs[run.clone()], &ys[run.clone()]);
            if let Some(face) = shape.as_face() {
                // On a face, meeting it is meeting its plane.
                for (((cast, &uniform), &x), &y) in cast[run.clone()]
                    .iter_mut()
                    .zip(&uniform[run.clone()])
                    .zip(xs)
                    .zip(ys)
                {
                    let t = pack(face.plane_depth(&Vector3::new(x, y, 1.0)), word as u64);
                    *cast = if uniform { t } else { *cast };
                }
                continue;
            }
            for ((((cast, &uniform), again), &x), &y) in cast[run.clone()]
                .iter_mut()
                .zip(&uniform[run.clone()])
                .zip(&mut recast[run])
                .zip(xs)
                .zip(ys)
            {
                if uniform {
                    match shape.hit(&Vector3::new(x, y, 1.0)) {
                        Some(t) => *cast = pack(t, word as u64),
                        None => *again = true,
                    }
                }
            }
        }
        // The rest against every primitive that may cover them.
        if !recast.iter().any(|&again| again) {
            continue;
        }
        spans.clear();
        spans.extend(
            listed
                .iter()
                .map(|&k| (k as usize, &candidates[k as usize]))
                .filter(|(_, c)| c.rows.contains(&v))
                .map(|(k, c)| (k, jittered.columns(c, v)))
                .filter(|(_, columns)| !columns.is_empty()),
        );
        // Primitive by primitive over its columns (the nearest hit is the same in any
        // order: hits on different primitives never pack to the same value).
        for (cast, _) in cast
            .iter_mut()
            .zip(recast.iter())
            .filter(|(_, again)| **again)
        {
            *cast = f64::INFINITY;
        }
        for (k, columns) in spans.iter() {
            let shape = &candidates[*k].shape;
            for u in columns.clone().filter(|&u| recast[u]) {
                if let Some(t) = shape.hit(&Vector3::new(xs[u], ys[u], 1.0)) {
                    let t = pack(t, *k as u64 + 1);
                    cast[u] = if t < cast[u] { t } else { cast[u] };
                }
            }
        }
    }
    shade_band(candidates, &rows, w, &jittered, cast, out);
}

/// How far, in pixels, a jittered ray may leave its pixel centre (see [`jitter_limit`]).
pub(crate) const JITTER_PIXELS: usize = 2;

/// Per pixel of `rows`: whether every pixel within JITTER_PIXELS (a square) saw the same
/// primitive in the ideal cast `ideal` of the rows `halo`. Then a jittered ray, which stays
/// within that square, meets that primitive (each is convex), unless something thinner than
/// a pixel lies in front of it there. Only for undistorted cameras, whose pixel rays form a
/// regular grid, and never at the image border.
#[inline(always)]
fn uniform_neighbourhoods(
    camera: &CameraModel,
    ideal: &[f64],
    halo: &std::ops::Range<usize>,
    rows: &std::ops::Range<usize>,
    uniform: &mut [bool],
    masks: &mut NeighbourhoodMasks,
) {
    let (w, h) = (camera.width(), camera.height());
    let reach = JITTER_PIXELS;
    uniform.fill(false);
    if camera.separable_rays().is_none() || w <= 2 * reach {
        return;
    }
    let words = &mut masks.words;
    words.clear();
    words.extend(ideal.iter().map(|&packed| unpack(packed).1));
    // Per halo row: the same word from u − reach to u + reach (chains of equal right
    // neighbours; byte masks, so that the loops vectorise).
    let across = refill(&mut masks.across, halo.len() * w, 0);
    let right = refill(&mut masks.right, w - 1, 0);
    for (row, same) in words.chunks_exact(w).zip(across.chunks_exact_mut(w)) {
        for ((r, a), b) in right.iter_mut().zip(row).zip(&row[1..]) {
            *r = u8::from(a == b);
        }
        for (u, s) in same[reach..w - reach].iter_mut().enumerate() {
            // Columns u .. u + 2·reach of the window centred on u + reach.
            *s = right[u..u + 2 * reach].iter().fold(1, |all, r| all & r);
        }
    }
    // Down the columns: the rows from v − reach to v + reach each the same across, and
    // each the same word as the next.
    let down = refill(&mut masks.down, w, 0);
    for (r, v) in rows.clone().enumerate() {
        if v < reach || v + reach >= h {
            continue;
        }
        let first = v - reach - halo.start;
        down.copy_from_slice(&across[first * w..][..w]);
        for n in first..first + 2 * reach {
            let (upper, lower) = (&words[n * w..][..w], &words[(n + 1) * w..][..w]);
            let lower_across = &across[(n + 1) * w..][..w];
            for (((d, a), b), s) in down.iter_mut().zip(upper).zip(lower).zip(lower_across) {
                *d &= u8::from(a == b) & s;
            }
        }
        for (out, &d) in uniform[r * w..][..w].iter_mut().zip(down.iter()) {
            *out = d != 0;
        }
    }
}

/// Nearest hit per pixel of the band, packed (see the module notes).
#[inline(always)]
fn cast_band(
    camera: &CameraModel,
    candidates: &[Candidate],
    listed: &[u32],
    rows: &std::ops::Range<usize>,
    rays: &impl Rays,
    cast: &mut [f64],
) {
    let w = camera.width();
    let centres = rays.separable();
    for &k in listed {
        let c = &candidates[k as usize];
        let code = k as u64 + 1;
        if let (Prepared::Triangle(triangle), Some((xs, ys))) = (&c.shape, centres) {
            cast_triangle(camera, c, triangle, rows, xs, ys, code, cast);
            continue;
        }
        for v in rows.start.max(c.rows.start)..rows.end.min(c.rows.end) {
            let row = &mut cast[(v - rows.start) * w..(v - rows.start + 1) * w];
            let row_cast = centres.and_then(|(xs, ys)| Some((xs, ys[v], c.shape.row(ys[v])?)));
            let Some((xs, y, row_cast)) = row_cast else {
                for u in rays.columns(c, v) {
                    if let Some(t) = c.shape.hit(&rays.ray(u, v)) {
                        let t = pack(t, code);
                        if t < row[u] {
                            row[u] = t;
                        }
                    }
                }
                continue;
            };
            // The pixel rays of the row, all at height y.
            let Some((lo, hi)) = c.silhouette.x_extent(y, y) else {
                continue;
            };
            let columns = extent_columns(camera, c, lo, hi);
            if columns.is_empty() {
                continue;
            }
            match row_cast {
                RowCast::Face(face) => {
                    // A pixel a whole pixel inside the polygon's span meets the face: its
                    // depth needs no inside test.
                    let inner = camera.columns_within(lo, hi);
                    let inner = inner.start.clamp(columns.start, columns.end)
                        ..inner.end.clamp(columns.start, columns.end);
                    let inner = inner.start..inner.end.max(inner.start);
                    for part in [columns.start..inner.start, inner.end..columns.end] {
                        let (xs, row) = (&xs[part.clone()], &mut row[part]);
                        nearest_along_row(
                            xs,
                            row,
                            code,
                            #[inline(always)]
                            |x| face.depth(x),
                        );
                    }
                    let (xs, row) = (&xs[inner.clone()], &mut row[inner]);
                    nearest_along_row(
                        xs,
                        row,
                        code,
                        #[inline(always)]
                        |x| face.interior_depth(x),
                    );
                }
                RowCast::Sphere(sphere) => {
                    let (xs, row) = (&xs[columns.clone()], &mut row[columns]);
                    nearest_along_row(
                        xs,
                        row,
                        code,
                        #[inline(always)]
                        |x| sphere.depth(x),
                    );
                }
                RowCast::Capsule(capsule) => {
                    let (xs, row) = (&xs[columns.clone()], &mut row[columns]);
                    nearest_along_row(
                        xs,
                        row,
                        code,
                        #[inline(always)]
                        |x| capsule.depth(x),
                    );
                }
            }
        }
    }
}

/// Triangles whose rectangle is at most this many columns wide are tested on every pixel of
/// it (cheaper than finding each row's span).
const NARROW_TRIANGLE_COLUMNS: usize = 8;

/// Casts the rows of `rows` that candidate `c`, a mesh triangle, may cover, for rays through
/// the pixel centres (x of every column `xs`, y of every row `ys`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cast_triangle(
    camera: &CameraModel,
    c: &Candidate,
    triangle: &Triangle,
    rows: &std::ops::Range<usize>,
    xs: &[f64],
    ys: &[f64],
    code: u64,
    cast: &mut [f64],
) {
    let w = camera.width();
    for v in rows.start.max(c.rows.start)..rows.end.min(c.rows.end) {
        let y = ys[v];
        let columns = silhouette_columns(camera, c, y, y, 0.0);
        let row = &mut cast[(v - rows.start) * w..(v - rows.start + 1) * w];
        let along = triangle.row(y);
        nearest_along_row(
            &xs[columns.clone()],
            &mut row[columns],
            code,
            #[inline(always)]
            |x| along.depth(x),
        );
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

/// Incidence of the band's hits, a
/// run of pixels on the same primitive at a time (a flat face's in closed form).
#[inline(always)]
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
                out.cos[pixels].fill(0.0);
                continue;
            };
            let inverse_lengths = rays.inverse_lengths(v);
            if let (Some(n), Some((xs, y)), Some(inverse_lengths)) =
                (c.shape.flat_normal(), flat_row, inverse_lengths)
            {
                // −n · d is linear along the row.
                let (slope, base) = (-n.x, -(n.y * y + n.z));
                for ((cos, x), inverse) in out.cos[pixels]
                    .iter_mut()
                    .zip(&xs[columns.clone()])
                    .zip(&inverse_lengths[columns])
                {
                    *cos = ((slope * x + base) * inverse).clamp(0.0, 1.0) as f32;
                }
                continue;
            }
            if let (Some(n), Some((xs, ys))) = (c.shape.flat_normal(), rays.row_rays(v)) {
                // −n · d / |d| with the constant normal, summed as `dot` and `norm` sum (so
                // the same to the bit as the general case below).
                for ((cos, &x), &y) in out.cos[pixels]
                    .iter_mut()
                    .zip(&xs[columns.clone()])
                    .zip(&ys[columns])
                {
                    let dot = n.x * x + n.y * y + n.z;
                    let inverse = 1.0 / (x * x + y * y + 1.0).sqrt();
                    *cos = (-dot * inverse).clamp(0.0, 1.0) as f32;
                }
                continue;
            }
            let surface = c.shape.normals();
            for (u, i) in columns.zip(pixels) {
                let d = rays.ray(u, v);
                let t = unpack(cast[i]).0;
                let normal = surface.at(&(d * t));
                let cos = (-normal.dot(&d) * rays.inverse_length(u, v, &d)).clamp(0.0, 1.0) as f32;
                out.cos[i] = cos;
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
/// conversion: adding 1.5 · 2²³ leaves round(x) in the low bits of the sum's mantissa.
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
    render_into(camera, snapshot, parallel, None, frame);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn millimetre_depths_round_half_away_from_zero_and_saturate() {
        let mut depth = vec![
            f32::NAN,
            -0.2,
            0.0,
            0.000_499_9,
            0.0005,
            0.000_500_1,
            1.2345,
            4.499_5,
            65.535,
            70.0,
            f32::INFINITY,
        ];
        // And a sweep of ordinary depths, ties among them.
        depth.extend((0..200_000).map(|k| k as f32 * 2.5e-5));
        let frame = Frame {
            width: depth.len(),
            height: 1,
            depth: depth.clone(),
            ..Frame::default()
        };
        let expected: Vec<u16> = depth
            .iter()
            .map(|&z| (z * 1000.0).round().clamp(0.0, u16::MAX as f32) as u16)
            .collect();
        assert_eq!(frame.depth_mm(), expected);
    }

    /// The benchmark cell after one step, and its camera.
    fn bench_cell() -> (Snapshot, CameraModel) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenes/bench_workcell.toml"
        );
        let scene = workcell_scene::load_scene(path).expect("the benchmark scene loads");
        let mut sim = workcell_sim::Simulation::new(&scene);
        let tau = nalgebra::DVector::zeros(scene.robot.model.dof());
        sim.step(&tau).expect("zero torques are finite");
        (sim.snapshot(), CameraModel::from_scene(&scene.cameras[0]))
    }

    #[test]
    fn the_jittered_cast_only_recasts_where_it_matters() {
        let (snapshot, camera) = bench_cell();
        let [lx, ly] = jitter_limit(&camera);
        // Offsets up to the limit, from a hash of the pixel (no randomness needed).
        let draw = |v: usize, _: &[f64], offsets: &mut [[f64; 2]]| {
            for (u, offset) in offsets.iter_mut().enumerate() {
                let h = (u as u64 * 0x9e37_79b9 + v as u64 * 0x85eb_ca6b) % 1000;
                let s = (
                    h as f64 / 500.0 - 1.0,
                    ((h * 7) % 1000) as f64 / 500.0 - 1.0,
                );
                *offset = [s.0 * lx, s.1 * ly];
            }
        };
        let mut fast = Frame::default();
        let mut exact = Frame::default();
        for (frame, recast_everywhere) in [(&mut fast, false), (&mut exact, true)] {
            let pass = JitterPass {
                draw: &draw,
                recast_everywhere,
            };
            render_into(&camera, &snapshot, true, Some(pass), frame);
        }
        let n = fast.depth.len();
        let differ = (0..n)
            .filter(|&i| fast.depth[i] != exact.depth[i] || fast.hit[i] != exact.hit[i])
            .count();
        // Only rays that pass something thinner than a pixel between the pixel rays may
        // differ; the benchmark cell has nothing that thin.
        assert_eq!(differ, 0, "{differ} of {n} pixels differ");
        assert!(fast.labels().filter(Option::is_some).count() > 150_000);
    }
}
