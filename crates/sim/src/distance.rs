//! Ground-truth distances between the robot's collision capsules and the parts of
//! obstacles and people, with the closest points.
//!
//! Distances are signed: negative values are penetration depths. Sphere and capsule parts
//! use the exact segment–point and segment–segment closest points; boxes and cylinders use
//! parry's GJK/EPA contact query between the capsule's core segment and the shape.

use nalgebra::{Point3, Vector3};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::{Cuboid, Cylinder, Segment, SegmentPointLocation};
use workcell_model::{BodyId, Pose, PosedCapsule};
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
    match *shape {
        Shape::Sphere { radius } => {
            let centre = pose * Point3::origin();
            let on_axis = closest_on_segment(&capsule.a, &capsule.b, &centre);
            spheres_apart(&on_axis, capsule.radius, &centre, radius)
        }
        Shape::Capsule { a, b, radius } => {
            let (a2, b2) = (pose * a, pose * b);
            let (p1, p2) = closest_between_segments(&capsule.a, &capsule.b, &a2, &b2);
            spheres_apart(&p1, capsule.radius, &p2, radius)
        }
        Shape::Box { half_extents } => {
            let cuboid = Cuboid::new(convert::vector(&half_extents));
            segment_convex_distance(capsule, &cuboid, &convert::pose(pose))
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let cylinder = Cylinder::new(half_length, radius);
            let engine_pose = convert::pose(&(pose * convert::cylinder_along_z()));
            segment_convex_distance(capsule, &cylinder, &engine_pose)
        }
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

fn closest_on_segment(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
    let d = b - a;
    let l2 = d.norm_squared();
    if l2 <= f64::EPSILON {
        return *a;
    }
    let t = ((p - a).dot(&d) / l2).clamp(0.0, 1.0);
    a + d * t
}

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
