//! Reading URDF files through `urdf-rs`.
//!
//! `urdf-rs` reports malformed XML and schema violations without positions or element names
//! ("Elements not properly nested", "missing field `type`"). Before handing the text to it,
//! [`parse_urdf`] checks that the file is well-formed XML (reporting the line and column of the
//! first fault) and that the elements `urdf-rs` reads have the attributes it needs, with numbers
//! where numbers belong (reporting the link or joint and the line). What passes those checks and
//! still fails in `urdf-rs` is reported with its own message, on one line.

use crate::actuation::JointActuation;
use crate::description::{Cylinder, Description, Inertial, Joint, JointKind, Link, Mimic, Pose};
use crate::error::{Element, Error, Result};
use std::path::Path;

fn pose(p: &urdf_rs::Pose) -> Pose {
    Pose {
        xyz: p.xyz.0,
        rpy: p.rpy.0,
    }
}

/// Parses URDF text; `path` is only used in error messages.
pub fn parse_urdf(text: &str, path: &Path) -> Result<Description> {
    let root = xml::parse(text).map_err(|e| Error::syntax(path, e))?;
    check_schema(&root, path)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let message = e.to_string();
        // serde-xml-rs prefixes its custom errors with "custom: ", which tells the user nothing.
        let message = message.strip_prefix("custom: ").unwrap_or(&message);
        Error::syntax(path, format!("urdf-rs: {message}"))
    })?;
    let links = robot
        .links
        .iter()
        .map(|l| {
            let i = &l.inertial;
            let t = &i.inertia;
            let tensor = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
            // urdf-rs fills in an all-zero inertial when the element is absent.
            let absent = i.mass.value == 0.0 && tensor.iter().all(|&x| x == 0.0);
            Link {
                name: l.name.clone(),
                inertial: (!absent).then_some(Inertial {
                    origin: pose(&i.origin),
                    mass: i.mass.value,
                    inertia: tensor,
                }),
                cylinders: l
                    .collision
                    .iter()
                    .filter_map(|c| match c.geometry {
                        urdf_rs::Geometry::Cylinder { radius, length } => Some(Cylinder {
                            origin: pose(&c.origin),
                            radius,
                            length,
                        }),
                        _ => None,
                    })
                    .collect(),
            }
        })
        .collect();
    let joints = robot
        .joints
        .iter()
        .map(|j| {
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Floating => JointKind::Floating,
                urdf_rs::JointType::Planar => JointKind::Planar,
                urdf_rs::JointType::Spherical => JointKind::Spherical,
            };
            // Limits of -inf and +inf are no limits, as a continuous joint has none.
            let limited = matches!(kind, JointKind::Revolute | JointKind::Prismatic)
                && !(j.limit.lower == f64::NEG_INFINITY && j.limit.upper == f64::INFINITY);
            Joint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose(&j.origin),
                axis: j.axis.xyz.0,
                limits: limited.then_some([j.limit.lower, j.limit.upper]),
                // URDF's effort and velocity default to 0 when absent (URDF 1.2's velocity to
                // infinity); 0 and +infinity read as "not given", which is what they mean.
                effort: given(j.limit.effort),
                velocity: given(j.limit.velocity),
                mimic: j.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }),
                dynamics: j
                    .dynamics
                    .as_ref()
                    .map(|d| JointActuation {
                        damping: d.damping,
                        friction: d.friction,
                        ..Default::default()
                    })
                    .unwrap_or_default(),
            }
        })
        .collect();
    Ok(Description {
        name: robot.name.clone(),
        source: path.to_path_buf(),
        links,
        joints,
        options: Default::default(),
    })
}

/// The URDF joint types.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Checks the elements `urdf-rs` reads for the attributes and children it requires, and that
/// numbers are numbers, so that the error names the link or joint and the line.
fn check_schema(root: &xml::Element, path: &Path) -> Result<()> {
    if root.name != "robot" {
        return Err(Error::invalid(
            path,
            format!("<{}> (line {})", root.name, root.line),
            "the root element of a URDF must be <robot>",
        ));
    }
    // The `version` attribute as urdf-rs reads it: "major.minor", anything else is 1.0.
    let version = root
        .attr("version")
        .and_then(|v| {
            let (major, minor) = v.trim().split_once('.')?;
            Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
        })
        .unwrap_or((1, 0));
    for e in &root.children {
        match e.name.as_str() {
            "link" => {
                let el = named(e, path, "link")?;
                let c = Checker {
                    path,
                    el: &el,
                    version,
                };
                c.at_most_one(e, "inertial")?;
                for ch in &e.children {
                    match ch.name.as_str() {
                        "inertial" => {
                            c.origins(ch)?;
                            let mass = c.required_child(ch, "mass")?;
                            c.number(mass, "value", true)?;
                            let inertia = c.required_child(ch, "inertia")?;
                            for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                                c.number(inertia, a, true)?;
                            }
                        }
                        "visual" | "collision" => {
                            c.origins(ch)?;
                            c.geometry(c.required_child(ch, "geometry")?)?;
                            if ch.name == "visual" {
                                c.at_most_one(ch, "material")?;
                                for m in ch.children.iter().filter(|m| m.name == "material") {
                                    c.material(m)?;
                                }
                            }
                        }
                        _ => {}
                    }
                }
            }
            "joint" => {
                let el = named(e, path, "joint")?;
                let c = Checker {
                    path,
                    el: &el,
                    version,
                };
                match e.attr("type") {
                    None => return Err(c.err(e, "has no type attribute")),
                    Some(t) if !JOINT_TYPES.contains(&t) => {
                        return Err(c.err(
                            e,
                            format!(
                                "unknown joint type '{t}' (URDF types: {})",
                                JOINT_TYPES.join(", ")
                            ),
                        ))
                    }
                    Some(_) => {}
                }
                c.origins(e)?;
                for (tag, attr) in [("parent", "link"), ("child", "link")] {
                    let ch = c.required_child(e, tag)?;
                    c.at_most_one(e, tag)?;
                    if ch.attr(attr).is_none() {
                        return Err(c.err(ch, format!("<{tag}> has no {attr} attribute")));
                    }
                }
                for ch in &e.children {
                    match ch.name.as_str() {
                        "axis" => c.vector(ch, "xyz", 3, true)?,
                        "limit" => {
                            for a in ["lower", "upper", "effort"] {
                                c.number(ch, a, false)?;
                            }
                            // URDF 1.2 makes every limit optional (no limit).
                            c.number(ch, "velocity", version < (1, 2))?;
                        }
                        "mimic" => {
                            if ch.attr("joint").is_none() {
                                return Err(c.err(ch, "<mimic> has no joint attribute"));
                            }
                            c.number(ch, "multiplier", false)?;
                            c.number(ch, "offset", false)?;
                        }
                        "calibration" => {
                            c.number(ch, "rising", false)?;
                            c.number(ch, "falling", false)?;
                        }
                        "dynamics" => {
                            c.number(ch, "damping", false)?;
                            c.number(ch, "friction", false)?;
                        }
                        "safety_controller" => {
                            for a in ["soft_lower_limit", "soft_upper_limit", "k_position"] {
                                c.number(ch, a, false)?;
                            }
                            c.number(ch, "k_velocity", true)?;
                        }
                        _ => {}
                    }
                }
            }
            "material" => {
                let el = Element::Field(match e.attr("name") {
                    Some(n) => format!("material '{n}'"),
                    None => format!("<material> (line {})", e.line),
                });
                Checker {
                    path,
                    el: &el,
                    version,
                }
                .material(e)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// The element of a named `<link>` or `<joint>` (`kind`): `link 'name'`.
fn named(e: &xml::Element, path: &Path, kind: &str) -> Result<Element> {
    match e.attr("name") {
        Some(n) if !n.trim().is_empty() => Ok(if kind == "link" {
            Element::Link(n.to_string())
        } else {
            Element::Joint(n.to_string())
        }),
        _ => Err(Error::invalid(
            path,
            format!("<{kind}> (line {})", e.line),
            "has no name attribute",
        )),
    }
}

/// Schema checks inside one link, joint or material.
struct Checker<'a> {
    path: &'a Path,
    el: &'a Element,
    /// URDF version (major, minor).
    version: (u32, u32),
}

impl Checker<'_> {
    fn err(&self, at: &xml::Element, message: impl std::fmt::Display) -> Error {
        Error::invalid(self.path, self.el, format!("{message} (line {})", at.line))
    }

    fn required_child<'e>(&self, e: &'e xml::Element, tag: &str) -> Result<&'e xml::Element> {
        e.child(tag)
            .ok_or_else(|| self.err(e, format!("<{}> has no <{tag}>", e.name)))
    }

    fn at_most_one(&self, e: &xml::Element, tag: &str) -> Result<()> {
        if let Some(second) = e.children.iter().filter(|c| c.name == tag).nth(1) {
            return Err(self.err(second, format!("<{}> has more than one <{tag}>", e.name)));
        }
        Ok(())
    }

    /// One number, as `urdf-rs` parses it (NaN and infinities are left to the mechanism, which
    /// says which quantity they are in).
    fn number(&self, e: &xml::Element, attr: &str, required: bool) -> Result<()> {
        match e.attr(attr) {
            None if required => Err(self.err(e, format!("<{}> has no {attr} attribute", e.name))),
            None => Ok(()),
            Some(v) if v.trim().parse::<f64>().is_ok() => Ok(()),
            Some(v) => Err(self.err(
                e,
                format!(
                    "<{}> {attr} \"{}\" is not a number",
                    e.name,
                    xml::shorten(v)
                ),
            )),
        }
    }

    /// A vector of `n` numbers separated by whitespace. `urdf-rs` silently drops words that do
    /// not parse (`"0 abc 0 0"` reads as three zeros); this does not.
    fn vector(&self, e: &xml::Element, attr: &str, n: usize, required: bool) -> Result<()> {
        let Some(v) = e.attr(attr) else {
            if required {
                return Err(self.err(e, format!("<{}> has no {attr} attribute", e.name)));
            }
            return Ok(());
        };
        let words: Vec<&str> = v.split_whitespace().collect();
        if words.len() != n || words.iter().any(|w| w.parse::<f64>().is_err()) {
            return Err(self.err(
                e,
                format!(
                    "<{}> {attr} \"{}\" is not {n} numbers",
                    e.name,
                    xml::shorten(v)
                ),
            ));
        }
        Ok(())
    }

    fn origins(&self, e: &xml::Element) -> Result<()> {
        self.at_most_one(e, "origin")?;
        if let Some(o) = e.child("origin") {
            self.vector(o, "xyz", 3, false)?;
            self.vector(o, "rpy", 3, false)?;
            // URDF 1.1 adds quat_xyzw (older versions ignore it, as urdfdom does).
            if self.version >= (1, 1) && o.attr("quat_xyzw").is_some() {
                if o.attr("rpy").is_some() {
                    return Err(self.err(o, "<origin> has both rpy and quat_xyzw; give one"));
                }
                self.vector(o, "quat_xyzw", 4, true)?;
            }
        }
        Ok(())
    }

    fn geometry(&self, g: &xml::Element) -> Result<()> {
        let shapes: Vec<&xml::Element> = g.children.iter().collect();
        let [shape] = shapes.as_slice() else {
            return Err(self.err(
                g,
                format!(
                    "<geometry> must hold exactly one shape, it holds {}",
                    shapes.len()
                ),
            ));
        };
        let sizes: &[&str] = match shape.name.as_str() {
            "box" => {
                self.vector(shape, "size", 3, true)?;
                &["size"]
            }
            "cylinder" | "capsule" => {
                self.number(shape, "radius", true)?;
                self.number(shape, "length", true)?;
                &["radius", "length"]
            }
            "sphere" => {
                self.number(shape, "radius", true)?;
                &["radius"]
            }
            _ => &[],
        };
        // URDF 1.2 requires positive finite sizes (urdf-rs checks it without naming the link).
        if self.version >= (1, 2) {
            for &a in sizes {
                let v = shape.attr(a).unwrap_or_default();
                if v.split_whitespace()
                    .any(|w| !w.parse::<f64>().is_ok_and(|x| x.is_finite() && x > 0.0))
                {
                    return Err(self.err(
                        shape,
                        format!(
                            "<{}> {a} \"{}\" must be positive and finite",
                            shape.name,
                            xml::shorten(v)
                        ),
                    ));
                }
            }
        }
        match shape.name.as_str() {
            "box" | "cylinder" | "capsule" | "sphere" => Ok(()),
            "mesh" => {
                if shape.attr("filename").is_none() {
                    return Err(self.err(shape, "<mesh> has no filename attribute"));
                }
                self.vector(shape, "scale", 3, false)
            }
            other => Err(self.err(
                shape,
                format!("unknown geometry <{other}> (URDF shapes: box, cylinder, capsule, sphere, mesh)"),
            )),
        }
    }

    fn material(&self, m: &xml::Element) -> Result<()> {
        if m.attr("name").is_none() {
            return Err(self.err(m, "<material> has no name attribute"));
        }
        if let Some(c) = m.child("color") {
            self.vector(c, "rgba", 4, true)?;
        }
        if let Some(t) = m.child("texture") {
            if t.attr("filename").is_none() {
                return Err(self.err(t, "<texture> has no filename attribute"));
            }
        }
        Ok(())
    }
}

/// A small well-formedness checker for XML that builds an element tree with positions.
///
/// It accepts what XML 1.0 allows in practice for robot descriptions (declaration, comments,
/// processing instructions, a DOCTYPE, CDATA, character and the five predefined entity
/// references) and reports the first fault with its line and column, on one line.
mod xml {
    use std::fmt;

    /// An element: name, attributes, child elements and where its start tag begins.
    #[derive(Debug)]
    pub struct Element {
        pub name: String,
        pub attrs: Vec<(String, String)>,
        pub children: Vec<Element>,
        pub line: usize,
        pub col: usize,
    }

    impl Element {
        pub fn attr(&self, name: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| v.as_str())
        }

        pub fn child(&self, name: &str) -> Option<&Element> {
            self.children.iter().find(|c| c.name == name)
        }

        /// `<link name="arm">`-style description for messages.
        fn describe(&self) -> String {
            match self.attr("name") {
                Some(n) => format!("<{} name=\"{}\">", self.name, shorten(n)),
                None => format!("<{}>", self.name),
            }
        }
    }

    /// The first well-formedness fault.
    #[derive(Debug)]
    pub struct SyntaxError {
        pub line: usize,
        pub col: usize,
        pub message: String,
    }

    impl fmt::Display for SyntaxError {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(
                f,
                "line {}, column {}: {}",
                self.line, self.col, self.message
            )
        }
    }

    /// Quotes at most 40 characters of user text, on one line.
    pub fn shorten(s: &str) -> String {
        let one: String = s
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        if one.chars().count() > 40 {
            format!("{}...", one.chars().take(40).collect::<String>())
        } else {
            one
        }
    }

    struct Scanner<'a> {
        chars: std::iter::Peekable<std::str::Chars<'a>>,
        rest: &'a str,
        line: usize,
        col: usize,
    }

    type Res<T> = Result<T, SyntaxError>;

    impl<'a> Scanner<'a> {
        fn new(text: &'a str) -> Self {
            let text = text.strip_prefix('\u{feff}').unwrap_or(text);
            Scanner {
                chars: text.chars().peekable(),
                rest: text,
                line: 1,
                col: 1,
            }
        }

        fn peek(&mut self) -> Option<char> {
            self.chars.peek().copied()
        }

        fn starts_with(&self, s: &str) -> bool {
            self.rest.starts_with(s)
        }

        fn bump(&mut self) -> Option<char> {
            let c = self.chars.next()?;
            self.rest = &self.rest[c.len_utf8()..];
            if c == '\n' {
                self.line += 1;
                self.col = 1;
            } else {
                self.col += 1;
            }
            Some(c)
        }

        fn skip(&mut self, n: usize) {
            for _ in 0..n {
                self.bump();
            }
        }

        fn pos(&self) -> (usize, usize) {
            (self.line, self.col)
        }

        fn error_at(&self, (line, col): (usize, usize), message: impl Into<String>) -> SyntaxError {
            SyntaxError {
                line,
                col,
                message: message.into(),
            }
        }

        fn error(&self, message: impl Into<String>) -> SyntaxError {
            self.error_at(self.pos(), message)
        }

        fn skip_ws(&mut self) -> bool {
            let mut any = false;
            while matches!(self.peek(), Some(' ' | '\t' | '\r' | '\n')) {
                self.bump();
                any = true;
            }
            any
        }

        /// Skips to just after `end`; `what` names the construct for the error at end of file.
        fn skip_past(&mut self, end: &str, what: &str, start: (usize, usize)) -> Res<()> {
            loop {
                if self.starts_with(end) {
                    self.skip(end.chars().count());
                    return Ok(());
                }
                if self.bump().is_none() {
                    return Err(self.error(format!(
                        "unexpected end of file inside the {what} that starts at line {}, column {}",
                        start.0, start.1
                    )));
                }
            }
        }

        fn name(&mut self, what: &str) -> Res<String> {
            let start = self.pos();
            let mut s = String::new();
            match self.peek() {
                Some(c) if is_name_start(c) => {}
                Some(c) => {
                    return Err(self.error(format!("expected {what}, found {}", show(c))));
                }
                None => return Err(self.error(format!("expected {what}, found end of file"))),
            }
            while let Some(c) = self.peek() {
                if !is_name_char(c) {
                    break;
                }
                if s.len() >= MAX_NAME_BYTES {
                    return Err(self.error_at(
                        start,
                        format!(
                            "the name '{}' is longer than the limit of {MAX_NAME_BYTES} bytes",
                            shorten(&s)
                        ),
                    ));
                }
                s.push(c);
                self.bump();
            }
            Ok(s)
        }

        /// An entity or character reference after `&` (already consumed at `start`).
        fn reference(&mut self, start: (usize, usize)) -> Res<char> {
            let mut body = String::new();
            loop {
                match self.peek() {
                    Some(';') => {
                        self.bump();
                        break;
                    }
                    Some(c) if (c.is_alphanumeric() || c == '#') && body.len() < 12 => {
                        body.push(c);
                        self.bump();
                    }
                    _ => {
                        return Err(self.error_at(
                            start,
                            "'&' must start an entity reference such as &amp; (write & as &amp;)",
                        ))
                    }
                }
            }
            let c = match body.as_str() {
                "amp" => Some('&'),
                "lt" => Some('<'),
                "gt" => Some('>'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                b if b.starts_with("#x") => u32::from_str_radix(&b[2..], 16)
                    .ok()
                    .and_then(char::from_u32),
                b if b.starts_with('#') => b[1..].parse::<u32>().ok().and_then(char::from_u32),
                _ => None,
            };
            c.ok_or_else(|| self.error_at(start, format!("unknown entity reference &{body};")))
        }

        /// Comments, processing instructions and a DOCTYPE outside the root element.
        fn misc(&mut self, allow_doctype: bool) -> Res<()> {
            loop {
                self.skip_ws();
                let start = self.pos();
                if self.starts_with("<!--") {
                    self.skip(4);
                    self.skip_past("-->", "comment", start)?;
                } else if self.starts_with("<?") {
                    self.skip(2);
                    self.skip_past("?>", "processing instruction", start)?;
                } else if allow_doctype && self.starts_with("<!DOCTYPE") {
                    self.skip(9);
                    let mut depth = 0usize;
                    loop {
                        match self.bump() {
                            Some('[') => depth += 1,
                            Some(']') => depth = depth.saturating_sub(1),
                            Some('>') if depth == 0 => break,
                            Some(_) => {}
                            None => {
                                return Err(self.error(format!(
                                    "unexpected end of file inside the DOCTYPE that starts at line {}, column {}",
                                    start.0, start.1
                                )))
                            }
                        }
                    }
                } else {
                    return Ok(());
                }
            }
        }

        /// A start tag after `<` (consumed at `start`); returns the element and whether it is
        /// empty (`/>`).
        fn start_tag(&mut self, start: (usize, usize)) -> Res<(Element, bool)> {
            let name = self.name("an element name after '<'")?;
            let mut e = Element {
                name,
                attrs: Vec::new(),
                children: Vec::new(),
                line: start.0,
                col: start.1,
            };
            let mut names: std::collections::HashSet<String> = std::collections::HashSet::new();
            loop {
                let ws = self.skip_ws();
                match self.peek() {
                    Some('>') => {
                        self.bump();
                        return Ok((e, false));
                    }
                    Some('/') => {
                        self.bump();
                        if self.peek() != Some('>') {
                            return Err(self.error(format!(
                                "expected '>' after '/' in the start tag of {}",
                                e.describe()
                            )));
                        }
                        self.bump();
                        return Ok((e, true));
                    }
                    None => {
                        return Err(self.error(format!(
                        "unexpected end of file inside the start tag of <{}> at line {}, column {}",
                        e.name, start.0, start.1
                    )))
                    }
                    Some(c) => {
                        if !ws || !is_name_start(c) {
                            return Err(self.error(format!(
                                "expected an attribute name, '>' or '/>' in the start tag of <{}>, found {}",
                                e.name,
                                show(c)
                            )));
                        }
                    }
                }
                let apos = self.pos();
                if e.attrs.len() >= MAX_ATTRIBUTES {
                    return Err(self.error_at(
                        apos,
                        format!(
                            "<{}> has more than the limit of {MAX_ATTRIBUTES} attributes",
                            e.name
                        ),
                    ));
                }
                let attr = self.name("an attribute name")?;
                self.skip_ws();
                if self.peek() != Some('=') {
                    return Err(self.error(format!(
                        "expected '=' after attribute '{attr}' of <{}>",
                        e.name
                    )));
                }
                self.bump();
                self.skip_ws();
                let quote = match self.peek() {
                    Some(q @ ('"' | '\'')) => q,
                    _ => {
                        return Err(self.error(format!(
                            "the value of attribute '{attr}' of <{}> must be quoted",
                            e.name
                        )))
                    }
                };
                let vpos = self.pos();
                self.bump();
                let mut value = String::new();
                loop {
                    let here = self.pos();
                    match self.bump() {
                        Some(c) if c == quote => break,
                        Some('<') => {
                            return Err(self.error_at(
                                here,
                                format!(
                                    "'<' in the value of attribute '{attr}' of <{}>, which opens at line {}, column {}: is a closing quote missing?",
                                    e.name, vpos.0, vpos.1
                                ),
                            ))
                        }
                        Some('&') => value.push(self.reference(here)?),
                        Some(c) => value.push(c),
                        None => {
                            return Err(self.error(format!(
                                "unexpected end of file in the value of attribute '{attr}' of <{}> that opens at line {}, column {}",
                                e.name, vpos.0, vpos.1
                            )))
                        }
                    }
                }
                // A linear scan for the usual few attributes, a set beyond (quadratic time
                // otherwise for a tag with very many).
                let duplicate = if e.attrs.len() < 16 {
                    e.attrs.iter().any(|(n, _)| *n == attr)
                } else {
                    if names.is_empty() {
                        names.extend(e.attrs.iter().map(|(n, _)| n.clone()));
                    }
                    !names.insert(attr.clone())
                };
                if duplicate {
                    return Err(self.error_at(
                        apos,
                        format!("duplicate attribute '{attr}' in <{}>", e.name),
                    ));
                }
                e.attrs.push((attr, value));
            }
        }
    }

    fn is_name_start(c: char) -> bool {
        c.is_alphabetic() || c == '_' || c == ':'
    }

    fn is_name_char(c: char) -> bool {
        is_name_start(c) || c.is_ascii_digit() || c == '-' || c == '.' || c.is_alphanumeric()
    }

    fn show(c: char) -> String {
        if c.is_control() || c.is_whitespace() {
            format!("{:?}", c)
        } else {
            format!("'{c}'")
        }
    }

    /// Deepest element nesting accepted (deeper trees would overflow the stack of recursive
    /// consumers such as `urdf-rs`).
    pub const MAX_DEPTH: usize = 256;

    /// Most attributes of one element (the limit of `xml-rs`, which `urdf-rs` uses, and which
    /// reports it without a position).
    pub const MAX_ATTRIBUTES: usize = 1 << 16;

    /// Longest element or attribute name, bytes (below the limit of `xml-rs`, 2^18, which it
    /// also reports without a position).
    pub const MAX_NAME_BYTES: usize = 1 << 16;

    /// Parses `text` into its root element.
    pub fn parse(text: &str) -> Result<Element, SyntaxError> {
        let mut s = Scanner::new(text);
        s.misc(true)?;
        match s.peek() {
            None => return Err(s.error("the file has no XML element (is it empty?)")),
            Some('<') => {}
            Some(_) => {
                return Err(s.error("text before the root element; a URDF starts with <robot>"))
            }
        }
        // Open elements; the root is completed when the stack empties.
        let mut stack: Vec<Element> = Vec::new();
        let root = loop {
            let start = s.pos();
            if stack.is_empty() {
                // At the root's start tag.
                s.bump();
                let (e, empty) = s.start_tag(start)?;
                if empty {
                    break e;
                }
                stack.push(e);
                continue;
            }
            match s.peek() {
                None => {
                    let open = stack.last().expect("stack is not empty");
                    return Err(s.error(format!(
                        "unexpected end of file: {} from line {}, column {} is not closed",
                        open.describe(),
                        open.line,
                        open.col
                    )));
                }
                Some('<') => {
                    if s.starts_with("<!--") {
                        s.skip(4);
                        s.skip_past("-->", "comment", start)?;
                    } else if s.starts_with("<![CDATA[") {
                        s.skip(9);
                        s.skip_past("]]>", "CDATA section", start)?;
                    } else if s.starts_with("<?") {
                        s.skip(2);
                        s.skip_past("?>", "processing instruction", start)?;
                    } else if s.starts_with("</") {
                        s.skip(2);
                        let name = s.name("an element name after '</'")?;
                        s.skip_ws();
                        if s.peek() != Some('>') {
                            return Err(
                                s.error(format!("expected '>' to end the closing tag </{name}>"))
                            );
                        }
                        s.bump();
                        let open = stack.pop().expect("stack is not empty");
                        if name != open.name {
                            return Err(s.error_at(
                                start,
                                format!(
                                    "found </{name}>, expected </{}> to close {} from line {}, column {}",
                                    open.name,
                                    open.describe(),
                                    open.line,
                                    open.col
                                ),
                            ));
                        }
                        match stack.last_mut() {
                            Some(parent) => parent.children.push(open),
                            None => break open,
                        }
                    } else {
                        s.bump();
                        let (e, empty) = s.start_tag(start)?;
                        if empty {
                            stack
                                .last_mut()
                                .expect("stack is not empty")
                                .children
                                .push(e);
                        } else if stack.len() >= MAX_DEPTH {
                            return Err(s.error_at(
                                start,
                                format!("elements are nested more than {MAX_DEPTH} deep"),
                            ));
                        } else {
                            stack.push(e);
                        }
                    }
                }
                Some('&') => {
                    s.bump();
                    s.reference(start)?;
                }
                Some(_) => {
                    s.bump();
                }
            }
        };
        s.misc(false)?;
        if s.peek().is_some() {
            return Err(s.error(format!(
                "content after the end of the root element <{}>",
                root.name
            )));
        }
        Ok(root)
    }

    #[cfg(test)]
    mod tests {
        use super::parse;

        fn err(text: &str) -> String {
            parse(text).unwrap_err().to_string()
        }

        #[test]
        fn well_formed() {
            let e = parse(
                "\u{feff}<?xml version=\"1.0\"?>\n<!DOCTYPE robot [ <!ENTITY x \"y\"> ]>\n<!-- c -->\n<robot name='r &amp; s'>\n  <link name=\"a\"><![CDATA[<x>]]>&#65;&#x42;</link>\n  <joint name=\"j\"/>\n</robot>\n<!-- after -->\n",
            )
            .unwrap();
            assert_eq!(e.name, "robot");
            assert_eq!(e.attr("name"), Some("r & s"));
            assert_eq!(e.children.len(), 2);
            assert_eq!((e.children[0].line, e.children[0].col), (5, 3));
        }

        #[test]
        fn faults_have_positions() {
            assert_eq!(
                err("<robot>\n  <link name=\"a\">\n  </lnk>\n</robot>"),
                "line 3, column 3: found </lnk>, expected </link> to close <link name=\"a\"> from line 2, column 3"
            );
            assert_eq!(
                err("<robot>\n  <link name=\"a\">\n"),
                "line 3, column 1: unexpected end of file: <link name=\"a\"> from line 2, column 3 is not closed"
            );
            assert_eq!(
                err("<robot a=\"1\" a=\"2\"/>"),
                "line 1, column 14: duplicate attribute 'a' in <robot>"
            );
            assert_eq!(
                err("<robot a=\"1\"b=\"2\"/>"),
                "line 1, column 13: expected an attribute name, '>' or '/>' in the start tag of <robot>, found 'b'"
            );
            assert_eq!(
                err("<robot>&nbsp;</robot>"),
                "line 1, column 8: unknown entity reference &nbsp;"
            );
            assert_eq!(
                err("<robot/><robot/>"),
                "line 1, column 9: content after the end of the root element <robot>"
            );
            assert_eq!(
                err(""),
                "line 1, column 1: the file has no XML element (is it empty?)"
            );
            assert_eq!(
                err("<robot><!-- x </robot>"),
                "line 1, column 23: unexpected end of file inside the comment that starts at line 1, column 8"
            );
            assert_eq!(
                err("<robot a=1/>"),
                "line 1, column 10: the value of attribute 'a' of <robot> must be quoted"
            );
        }

        #[test]
        fn deep_nesting_is_refused() {
            let ok = "<a>".repeat(200) + &"</a>".repeat(200);
            assert!(parse(&ok).is_ok());
            let text = "<a>".repeat(100_000) + &"</a>".repeat(100_000);
            assert_eq!(
                err(&text),
                "line 1, column 769: elements are nested more than 256 deep"
            );
        }
    }
}

/// A URDF effort or velocity limit: `None` for 0 (absent) and +infinity (no limit).
fn given(v: f64) -> Option<f64> {
    (v != 0.0 && v != f64::INFINITY).then_some(v)
}
