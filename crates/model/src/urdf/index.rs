//! The first stage: the document read once with quick-xml for what the URDF reader does not
//! keep or does not place: well-formedness, every element's position, joint types, which
//! `<limit>` attributes are given, required children, and numbers that are numbers.

use std::collections::HashMap;

use quick_xml::events::{BytesStart, Event};

use super::document::{Document, line_column};
use crate::error::ModelError;
use crate::input::MAX_MAGNITUDE;

/// Where each `<link>` and `<joint>` starts in the document, and what urdf-rs does not keep.
pub(super) struct XmlIndex {
    pub links: HashMap<String, (usize, usize)>,
    pub joints: HashMap<String, JointEntry>,
}

/// What the index knows of a `<joint>`.
pub(super) struct JointEntry {
    pub line: usize,
    pub column: usize,
    pub kind: String,
    pub has_limit: bool,
    /// Which of lower, upper, effort, velocity the `<limit>` gives.
    pub limit_attributes: [bool; 4],
    pub limit_position: (usize, usize),
    pub has_parent: bool,
    pub has_child: bool,
    pub mimic_position: Option<(usize, usize)>,
}

impl XmlIndex {
    /// Where link `name` starts.
    pub fn link_at(&self, name: &str) -> Option<(usize, usize)> {
        self.links.get(name).copied()
    }

    /// Where joint `name` starts.
    pub fn joint_at(&self, name: &str) -> Option<(usize, usize)> {
        self.joints.get(name).map(|e| (e.line, e.column))
    }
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

/// The index being built, element by element.
struct Indexer<'d, 'a> {
    document: &'d Document<'a>,
    depth: usize,
    saw_root: bool,
    links: HashMap<String, (usize, usize)>,
    joints: HashMap<String, JointEntry>,
    open_joint: Option<String>,
    open_link: Option<String>,
    open_inertial: Option<InertialEntry>,
    inertials: Vec<(String, Option<InertialEntry>)>,
    /// The open elements: tag, where it starts, and the tags of its children so far.
    open: Vec<(String, usize, Vec<String>)>,
}

/// An element as the index meets it: its tag, where it starts (byte offset and line,
/// column), and whether it is empty (`<x/>`).
struct Element<'e, 'x> {
    tag: String,
    offset: usize,
    position: (usize, usize),
    empty: bool,
    xml: &'e BytesStart<'x>,
}

/// Reads the document once: its index, or the first problem found.
pub(super) fn index(document: &Document<'_>) -> Result<XmlIndex, ModelError> {
    let mut reader = quick_xml::Reader::from_str(document.text);
    let mut indexer = Indexer {
        document,
        depth: 0,
        saw_root: false,
        links: HashMap::new(),
        joints: HashMap::new(),
        open_joint: None,
        open_link: None,
        open_inertial: None,
        inertials: Vec::new(),
        open: Vec::new(),
    };
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            document.malformed(Some(reader.error_position() as usize), e.to_string())
        })?;
        let (xml, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                indexer.end()?;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let offset = start + document.text[start..].find('<').unwrap_or(0);
        indexer.element(&Element {
            tag: String::from_utf8_lossy(xml.name().as_ref()).into_owned(),
            offset,
            position: line_column(document.text, offset),
            empty,
            xml,
        })?;
    }
    indexer.finish()
}

impl Indexer<'_, '_> {
    /// The value of attribute `key` of `element`, if it has one.
    fn attribute(
        &self,
        element: &Element<'_, '_>,
        key: &str,
    ) -> Result<Option<String>, ModelError> {
        match element.xml.try_get_attribute(key) {
            Ok(Some(a)) => a
                .unescape_value()
                .map(|v| Some(v.into_owned()))
                .map_err(|e| self.document.malformed(Some(element.offset), e.to_string())),
            Ok(None) => Ok(None),
            Err(e) => Err(self.document.malformed(Some(element.offset), e.to_string())),
        }
    }

    /// An element starts (or is empty): checked, and recorded where it matters.
    fn element(&mut self, element: &Element<'_, '_>) -> Result<(), ModelError> {
        let (tag, offset) = (&element.tag, element.offset);
        self.check_numbers(tag, element.xml, offset)?;
        if let Some((parent, _, siblings)) = self.open.last_mut() {
            if single_children(parent).contains(&tag.as_str()) && siblings.contains(tag) {
                return Err(self.document.malformed(
                    Some(offset),
                    format!("a second <{tag}> in one <{parent}>: it takes one"),
                ));
            }
            siblings.push(tag.clone());
        }
        if element.empty {
            self.check_children(tag, offset, &[])?;
        }
        match self.depth {
            0 => self.root(element)?,
            1 if tag == "link" || tag == "joint" => self.top_level(element)?,
            2 if self.open_joint.is_some() => self.in_joint(element)?,
            2 if tag == "inertial" && self.open_link.is_some() => self.inertial(element),
            3 if self.open_inertial.is_some() => self.in_inertial(element),
            _ => {}
        }
        if !element.empty {
            self.depth += 1;
            self.open.push((tag.clone(), offset, Vec::new()));
            if self.depth > MAX_DEPTH {
                return Err(self.document.malformed(
                    Some(offset),
                    format!("elements nest deeper than {MAX_DEPTH} levels"),
                ));
            }
        }
        Ok(())
    }

    /// An element ends.
    fn end(&mut self) -> Result<(), ModelError> {
        if let Some((tag, at, children)) = self.open.pop() {
            self.check_children(&tag, at, &children)?;
        }
        self.depth = self.depth.saturating_sub(1);
        if self.depth == 1 {
            self.open_joint = None;
            self.open_link = None;
        }
        if self.depth == 2 && self.open_inertial.is_some() {
            let link = self.open_link.clone().unwrap_or_default();
            self.inertials.push((link, self.open_inertial.take()));
        }
        Ok(())
    }

    /// The top-level element: one `<robot>`.
    fn root(&mut self, element: &Element<'_, '_>) -> Result<(), ModelError> {
        if self.saw_root {
            return Err(self
                .document
                .malformed(Some(element.offset), "more than one top-level element"));
        }
        self.saw_root = true;
        self.document.root.set(element.position);
        if element.tag != "robot" {
            return Err(self.document.malformed(
                Some(element.offset),
                format!(
                    "the top-level element is <{}>, a URDF needs <robot>",
                    element.tag
                ),
            ));
        }
        Ok(())
    }

    /// A `<link>` or `<joint>` of the robot: its name (unique), and a joint's type.
    fn top_level(&mut self, element: &Element<'_, '_>) -> Result<(), ModelError> {
        let (tag, position) = (&element.tag, element.position);
        let Some(name) = self.attribute(element, "name")? else {
            return Err(ModelError::Invalid {
                location: self.document.at(Some(position)),
                element: format!("<{tag}>"),
                message: "missing the name attribute".into(),
            });
        };
        if tag == "link" {
            if !element.empty {
                self.open_link = Some(name.clone());
            }
            if self.links.insert(name.clone(), position).is_some() {
                return Err(self.document.invalid(
                    Some(position),
                    format!("link \"{name}\""),
                    "a second link with this name",
                ));
            }
            return Ok(());
        }
        let element_name = format!("joint \"{name}\"");
        let kind = self.attribute(element, "type")?;
        let problem = match kind.as_deref() {
            None => Some("missing the type attribute".to_string()),
            Some("revolute" | "continuous" | "prismatic" | "fixed") => None,
            Some(other @ ("floating" | "planar" | "spherical")) => Some(format!(
                "unsupported joint type \"{other}\" (workcell models revolute, continuous, \
                 prismatic and fixed joints)"
            )),
            Some(other) => Some(format!(
                "unknown joint type \"{other}\" (expected revolute, continuous, prismatic or \
                 fixed)"
            )),
        };
        if let Some(problem) = problem {
            return Err(self.document.invalid(Some(position), element_name, problem));
        }
        let entry = JointEntry {
            line: position.0,
            column: position.1,
            kind: kind.unwrap_or_default(),
            has_limit: false,
            limit_attributes: [false; 4],
            limit_position: position,
            has_parent: false,
            has_child: false,
            mimic_position: None,
        };
        if self.joints.insert(name.clone(), entry).is_some() {
            return Err(self.document.invalid(
                Some(position),
                element_name,
                "a second joint with this name",
            ));
        }
        if !element.empty {
            self.open_joint = Some(name);
        }
        Ok(())
    }

    /// A child of the open `<joint>`: its `<limit>`, `<parent>`, `<child>` and `<mimic>`.
    fn in_joint(&mut self, element: &Element<'_, '_>) -> Result<(), ModelError> {
        let mut given = [false; 4];
        if element.tag == "limit" {
            for (i, key) in LIMIT_ATTRIBUTES.iter().enumerate() {
                given[i] = self.attribute(element, key)?.is_some();
            }
        }
        let name = self.open_joint.as_ref().expect("a joint is open");
        let Some(entry) = self.joints.get_mut(name) else {
            return Ok(());
        };
        match element.tag.as_str() {
            "limit" => {
                entry.has_limit = true;
                entry.limit_position = element.position;
                entry.limit_attributes = given;
            }
            "parent" => entry.has_parent = true,
            "child" => entry.has_child = true,
            "mimic" => entry.mimic_position = Some(element.position),
            _ => {}
        }
        Ok(())
    }

    /// A link's `<inertial>`.
    fn inertial(&mut self, element: &Element<'_, '_>) {
        self.open_inertial = Some(InertialEntry {
            position: element.position,
            has_mass: false,
            has_inertia: false,
        });
        if element.empty {
            let link = self.open_link.clone().unwrap_or_default();
            self.inertials.push((link, self.open_inertial.take()));
        }
    }

    /// A child of the open `<inertial>`: its `<mass>` and `<inertia>`.
    fn in_inertial(&mut self, element: &Element<'_, '_>) {
        let inertial = self.open_inertial.as_mut().expect("an inertial is open");
        match element.tag.as_str() {
            "mass" => inertial.has_mass = true,
            "inertia" => inertial.has_inertia = true,
            _ => {}
        }
    }

    /// The end of the document: nothing left open, a `<robot>` seen, every required
    /// element there.
    fn finish(self) -> Result<XmlIndex, ModelError> {
        if let Some((tag, at, _)) = self.open.last() {
            let (line, column) = line_column(self.document.text, *at);
            return Err(self.document.malformed(
                Some(self.document.text.len()),
                format!(
                    "the document ends inside <{tag}> (opened at line {line}, column {column}): \
                     is the file cut short?"
                ),
            ));
        }
        if !self.saw_root {
            return Err(self
                .document
                .malformed(Some(0), "the document has no <robot> element"));
        }
        self.check_required_elements(&self.joints, &self.inertials)?;
        Ok(XmlIndex {
            links: self.links,
            joints: self.joints,
        })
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
                return Err(self
                    .document
                    .malformed(Some(offset), "<geometry> holds more than one shape"));
            }
            _ => None,
        };
        match missing {
            Some(what) => Err(self
                .document
                .malformed(Some(offset), format!("<{tag}> needs {what}"))),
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
                return Err(self
                    .document
                    .invalid(at, element, format!("missing {missing}")));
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
                    return Err(self.document.invalid(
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
                return Err(self.document.invalid(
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
                .map_err(|e| self.document.malformed(Some(offset), e.to_string()))?;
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
                return Err(self.document.invalid(
                    Some(line_column(self.document.text, offset)),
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
                return Err(self.document.invalid(
                    Some(line_column(self.document.text, offset)),
                    format!("<{tag}>"),
                    format!("{key}=\"{value}\" must be {what}"),
                ));
            }
        }
        Ok(())
    }
}
