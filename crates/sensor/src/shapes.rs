//! Scene shapes prepared in the camera's optical frame for ray casting.
//!
//! Every ray leaves the optical centre with direction d = (x, y, 1), so a hit at parameter t
//! lies at depth t. Each primitive knows an exact intersection and a silhouette: a region of
//! the normalised image plane that holds every ray able to hit it, from which the renderer
//! takes, row by row, the pixels worth testing.

use nalgebra::{Matrix3, Point3, Vector3};
use workcell_model::Pose;
use workcell_scene::{PosedShape, Shape};

use crate::mesh_tree::MeshView;

/// `r · d` for a ray d = (x, y, 1): every ray the renderer casts has z = 1.
#[inline(always)]
fn dot_ray(r: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    debug_assert!(d.z == 1.0);
    r.x * d.x + r.y * d.y + r.z
}

/// Rays closer than this to tangency count as misses (keeps roots well conditioned).
const EPS: f64 = 1e-12;

/// Face polygons are clipped to z ≥ this (m) before projection.
pub(crate) const NEAR_CLIP: f64 = 1e-6;

/// One ray-castable primitive in the camera frame. A box becomes the faces it turns towards
/// the camera (a ray from outside enters through exactly one of them), so that each face
/// can be cast on its own, with its own silhouette.
#[derive(Debug, Clone, PartialEq)]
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
    Face(Face),
    /// A box around the camera: rays leave through its far side. Rotation from the camera
    /// frame into the box frame, the camera origin in the box frame, half extents.
    Enclosing {
        to_local: Matrix3<f64>,
        origin: Vector3<f64>,
        half: Vector3<f64>,
    },
    /// A cylinder along its local z.
    Cylinder {
        to_local: Matrix3<f64>,
        origin: Vector3<f64>,
        radius: f64,
        half_length: f64,
    },
    /// One triangle of a mesh, turned towards the camera.
    Triangle(Triangle),
    /// A mesh too large for a primitive per triangle, cast through its tree.
    Mesh(MeshView),
}

/// A mesh triangle in the camera frame, set up for the ray test of Möller and Trumbore from
/// the camera's origin. For a ray d its determinant and the barycentric numerators are dot
/// products with d, kept as three vectors, so that along a row of rays (y fixed) each is
/// linear in x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Triangle {
    corners: [Vector3<f64>; 3],
    /// Unit normal, facing the camera.
    normal: Vector3<f64>,
    /// With edges e₁ = b − a, e₂ = c − a and s = −a: the determinant e₁ · (d × e₂) = d ·
    /// (e₂ × e₁), the first barycentric numerator s · (d × e₂) = d · (e₂ × s) and the second
    /// d · (s × e₁).
    determinant: Vector3<f64>,
    first: Vector3<f64>,
    second: Vector3<f64>,
    /// e₂ · (s × e₁): the hit's depth times the determinant.
    depth_numerator: f64,
}

impl Triangle {
    /// The triangle (a, b, c), counter-clockwise seen from outside, if the camera sees its
    /// outer side (a closed mesh's far side is hidden behind its near side).
    pub(crate) fn facing_camera(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> Option<Self> {
        let (e1, e2) = (b - a, c - a);
        let normal = e1.cross(&e2).try_normalize(EPS)?;
        if normal.dot(&a) >= 0.0 {
            return None;
        }
        let s = -a;
        let second = s.cross(&e1);
        Some(Triangle {
            corners: [a, b, c],
            normal,
            determinant: e2.cross(&e1),
            first: e2.cross(&s),
            second,
            depth_numerator: e2.dot(&second),
        })
    }

    /// Where the ray t·d meets the triangle (edges included, with a hair of tolerance so
    /// that no ray slips between two triangles that share an edge).
    #[inline(always)]
    fn hit(&self, d: &Vector3<f64>) -> Option<f64> {
        let t = self.row(d.y).depth(d.x);
        t.is_finite().then_some(t)
    }

    /// The test along the row of rays at height y.
    #[inline(always)]
    pub(crate) fn row(&self, y: f64) -> TriangleRow {
        let linear = |r: &Vector3<f64>| [r.x, r.y * y + r.z];
        TriangleRow {
            determinant: linear(&self.determinant),
            first: linear(&self.first),
            second: linear(&self.second),
            depth_numerator: self.depth_numerator,
        }
    }
}

/// A triangle's test along one row of rays: determinant and barycentric numerators linear
/// in x.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TriangleRow {
    determinant: [f64; 2],
    first: [f64; 2],
    second: [f64; 2],
    depth_numerator: f64,
}

impl TriangleRow {
    /// The depth where the ray (x, y, 1) meets the triangle, or +∞ on a miss. Branch-free,
    /// so that a row of pixels vectorises.
    #[inline(always)]
    pub(crate) fn depth(&self, x: f64) -> f64 {
        let at = |form: &[f64; 2]| form[0] * x + form[1];
        let determinant = at(&self.determinant);
        let inverse = 1.0 / determinant;
        let (u, v) = (at(&self.first) * inverse, at(&self.second) * inverse);
        let t = self.depth_numerator * inverse;
        let tolerance = 1e-9;
        // `&` rather than `&&`: no branches; NaN fails every comparison.
        let inside = (determinant.abs() >= EPS)
            & (u >= -tolerance)
            & (v >= -tolerance)
            & (u + v <= 1.0 + tolerance)
            & (t > 0.0);
        if inside { t } else { f64::INFINITY }
    }
}

/// A box face turned towards the camera, set up for the entry test of rays t·d.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// Outward unit normal in the camera frame.
    normal: Vector3<f64>,
    /// Corners in the camera frame, in order around the face.
    corners: [Vector3<f64>; 4],
}

/// The shape's bounding box in the camera frame.
pub(crate) struct Bounds {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
}

/// A region of the normalised image plane (x, y) that contains every ray able to hit a
/// primitive.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Silhouette {
    /// Nothing tighter than the primitive's bounding rectangle.
    Rectangle,
    /// {(x, y) : [x y 1] M [x y 1]ᵀ ≥ 0} where M₀₀ < 0, so that every row holds one interval
    /// (the rays that meet a sphere, or the infinite cylinder around a capsule).
    Conic(Matrix3<f64>),
    /// A convex polygon (vertices in order).
    Polygon(ProjectedPolygon),
}

/// The vertices of a flat face or triangle projected onto the image plane, in order: at
/// most five (a quadrilateral cut by the near clipping plane), held inline so that a mesh's
/// thousands of triangles allocate nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ProjectedPolygon {
    vertices: [[f64; 2]; 5],
    len: usize,
}

impl ProjectedPolygon {
    /// A triangle whose corners, all in front of the near clipping plane, project to
    /// `corners` (as [`Prepared::silhouette`] would find them).
    pub(crate) fn triangle(corners: [[f64; 2]; 3]) -> Self {
        let mut polygon = ProjectedPolygon {
            vertices: [[0.0; 2]; 5],
            len: 0,
        };
        corners.into_iter().for_each(|corner| polygon.push(corner));
        polygon
    }

    fn push(&mut self, vertex: [f64; 2]) {
        self.vertices[self.len] = vertex;
        self.len += 1;
    }

    fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices[..self.len]
    }
}

impl Prepared {
    /// The primitives of `shape` seen from a camera at `camera` (optical frame in the
    /// world), appended to `out`.
    pub(crate) fn push_all(shape: &PosedShape, camera: &Pose, out: &mut Vec<Prepared>) {
        let in_camera = camera.inverse() * shape.pose;
        let rotation = *in_camera.rotation.matrix();
        let centre = in_camera.translation.vector;
        match shape.shape {
            Shape::Sphere { radius } => out.push(Prepared::Sphere { centre, radius }),
            Shape::Capsule { a, b, radius } => out.push(Prepared::Capsule {
                a: (in_camera * a).coords,
                b: (in_camera * b).coords,
                radius,
            }),
            Shape::Box { half_extents } => {
                let to_local = rotation.transpose();
                let origin = -(to_local * centre);
                let row = |k: usize| to_local.row(k).transpose();
                let before = out.len();
                for axis in 0..3 {
                    if origin[axis].abs() <= half_extents[axis] {
                        continue;
                    }
                    let side = origin[axis].signum();
                    let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
                    let tolerant = |h: f64| h * (1.0 + 1e-12) + 1e-12;
                    let face_centre = centre + row(axis) * (side * half_extents[axis]);
                    let (across_j, across_k) = (row(j) * half_extents[j], row(k) * half_extents[k]);
                    out.push(Prepared::Face(Face {
                        rows: [row(axis), row(j), row(k)],
                        side,
                        plane: side * half_extents[axis] - origin[axis],
                        origin: [origin[j], origin[k]],
                        half: [tolerant(half_extents[j]), tolerant(half_extents[k])],
                        normal: row(axis) * side,
                        corners: [
                            face_centre - across_j - across_k,
                            face_centre + across_j - across_k,
                            face_centre + across_j + across_k,
                            face_centre - across_j + across_k,
                        ],
                    }));
                }
                if out.len() == before {
                    out.push(Prepared::Enclosing {
                        to_local,
                        origin,
                        half: half_extents,
                    });
                }
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => out.push(Prepared::Cylinder {
                to_local: rotation.transpose(),
                origin: -(rotation.transpose() * centre),
                radius,
                half_length,
            }),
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
        match self {
            Prepared::Sphere { centre, radius } => Bounds {
                min: centre.add_scalar(-radius),
                max: centre.add_scalar(*radius),
            },
            Prepared::Capsule { a, b, radius } => Bounds {
                min: a.inf(b).add_scalar(-radius),
                max: a.sup(b).add_scalar(*radius),
            },
            Prepared::Face(face) => {
                let [c0, c1, c2, c3] = &face.corners;
                Bounds {
                    min: c0.inf(c1).inf(&c2.inf(c3)),
                    max: c0.sup(c1).sup(&c2.sup(c3)),
                }
            }
            Prepared::Triangle(triangle) => {
                let [a, b, c] = &triangle.corners;
                Bounds {
                    min: a.inf(b).inf(c),
                    max: a.sup(b).sup(c),
                }
            }
            Prepared::Enclosing {
                to_local,
                origin,
                half,
            } => oriented(to_local, origin, *half),
            Prepared::Cylinder {
                to_local,
                origin,
                radius,
                half_length,
            } => oriented(
                to_local,
                origin,
                Vector3::new(*radius, *radius, *half_length),
            ),
            Prepared::Mesh(view) => {
                let (min, max) = view.bounds();
                Bounds { min, max }
            }
        }
    }

    /// A region of the normalised image plane holding every ray that can hit this.
    pub(crate) fn silhouette(&self) -> Silhouette {
        match self {
            // The ray t·d meets the sphere iff (c·d)² − |d|²(|c|² − r²) ≥ 0.
            Prepared::Sphere { centre, radius } => {
                let k = centre.norm_squared() - radius * radius;
                conic(centre * centre.transpose() - Matrix3::identity() * k)
            }
            // Any ray that meets the capsule meets the infinite cylinder around its axis:
            // qb² − qa·qc ≥ 0 with the quantities of `CapsuleRow`, a quadratic form in d.
            Prepared::Capsule { a, b, radius } => {
                let axis = b - a;
                let length2 = axis.norm_squared();
                if length2 < EPS {
                    let k = a.norm_squared() - radius * radius;
                    return conic(a * a.transpose() - Matrix3::identity() * k);
                }
                let oa = -a;
                let o_along = oa.dot(&axis);
                let g = oa * length2 - axis * o_along;
                let qc =
                    length2 * oa.norm_squared() - o_along * o_along - radius * radius * length2;
                let across = Matrix3::identity() * length2 - axis * axis.transpose();
                conic(g * g.transpose() - across * qc)
            }
            Prepared::Face(face) => projected_polygon(&face.corners),
            Prepared::Triangle(triangle) => projected_polygon(&triangle.corners),
            Prepared::Enclosing { .. } | Prepared::Cylinder { .. } | Prepared::Mesh(_) => {
                Silhouette::Rectangle
            }
        }
    }

    /// The smallest t > 0 at which the ray t·d enters the primitive.
    #[inline(always)]
    pub(crate) fn hit(&self, d: &Vector3<f64>) -> Option<f64> {
        // Fields by reference: copying the variant out costs more than the test.
        match self {
            Prepared::Sphere { centre, radius } => ray_sphere(d, centre, *radius),
            Prepared::Capsule { a, b, radius } => {
                let depth = CapsuleRow::new(a, b, *radius, d.y).depth(d.x);
                depth.is_finite().then_some(depth)
            }
            Prepared::Face(face) => face.hit(d),
            Prepared::Triangle(triangle) => triangle.hit(d),
            Prepared::Enclosing {
                to_local,
                origin,
                half,
            } => ray_box(origin, &(to_local * d), half),
            Prepared::Cylinder {
                to_local,
                origin,
                radius,
                half_length,
            } => ray_cylinder(origin, &(to_local * d), *radius, *half_length),
            Prepared::Mesh(view) => view.cast(d, NEAR_CLIP).map(|(t, _)| t),
        }
    }

    /// The outward unit normal of a flat primitive (a box face or a mesh triangle), the same
    /// everywhere on it.
    pub(crate) fn flat_normal(&self) -> Option<Vector3<f64>> {
        match self {
            Prepared::Face(face) => Some(face.normal),
            Prepared::Triangle(triangle) => Some(triangle.normal),
            _ => None,
        }
    }

    /// The face, if this is a flat face (whose rows the renderer casts in closed form).
    pub(crate) fn as_face(&self) -> Option<&Face> {
        match self {
            Prepared::Face(face) => Some(face),
            _ => None,
        }
    }

    /// The test along the row of rays at height y, for the primitives that have one.
    pub(crate) fn row(&self, y: f64) -> Option<RowCast> {
        let linear = |r: &Vector3<f64>| [r.x, r.y * y + r.z];
        match self {
            Prepared::Face(face) => Some(RowCast::Face(face.row(y))),
            Prepared::Sphere { centre, radius } => Some(RowCast::Sphere(SphereRow {
                centre: linear(centre),
                length2: y * y + 1.0,
                k: centre.norm_squared() - radius * radius,
            })),
            Prepared::Capsule { a, b, radius } => {
                Some(RowCast::Capsule(CapsuleRow::new(a, b, *radius, y)))
            }
            // Triangles are cast on their own (see `TriangleRow`).
            Prepared::Enclosing { .. }
            | Prepared::Cylinder { .. }
            | Prepared::Triangle(_)
            | Prepared::Mesh(_) => None,
        }
    }

    /// The primitive's normals set up for many surface points (a run of pixels).
    pub(crate) fn normals(&self) -> SurfaceNormals<'_> {
        match self {
            Prepared::Sphere { centre, radius } => SurfaceNormals::Sphere {
                centre: *centre,
                inverse_radius: 1.0 / radius,
            },
            Prepared::Capsule { a, b, radius } => {
                let axis = b - a;
                // A capsule of no length is a sphere about a: every point projects onto it.
                let length2 = axis.norm_squared();
                SurfaceNormals::Capsule {
                    a: *a,
                    axis,
                    inverse_length2: if length2 > EPS { 1.0 / length2 } else { 0.0 },
                    inverse_radius: 1.0 / radius,
                }
            }
            _ => SurfaceNormals::Any(self),
        }
    }

    /// The outward unit normal (camera frame) where the ray t·d meets the primitive, or,
    /// where it misses, at the surface point nearest the ray.
    pub(crate) fn normal_seen(&self, d: &Vector3<f64>) -> Vector3<f64> {
        if let Some(t) = self.hit(d) {
            return self.normal(&Point3::from(d * t));
        }
        // The ray's point nearest the primitive's core; the normal points from the core
        // to it.
        let nearest_on_ray = |q: &Vector3<f64>| d * (q.dot(d) / d.norm_squared()).max(0.0);
        let (core, ray) = match self {
            Prepared::Face(face) => return face.normal,
            Prepared::Triangle(triangle) => return triangle.normal,
            Prepared::Sphere { centre, .. } => (*centre, nearest_on_ray(centre)),
            Prepared::Capsule { a, b, .. } => {
                let core = axis_point_nearest_ray(d, a, b);
                (core, nearest_on_ray(&core))
            }
            Prepared::Cylinder {
                to_local,
                origin,
                half_length,
                ..
            } => {
                // The axis in the camera frame; the normal of the side or cap nearest the
                // ray's point closest to it.
                let axis = to_local.row(2).transpose() * *half_length;
                let centre = -(to_local.transpose() * origin);
                let core = axis_point_nearest_ray(d, &(centre - axis), &(centre + axis));
                return self.normal(&Point3::from(nearest_on_ray(&core)));
            }
            // Every ray from inside a box meets it.
            Prepared::Enclosing { .. } => return self.normal(&Point3::from(*d)),
            // A ray that misses a mesh sees it as facing the camera.
            Prepared::Mesh(_) => return -d.try_normalize(EPS).unwrap_or(Vector3::z()),
        };
        (ray - core).try_normalize(EPS).unwrap_or(-Vector3::z())
    }

    /// The outward unit normal (camera frame) at a surface point `p` (camera frame).
    #[inline(always)]
    pub(crate) fn normal(&self, p: &Point3<f64>) -> Vector3<f64> {
        let n = match self {
            Prepared::Face(face) => return face.normal,
            Prepared::Triangle(triangle) => return triangle.normal,
            Prepared::Sphere { .. } | Prepared::Capsule { .. } => {
                return self.normals().at(&p.coords);
            }
            Prepared::Enclosing {
                to_local,
                origin,
                half,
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
                // Row k of the rotation into the box frame is the face axis in the camera
                // frame; seen from inside, the surface faces the camera.
                let sign = local[k].signum();
                return Vector3::new(to_local[(k, 0)], to_local[(k, 1)], to_local[(k, 2)]) * -sign;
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
            // The point lies on the ray through it from the optical centre: the normal of
            // the triangle that ray meets.
            Prepared::Mesh(view) => {
                let ray = (p.z > 0.0).then(|| p.coords / p.z);
                return ray
                    .and_then(|d| view.cast(&d, NEAR_CLIP))
                    .map_or(-Vector3::z(), |(_, n)| n);
            }
        };
        n.try_normalize(EPS).unwrap_or(-Vector3::z())
    }
}

/// A flat convex polygon's silhouette: its corners projected onto the image plane, the part
/// behind the near clipping plane cut away.
fn projected_polygon(corners: &[Vector3<f64>]) -> Silhouette {
    debug_assert!(corners.len() <= 4);
    let mut polygon = ProjectedPolygon {
        vertices: [[0.0; 2]; 5],
        len: 0,
    };
    for (k, p) in corners.iter().enumerate() {
        let q = &corners[(k + 1) % corners.len()];
        if p.z >= NEAR_CLIP {
            polygon.push([p.x / p.z, p.y / p.z]);
        }
        // The edge crosses the clipping plane: keep the crossing point.
        if (p.z >= NEAR_CLIP) != (q.z >= NEAR_CLIP) {
            let s = (NEAR_CLIP - p.z) / (q.z - p.z);
            let c = p + (q - p) * s;
            polygon.push([c.x / NEAR_CLIP, c.y / NEAR_CLIP]);
        }
    }
    Silhouette::Polygon(polygon)
}

/// The point of segment ab nearest the line through the camera along d (the closest points
/// of two lines, with the segment's parameter clamped to its ends).
fn axis_point_nearest_ray(d: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let (ab, w) = (b - a, -a);
    let (aa, bb, ab_d) = (d.norm_squared(), ab.norm_squared(), d.dot(&ab));
    let (dw, abw) = (d.dot(&w), ab.dot(&w));
    let denominator = aa * bb - ab_d * ab_d;
    let s = if denominator > EPS {
        ((aa * abw - ab_d * dw) / denominator).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * s
}

/// A primitive's outward unit normals at points of its surface, with the per-primitive
/// parts computed once.
pub(crate) enum SurfaceNormals<'a> {
    Sphere {
        centre: Vector3<f64>,
        inverse_radius: f64,
    },
    Capsule {
        a: Vector3<f64>,
        axis: Vector3<f64>,
        inverse_length2: f64,
        inverse_radius: f64,
    },
    Any(&'a Prepared),
}

impl SurfaceNormals<'_> {
    /// The normal at surface point `p` (camera frame): on a sphere or capsule, the offset
    /// from the core has length r.
    #[inline(always)]
    pub(crate) fn at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        match self {
            SurfaceNormals::Sphere {
                centre,
                inverse_radius,
            } => (p - centre) * *inverse_radius,
            SurfaceNormals::Capsule {
                a,
                axis,
                inverse_length2,
                inverse_radius,
            } => {
                let s = ((p - a).dot(axis) * inverse_length2).clamp(0.0, 1.0);
                (p - (a + axis * s)) * *inverse_radius
            }
            SurfaceNormals::Any(shape) => shape.normal(&Point3::from(*p)),
        }
    }
}

/// The conic silhouette {dᵀ M d ≥ 0}, where every row holds one interval (M₀₀ < 0); the
/// rectangle otherwise (for instance a camera inside the shape).
fn conic(m: Matrix3<f64>) -> Silhouette {
    if m[(0, 0)] < 0.0 && m.iter().all(|x| x.is_finite()) {
        Silhouette::Conic(m)
    } else {
        Silhouette::Rectangle
    }
}

impl Silhouette {
    /// The x interval the region covers for y in `[y0, y1]`, or `None` if it covers nothing
    /// there; (−∞, ∞) when unknown.
    pub(crate) fn x_extent(&self, y0: f64, y1: f64) -> Option<(f64, f64)> {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut extend = |x: f64| {
            lo = lo.min(x);
            hi = hi.max(x);
        };
        match self {
            Silhouette::Rectangle => return Some((f64::NEG_INFINITY, f64::INFINITY)),
            Silhouette::Conic(m) => {
                // Row y: a x² + b x + c ≥ 0 with a = M₀₀ < 0 holds between the roots.
                let a = m[(0, 0)];
                let row = |y: f64| {
                    let b = 2.0 * (m[(0, 1)] * y + m[(0, 2)]);
                    let c = m[(1, 1)] * y * y + 2.0 * m[(1, 2)] * y + m[(2, 2)];
                    roots(a, b, c)
                };
                for y in [y0, y1] {
                    if let Some((r0, r1)) = row(y) {
                        extend(r0);
                        extend(r1);
                    }
                }
                if y1 > y0 && m[(1, 1)] != 0.0 {
                    // Between the two rows the boundary is extreme in x where ∂F/∂y = 0,
                    // on the line y = p + q x.
                    let (p, q) = (-m[(1, 2)] / m[(1, 1)], -m[(0, 1)] / m[(1, 1)]);
                    let v0 = Vector3::new(0.0, p, 1.0);
                    let v1 = Vector3::new(1.0, q, 0.0);
                    let a2 = v1.dot(&(m * v1));
                    let b2 = 2.0 * v0.dot(&(m * v1));
                    let c2 = v0.dot(&(m * v0));
                    if let Some((s0, s1)) = roots(a2, b2, c2) {
                        for s in [s0, s1] {
                            let y = p + q * s;
                            if (y0..=y1).contains(&y) {
                                extend(s);
                            }
                        }
                    }
                }
            }
            Silhouette::Polygon(polygon) => {
                let vertices = polygon.vertices();
                // A hair of tolerance, as the faces' own inside tests have.
                let (y0, y1) = (y0 - 1e-12 * (y0.abs() + 1.0), y1 + 1e-12 * (y1.abs() + 1.0));
                for (k, p) in vertices.iter().enumerate() {
                    let q = vertices[(k + 1) % vertices.len()];
                    let (low, high) = if p[1] <= q[1] { (*p, q) } else { (q, *p) };
                    if high[1] < y0 || low[1] > y1 {
                        continue;
                    }
                    // The part of the edge inside the band of rows.
                    let at = |y: f64| {
                        if high[1] - low[1] <= 0.0 {
                            low[0]
                        } else {
                            let s = ((y - low[1]) / (high[1] - low[1])).clamp(0.0, 1.0);
                            low[0] + s * (high[0] - low[0])
                        }
                    };
                    if high[1] - low[1] <= 0.0 {
                        extend(low[0]);
                        extend(high[0]);
                    } else {
                        extend(at(y0.max(low[1])));
                        extend(at(y1.min(high[1])));
                    }
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// A primitive's entry test along one row of rays d = (x, y, 1) with y fixed: the ray's
/// dot products are linear in x. Each gives the depth of the entry, or +∞ on a miss.
#[derive(Debug, Clone, Copy)]
pub(crate) enum RowCast {
    Face(FaceRow),
    Sphere(SphereRow),
    Capsule(CapsuleRow),
}

/// A sphere's row test: `entry(|d|², c · d, |c|² − r²)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SphereRow {
    centre: [f64; 2],
    length2: f64,
    k: f64,
}

impl SphereRow {
    #[inline(always)]
    pub(crate) fn depth(&self, x: f64) -> f64 {
        entry(
            x * x + self.length2,
            self.centre[0] * x + self.centre[1],
            self.k,
        )
        .unwrap_or(f64::INFINITY)
    }
}

/// A capsule's entry test along a row, with the per-row parts computed once. The ray meets
/// the infinite cylinder about the axis where qa t² + 2 qb t + qc = 0 (the components of
/// the ray and of −a across the axis).
#[derive(Debug, Clone, Copy)]
pub(crate) struct CapsuleRow {
    y: f64,
    a: Vector3<f64>,
    b: Vector3<f64>,
    radius: f64,
    /// `axis · d` and `−a · d` as linear functions of x.
    axis: [f64; 2],
    oa: [f64; 2],
    /// |d|² − x².
    d_length2: f64,
    length2: f64,
    o_along: f64,
    qc: f64,
}

impl CapsuleRow {
    fn new(a: &Vector3<f64>, b: &Vector3<f64>, radius: f64, y: f64) -> Self {
        let linear = |r: &Vector3<f64>| [r.x, r.y * y + r.z];
        let axis = b - a;
        let oa = -a;
        let length2 = axis.norm_squared();
        let o_along = oa.dot(&axis);
        CapsuleRow {
            y,
            a: *a,
            b: *b,
            radius,
            axis: linear(&axis),
            oa: linear(&oa),
            d_length2: y * y + 1.0,
            length2,
            o_along,
            qc: length2 * oa.norm_squared() - o_along * o_along - radius * radius * length2,
        }
    }

    #[inline(always)]
    pub(crate) fn depth(&self, x: f64) -> f64 {
        let d = Vector3::new(x, self.y, 1.0);
        let caps = || match (
            ray_sphere(&d, &self.a, self.radius),
            ray_sphere(&d, &self.b, self.radius),
        ) {
            (Some(s), Some(t)) => s.min(t),
            (s, t) => s.or(t).unwrap_or(f64::INFINITY),
        };
        let length2 = self.length2;
        if length2 < EPS {
            return ray_sphere(&d, &self.a, self.radius).unwrap_or(f64::INFINITY);
        }
        let d_along = self.axis[0] * x + self.axis[1];
        let qa = length2 * (x * x + self.d_length2) - d_along * d_along;
        if qa <= EPS {
            return caps(); // along the axis: only the end caps can be met
        }
        let qb = length2 * (self.oa[0] * x + self.oa[1]) - self.o_along * d_along;
        let disc = qb * qb - qa * self.qc;
        if disc < 0.0 {
            return f64::INFINITY; // misses the infinite cylinder, which holds the capsule
        }
        let t = (-qb - disc.sqrt()) / qa;
        let along = self.o_along + t * d_along;
        // Entering the infinite cylinder beyond an end, the ray meets that end's cap first
        // (it must cross the cap's disc, inside the cap, to reach the rest).
        if along < 0.0 {
            ray_sphere(&d, &self.a, self.radius).unwrap_or(f64::INFINITY)
        } else if along > length2 {
            ray_sphere(&d, &self.b, self.radius).unwrap_or(f64::INFINITY)
        } else if t > 0.0 {
            t
        } else {
            caps() // the cylinder part is behind the camera or around it
        }
    }
}

/// Both real roots of a x² + b x + c = 0 in ascending order (a ≠ 0).
fn roots(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let disc = b * b - 4.0 * a * c;
    if disc.is_nan() || disc < 0.0 || a == 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let (r0, r1) = ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a));
    Some((r0.min(r1), r0.max(r1)))
}

/// A face's entry test along one row of rays d = (x, y, 1), with y fixed: the row's
/// dot products are linear in x.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceRow {
    along: [f64; 2],
    across: [[f64; 2]; 2],
    side: f64,
    plane: f64,
    origin: [f64; 2],
    half: [f64; 2],
}

impl Face {
    #[inline(always)]
    fn hit(&self, d: &Vector3<f64>) -> Option<f64> {
        let along = dot_ray(&self.rows[0], d);
        if along * self.side >= 0.0 {
            return None; // moving away from the face's plane
        }
        let t = self.plane / along;
        let inside =
            |c: usize| (self.origin[c] + t * dot_ray(&self.rows[c + 1], d)).abs() <= self.half[c];
        // `&` rather than `&&`: no branch on a pattern as irregular as a face's outline.
        (inside(0) & inside(1)).then_some(t)
    }

    /// The depth where the ray t·d meets the face's plane (the entry for a ray known to
    /// pass inside the face).
    #[inline(always)]
    pub(crate) fn plane_depth(&self, d: &Vector3<f64>) -> f64 {
        self.plane / dot_ray(&self.rows[0], d)
    }

    /// The face's test for the row of rays at height y.
    pub(crate) fn row(&self, y: f64) -> FaceRow {
        let linear = |r: &Vector3<f64>| [r.x, r.y * y + r.z];
        FaceRow {
            along: linear(&self.rows[0]),
            across: [linear(&self.rows[1]), linear(&self.rows[2])],
            side: self.side,
            plane: self.plane,
            origin: self.origin,
            half: self.half,
        }
    }
}

impl FaceRow {
    /// The depth where the ray (x, y, 1) meets the face's plane: the entry for a ray known
    /// to pass inside the face.
    #[inline(always)]
    pub(crate) fn interior_depth(&self, x: f64) -> f64 {
        self.plane / (self.along[0] * x + self.along[1])
    }

    /// Where the ray (x, y, 1) enters the face: its depth, or +∞ on a miss. Branch-free, so
    /// that a row of pixels vectorises.
    #[inline(always)]
    pub(crate) fn depth(&self, x: f64) -> f64 {
        let along = self.along[0] * x + self.along[1];
        let t = self.plane / along;
        let c0 = self.origin[0] + t * (self.across[0][0] * x + self.across[0][1]);
        let c1 = self.origin[1] + t * (self.across[1][0] * x + self.across[1][1]);
        // `&` rather than `&&`: no branches.
        let entering = along * self.side < 0.0;
        if entering & (c0.abs() <= self.half[0]) & (c1.abs() <= self.half[1]) {
            t
        } else {
            f64::INFINITY
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_that_just_misses_a_capsule_gets_the_normal_of_its_nearest_point() {
        // A vertical capsule 2 m ahead; a ray passing 1 mm to its right.
        let capsule = Prepared::Capsule {
            a: Vector3::new(0.0, -0.5, 2.0),
            b: Vector3::new(0.0, 0.5, 2.0),
            radius: 0.1,
        };
        let d = Vector3::new(0.101 / 2.0, 0.2, 1.0);
        assert!(capsule.hit(&d).is_none());
        // Along the common perpendicular of the ray and the axis, towards the ray.
        let n = capsule.normal_seen(&d);
        assert!((n.norm() - 1.0).abs() < 1e-12, "{n}");
        assert!(
            n.y.abs() < 1e-9 && n.dot(&d).abs() < 1e-9 && n.x > 0.99,
            "{n}"
        );
        // Hit: the normal at the surface point.
        let d = Vector3::new(0.05 / 2.0, 0.2, 1.0);
        let t = capsule.hit(&d).expect("hits");
        let p = d * t;
        let expected = (p - Vector3::new(0.0, p.y, 2.0)) / 0.1;
        assert!((capsule.normal_seen(&d) - expected).norm() < 1e-9);
    }
}
