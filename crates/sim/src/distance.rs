//! Ground-truth distances between the robot's collision capsules (or, with
//! `robot.collision = "convex"`, the convex hulls of its boxes, cylinders and meshes) and the
//! parts of obstacles and people, with the closest points.
//!
//! Distances are signed: negative values are penetration depths. Sphere and capsule parts
//! use the exact segment–point and segment–segment closest points; a box whose core segment
//! stays outside it, a closed form (piecewise quadratic along the segment). Cylinders, and
//! boxes the core segment touches or enters, use parry's GJK/EPA contact query between the
//! core segment and the shape.

use nalgebra::{Point3, Vector3};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::{
    Ball, Capsule as ParryCapsule, ConvexPolyhedron, Cuboid, Cylinder, Segment,
    SegmentPointLocation,
};
use workcell_model::{BodyId, Pose, PosedCapsule, closest_on_segment};
use workcell_scene::{ObjectId, Shape};

use crate::convert;

/// The distance between one robot capsule and one part of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// Index of the capsule in `Model::capsules()`.
    pub capsule: usize,
    /// The robot body carrying the capsule.
    pub body: BodyId,
    /// The obstacle or person part.
    pub object: ObjectId,
    /// Index of the part within an obstacle (0 for people, whose part is in `object`).
    pub part: usize,
    /// Signed distance in metres (negative when the shapes overlap).
    pub distance: f64,
    /// Closest point on the robot capsule (deepest point when overlapping).
    pub on_robot: Point3<f64>,
    /// Closest point on the object part.
    pub on_object: Point3<f64>,
}

/// Every robot-capsule × object-part distance of one tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Distances {
    pub pairs: Vec<PairDistance>,
}

impl Distances {
    /// The closest pair overall.
    pub fn minimum(&self) -> Option<&PairDistance> {
        self.closest(|_| true)
    }

    /// The closest pair among those `filter` accepts.
    pub fn closest(&self, filter: impl Fn(&PairDistance) -> bool) -> Option<&PairDistance> {
        self.pairs
            .iter()
            .filter(|p| filter(p))
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }
}

/// Signed distance and closest points between a capsule and a posed shape.
pub fn capsule_shape_distance(
    capsule: &PosedCapsule,
    shape: &Shape,
    pose: &Pose,
) -> (f64, Point3<f64>, Point3<f64>) {
    PosedPart::new(shape, pose).distance(capsule)
}

/// A shape posed once for the distances of many capsules.
pub(crate) enum PosedPart {
    Sphere {
        centre: Point3<f64>,
        radius: f64,
    },
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    Box {
        half_extents: Vector3<f64>,
        pose: Pose,
        to_box: Pose,
    },
    Cylinder {
        cylinder: Cylinder,
        pose: rapier3d_f64::math::Pose,
    },
}

impl PosedPart {
    pub(crate) fn new(shape: &Shape, pose: &Pose) -> PosedPart {
        match *shape {
            Shape::Sphere { radius } => PosedPart::Sphere {
                centre: pose * Point3::origin(),
                radius,
            },
            Shape::Capsule { a, b, radius } => PosedPart::Capsule {
                a: pose * a,
                b: pose * b,
                radius,
            },
            Shape::Box { half_extents } => PosedPart::Box {
                half_extents,
                pose: *pose,
                to_box: pose.inverse(),
            },
            Shape::Cylinder {
                radius,
                half_length,
            } => PosedPart::Cylinder {
                cylinder: Cylinder::new(half_length, radius),
                pose: convert::pose(&(pose * convert::cylinder_along_z())),
            },
        }
    }

    /// Signed distance from `capsule`, and the closest points on the capsule and the part.
    pub(crate) fn distance(&self, capsule: &PosedCapsule) -> (f64, Point3<f64>, Point3<f64>) {
        match self {
            PosedPart::Sphere { centre, radius } => {
                let on_axis = closest_on_segment(centre, &capsule.a, &capsule.b);
                spheres_apart(&on_axis, capsule.radius, centre, *radius)
            }
            PosedPart::Capsule { a, b, radius } => {
                let (p1, p2) = closest_between_segments(&capsule.a, &capsule.b, a, b);
                spheres_apart(&p1, capsule.radius, &p2, *radius)
            }
            PosedPart::Box {
                half_extents,
                pose,
                to_box,
            } => {
                // Apart: in closed form. Touching or overlapping: the engine's penetration
                // query.
                if let Some(apart) = capsule_box_apart(capsule, half_extents, pose, to_box) {
                    return apart;
                }
                let cuboid = Cuboid::new(convert::vector(half_extents));
                segment_convex_distance(capsule, &cuboid, &convert::pose(pose))
            }
            PosedPart::Cylinder { cylinder, pose } => {
                segment_convex_distance(capsule, cylinder, pose)
            }
        }
    }
}

impl PosedPart {
    /// Signed distance from a convex hull of the robot posed at `pose`, and the closest
    /// points on the hull and on the part (the deepest ones when they overlap).
    pub(crate) fn hull_distance(
        &self,
        hull: &ConvexPolyhedron,
        pose: &Pose,
    ) -> (f64, Point3<f64>, Point3<f64>) {
        let hull_pose = convert::pose(pose);
        let identity = rapier3d_f64::math::Pose::IDENTITY;
        let contact = match self {
            PosedPart::Sphere { centre, radius } => query::contact(
                &hull_pose,
                hull,
                &convert::pose(&Pose::translation(centre.x, centre.y, centre.z)),
                &Ball::new(*radius),
                UNBOUNDED,
            ),
            PosedPart::Capsule { a, b, radius } => query::contact(
                &hull_pose,
                hull,
                &identity,
                &ParryCapsule::new(convert::point(a), convert::point(b), *radius),
                UNBOUNDED,
            ),
            PosedPart::Box {
                half_extents, pose, ..
            } => query::contact(
                &hull_pose,
                hull,
                &convert::pose(pose),
                &Cuboid::new(convert::vector(half_extents)),
                UNBOUNDED,
            ),
            PosedPart::Cylinder { cylinder, pose } => {
                query::contact(&hull_pose, hull, pose, cylinder, UNBOUNDED)
            }
        };
        let contact = contact
            .expect("convex shapes are supported")
            .expect("the prediction distance covers any cell");
        (
            contact.dist,
            convert::to_point(contact.point1),
            convert::to_point(contact.point2),
        )
    }
}

/// Two balls (centre, radius) apart: signed gap and the facing surface points.
fn spheres_apart(
    c1: &Point3<f64>,
    r1: f64,
    c2: &Point3<f64>,
    r2: f64,
) -> (f64, Point3<f64>, Point3<f64>) {
    let d = c2 - c1;
    let length = d.norm();
    // Coincident centres: any direction is a closest direction; take +z.
    let n = if length > 1e-12 {
        d / length
    } else {
        Vector3::z()
    };
    (length - r1 - r2, c1 + n * r1, c2 - n * r2)
}

/// The closest points between two segments, by the engine's segment–segment query (the
/// ground truth keeps the physics engine's own arithmetic).
fn closest_between_segments(
    a1: &Point3<f64>,
    b1: &Point3<f64>,
    a2: &Point3<f64>,
    b2: &Point3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    let (ea1, eb1, ea2, eb2) = (
        convert::point(a1),
        convert::point(b1),
        convert::point(a2),
        convert::point(b2),
    );
    let (l1, l2) = query::details::closest_points_segment_segment_with_locations_nD(
        (&ea1, &eb1),
        (&ea2, &eb2),
    );
    let at = |location: SegmentPointLocation, a: &Point3<f64>, b: &Point3<f64>| match location {
        SegmentPointLocation::OnVertex(0) => *a,
        SegmentPointLocation::OnVertex(_) => *b,
        SegmentPointLocation::OnEdge([wa, wb]) => Point3::from(a.coords * wa + b.coords * wb),
    };
    (at(l1, a1, b1), at(l2, a2, b2))
}

/// A capsule and a box whose core segment stays outside the box: signed distance and
/// closest points, exactly; `None` when the segment touches or enters the box.
///
/// In the box's frame the squared distance from the segment point a + t·d to the box is
/// Σᵢ max(|aᵢ + t·dᵢ| − hᵢ, 0)², convex in t and quadratic between the (at most six) values
/// of t where a coordinate crosses a face plane. Its minimum is the smallest of the
/// per-piece minima.
fn capsule_box_apart(
    capsule: &PosedCapsule,
    half: &Vector3<f64>,
    pose: &Pose,
    to_box: &Pose,
) -> Option<(f64, Point3<f64>, Point3<f64>)> {
    let a = (to_box * capsule.a).coords;
    let d = (to_box * capsule.b).coords - a;
    // The segment's ends (t = 0 first) and where it crosses a face plane.
    let mut cuts = [0.0f64; 8];
    let mut count = 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for plane in [-half[i], half[i]] {
                let t = (plane - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    cuts[count] = t;
                    count += 1;
                }
            }
        }
    }
    cuts[count] = 1.0;
    count += 1;
    let cuts = &mut cuts[..count];
    cuts.sort_unstable_by(f64::total_cmp);
    // Squared distance at t.
    let gap2 = |t: f64| {
        (0..3)
            .map(|i| {
                let excess = (a[i] + t * d[i]).abs() - half[i];
                if excess > 0.0 { excess * excess } else { 0.0 }
            })
            .sum::<f64>()
    };
    let (mut best_t, mut best) = (0.0, gap2(0.0));
    for piece in cuts.windows(2) {
        let (t0, t1) = (piece[0], piece[1]);
        // The coordinates outside the box on this piece (their side is that of its middle)
        // make the quadratic Σ (aᵢ − sᵢhᵢ + t·dᵢ)²: minimum at t = −Σ eᵢdᵢ / Σ dᵢ².
        let middle = 0.5 * (t0 + t1);
        let (mut dd, mut ed) = (0.0, 0.0);
        for i in 0..3 {
            let x = a[i] + middle * d[i];
            if x.abs() > half[i] {
                let e = a[i] - half[i].copysign(x);
                dd += d[i] * d[i];
                ed += e * d[i];
            }
        }
        let t = if dd > 0.0 {
            (-ed / dd).clamp(t0, t1)
        } else {
            t1
        };
        for t in [t, t1] {
            let g = gap2(t);
            if g < best {
                (best_t, best) = (t, g);
            }
        }
    }
    // Apart by clearly more than rounding: the closed form holds.
    if best <= 1e-18 {
        return None;
    }
    let on_core = a + d * best_t;
    let on_box = Vector3::new(
        on_core.x.clamp(-half.x, half.x),
        on_core.y.clamp(-half.y, half.y),
        on_core.z.clamp(-half.z, half.z),
    );
    let gap = best.sqrt();
    let towards = (on_box - on_core) / gap;
    let on_robot = on_core + towards * capsule.radius;
    Some((
        gap - capsule.radius,
        pose * Point3::from(on_robot),
        pose * Point3::from(on_box),
    ))
}

/// Far enough to always get the closest points back from the contact query.
const UNBOUNDED: f64 = 1.0e6;

fn segment_convex_distance(
    capsule: &PosedCapsule,
    shape: &dyn rapier3d_f64::parry::shape::Shape,
    pose: &rapier3d_f64::math::Pose,
) -> (f64, Point3<f64>, Point3<f64>) {
    let segment = Segment::new(convert::point(&capsule.a), convert::point(&capsule.b));
    let identity = rapier3d_f64::math::Pose::IDENTITY;
    let contact = query::contact(&identity, &segment, pose, shape, UNBOUNDED)
        .expect("segment against box or cylinder is supported")
        .expect("the prediction distance covers any cell");
    let normal = convert::to_vector(contact.normal1);
    let on_core = convert::to_point(contact.point1);
    (
        contact.dist - capsule.radius,
        on_core + normal * capsule.radius,
        convert::to_point(contact.point2),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The closed form against the engine's GJK/EPA query on random boxes and capsules:
    /// the same signed distance wherever the core segment stays outside the box, closest
    /// points that are on their shapes and that distance apart, and the engine's answer
    /// itself where the segment touches or enters the box.
    #[test]
    fn the_closed_form_capsule_box_distance_matches_the_engine() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let (mut apart, mut overlapping) = (0, 0);
        for k in 0..4000 {
            let half = Vector3::new(r(0.01, 0.5), r(0.01, 0.5), r(0.01, 0.5));
            let rotation = Rotation3::from_euler_angles(r(-3.2, 3.2), r(-1.6, 1.6), r(-3.2, 3.2));
            let pose = Pose::from_parts(
                Translation3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(0.0, 1.0)),
                rotation,
            );
            let centre = pose.translation.vector;
            // Around the box, from touching to well away; every tenth segment is axis-aligned
            // with the box (parallel to faces: a line of closest points).
            let a = Point3::from(centre + Vector3::new(r(-0.8, 0.8), r(-0.8, 0.8), r(-0.8, 0.8)));
            let direction = if k % 10 == 0 {
                pose.rotation * (Vector3::x() * r(-0.6, 0.6))
            } else {
                Vector3::new(r(-0.6, 0.6), r(-0.6, 0.6), r(-0.6, 0.6))
            };
            let capsule = PosedCapsule {
                body: BodyId(1),
                a,
                b: a + direction,
                radius: r(0.0, 0.1),
            };
            let shape = Shape::Box { half_extents: half };
            let (d, on_robot, on_box) = capsule_shape_distance(&capsule, &shape, &pose);
            let cuboid = Cuboid::new(convert::vector(&half));
            let (engine, _, _) = segment_convex_distance(&capsule, &cuboid, &convert::pose(&pose));
            if capsule_box_apart(&capsule, &half, &pose, &pose.inverse()).is_none() {
                overlapping += 1;
                assert_eq!(d, engine, "case {k}: the engine answers when touching");
                continue;
            }
            apart += 1;
            assert!(
                (d - engine).abs() < 1e-9,
                "case {k}: {d} against the engine's {engine}"
            );
            // The box point is on the box; the robot point is on the capsule's surface;
            // they are the distance apart.
            let local = pose.inverse() * on_box;
            for i in 0..3 {
                assert!(local[i].abs() <= half[i] + 1e-12, "case {k}: off the box");
            }
            assert!(
                ((on_box - on_robot).norm() - d.abs()).abs() < 1e-9,
                "case {k}: points"
            );
            let core = closest_on_segment(&on_robot, &capsule.a, &capsule.b);
            assert!(
                ((on_robot - core).norm() - capsule.radius).abs() < 1e-9,
                "case {k}: surface"
            );
        }
        assert!(
            apart > 3000 && overlapping > 50,
            "{apart} apart, {overlapping} overlapping"
        );
    }
}
