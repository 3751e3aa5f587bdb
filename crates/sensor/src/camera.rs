//! The pinhole camera with radial distortion: projection, back-projection and the per-pixel
//! ray table the renderer casts.

use std::sync::{Arc, Mutex};

use nalgebra::{Point3, Vector3};
use workcell_model::Pose;
use workcell_scene::{Camera, Intrinsics};

/// A depth camera's geometry. Depth is the z coordinate in the optical frame
/// (x right, y down, z forward), not the range along the ray.
#[derive(Debug, Clone)]
pub struct CameraModel {
    pub intrinsics: Intrinsics,
    /// Pose of the optical frame in the world.
    pub pose: Pose,
    /// Valid depth range (m).
    pub range: (f64, f64),
    /// The pixels' rays, shared by every camera model of the same intrinsics.
    table: Arc<RayTable>,
}

/// What a camera's pixel rays are, a function of its intrinsics alone.
#[derive(Debug)]
struct RayTable {
    /// For every pixel centre (row-major), the undistorted normalised coordinates (x, y):
    /// the ray through the pixel is t · (x, y, 1), and t is the depth of the point it reaches.
    rays: Vec<[f64; 2]>,
    /// 1 / |(x, y, 1)| of every pixel ray.
    inverse_ray_lengths: Vec<f64>,
    /// |(x, y, 1)| of every pixel ray: a depth times it is the range along the ray.
    ray_lengths: Vec<f64>,
    /// Smallest and largest x of the rays in each column, and y in each row (for culling).
    column_x: Vec<(f64, f64)>,
    row_y: Vec<(f64, f64)>,
    /// Without distortion, the x of every column and the y of every row (rays are then
    /// separable); empty otherwise.
    column_centres: Vec<f64>,
    row_centres: Vec<f64>,
    /// Whether the column intervals grow with the column (then found by bisection).
    columns_monotone: bool,
    /// Whether the row intervals grow with the row.
    rows_monotone: bool,
}

/// Ray tables made so far, newest last: a run builds several camera models of each camera,
/// and a sweep's runs the same ones again.
static RAY_TABLES: Mutex<Vec<(Intrinsics, Arc<RayTable>)>> = Mutex::new(Vec::new());
/// Ray tables kept at most (a few megabytes each).
const RAY_TABLES_KEPT: usize = 8;

impl RayTable {
    /// The table of `intrinsics`: made once, then shared.
    fn of(intrinsics: &Intrinsics) -> Arc<RayTable> {
        // A table is only ever added whole, so a poisoned lock still holds sound ones.
        let mut kept = RAY_TABLES
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, table)) = kept.iter().find(|(k, _)| k == intrinsics) {
            return table.clone();
        }
        let table = Arc::new(RayTable::new(intrinsics));
        if kept.len() >= RAY_TABLES_KEPT {
            kept.remove(0);
        }
        kept.push((*intrinsics, table.clone()));
        table
    }

    fn new(intrinsics: &Intrinsics) -> Self {
        let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
        let mut rays = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                let (x, y) = undistort(intrinsics, u as f64, v as f64);
                rays.push([x, y]);
            }
        }
        let mut column_x = vec![(f64::INFINITY, f64::NEG_INFINITY); w];
        let mut row_y = vec![(f64::INFINITY, f64::NEG_INFINITY); h];
        for v in 0..h {
            for u in 0..w {
                let [x, y] = rays[v * w + u];
                column_x[u] = (column_x[u].0.min(x), column_x[u].1.max(x));
                row_y[v] = (row_y[v].0.min(y), row_y[v].1.max(y));
            }
        }
        let separable = intrinsics.distortion == [0.0; 3];
        let (column_centres, row_centres) = if separable {
            (
                column_x.iter().map(|c| c.0).collect(),
                row_y.iter().map(|r| r.0).collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let columns_monotone = column_x
            .windows(2)
            .all(|p| p[0].0 <= p[1].0 && p[0].1 <= p[1].1);
        let rows_monotone = row_y
            .windows(2)
            .all(|p| p[0].0 <= p[1].0 && p[0].1 <= p[1].1);
        let inverse_ray_lengths = rays
            .iter()
            .map(|[x, y]| 1.0 / (x * x + y * y + 1.0).sqrt())
            .collect();
        let ray_lengths = rays
            .iter()
            .map(|&[x, y]| Vector3::new(x, y, 1.0).norm())
            .collect();
        RayTable {
            rays,
            inverse_ray_lengths,
            ray_lengths,
            column_x,
            row_y,
            column_centres,
            row_centres,
            columns_monotone,
            rows_monotone,
        }
    }
}

impl CameraModel {
    /// A camera with the given intrinsics at `pose` (the optical frame in the world).
    pub fn new(intrinsics: Intrinsics, pose: Pose, range: (f64, f64)) -> Self {
        CameraModel {
            intrinsics,
            pose,
            range,
            table: RayTable::of(&intrinsics),
        }
    }

    /// The camera of a scene at its true pose.
    pub fn from_scene(camera: &Camera) -> Self {
        CameraModel::new(camera.intrinsics, camera.pose, camera.range)
    }

    /// The same camera at another pose (for instance the pose perception believes).
    pub fn with_pose(&self, pose: Pose) -> Self {
        CameraModel {
            pose,
            ..self.clone()
        }
    }

    pub fn width(&self) -> usize {
        self.intrinsics.width as usize
    }

    pub fn height(&self) -> usize {
        self.intrinsics.height as usize
    }

    /// The ray of pixel (u, v) in the optical frame, scaled so that its z is 1.
    pub fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        let [x, y] = self.table.rays[v * self.width() + u];
        Vector3::new(x, y, 1.0)
    }

    /// x and y of every pixel's ray, row-major (z is 1).
    pub(crate) fn rays(&self) -> &[[f64; 2]] {
        &self.table.rays
    }

    /// 1 / |ray| of every pixel of row `v`.
    pub(crate) fn inverse_ray_lengths(&self, v: usize) -> &[f64] {
        let w = self.width();
        &self.table.inverse_ray_lengths[v * w..(v + 1) * w]
    }

    /// |ray(u, v)|: a depth times it is the range along the ray.
    pub fn ray_length(&self, u: usize, v: usize) -> f64 {
        self.table.ray_lengths[v * self.width() + u]
    }

    /// 1 / |ray(u, v)|.
    pub(crate) fn inverse_ray_length(&self, u: usize, v: usize) -> f64 {
        self.table.inverse_ray_lengths[v * self.width() + u]
    }

    /// Image position (u, v) and depth of a world point; `None` behind the camera.
    pub fn project(&self, world: &Point3<f64>) -> Option<(f64, f64, f64)> {
        let p = self.pose.inverse_transform_point(world);
        if p.z <= 0.0 {
            return None;
        }
        let (u, v) = distort(&self.intrinsics, p.x / p.z, p.y / p.z);
        Some((u, v, p.z))
    }

    /// The pixel (column, row) nearest the image position of the world point `p`, and `p`'s
    /// depth, when `p` lies in front of the camera and projects into the image.
    pub fn pixel_of(&self, p: &Point3<f64>) -> Option<(usize, usize, f64)> {
        let (u, v, z) = self.project(p)?;
        let (u, v) = (u.round(), v.round());
        let inside =
            (0.0..self.width() as f64).contains(&u) && (0.0..self.height() as f64).contains(&v);
        inside.then_some((u as usize, v as usize, z))
    }

    /// The point in the optical frame seen at image position (u, v) with depth z.
    pub fn back_project_camera(&self, u: f64, v: f64, z: f64) -> Point3<f64> {
        let (x, y) = undistort(&self.intrinsics, u, v);
        Point3::new(x * z, y * z, z)
    }

    /// The world point seen at image position (u, v) with depth z.
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> Point3<f64> {
        self.pose * self.back_project_camera(u, v, z)
    }

    /// The world point seen at pixel (u, v) with depth z: [`CameraModel::back_project`] at
    /// the pixel's position, from the table of pixel rays (the same point, without undoing
    /// the distortion again).
    pub fn back_project_pixel(&self, u: usize, v: usize, z: f64) -> Point3<f64> {
        let [x, y] = self.table.rays[v * self.width() + u];
        self.pose * Point3::new(x * z, y * z, z)
    }

    /// Pixel columns whose rays can have normalised x within `[x_min, x_max]`.
    pub(crate) fn columns_covering(&self, x_min: f64, x_max: f64) -> std::ops::Range<usize> {
        if !self.table.column_centres.is_empty() {
            // Column u looks along x = (u − cx) / fx.
            let k = &self.intrinsics;
            return pixels_near(k.cx + k.fx * x_min, k.cx + k.fx * x_max, self.width());
        }
        if self.table.columns_monotone {
            monotone_covering(&self.table.column_x, x_min, x_max)
        } else {
            covering(&self.table.column_x, x_min, x_max)
        }
    }

    /// Without distortion: the columns whose rays have x at least a whole pixel inside
    /// `[x_min, x_max]` (empty with distortion).
    pub(crate) fn columns_within(&self, x_min: f64, x_max: f64) -> std::ops::Range<usize> {
        if self.table.column_centres.is_empty() {
            return 0..0;
        }
        let k = &self.intrinsics;
        let (lo, hi) = (k.cx + k.fx * x_min, k.cx + k.fx * x_max);
        if lo.is_nan() || hi.is_nan() {
            return 0..0;
        }
        let w = self.width() as f64;
        // Column u sits at u = cx + fx · x: from ⌈lo⌉ + 1 to ⌊hi⌋ − 1.
        let start = (-floor(-lo) + 1.0).clamp(0.0, w) as usize;
        let end = floor(hi).clamp(0.0, w) as usize;
        start..end.max(start)
    }

    /// The columns and rows whose pixel-centre rays have x within `[x_min, x_max]` and y
    /// within `[y_min, y_max]`, give or take a thousandth of a pixel (far more than any
    /// rounding, far less than a pixel); without distortion only, else `None`.
    pub(crate) fn pixels_within(
        &self,
        [x_min, x_max]: [f64; 2],
        [y_min, y_max]: [f64; 2],
    ) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
        if self.table.column_centres.is_empty() {
            return None;
        }
        const SLACK: f64 = 1e-3;
        let k = &self.intrinsics;
        let span = |lo: f64, hi: f64, n: usize| {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return 0..0;
            }
            // Pixel centres at integers: from ⌈lo⌉ to ⌊hi⌋.
            let n = n as f64;
            let start = (-floor(-(lo - SLACK))).clamp(0.0, n) as usize;
            let end = (floor(hi + SLACK) + 1.0).clamp(0.0, n) as usize;
            start..end.max(start)
        };
        Some((
            span(k.cx + k.fx * x_min, k.cx + k.fx * x_max, self.width()),
            span(k.cy + k.fy * y_min, k.cy + k.fy * y_max, self.height()),
        ))
    }

    /// Smallest and largest normalised y of the rays in row `v`.
    pub(crate) fn row_extent(&self, v: usize) -> (f64, f64) {
        self.table.row_y[v]
    }

    /// Without distortion: the normalised x of every column and y of every row.
    pub(crate) fn separable_rays(&self) -> Option<(&[f64], &[f64])> {
        (!self.table.column_centres.is_empty())
            .then_some((&self.table.column_centres, &self.table.row_centres))
    }

    /// Pixel rows whose rays can have normalised y within `[y_min, y_max]`.
    pub(crate) fn rows_covering(&self, y_min: f64, y_max: f64) -> std::ops::Range<usize> {
        if !self.table.row_centres.is_empty() {
            // Row v looks along y = (v − cy) / fy.
            let k = &self.intrinsics;
            return pixels_near(k.cy + k.fy * y_min, k.cy + k.fy * y_max, self.height());
        }
        if self.table.rows_monotone {
            monotone_covering(&self.table.row_y, y_min, y_max)
        } else {
            covering(&self.table.row_y, y_min, y_max)
        }
    }
}

/// The pixels (of `n` in a row or column, centres at 0, 1, …) from ⌊lo⌋ to ⌊hi⌋ + 1: one
/// more each side of those whose centres lie in `[lo, hi]`, against rounding.
#[inline]
fn pixels_near(lo: f64, hi: f64, n: usize) -> std::ops::Range<usize> {
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return 0..0;
    }
    let n = n as f64;
    let start = floor(lo).clamp(0.0, n) as usize;
    let end = (floor(hi) + 2.0).clamp(0.0, n) as usize;
    start..end.max(start)
}

/// ⌊x⌋ for a number x (not NaN), exact for |x| < 2⁶³ and, beyond, some number at least as
/// far out (which the callers clamp to the image): without SSE4.1 (the baseline x86-64),
/// `f64::floor` is a library call, too slow for the per-primitive culling.
#[inline(always)]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// [`covering`] for intervals whose ends both grow with the index, by bisection (the same
/// range: the intervals that meet `[lo, hi]` are then consecutive).
fn monotone_covering(intervals: &[(f64, f64)], lo: f64, hi: f64) -> std::ops::Range<usize> {
    if lo.is_nan() || hi.is_nan() {
        return 0..0;
    }
    let start = intervals.partition_point(|c| c.1 < lo);
    let end = intervals.partition_point(|c| c.0 <= hi);
    start..end.max(start)
}

/// From the first to one past the last index whose interval meets `[lo, hi]`.
fn covering(intervals: &[(f64, f64)], lo: f64, hi: f64) -> std::ops::Range<usize> {
    let meets = |&(min, max): &(f64, f64)| max >= lo && min <= hi;
    match intervals.iter().position(meets) {
        Some(start) => start..intervals.iter().rposition(meets).map_or(start, |e| e + 1),
        None => 0..0,
    }
}

/// Normalised (undistorted) coordinates → pixel, with radial distortion k₁, k₂, k₃.
pub fn distort(k: &Intrinsics, x: f64, y: f64) -> (f64, f64) {
    let r2 = x * x + y * y;
    let [k1, k2, k3] = k.distortion;
    let s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    (k.fx * x * s + k.cx, k.fy * y * s + k.cy)
}

/// Pixel → normalised (undistorted) coordinates, inverting the radial model by fixed-point
/// iteration (exact without distortion).
pub fn undistort(k: &Intrinsics, u: f64, v: f64) -> (f64, f64) {
    let (xd, yd) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
    if k.distortion == [0.0; 3] {
        return (xd, yd);
    }
    let [k1, k2, k3] = k.distortion;
    let (mut x, mut y) = (xd, yd);
    for _ in 0..20 {
        let r2 = x * x + y * y;
        let s = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let (nx, ny) = (xd / s, yd / s);
        let done = (nx - x).abs() < 1e-15 && (ny - y).abs() < 1e-15;
        (x, y) = (nx, ny);
        if done {
            break;
        }
    }
    (x, y)
}
