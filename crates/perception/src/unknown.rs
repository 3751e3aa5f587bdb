//! What a camera cannot see of a supervised zone (docs/perception.md, "Unknown space").
//!
//! The zone's *footprint* is the set of pixels whose rays pass through the zone's sphere. A
//! footprint ray is *unknown* when nothing tells what lies along its stretch inside the
//! zone: the pixel gave no reading although its background did (blinded, too dark, dropped
//! out), or the first surface it met lies in front of the zone and is not the static
//! background (a person, an obstacle or the robot itself hides the zone behind it).

use nalgebra::{Point3, Vector3};
use workcell_sensor::{CameraModel, undistort};

/// Per sampled pixel of a frame, what the pipeline made of its reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PixelState {
    /// No reading where the background (or the lack of one) says a reading was possible;
    /// its range is the background's (0 when none is known).
    #[default]
    Blind,
    /// No reading, as the background predicts (the pixel never gives one).
    Silent,
    /// A reading on the static background (or behind it).
    Background,
    /// A reading on the robot.
    Robot,
    /// A reading of something in front of the background: an obstacle point.
    Foreground,
}

/// The sampled states of one frame: every `stride`-th pixel of every `stride`-th row, with
/// the range (m, along the ray) of each reading. An image is always of one camera.
#[derive(Debug, Clone, Default)]
pub struct SampledImage {
    pub stride: usize,
    pub columns: usize,
    pub rows: usize,
    pub states: Vec<PixelState>,
    pub ranges: Vec<f32>,
    /// The unit ray (optical frame) of every sampled pixel, when the image was made for its
    /// camera: each zone's footprint looks them up rather than normalising its rays again.
    directions: Vec<Vector3<f64>>,
}

impl SampledImage {
    /// An image of `camera` sampled every `stride` pixels, with its pixels' unit rays.
    pub fn new(camera: &CameraModel, stride: usize) -> Self {
        let (width, height) = (camera.width(), camera.height());
        let mut image = SampledImage::default();
        image.reset(width, height, stride);
        image.directions = (0..height)
            .step_by(stride)
            .flat_map(|v| (0..width).step_by(stride).map(move |u| (u, v)))
            .map(|(u, v)| camera.ray(u, v).normalize())
            .collect();
        image
    }

    /// Resets to a `width × height` image sampled every `stride` pixels (a different
    /// sampling forgets the unit rays).
    pub fn reset(&mut self, width: usize, height: usize, stride: usize) {
        let (columns, rows) = (width.div_ceil(stride), height.div_ceil(stride));
        if (columns, rows, stride) != (self.columns, self.rows, self.stride) {
            self.directions.clear();
        }
        self.stride = stride;
        self.columns = columns;
        self.rows = rows;
        let n = self.columns * self.rows;
        self.states.clear();
        self.states.resize(n, PixelState::Blind);
        self.ranges.clear();
        self.ranges.resize(n, 0.0);
    }

    /// The states and ranges alone, without the pixels' unit rays (a copy to hand on).
    pub fn without_rays(&self) -> SampledImage {
        SampledImage {
            stride: self.stride,
            columns: self.columns,
            rows: self.rows,
            states: self.states.clone(),
            ranges: self.ranges.clone(),
            directions: Vec::new(),
        }
    }

    /// Sets the state and range of the `k`-th sampled pixel (row-major).
    pub fn set_at(&mut self, k: usize, state: PixelState, range: f32) {
        self.states[k] = state;
        self.ranges[k] = range;
    }
}

/// Rays looked at per zone at most: a zone that covers much of the image is sampled more
/// sparsely than the frame's stride.
const MAX_FOOTPRINT_SAMPLES: usize = 4096;

/// What the camera leaves unknown of one zone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UnknownZone {
    /// Footprint rays looked at (outside the image included).
    pub footprint: usize,
    /// Of those, the unknown ones.
    pub unknown: usize,
}

impl UnknownZone {
    /// The unknown fraction of the footprint (1 for a zone the camera cannot look at).
    pub fn fraction(&self) -> f64 {
        if self.footprint == 0 {
            1.0
        } else {
            self.unknown as f64 / self.footprint as f64
        }
    }
}

/// The unknown part of the zone of radius `radius` around `centre`, from `image` through
/// `camera` (the believed model). With `stand_ins`, every unknown ray also gives a stand-in
/// obstacle point (the conservative policy): the point of its unknown stretch inside the
/// zone nearest the centre, as if that stretch were occupied (the gray area of Flacco et al.
/// applied to missing data). Rays in the robot's own shadow and rays outside the image count
/// as unknown but give no stand-in; a zone reaching behind the camera is wholly unknown.
/// With `stretches`, every ray that would give a stand-in also gives its whole unknown
/// stretch inside the zone (world points, from the camera's side), for fusion with other
/// cameras (docs/perception.md, "Several cameras").
pub fn unknown_zone(
    camera: &CameraModel,
    image: &SampledImage,
    centre: &Point3<f64>,
    radius: f64,
    mut stand_ins: Option<&mut Vec<Point3<f64>>>,
    mut stretches: Option<&mut Vec<[Point3<f64>; 2]>>,
) -> UnknownZone {
    let c = camera.pose.inverse_transform_point(centre);
    let origin = Point3::from(camera.pose.translation.vector);
    let (near, far) = (c.z - radius, c.z + radius);
    if near <= 1e-3 {
        // The zone reaches behind the camera's image plane: it cannot be seen as a whole.
        return UnknownZone {
            footprint: 1,
            unknown: 1,
        };
    }
    // The zone's extent in normalised image coordinates, then in pixels.
    let x_lo = ((c.x - radius) / near).min((c.x - radius) / far);
    let x_hi = ((c.x + radius) / near).max((c.x + radius) / far);
    let y_lo = ((c.y - radius) / near).min((c.y - radius) / far);
    let y_hi = ((c.y + radius) / near).max((c.y + radius) / far);
    let k = &camera.intrinsics;
    let corners = [(x_lo, y_lo), (x_lo, y_hi), (x_hi, y_lo), (x_hi, y_hi)];
    let (mut u_lo, mut u_hi, mut v_lo, mut v_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in corners {
        let (u, v) = workcell_sensor::distort(k, x, y);
        u_lo = u_lo.min(u);
        u_hi = u_hi.max(u);
        v_lo = v_lo.min(v);
        v_hi = v_hi.max(v);
    }
    let margin = 2.0 * image.stride as f64;
    let (u_lo, u_hi) = ((u_lo - margin).floor(), (u_hi + margin).ceil());
    let (v_lo, v_hi) = ((v_lo - margin).floor(), (v_hi + margin).ceil());
    let area = (u_hi - u_lo).max(1.0) * (v_hi - v_lo).max(1.0);
    let base = image.stride as f64;
    let step = base.max((area / MAX_FOOTPRINT_SAMPLES as f64).sqrt().ceil());
    // Sample on the frame's grid (multiples of the stride) so the states are at hand.
    let step = ((step / base).ceil() * base) as i64;
    let start = |lo: f64| ((lo / step as f64).floor() as i64) * step;
    let (w, h) = (camera.width() as i64, camera.height() as i64);
    let to_centre = c.coords;
    let c2 = to_centre.norm_squared() - radius * radius;
    let mut zone = UnknownZone::default();
    // Every sample is on the stride's grid: its place among the sampled pixels follows
    // from the counts of steps, without a division per sample.
    let (stride, columns) = (image.stride as i64, image.columns as i64);
    let mut v = start(v_lo);
    while v as f64 <= v_hi {
        let mut u = start(u_lo);
        let mut i = (v / stride) * columns + u / stride;
        while u as f64 <= u_hi {
            let inside = (0..w).contains(&u) && (0..h).contains(&v);
            let direction = if inside && !image.directions.is_empty() {
                image.directions[i as usize]
            } else if inside {
                camera.ray(u as usize, v as usize).normalize()
            } else {
                let (x, y) = undistort(k, u as f64, v as f64);
                Vector3::new(x, y, 1.0).normalize()
            };
            let b = direction.dot(&to_centre);
            let disc = b * b - c2;
            if disc >= 0.0 {
                let (entry, exit) = (b - disc.sqrt(), b + disc.sqrt());
                zone.footprint += 1;
                // The unknown stretch of the ray inside the zone, if any, and whether a
                // stand-in point goes there (not in the robot's own shadow, lest the arm
                // flee it).
                let unknown = if inside {
                    let i = i as usize;
                    let range = image.ranges[i] as f64;
                    match image.states[i] {
                        // Unknown up to the static background, if one is known beyond the
                        // zone's entry.
                        PixelState::Blind if range <= 0.0 => Some((exit, true)),
                        PixelState::Blind if range >= entry => Some((exit.min(range), true)),
                        PixelState::Blind | PixelState::Silent | PixelState::Background => None,
                        PixelState::Foreground if range < entry => Some((exit, true)),
                        PixelState::Robot if range < entry => Some((exit, false)),
                        PixelState::Foreground | PixelState::Robot => None,
                    }
                } else {
                    // Outside the field of view: unknown, but where to place the cameras is
                    // a question of the cell's layout, not of this frame (no stand-in).
                    Some((exit, false))
                };
                if let Some((end, stand_in)) = unknown {
                    zone.unknown += 1;
                    if let (Some(points), true) = (stand_ins.as_deref_mut(), stand_in) {
                        // The point of the unknown stretch nearest the zone's centre.
                        let t = b.clamp(entry.max(0.0), end.max(entry.max(0.0)));
                        let point = direction * t;
                        points.push(origin + camera.pose.rotation * point);
                    }
                    if let (Some(stretches), true) = (stretches.as_deref_mut(), stand_in) {
                        let (from, to) = (entry.max(0.0), end.max(entry.max(0.0)));
                        let world = |t: f64| origin + camera.pose.rotation * (direction * t);
                        stretches.push([world(from), world(to)]);
                    }
                }
            }
            u += step;
            i += step / stride;
        }
        v += step;
    }
    zone
}
