//! URDF → [`Model`]: parsing (urdf-rs), validation with located messages, and the
//! construction of the kinematic tree (fixed joints merged into their parent body).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Unit, Vector3};
use quick_xml::events::Event;

use crate::error::{Location, ModelError};
use crate::input::shown_number;
use crate::mesh::{
    TriangleMesh, capsule_volume, covering_capsule, covering_capsules,
    package_path_from_environment, resolve_mesh_path,
};
use crate::model::{
    AxisKind, Body, BodyId, Capsule, CapsuleFit, CollisionHull, FrameId, Joint, JointKind,
    LinkFrame, Mimic, Model, OriginRotation, Pose, RigidInertia, Visual, VisualShape,
};
use crate::spatial::SpatialInertia;

/// Relative tolerance for the inertia checks (positive definiteness, triangle inequality).
const INERTIA_TOLERANCE: f64 = 1e-9;

/// Where each `<link>` and `<joint>` starts in the document, and what urdf-rs does not keep.
struct XmlIndex {
    links: HashMap<String, (usize, usize)>,
    joints: HashMap<String, JointEntry>,
}

struct JointEntry {
    line: usize,
    column: usize,
    kind: String,
    has_limit: bool,
    /// Which of lower, upper, effort, velocity the `<limit>` gives.
    limit_attributes: [bool; 4],
    limit_position: (usize, usize),
    has_parent: bool,
    has_child: bool,
    mimic_position: Option<(usize, usize)>,
}

/// What an `<inertial>` element holds.
struct InertialEntry {
    position: (usize, usize),
    has_mass: bool,
    has_inertia: bool,
}

const LIMIT_ATTRIBUTES: [&str; 4] = ["lower", "upper", "effort", "velocity"];

/// The shapes a `<geometry>` holds one of.
const SHAPES: [&str; 5] = ["box", "cylinder", "sphere", "capsule", "mesh"];

/// The children `parent` may have at most one of (the URDF reader refuses a second without
/// saying where it is).
fn single_children(parent: &str) -> &'static [&'static str] {
    match parent {
        "joint" => &[
            "parent",
            "child",
            "origin",
            "axis",
            "limit",
            "dynamics",
            "mimic",
            "calibration",
            "safety_controller",
        ],
        "link" => &["inertial"],
        "inertial" => &["origin", "mass", "inertia"],
        "visual" => &["origin", "geometry", "material"],
        "collision" => &["origin", "geometry"],
        "geometry" => &SHAPES,
        _ => &[],
    }
}

/// How deep elements may nest: a URDF needs five levels; far deeper is not a robot, and
/// the XML readers recurse on it.
const MAX_DEPTH: usize = 64;

/// The largest magnitude of a length, mass or inertia in a URDF (a thousand kilometres,
/// a thousand tonnes): beyond it arithmetic overflows far from the attribute.
const MAX_MAGNITUDE: f64 = 1e6;

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |nl| nl + 1);
    (line, before[line_start..].chars().count() + 1)
}

struct Loader<'a> {
    text: &'a str,
    source: PathBuf,
    /// Where `<robot>` starts (once the index has found it): the place of a problem of the
    /// whole robot.
    root: std::cell::Cell<(usize, usize)>,
}

impl<'a> Loader<'a> {
    /// The location `position`, or `<robot>` for a problem of no one element.
    fn at(&self, position: Option<(usize, usize)>) -> Location {
        let (line, column) = position.unwrap_or(self.root.get());
        Location {
            source: self.source.clone(),
            line: Some(line),
            column: Some(column),
        }
    }

    fn malformed(&self, offset: Option<usize>, message: impl Into<String>) -> ModelError {
        ModelError::Malformed {
            location: self.at(offset.map(|o| line_column(self.text, o))),
            message: message.into(),
        }
    }

    /// Reads the document once with quick-xml: well-formedness, element positions, joint
    /// types and the presence of `<limit>`, which urdf-rs fills with defaults.
    fn index(&self) -> Result<XmlIndex, ModelError> {
        let mut reader = quick_xml::Reader::from_str(self.text);
        let mut depth = 0usize;
        let mut saw_root = false;
        let mut links = HashMap::new();
        let mut joints: HashMap<String, JointEntry> = HashMap::new();
        let mut open_joint: Option<String> = None;
        let mut open_link: Option<String> = None;
        let mut open_inertial: Option<InertialEntry> = None;
        let mut inertials: Vec<(String, Option<InertialEntry>)> = Vec::new();
        // The open elements: tag, where it starts, and the tags of its children so far.
        let mut open: Vec<(String, usize, Vec<String>)> = Vec::new();
        loop {
            let start = reader.buffer_position() as usize;
            let event = reader.read_event().map_err(|e| {
                self.malformed(Some(reader.error_position() as usize), e.to_string())
            })?;
            let (element, is_empty) = match &event {
                Event::Start(e) => (Some(e), false),
                Event::Empty(e) => (Some(e), true),
                Event::End(_) => {
                    if let Some((tag, at, children)) = open.pop() {
                        self.check_children(&tag, at, &children)?;
                    }
                    depth = depth.saturating_sub(1);
                    if depth == 1 {
                        open_joint = None;
                        open_link = None;
                    }
                    if depth == 2 && open_inertial.is_some() {
                        inertials
                            .push((open_link.clone().unwrap_or_default(), open_inertial.take()));
                    }
                    continue;
                }
                Event::Eof => {
                    if let Some((tag, at, _)) = open.last() {
                        let (line, column) = line_column(self.text, *at);
                        return Err(self.malformed(
                            Some(self.text.len()),
                            format!(
                                "the document ends inside <{tag}> (opened at line {line}, \
                                 column {column}): is the file cut short?"
                            ),
                        ));
                    }
                    break;
                }
                _ => continue,
            };
            let Some(element) = element else { continue };
            let tag = String::from_utf8_lossy(element.name().as_ref()).into_owned();
            let offset = start + self.text[start..].find('<').unwrap_or(0);
            let position = line_column(self.text, offset);
            let attribute = |key: &str| -> Result<Option<String>, ModelError> {
                match element.try_get_attribute(key) {
                    Ok(Some(a)) => a
                        .unescape_value()
                        .map(|v| Some(v.into_owned()))
                        .map_err(|e| self.malformed(Some(offset), e.to_string())),
                    Ok(None) => Ok(None),
                    Err(e) => Err(self.malformed(Some(offset), e.to_string())),
                }
            };
            self.check_numbers(&tag, element, offset)?;
            if let Some((parent, _, siblings)) = open.last_mut() {
                if single_children(parent).contains(&tag.as_str()) && siblings.contains(&tag) {
                    return Err(self.malformed(
                        Some(offset),
                        format!("a second <{tag}> in one <{parent}>: it takes one"),
                    ));
                }
                siblings.push(tag.clone());
            }
            if is_empty {
                self.check_children(&tag, offset, &[])?;
            }
            if depth == 0 {
                if saw_root {
                    return Err(self.malformed(Some(offset), "more than one top-level element"));
                }
                saw_root = true;
                self.root.set(position);
                if tag != "robot" {
                    return Err(self.malformed(
                        Some(offset),
                        format!("the top-level element is <{tag}>, a URDF needs <robot>"),
                    ));
                }
            } else if depth == 1 && (tag == "link" || tag == "joint") {
                let Some(name) = attribute("name")? else {
                    return Err(ModelError::Invalid {
                        location: self.at(Some(position)),
                        element: format!("<{tag}>"),
                        message: "missing the name attribute".into(),
                    });
                };
                if tag == "link" {
                    if !is_empty {
                        open_link = Some(name.clone());
                    }
                    if links.insert(name.clone(), position).is_some() {
                        return Err(self.invalid(
                            Some(position),
                            format!("link \"{name}\""),
                            "a second link with this name",
                        ));
                    }
                } else {
                    let element_name = format!("joint \"{name}\"");
                    match attribute("type")?.as_deref() {
                        None => {
                            return Err(self.invalid(
                                Some(position),
                                element_name,
                                "missing the type attribute",
                            ));
                        }
                        Some("revolute" | "continuous" | "prismatic" | "fixed") => {}
                        Some(other @ ("floating" | "planar" | "spherical")) => {
                            return Err(self.invalid(
                                Some(position),
                                element_name,
                                format!(
                                    "unsupported joint type \"{other}\" (workcell models revolute, \
                                     continuous, prismatic and fixed joints)"
                                ),
                            ));
                        }
                        Some(other) => {
                            return Err(self.invalid(
                                Some(position),
                                element_name,
                                format!(
                                    "unknown joint type \"{other}\" (expected revolute, \
                                     continuous, prismatic or fixed)"
                                ),
                            ));
                        }
                    }
                    let entry = JointEntry {
                        line: position.0,
                        column: position.1,
                        kind: attribute("type")?.unwrap_or_default(),
                        has_limit: false,
                        limit_attributes: [false; 4],
                        limit_position: position,
                        has_parent: false,
                        has_child: false,
                        mimic_position: None,
                    };
                    if joints.insert(name.clone(), entry).is_some() {
                        return Err(self.invalid(
                            Some(position),
                            element_name,
                            "a second joint with this name",
                        ));
                    }
                    if !is_empty {
                        open_joint = Some(name);
                    }
                }
            } else if depth == 2
                && let Some(entry) = open_joint.as_ref().and_then(|j| joints.get_mut(j))
            {
                match tag.as_str() {
                    "limit" => {
                        entry.has_limit = true;
                        entry.limit_position = position;
                        for (i, key) in LIMIT_ATTRIBUTES.iter().enumerate() {
                            entry.limit_attributes[i] = attribute(key)?.is_some();
                        }
                    }
                    "parent" => entry.has_parent = true,
                    "child" => entry.has_child = true,
                    "mimic" => entry.mimic_position = Some(position),
                    _ => {}
                }
            } else if depth == 2 && tag == "inertial" && open_link.is_some() {
                open_inertial = Some(InertialEntry {
                    position,
                    has_mass: false,
                    has_inertia: false,
                });
                if is_empty {
                    inertials.push((open_link.clone().unwrap_or_default(), open_inertial.take()));
                }
            } else if depth == 3
                && let Some(inertial) = open_inertial.as_mut()
            {
                match tag.as_str() {
                    "mass" => inertial.has_mass = true,
                    "inertia" => inertial.has_inertia = true,
                    _ => {}
                }
            }
            if !is_empty {
                depth += 1;
                open.push((tag, offset, Vec::new()));
                if depth > MAX_DEPTH {
                    return Err(self.malformed(
                        Some(offset),
                        format!("elements nest deeper than {MAX_DEPTH} levels"),
                    ));
                }
            }
        }
        if !saw_root {
            return Err(self.malformed(Some(0), "the document has no <robot> element"));
        }
        self.check_required_elements(&joints, &inertials)?;
        Ok(XmlIndex { links, joints })
    }

    /// An error of the URDF reader, placed where it says (`Line: N, Column: M`) or, when it
    /// does not say, at `<robot>`.
    fn reader_error(&self, message: &str) -> ModelError {
        let number_after = |label: &str| -> Option<usize> {
            let rest = &message[message.find(label)? + label.len()..];
            rest.trim_start()
                .split(|c: char| !c.is_ascii_digit())
                .next()?
                .parse()
                .ok()
        };
        let message = message.trim_start_matches("custom: ").to_string();
        match (number_after("Line:"), number_after("Column:")) {
            (Some(line), Some(column)) => ModelError::Malformed {
                location: self.at(Some((line.max(1), column.max(1)))),
                message,
            },
            _ => self.malformed(None, message),
        }
    }

    /// The children an element at `offset` must have, given the `children` it has.
    fn check_children(
        &self,
        tag: &str,
        offset: usize,
        children: &[String],
    ) -> Result<(), ModelError> {
        let has = |child: &str| children.iter().any(|c| c == child);
        let missing = match tag {
            "visual" | "collision" if !has("geometry") => Some("a <geometry>"),
            "geometry" if !SHAPES.iter().any(|s| has(s)) => {
                Some("a shape (<box>, <cylinder>, <sphere>, <capsule> or <mesh>)")
            }
            "geometry"
                if children
                    .iter()
                    .filter(|c| SHAPES.contains(&c.as_str()))
                    .count()
                    > 1 =>
            {
                return Err(self.malformed(Some(offset), "<geometry> holds more than one shape"));
            }
            _ => None,
        };
        match missing {
            Some(what) => Err(self.malformed(Some(offset), format!("<{tag}> needs {what}"))),
            None => Ok(()),
        }
    }

    /// Elements and attributes urdf-rs requires (or silently defaults), checked where their
    /// positions are known.
    fn check_required_elements(
        &self,
        joints: &HashMap<String, JointEntry>,
        inertials: &[(String, Option<InertialEntry>)],
    ) -> Result<(), ModelError> {
        let mut sorted: Vec<(&String, &JointEntry)> = joints.iter().collect();
        sorted.sort_by_key(|(_, e)| (e.line, e.column));
        for (name, entry) in sorted {
            let at = Some((entry.line, entry.column));
            let element = format!("joint \"{name}\"");
            if !entry.has_parent || !entry.has_child {
                let missing = if entry.has_parent {
                    "<child link=..>"
                } else {
                    "<parent link=..>"
                };
                return Err(self.invalid(at, element, format!("missing {missing}")));
            }
            let movable_with_range = entry.kind == "revolute" || entry.kind == "prismatic";
            if entry.has_limit {
                let required: &[usize] = if movable_with_range {
                    &[0, 1, 2, 3]
                } else {
                    &[2, 3]
                };
                let missing: Vec<&str> = required
                    .iter()
                    .filter(|&&i| !entry.limit_attributes[i])
                    .map(|&i| LIMIT_ATTRIBUTES[i])
                    .collect();
                if !missing.is_empty() && entry.kind != "fixed" {
                    return Err(self.invalid(
                        Some(entry.limit_position),
                        element,
                        format!(
                            "<limit> needs {} (missing {})",
                            required
                                .iter()
                                .map(|&i| LIMIT_ATTRIBUTES[i])
                                .collect::<Vec<_>>()
                                .join(", "),
                            missing.join(", ")
                        ),
                    ));
                }
            }
        }
        for (link, inertial) in inertials {
            let Some(inertial) = inertial else { continue };
            if !inertial.has_mass || !inertial.has_inertia {
                let missing = if inertial.has_mass {
                    "<inertia ixx=.. ixy=.. ixz=.. iyy=.. iyz=.. izz=..>"
                } else {
                    "<mass value=..>"
                };
                return Err(self.invalid(
                    Some(inertial.position),
                    format!("link \"{link}\""),
                    format!("<inertial> is missing {missing}"),
                ));
            }
        }
        Ok(())
    }

    /// Numeric attributes must hold numbers (and the right count of them); urdf-rs would
    /// otherwise reject them without saying where.
    fn check_numbers(
        &self,
        tag: &str,
        element: &quick_xml::events::BytesStart<'_>,
        offset: usize,
    ) -> Result<(), ModelError> {
        let expected: &[(&str, usize)] = match tag {
            "mass" => &[("value", 1)],
            "inertia" => &[
                ("ixx", 1),
                ("ixy", 1),
                ("ixz", 1),
                ("iyy", 1),
                ("iyz", 1),
                ("izz", 1),
            ],
            "origin" => &[("xyz", 3), ("rpy", 3)],
            "axis" => &[("xyz", 3)],
            "capsule" | "cylinder" => &[("radius", 1), ("length", 1)],
            "sphere" => &[("radius", 1)],
            "box" => &[("size", 3)],
            "limit" => &[("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)],
            "dynamics" => &[("damping", 1), ("friction", 1)],
            "mesh" => &[("scale", 3)],
            "color" => &[("rgba", 4)],
            _ => return Ok(()),
        };
        for (key, count) in expected {
            let Ok(Some(attribute)) = element.try_get_attribute(key) else {
                continue;
            };
            let value = attribute
                .unescape_value()
                .map_err(|e| self.malformed(Some(offset), e.to_string()))?;
            let numbers: Vec<Option<f64>> = value
                .split_whitespace()
                .map(|t| t.parse::<f64>().ok())
                .collect();
            // Limits may be any finite number (a large one for "unlimited"); geometry,
            // masses and inertias are bounded.
            let bounded = tag != "limit";
            let implausible = numbers
                .iter()
                .flatten()
                .find(|v| !v.is_finite() || (bounded && v.abs() > MAX_MAGNITUDE));
            if let (Some(v), true) = (implausible, numbers.len() == *count) {
                let problem = if v.is_finite() {
                    format!("at most {MAX_MAGNITUDE:e} in size")
                } else {
                    "finite".to_string()
                };
                return Err(self.invalid(
                    Some(line_column(self.text, offset)),
                    format!("<{tag}>"),
                    format!("{key}=\"{value}\": every number must be {problem}"),
                ));
            }
            if numbers.len() != *count || numbers.iter().any(Option::is_none) {
                let what = if *count == 1 {
                    "a number".to_string()
                } else {
                    format!("{count} numbers")
                };
                return Err(self.invalid(
                    Some(line_column(self.text, offset)),
                    format!("<{tag}>"),
                    format!("{key}=\"{value}\" must be {what}"),
                ));
            }
        }
        Ok(())
    }

    fn invalid(
        &self,
        position: Option<(usize, usize)>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> ModelError {
        ModelError::Invalid {
            location: self.at(position),
            element: element.into(),
            message: message.into(),
        }
    }
}

fn pose_from_urdf(p: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn finite_pose(p: &urdf_rs::Pose) -> bool {
    p.xyz.iter().chain(p.rpy.iter()).all(|v| v.is_finite())
}

fn eigenvalues_symmetric(m: &Matrix3<f64>) -> [f64; 3] {
    let eig = m.symmetric_eigenvalues();
    [eig[0], eig[1], eig[2]]
}

/// Checks one link's `<inertial>`; returns its mass properties in the link frame.
fn validate_inertial(inertial: &urdf_rs::Inertial) -> Result<RigidInertia, String> {
    let mass = inertial.mass.value;
    if !mass.is_finite() {
        return Err(format!(
            "<inertial> mass must be a finite number (got {})",
            shown_number(mass)
        ));
    }
    if mass < 0.0 {
        return Err(format!(
            "<inertial> mass must be >= 0 (got {})",
            shown_number(mass)
        ));
    }
    if !finite_pose(&inertial.origin) {
        return Err("<inertial> origin has a non-finite value".into());
    }
    let i = &inertial.inertia;
    let values = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if values.iter().any(|v| !v.is_finite()) {
        return Err("<inertia> has a non-finite value".into());
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let scale = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let eig = eigenvalues_symmetric(&tensor);
    let smallest = eig.iter().copied().fold(f64::INFINITY, f64::min);
    let describe = || {
        format!(
            "ixx={} ixy={} ixz={} iyy={} iyz={} izz={}",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        )
    };
    if mass > 0.0 {
        if smallest <= INERTIA_TOLERANCE * scale || scale == 0.0 {
            return Err(format!(
                "<inertia> is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e}; {})",
                eig[0],
                eig[1],
                eig[2],
                describe()
            ));
        }
        // A rigid body's principal moments satisfy the triangle inequality.
        let [a, b, c] = eig;
        let slack = INERTIA_TOLERANCE * scale.max(1e-12) * 10.0;
        if a + b < c - slack || b + c < a - slack || a + c < b - slack {
            return Err(format!(
                "<inertia> is not physically possible: principal moments {a:.6e}, {b:.6e}, {c:.6e} \
                 violate the triangle inequality ({})",
                describe()
            ));
        }
    } else if smallest < -INERTIA_TOLERANCE * scale {
        return Err(format!(
            "<inertia> of a massless link must be zero or positive semi-definite ({})",
            describe()
        ));
    }
    let origin = pose_from_urdf(&inertial.origin);
    let local = RigidInertia {
        mass,
        com: Point3::origin(),
        inertia_com: tensor,
    };
    Ok(local.transformed(&origin))
}

fn positive(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!("{name} must be > 0 (got {})", shown_number(value)))
    }
}

/// What a capsule covers, when it is fitted to other geometry: its description, and the
/// geometry's volume when it has one (m³).
type Covered = Option<(String, Option<f64>)>;

/// One capsule (a, b, radius) in the link frame.
type Segment = (Point3<f64>, Point3<f64>, f64);

/// A collision element's capsules, what they cover, and its points for a convex hull.
type CollisionParts = (Vec<Segment>, Covered, Option<Vec<Point3<f64>>>);

/// Collision geometry in the link frame as capsules: a capsule or sphere as it is, a
/// cylinder or box covered by the tightest capsule along its principal axis, a mesh by one
/// such capsule or, for a long or bent mesh, a few (`covering_capsules`). A box, cylinder or
/// mesh also gives its points, for its convex hull.
fn collision_capsules(
    collision: &urdf_rs::Collision,
    meshes: &MeshPaths<'_>,
) -> Result<CollisionParts, String> {
    if !finite_pose(&collision.origin) {
        return Err("<collision> origin has a non-finite value".into());
    }
    let origin = pose_from_urdf(&collision.origin);
    match &collision.geometry {
        urdf_rs::Geometry::Capsule { radius, length } => {
            let radius = positive("<capsule> radius", *radius)?;
            if !length.is_finite() || *length < 0.0 {
                return Err(format!("<capsule> length must be >= 0 (got {length})"));
            }
            let half = Vector3::new(0.0, 0.0, length / 2.0);
            Ok((
                vec![(
                    origin * Point3::from(-half),
                    origin * Point3::from(half),
                    radius,
                )],
                None,
                None,
            ))
        }
        urdf_rs::Geometry::Sphere { radius } => {
            let radius = positive("<sphere> radius", *radius)?;
            let centre = origin * Point3::origin();
            Ok((vec![(centre, centre, radius)], None, None))
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            // The capsule that covers a cylinder best: its axis, ends at the faces.
            let radius = positive("<cylinder> radius", *radius)?;
            let length = positive("<cylinder> length", *length)?;
            let half = Vector3::new(0.0, 0.0, length / 2.0);
            let volume = std::f64::consts::PI * radius * radius * length;
            let rims = (0..2 * CYLINDER_RIM_POINTS)
                .map(|k| {
                    let angle = std::f64::consts::TAU * (k % CYLINDER_RIM_POINTS) as f64
                        / CYLINDER_RIM_POINTS as f64;
                    let z = if k < CYLINDER_RIM_POINTS {
                        -half.z
                    } else {
                        half.z
                    };
                    origin * Point3::new(radius * angle.cos(), radius * angle.sin(), z)
                })
                .collect();
            Ok((
                vec![(
                    origin * Point3::from(-half),
                    origin * Point3::from(half),
                    radius,
                )],
                Some(("cylinder".to_string(), Some(volume))),
                Some(rims),
            ))
        }
        urdf_rs::Geometry::Box { size } => {
            let half = Vector3::new(
                positive("<box> size x", size[0])? / 2.0,
                positive("<box> size y", size[1])? / 2.0,
                positive("<box> size z", size[2])? / 2.0,
            );
            let corners: Vec<Point3<f64>> = (0..8)
                .map(|k| {
                    let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    origin * Point3::new(sign(1) * half.x, sign(2) * half.y, sign(4) * half.z)
                })
                .collect();
            let volume = 8.0 * half.x * half.y * half.z;
            Ok((
                vec![covering_capsule(&corners)],
                Some(("box".to_string(), Some(volume))),
                Some(corners),
            ))
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0], s[1], s[2]));
            if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
                return Err(format!(
                    "<mesh> scale must be finite and not 0 (mesh `{filename}`)"
                ));
            }
            let path = resolve_mesh_path(filename, meshes.base, &meshes.packages)?;
            let mesh = TriangleMesh::load(&path, &scale)?;
            let points: Vec<Point3<f64>> = mesh.vertices.iter().map(|v| origin * v).collect();
            let volume = mesh.volume();
            Ok((
                covering_capsules(&points, &mesh.triangles, MAX_CAPSULES_PER_MESH),
                Some((format!("mesh {filename}"), (volume > 0.0).then_some(volume))),
                Some(points),
            ))
        }
    }
}

/// Where a URDF's meshes are looked for: its folder and the package search path.
pub(crate) struct MeshPaths<'p> {
    pub base: &'p Path,
    pub packages: Vec<PathBuf>,
}

fn visual_shape(visual: &urdf_rs::Visual, meshes: &MeshPaths<'_>) -> Result<VisualShape, String> {
    if !finite_pose(&visual.origin) {
        return Err("<visual> origin has a non-finite value".into());
    }
    Ok(match &visual.geometry {
        urdf_rs::Geometry::Box { size } => VisualShape::Box {
            half_extents: Vector3::new(
                positive("<box> size x", size[0])? / 2.0,
                positive("<box> size y", size[1])? / 2.0,
                positive("<box> size z", size[2])? / 2.0,
            ),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => VisualShape::Cylinder {
            radius: positive("<cylinder> radius", *radius)?,
            length: positive("<cylinder> length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Capsule {
            radius: positive("<capsule> radius", *radius)?,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => VisualShape::Sphere {
            radius: positive("<sphere> radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0], s[1], s[2]));
            if !scale.iter().all(|v| v.is_finite() && *v != 0.0) {
                return Err(format!(
                    "<visual> mesh `{filename}`: scale must be finite and non-zero on every axis"
                ));
            }
            VisualShape::Mesh {
                filename: filename.clone(),
                path: resolve_mesh_path(filename, meshes.base, &meshes.packages)
                    .map_err(|m| format!("<visual> {m}"))?,
                scale,
            }
        }
    })
}

fn axis_kind(axis: &Vector3<f64>) -> AxisKind {
    if *axis == Vector3::x() {
        AxisKind::X
    } else if *axis == Vector3::y() {
        AxisKind::Y
    } else if *axis == Vector3::z() {
        AxisKind::Z
    } else {
        AxisKind::General
    }
}

/// Builds a model from URDF text. `source` names the document in error messages.
pub(crate) fn load(text: &str, source: &Path, packages: &[PathBuf]) -> Result<Model, ModelError> {
    let loader = Loader {
        text,
        source: source.to_path_buf(),
        root: std::cell::Cell::new((1, 1)),
    };
    let index = loader.index()?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| loader.reader_error(&e.to_string()))?;
    let link_at = |name: &str| index.links.get(name).copied();
    let joint_at = |name: &str| index.joints.get(name).map(|e| (e.line, e.column));

    // Links: check mass properties and geometry first, so errors name the link.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    let mut link_inertia = Vec::with_capacity(robot.links.len());
    for (i, link) in robot.links.iter().enumerate() {
        link_index.insert(link.name.as_str(), i);
        let element = format!("link \"{}\"", link.name);
        let inertia = validate_inertial(&link.inertial)
            .map_err(|m| loader.invalid(link_at(&link.name), &element, m))?;
        link_inertia.push(inertia);
    }
    if robot.links.is_empty() {
        return Err(ModelError::Topology {
            location: loader.at(None),
            message: "the robot has no <link>".into(),
        });
    }

    // Joints: endpoints, axes, limits.
    struct JointSpec<'r> {
        urdf: &'r urdf_rs::Joint,
        parent: usize,
        child: usize,
        kind: Option<JointKind>,
    }
    let mut specs = Vec::with_capacity(robot.joints.len());
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for joint in &robot.joints {
        let at = joint_at(&joint.name);
        let element = format!("joint \"{}\"", joint.name);
        let endpoint = |role: &str, link: &str| {
            link_index.get(link).copied().ok_or_else(|| {
                loader.invalid(
                    at,
                    &element,
                    format!("{role} link \"{link}\" is not declared in this robot"),
                )
            })
        };
        let parent = endpoint("parent", &joint.parent.link)?;
        let child = endpoint("child", &joint.child.link)?;
        if parent == child {
            return Err(ModelError::Topology {
                location: loader.at(at),
                message: format!(
                    "{element}: links form a cycle: \"{}\" is its own parent",
                    joint.child.link
                ),
            });
        }
        if let Some(other) = parent_joint[child] {
            return Err(ModelError::Topology {
                location: loader.at(at),
                message: format!(
                    "{element}: link \"{}\" already has the parent joint \"{}\"; a link can have \
                     only one parent (closed chains are not supported)",
                    joint.child.link, robot.joints[other].name
                ),
            });
        }
        parent_joint[child] = Some(specs.len());
        if !finite_pose(&joint.origin) {
            return Err(loader.invalid(at, &element, "<origin> has a non-finite value"));
        }
        let kind = match joint.joint_type {
            urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
            urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            urdf_rs::JointType::Fixed => None,
            // Rejected by the index pass with the element's position.
            _ => {
                return Err(loader.invalid(at, &element, "unsupported joint type"));
            }
        };
        if kind.is_some() {
            let a = joint.axis.xyz;
            let axis = Vector3::new(a[0], a[1], a[2]);
            if !axis.iter().all(|v| v.is_finite()) {
                return Err(loader.invalid(at, &element, "<axis> has a non-finite value"));
            }
            if axis.norm() < 1e-9 {
                return Err(loader.invalid(
                    at,
                    &element,
                    format!(
                        "<axis xyz=\"{} {} {}\"> has zero length; a joint axis needs a direction",
                        a[0], a[1], a[2]
                    ),
                ));
            }
        }
        let has_limit = index.joints.get(&joint.name).is_some_and(|e| e.has_limit);
        if matches!(kind, Some(JointKind::Revolute | JointKind::Prismatic)) {
            if !has_limit {
                return Err(loader.invalid(
                    at,
                    &element,
                    format!(
                        "a {} joint needs <limit lower=.. upper=.. effort=.. velocity=..>",
                        kind.unwrap().urdf_name()
                    ),
                ));
            }
            let l = &joint.limit;
            if !(l.lower.is_finite() && l.upper.is_finite()) {
                return Err(loader.invalid(
                    at,
                    &element,
                    format!(
                        "<limit> lower and upper must be finite (got {} and {})",
                        shown_number(l.lower),
                        shown_number(l.upper)
                    ),
                ));
            }
            if l.lower > l.upper {
                return Err(loader.invalid(
                    at,
                    &element,
                    format!(
                        "<limit> lower ({}) is above upper ({})",
                        shown_number(l.lower),
                        shown_number(l.upper)
                    ),
                ));
            }
        }
        if kind.is_some() && has_limit {
            for (name, value) in [
                ("effort", joint.limit.effort),
                ("velocity", joint.limit.velocity),
            ] {
                if value.is_nan() || value < 0.0 {
                    return Err(loader.invalid(
                        at,
                        &element,
                        format!("<limit> {name} must be >= 0 (got {})", shown_number(value)),
                    ));
                }
            }
        }
        if let Some(d) = &joint.dynamics {
            for (name, value) in [("damping", d.damping), ("friction", d.friction)] {
                if !value.is_finite() || value < 0.0 {
                    return Err(loader.invalid(
                        at,
                        &element,
                        format!(
                            "<dynamics> {name} must be >= 0 (got {})",
                            shown_number(value)
                        ),
                    ));
                }
            }
        }
        specs.push(JointSpec {
            urdf: joint,
            parent,
            child,
            kind,
        });
    }

    // Topology: exactly one root, everything reachable from it.
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    // The joint that closes the cycle reached by walking up from `start`.
    let closing_joint = |start: usize| -> Option<&str> {
        let mut visited = vec![false; robot.links.len()];
        let mut current = start;
        loop {
            let j = parent_joint[current]?;
            if visited[current] {
                return Some(specs[j].urdf.name.as_str());
            }
            visited[current] = true;
            current = specs[j].parent;
        }
    };
    let root = match roots.as_slice() {
        [root] => *root,
        [] => {
            let closing = closing_joint(0).unwrap_or(specs[0].urdf.name.as_str());
            return Err(ModelError::Topology {
                location: loader.at(joint_at(closing)),
                message: format!(
                    "links form a cycle closed by joint \"{closing}\": every link is the child \
                     of a joint, so there is no root link"
                ),
            });
        }
        [first, second, ..] => {
            let names: Vec<&str> = roots
                .iter()
                .map(|&l| robot.links[l].name.as_str())
                .collect();
            return Err(ModelError::Topology {
                location: loader.at(link_at(&robot.links[*second].name)),
                message: format!(
                    "the robot has {} root links ({}); links \"{}\" and \"{}\" are not connected \
                     by any joint chain — a robot is one tree",
                    roots.len(),
                    names.join(", "),
                    robot.links[*first].name,
                    robot.links[*second].name
                ),
            });
        }
    };
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, spec) in specs.iter().enumerate() {
        children[spec.parent].push(j);
    }

    // Depth-first walk from the root: movable joints open new bodies, fixed ones merge.
    let mut bodies = vec![Body {
        name: robot.links[root].name.clone(),
        parent: None,
        joint: None,
        joint_origin: Pose::identity(),
        inertia: RigidInertia::zero(),
        dof: None,
        mimic: None,
        origin_rotation: OriginRotation::General,
    }];
    // (body, pose of the link in the body frame) per link, once visited.
    let mut placement: Vec<Option<(BodyId, Pose)>> = vec![None; robot.links.len()];
    let mut order = Vec::with_capacity(robot.links.len());
    placement[root] = Some((BodyId(0), Pose::identity()));
    // Links are visited depth-first in declaration order; a body is created when its link
    // is visited, so bodies (and joint coordinates) come in depth-first pre-order.
    let mut stack: Vec<(usize, Option<usize>)> = vec![(root, None)];
    while let Some((link, via)) = stack.pop() {
        if let Some(j) = via {
            let spec = &specs[j];
            let (parent_body, parent_pose) = placement[spec.parent].expect("parent visited first");
            let origin = parent_pose * pose_from_urdf(&spec.urdf.origin);
            placement[link] = Some(match spec.kind {
                None => (parent_body, origin),
                Some(kind) => {
                    bodies.push(movable_body(
                        spec.urdf,
                        kind,
                        &robot.links[link].name,
                        parent_body,
                        origin,
                        &index,
                    ));
                    (BodyId(bodies.len() - 1), Pose::identity())
                }
            });
        }
        order.push(link);
        // Push in reverse so children are visited in declaration order.
        for &j in children[link].iter().rev() {
            stack.push((specs[j].child, Some(j)));
        }
    }
    if order.len() != robot.links.len() {
        let stranded: Vec<&str> = (0..robot.links.len())
            .filter(|&l| placement[l].is_none())
            .map(|l| robot.links[l].name.as_str())
            .collect();
        let closing = closing_joint(link_index[stranded[0]]);
        return Err(ModelError::Topology {
            location: loader.at(closing.and_then(joint_at)),
            message: format!(
                "links form a cycle: {} cannot be reached from the root link \"{}\"",
                stranded
                    .iter()
                    .map(|n| format!("\"{n}\""))
                    .collect::<Vec<_>>()
                    .join(", "),
                robot.links[root].name
            ),
        });
    }

    // Bodies were numbered in visiting order, which is depth-first, so parents come first.
    // Bodies of mimic joints move to the end (keeping that order), so that body i moves
    // coordinate i - 1 for every body with a coordinate of its own.
    let urdf_joint: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    for spec in &specs {
        if spec.kind.is_none() && spec.urdf.mimic.is_some() {
            let name = &spec.urdf.name;
            return Err(loader.invalid(
                joint_at(name),
                format!("joint \"{name}\""),
                "a fixed joint cannot <mimic> another; make it movable or drop the <mimic>",
            ));
        }
    }
    let body_of_joint: HashMap<&str, usize> = bodies
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, b)| (b.joint.as_ref().expect("movable body").name.as_str(), i))
        .collect();
    // (master body, multiplier, offset) per body whose joint mimics another.
    let mut mimic_of: Vec<Option<(usize, f64, f64)>> = vec![None; bodies.len()];
    for (i, body) in bodies.iter().enumerate().skip(1) {
        let name = &body.joint.as_ref().expect("movable body").name;
        let Some(mimic) = &urdf_joint[name.as_str()].mimic else {
            continue;
        };
        let element = format!("joint \"{name}\"");
        let at = index
            .joints
            .get(name)
            .and_then(|e| e.mimic_position)
            .or(joint_at(name));
        let master = match body_of_joint.get(mimic.joint.as_str()) {
            Some(&m) if m == i => {
                return Err(loader.invalid(at, &element, "<mimic> names the joint itself"));
            }
            Some(&m) => m,
            None => {
                let why = if urdf_joint.contains_key(mimic.joint.as_str()) {
                    "is fixed"
                } else {
                    "is not declared in this robot"
                };
                return Err(loader.invalid(
                    at,
                    &element,
                    format!("<mimic joint=\"{}\">: that joint {why}", mimic.joint),
                ));
            }
        };
        let multiplier = mimic.multiplier.unwrap_or(1.0);
        let offset = mimic.offset.unwrap_or(0.0);
        if !multiplier.is_finite() || !offset.is_finite() {
            return Err(loader.invalid(
                at,
                &element,
                "<mimic> multiplier and offset must be finite numbers",
            ));
        }
        mimic_of[i] = Some((master, multiplier, offset));
    }
    for (i, entry) in mimic_of.iter().enumerate() {
        let Some((master, _, _)) = entry else {
            continue;
        };
        if mimic_of[*master].is_some() {
            let name = &bodies[i].joint.as_ref().expect("movable body").name;
            return Err(loader.invalid(
                joint_at(name),
                format!("joint \"{name}\""),
                format!(
                    "<mimic> follows \"{}\", which mimics another joint itself; let it follow \
                     that joint's master directly",
                    bodies[*master].joint.as_ref().expect("movable body").name
                ),
            ));
        }
    }
    for (i, body) in bodies.iter().enumerate().skip(1) {
        if mimic_of[i].is_some() {
            continue;
        }
        let mut ancestor = body.parent;
        while let Some(a) = ancestor {
            if mimic_of[a.0].is_some() {
                let name = &body.joint.as_ref().expect("movable body").name;
                return Err(loader.invalid(
                    joint_at(name),
                    format!("joint \"{name}\""),
                    format!(
                        "is carried by the mimic joint \"{}\"; below a mimic joint only fixed \
                         and mimic joints are supported",
                        bodies[a.0].joint.as_ref().expect("movable body").name
                    ),
                ));
            }
            ancestor = bodies[a.0].parent;
        }
    }
    let order_of_bodies: Vec<usize> = (0..bodies.len())
        .filter(|&i| mimic_of[i].is_none())
        .chain((0..bodies.len()).filter(|&i| mimic_of[i].is_some()))
        .collect();
    let mut new_index = vec![0; bodies.len()];
    for (new, &old) in order_of_bodies.iter().enumerate() {
        new_index[old] = new;
    }
    let dof = mimic_of.iter().skip(1).filter(|m| m.is_none()).count();
    let mut old_bodies: Vec<Option<Body>> = bodies.into_iter().map(Some).collect();
    let mut bodies = Vec::with_capacity(old_bodies.len());
    for &old in &order_of_bodies {
        let mut body = old_bodies[old].take().expect("each body once");
        body.parent = body.parent.map(|p| BodyId(new_index[p.0]));
        let new = bodies.len();
        body.dof = (new >= 1 && new <= dof).then(|| new - 1);
        body.mimic = mimic_of[old].map(|(master, multiplier, offset)| Mimic {
            master: new_index[master] - 1,
            multiplier,
            offset,
        });
        bodies.push(body);
    }
    for entry in placement.iter_mut().flatten() {
        entry.0 = BodyId(new_index[entry.0.0]);
    }

    // Frames, inertias and geometry, in the depth-first order of links.
    let meshes = MeshPaths {
        base: loader.source.parent().unwrap_or(Path::new(".")),
        packages: packages
            .iter()
            .cloned()
            .chain(package_path_from_environment())
            .collect(),
    };
    let materials: HashMap<&str, [f64; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
        .collect();
    let mut frames = Vec::with_capacity(robot.links.len());
    let mut capsules = Vec::new();
    let mut hulls = Vec::new();
    let mut visuals = Vec::new();
    for &l in &order {
        let link = &robot.links[l];
        let (body, link_pose) = placement[l].expect("all links placed");
        frames.push(LinkFrame {
            name: link.name.clone(),
            body,
            offset: link_pose,
        });
        let inertia = link_inertia[l].transformed(&link_pose);
        bodies[body.0].inertia = bodies[body.0].inertia.combined(&inertia);
        let element = format!("link \"{}\"", link.name);
        for collision in &link.collision {
            let (parts, covered, points) = collision_capsules(collision, &meshes)
                .map_err(|m| loader.invalid(link_at(&link.name), &element, m))?;
            if let Some(points) = points {
                hulls.push(CollisionHull {
                    body,
                    link: link.name.clone(),
                    points: points.iter().map(|p| link_pose * p).collect(),
                    capsules: capsules.len()..capsules.len() + parts.len(),
                });
            }
            // The fit is the group's: all its capsules' volume over the geometry's.
            let total: f64 = parts
                .iter()
                .map(|(a, b, r)| capsule_volume((b - a).norm(), *r))
                .sum();
            let count = parts.len();
            for (k, (a, b, radius)) in parts.into_iter().enumerate() {
                let fit = covered.as_ref().map(|(geometry, volume)| CapsuleFit {
                    geometry: geometry.clone(),
                    volume_ratio: volume.map(|v| total / v),
                    part: (k + 1, count),
                });
                capsules.push(Capsule {
                    body,
                    link: link.name.clone(),
                    a: link_pose * a,
                    b: link_pose * b,
                    radius,
                    fit,
                });
            }
        }
        for visual in &link.visual {
            let shape = visual_shape(visual, &meshes)
                .map_err(|m| loader.invalid(link_at(&link.name), &element, m))?;
            let rgba = visual.material.as_ref().and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| materials.get(m.name.as_str()).copied())
            });
            visuals.push(Visual {
                body,
                link: link.name.clone(),
                offset: link_pose * pose_from_urdf(&visual.origin),
                shape,
                rgba,
            });
        }
    }

    // A moving body whose links, and every link it carries, have no mass would make the mass
    // matrix singular: it gets a small documented mass instead, with a warning
    // (docs/robots.md, "Links without mass").
    let mut warnings = Vec::new();
    let mut carried = vec![0.0; bodies.len()];
    for i in (1..bodies.len()).rev() {
        let inertia = &bodies[i].inertia;
        carried[i] += inertia.mass + inertia.inertia_com.trace();
        if let Some(parent) = bodies[i].parent {
            carried[parent.0] += carried[i];
        }
    }
    for (i, body) in bodies.iter_mut().enumerate().skip(1) {
        if carried[i] > 0.0 {
            continue;
        }
        let moment = 0.4 * MINIMUM_LINK_MASS * MINIMUM_LINK_RADIUS * MINIMUM_LINK_RADIUS;
        body.inertia = RigidInertia {
            mass: MINIMUM_LINK_MASS,
            com: Point3::origin(),
            inertia_com: Matrix3::identity() * moment,
        };
        warnings.push(format!(
            "{}: link \"{}\" (moved by joint \"{}\") has no mass and carries none; it is \
             given {} kg and the inertia of a {} m sphere so that the mass matrix stays invertible",
            loader.source.display(),
            body.name,
            body.joint.as_ref().map_or("", |j| j.name.as_str()),
            MINIMUM_LINK_MASS,
            MINIMUM_LINK_RADIUS
        ));
    }

    let ee_frame = choose_ee_frame(&frames, &bodies);
    let spatial_inertia = bodies
        .iter()
        .map(|b| SpatialInertia::from_rigid(&b.inertia))
        .collect();
    let model = Model {
        spatial_inertia,
        dof,
        name: robot.name.clone(),
        source: source.to_path_buf(),
        bodies,
        frames,
        capsules,
        hulls,
        visuals,
        ee_frame,
        base_pose: Pose::identity(),
        gravity: Vector3::new(0.0, 0.0, -9.81),
        warnings,
    };
    // A joint that moves no mass and no inertia makes M singular: refuse it here rather
    // than as a failed factorisation in a controller.
    let n = model.dof();
    let mut data = crate::Data::new(&model);
    let mut mass = nalgebra::DMatrix::zeros(n, n);
    let zero = nalgebra::DVector::zeros(n);
    model.mass_matrix(&mut data, &zero, &mut mass);
    let mut gravity = nalgebra::DVector::zeros(n);
    model.gravity_torques(&mut data, &zero, &mut gravity);
    if mass.iter().chain(gravity.iter()).any(|v| !v.is_finite()) {
        return Err(ModelError::Invalid {
            location: loader.at(Some((1, 1))),
            element: "<robot>".into(),
            message: "the mass matrix or the gravity torques are not finite at q = 0: check \
                      the masses, inertias and origins for extreme values"
                .into(),
        });
    }
    for i in 0..n {
        if mass[(i, i)].is_nan() || mass[(i, i)] <= 1e-12 {
            let name = &model.joint(i).name;
            return Err(loader.invalid(
                joint_at(name),
                format!("joint \"{name}\""),
                "moves no mass or inertia (the links it carries have no <inertial>), so the \
                 mass matrix would be singular",
            ));
        }
    }
    Ok(model)
}

/// Points on each rim of a collision cylinder, for its convex hull.
const CYLINDER_RIM_POINTS: usize = 64;

/// The most capsules one collision mesh is covered by.
pub const MAX_CAPSULES_PER_MESH: usize = 3;

/// Mass (kg) given to a moving link that has none and carries none.
pub const MINIMUM_LINK_MASS: f64 = 0.01;
/// Radius (m) of the solid sphere whose inertia such a link gets, about its frame origin.
pub const MINIMUM_LINK_RADIUS: f64 = 0.02;

/// The body opened by a movable joint.
fn movable_body(
    joint: &urdf_rs::Joint,
    kind: JointKind,
    child_name: &str,
    parent: BodyId,
    origin: Pose,
    index: &XmlIndex,
) -> Body {
    let a = joint.axis.xyz;
    let axis = Unit::new_normalize(Vector3::new(a[0], a[1], a[2]));
    let (origin_rotation, rotation) = OriginRotation::classify(origin.rotation.matrix());
    let joint_origin = Pose::from_parts(
        origin.translation,
        Rotation3::from_matrix_unchecked(rotation),
    );
    let limit = &joint.limit;
    let entry = index.joints.get(&joint.name);
    let given = |i: usize| entry.is_some_and(|e| e.has_limit && e.limit_attributes[i]);
    let (lower, upper) = match kind {
        JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        _ => (limit.lower, limit.upper),
    };
    Body {
        name: child_name.to_string(),
        parent: Some(parent),
        joint: Some(Joint {
            name: joint.name.clone(),
            kind,
            axis,
            axis_kind: axis_kind(&axis),
            lower,
            upper,
            // A limit of 0, like one not given, is no limit.
            velocity_limit: if given(3) && limit.velocity > 0.0 {
                limit.velocity
            } else {
                f64::INFINITY
            },
            effort_limit: if given(2) && limit.effort > 0.0 {
                limit.effort
            } else {
                f64::INFINITY
            },
            damping: joint.dynamics.as_ref().map_or(0.0, |d| d.damping),
            friction: joint.dynamics.as_ref().map_or(0.0, |d| d.friction),
        }),
        joint_origin,
        inertia: RigidInertia::zero(),
        dof: None,
        mimic: None,
        origin_rotation,
    }
}

/// A frame named `*_ee` if any; otherwise the last frame of the deepest chain, leaving out
/// a gripper's fingers: bodies moved by a mimic joint, and a body whose joint a mimic joint
/// beside it (not carried by it) follows.
fn choose_ee_frame(frames: &[LinkFrame], bodies: &[Body]) -> FrameId {
    if let Some(i) = frames.iter().position(|f| f.name.ends_with("_ee")) {
        return FrameId(i);
    }
    let fingers = crate::model::finger_bodies(bodies);
    let finger = |body: BodyId| fingers[body.0];
    let depth = |body: BodyId| {
        let mut d = 0;
        let mut current = bodies[body.0].parent;
        while let Some(p) = current {
            d += 1;
            current = bodies[p.0].parent;
        }
        d
    };
    // Frames come in depth-first order, so among frames on the deepest body the last one
    // is the tip of its chain (fixed children follow their parent link).
    let mut best = 0;
    let mut best_depth = 0;
    for (i, frame) in frames.iter().enumerate() {
        if finger(frame.body) {
            continue;
        }
        let d = depth(frame.body);
        let continues_chain = i > 0 && frames[best].body == frame.body;
        if d > best_depth || (d == best_depth && continues_chain) {
            best = i;
            best_depth = d;
        }
    }
    FrameId(best)
}
