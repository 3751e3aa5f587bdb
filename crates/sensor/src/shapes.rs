//! Scene shapes prepared in the camera's optical frame for ray casting.
//!
//! Every ray leaves the optical centre with direction d = (x, y, 1), so a hit at parameter t
//! lies at depth t. Each shape knows its image-space bounds and an exact intersection.

use nalgebra::{Matrix3, Point3, Vector3};
use workcell_model::Pose;
use workcell_scene::{PosedShape, Shape};

/// `r · d` for a ray d = (x, y, 1): every ray the renderer casts has z = 1.
#[inline(always)]
fn dot_ray(r: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    debug_assert!(d.z == 1.0);
    r.x * d.x + r.y * d.y + r.z
}

/// Rays closer than this to tangency count as misses (keeps roots well conditioned).
const EPS: f64 = 1e-12;

// One per shape per frame; boxing the large box variant would add an indirection to every
// ray test.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub(crate) enum Prepared {
    Sphere {
        centre: Vector3<f64>,
        radius: f64,
    },
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// A box: rotation from the camera frame into the box frame, the camera origin in the
    /// box frame, half extents, and the faces turned towards the camera as (axis, side ±1):
    /// a ray from the camera can only enter through those.
    Box {
        to_local: Matrix3<f64>,
        origin: Vector3<f64>,
        half: Vector3<f64>,
        facing: [Face; 3],
        facing_count: usize,
    },
    /// A cylinder along its local z.
    Cylinder {
        to_local: Matrix3<f64>,
        origin: Vector3<f64>,
        radius: f64,
        half_length: f64,
    },
}

/// A box face turned towards the camera, set up for the entry test of rays t·d.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Face {
    /// Rows of the rotation into the box frame: the face normal's axis, then the two axes
    /// across the face (so `row · d` is that component of the ray in the box frame).
    rows: [Vector3<f64>; 3],
    /// Which side of its axis the face is on (±1).
    side: f64,
    /// The face plane's offset from the camera along the axis: t = plane / (row₀ · d).
    plane: f64,
    /// The camera's coordinates across the face, and the face's half extents (with a hair of
    /// tolerance so rays through an edge are not lost between two faces).
    origin: [f64; 2],
    half: [f64; 2],
    /// 1 + 2·axis + (side > 0).
    code: u32,
}

/// The shape's bounding box in the camera frame.
pub(crate) struct Bounds {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

impl Prepared {
    /// `shape` in the frame of a camera at `camera` (optical frame in the world).
    pub(crate) fn new(shape: &PosedShape, camera: &Pose) -> Prepared {
        let in_camera = camera.inverse() * shape.pose;
        let rotation = *in_camera.rotation.matrix();
        let centre = in_camera.translation.vector;
        match shape.shape {
            Shape::Sphere { radius } => Prepared::Sphere { centre, radius },
            Shape::Capsule { a, b, radius } => Prepared::Capsule {
                a: (in_camera * a).coords,
                b: (in_camera * b).coords,
                radius,
            },
            Shape::Box { half_extents } => {
                let origin = -(rotation.transpose() * centre);
                let to_local = rotation.transpose();
                let row = |k: usize| to_local.row(k).transpose();
                let mut facing = [Face::default(); 3];
                let mut facing_count = 0;
                for axis in 0..3 {
                    if origin[axis].abs() > half_extents[axis] {
                        let side = origin[axis].signum();
                        let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
                        let tolerant = |h: f64| h * (1.0 + 1e-12) + 1e-12;
                        facing[facing_count] = Face {
                            rows: [row(axis), row(j), row(k)],
                            side,
                            plane: side * half_extents[axis] - origin[axis],
                            origin: [origin[j], origin[k]],
                            half: [tolerant(half_extents[j]), tolerant(half_extents[k])],
                            code: 1 + 2 * axis as u32 + u32::from(side > 0.0),
                        };
                        facing_count += 1;
                    }
                }
                Prepared::Box {
                    to_local,
                    origin,
                    half: half_extents,
                    facing,
                    facing_count,
                }
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => Prepared::Cylinder {
                to_local: rotation.transpose(),
                origin: -(rotation.transpose() * centre),
                radius,
                half_length,
            },
        }
    }

    pub(crate) fn bounds(&self) -> Bounds {
        let oriented = |to_local: &Matrix3<f64>, origin: &Vector3<f64>, half: Vector3<f64>| {
            // Centre and rotation back in the camera frame.
            let rotation = to_local.transpose();
            let centre = -(rotation * origin);
            let extent = rotation.abs() * half;
            Bounds {
                min: centre - extent,
                max: centre + extent,
            }
        };
        match *self {
            Prepared::Sphere { centre, radius } => Bounds {
                min: centre.add_scalar(-radius),
                max: centre.add_scalar(radius),
            },
            Prepared::Capsule { a, b, radius } => Bounds {
                min: a.inf(&b).add_scalar(-radius),
                max: a.sup(&b).add_scalar(radius),
            },
            Prepared::Box {
                to_local,
                origin,
                half,
                ..
            } => oriented(&to_local, &origin, half),
            Prepared::Cylinder {
                to_local,
                origin,
                radius,
                half_length,
            } => oriented(
                &to_local,
                &origin,
                Vector3::new(radius, radius, half_length),
            ),
        }
    }

    /// The smallest t > 0 at which the ray t·d enters the shape, and the face entered
    /// (1 + 2·axis + (side > 0) on a box; 0 for curved shapes or from inside a box).
    #[inline(always)]
    pub(crate) fn hit(&self, d: &Vector3<f64>) -> Option<(f64, u32)> {
        // Fields by reference: copying the variant out costs more than the test.
        match self {
            Prepared::Sphere { centre, radius } => ray_sphere(d, centre, *radius).map(|t| (t, 0)),
            Prepared::Capsule { a, b, radius } => ray_capsule(d, a, b, *radius).map(|t| (t, 0)),
            Prepared::Box {
                to_local,
                origin,
                half,
                facing,
                facing_count,
            } => {
                if *facing_count == 0 {
                    // The camera is inside: the ray leaves through the far side.
                    return ray_box(origin, &(to_local * d), half).map(|t| (t, 0));
                }
                ray_box_facing(d, &facing[..*facing_count])
            }
            Prepared::Cylinder {
                to_local,
                origin,
                radius,
                half_length,
            } => ray_cylinder(origin, &(to_local * d), *radius, *half_length).map(|t| (t, 0)),
        }
    }

    /// The outward unit normal (camera frame) at a surface point `p` (camera frame) on
    /// `face` (as [`Prepared::hit`] returned it).
    #[inline(always)]
    pub(crate) fn normal(&self, p: &Point3<f64>, face: u32) -> Vector3<f64> {
        if let (Prepared::Box { to_local, .. }, 1..) = (self, face) {
            let (axis, side) = (
                (face as usize - 1) / 2,
                if face.is_multiple_of(2) { 1.0 } else { -1.0 },
            );
            // Row `axis` of the rotation into the box frame is that axis in the camera frame.
            return Vector3::new(
                to_local[(axis, 0)],
                to_local[(axis, 1)],
                to_local[(axis, 2)],
            ) * side;
        }
        let n = match *self {
            Prepared::Sphere { centre, .. } => p.coords - centre,
            Prepared::Capsule { a, b, .. } => {
                let ab = b - a;
                let t = if ab.norm_squared() > EPS {
                    ((p.coords - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                p.coords - (a + ab * t)
            }
            Prepared::Box {
                to_local,
                origin,
                half,
                ..
            } => {
                // The face the point lies on: the axis where it is nearest its half extent.
                let local = to_local * p.coords + origin;
                let mut k = 0;
                let mut best = f64::INFINITY;
                for axis in 0..3 {
                    let gap = half[axis] - local[axis].abs();
                    if gap < best {
                        best = gap;
                        k = axis;
                    }
                }
                // Row k of the rotation into the box frame is the face axis in the camera frame.
                let sign = local[k].signum();
                return Vector3::new(to_local[(k, 0)], to_local[(k, 1)], to_local[(k, 2)]) * sign;
            }
            Prepared::Cylinder {
                to_local,
                origin,
                radius,
                half_length,
            } => {
                let local = to_local * p.coords + origin;
                let radial = (local.x * local.x + local.y * local.y).sqrt() / radius;
                let axial = local.z.abs() / half_length;
                let n = if axial > radial {
                    Vector3::new(0.0, 0.0, local.z.signum())
                } else {
                    Vector3::new(local.x, local.y, 0.0)
                };
                to_local.transpose() * n
            }
        };
        n.try_normalize(EPS).unwrap_or(-Vector3::z())
    }
}

/// Smallest positive root of a t² − 2 b t + c = 0 (rays from the origin).
#[inline]
fn entry(a: f64, b: f64, c: f64) -> Option<f64> {
    let disc = b * b - a * c;
    if disc < 0.0 || a < EPS {
        return None;
    }
    let s = disc.sqrt();
    let t0 = (b - s) / a;
    if t0 > 0.0 {
        Some(t0)
    } else if c < 0.0 {
        // The camera is inside: the ray meets the surface on its way out.
        Some((b + s) / a)
    } else {
        None
    }
}

#[inline(always)]
fn ray_sphere(d: &Vector3<f64>, centre: &Vector3<f64>, radius: f64) -> Option<f64> {
    entry(
        d.x * d.x + d.y * d.y + 1.0,
        dot_ray(centre, d),
        centre.dot(centre) - radius * radius,
    )
}

#[inline(always)]
fn ray_capsule(d: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, radius: f64) -> Option<f64> {
    let axis = b - a;
    let length2 = axis.dot(&axis);
    if length2 < EPS {
        return ray_sphere(d, a, radius);
    }
    // Infinite cylinder about the axis: components of the ray and of −a across the axis.
    let oa = -a;
    let d_along = d.dot(&axis);
    let o_along = oa.dot(&axis);
    let qa = length2 * d.dot(d) - d_along * d_along;
    let caps = || match (ray_sphere(d, a, radius), ray_sphere(d, b, radius)) {
        (Some(s), Some(t)) => Some(s.min(t)),
        (s, t) => s.or(t),
    };
    if qa <= EPS {
        return caps(); // along the axis: only the end caps can be met
    }
    let qb = length2 * oa.dot(d) - o_along * d_along;
    let qc = length2 * oa.dot(&oa) - o_along * o_along - radius * radius * length2;
    let disc = qb * qb - qa * qc;
    if disc < 0.0 {
        return None; // misses the infinite cylinder, which holds the capsule
    }
    let t = (-qb - disc.sqrt()) / qa;
    let along = o_along + t * d_along;
    // Entering the infinite cylinder beyond an end, the ray meets that end's cap first
    // (it must cross the cap's disc, inside the cap, to reach the rest).
    if along < 0.0 {
        ray_sphere(d, a, radius)
    } else if along > length2 {
        ray_sphere(d, b, radius)
    } else if t > 0.0 {
        Some(t)
    } else {
        caps() // the cylinder part is behind the camera or around it
    }
}

/// Entry through one of the faces turned towards the camera: the ray meets the face's plane
/// inside the face rectangle. Only one such face can be entered.
#[inline(always)]
fn ray_box_facing(d: &Vector3<f64>, facing: &[Face]) -> Option<(f64, u32)> {
    for face in facing {
        let along = dot_ray(&face.rows[0], d);
        if along * face.side >= 0.0 {
            continue; // moving away from this face's plane
        }
        let t = face.plane / along;
        let inside =
            |c: usize| (face.origin[c] + t * dot_ray(&face.rows[c + 1], d)).abs() <= face.half[c];
        if inside(0) && inside(1) {
            return Some((t, face.code));
        }
    }
    None
}

/// Slab test in the box frame for the ray origin + t·dir.
#[inline]
fn ray_box(origin: &Vector3<f64>, dir: &Vector3<f64>, half: &Vector3<f64>) -> Option<f64> {
    let mut t_near = f64::NEG_INFINITY;
    let mut t_far = f64::INFINITY;
    for k in 0..3 {
        let inv = 1.0 / dir[k];
        let t1 = (-half[k] - origin[k]) * inv;
        let t2 = (half[k] - origin[k]) * inv;
        let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        // NaN (ray parallel to a slab, origin on its plane) compares false and is skipped.
        if lo > t_near {
            t_near = lo;
        }
        if hi < t_far {
            t_far = hi;
        }
    }
    if t_near > t_far || t_far <= 0.0 {
        None
    } else if t_near > 0.0 {
        Some(t_near)
    } else {
        Some(t_far)
    }
}

#[inline]
fn ray_cylinder(
    origin: &Vector3<f64>,
    dir: &Vector3<f64>,
    radius: f64,
    half_length: f64,
) -> Option<f64> {
    let mut best = f64::INFINITY;
    // Side: x² + y² = r² with |z| <= h.
    let a = dir.x * dir.x + dir.y * dir.y;
    if a > EPS {
        let b = origin.x * dir.x + origin.y * dir.y;
        let c = origin.x * origin.x + origin.y * origin.y - radius * radius;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let s = disc.sqrt();
            for t in [(-b - s) / a, (-b + s) / a] {
                if t > 0.0 && (origin.z + t * dir.z).abs() <= half_length {
                    best = best.min(t);
                    break;
                }
            }
        }
    }
    // Caps: z = ±h with x² + y² <= r².
    if dir.z.abs() > EPS {
        for z in [-half_length, half_length] {
            let t = (z - origin.z) / dir.z;
            if t > 0.0 && t < best {
                let (x, y) = (origin.x + t * dir.x, origin.y + t * dir.y);
                if x * x + y * y <= radius * radius {
                    best = t;
                }
            }
        }
    }
    best.is_finite().then_some(best)
}
