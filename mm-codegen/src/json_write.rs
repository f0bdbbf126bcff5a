//! A description written in the project's JSON format ([`crate::json`]): self-contained (links
//! and joints, never a reference to a URDF), with every option the description carries, so
//! that [`crate::json::parse_json`] reads back the same [`Description`] (its `source` aside).
//! `mm inspect ROBOT --emit-json` prints it; it is how a URDF becomes an editable JSON file.
//!
//! Numbers are written as serde_json writes `f64`: the shortest text that reads back as the
//! same bits, so the round trip is exact. JSON has no infinities: a description with an
//! infinite number (a one-sided infinite limit, an unused infinite friction value) is refused
//! with the joint and field named. Arrays of numbers are written on one line.

use crate::actuation::Term;
use crate::description::{Description, Joint, Link, Pose};
use serde::Serialize;
use std::collections::BTreeMap;

/// The top level, in the order a reader expects: name, links, joints, then the options.
#[derive(Serialize)]
struct Top<'a> {
    name: &'a str,
    links: Vec<LinkOut<'a>>,
    joints: Vec<JointOut<'a>>,
    platform: PlatformOut<'a>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    lock: BTreeMap<&'a str, f64>,
    #[serde(skip_serializing_if = "<[String]>::is_empty")]
    actuated: &'a [String],
    #[serde(skip_serializing_if = "Option::is_none")]
    actuators: Option<ActuatorsOut>,
}

#[derive(Serialize)]
struct PlatformOut<'a> {
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    drive_wheels: Option<&'a [String]>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    roller_angles: BTreeMap<&'a str, f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_radius: Option<f64>,
}

#[derive(Serialize)]
struct ActuatorsOut {
    terms: Vec<&'static str>,
    coulomb_velocity: f64,
}

#[derive(Serialize)]
struct LinkOut<'a> {
    name: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    inertial: Option<InertialOut<'a>>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    collision: Vec<CollisionOut<'a>>,
}

#[derive(Serialize)]
struct InertialOut<'a> {
    mass: f64,
    origin: &'a Pose,
    inertia: InertiaOut,
}

#[derive(Serialize)]
struct InertiaOut {
    ixx: f64,
    ixy: f64,
    ixz: f64,
    iyy: f64,
    iyz: f64,
    izz: f64,
}

#[derive(Serialize)]
struct CollisionOut<'a> {
    cylinder: CylinderOut,
    origin: &'a Pose,
}

#[derive(Serialize)]
struct CylinderOut {
    radius: f64,
    length: f64,
}

#[derive(Serialize)]
struct JointOut<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: &'static str,
    parent: &'a str,
    child: &'a str,
    origin: &'a Pose,
    axis: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    limits: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    effort: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    velocity: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mimic: Option<MimicOut<'a>>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    dynamics: BTreeMap<&'static str, f64>,
}

#[derive(Serialize)]
struct MimicOut<'a> {
    joint: &'a str,
    multiplier: f64,
    offset: f64,
}

/// The description as a JSON value of the project's format (its objects sorted by key; the
/// text of [`to_json_string`] keeps the format's order); an error names a number JSON cannot
/// hold.
pub fn to_json(desc: &Description) -> Result<serde_json::Value, String> {
    let v = serde_json::to_value(top(desc)).map_err(|e| e.to_string())?;
    match null_at(&v) {
        Some(e) => Err(e),
        None => Ok(v),
    }
}

fn top(desc: &Description) -> Top<'_> {
    let o = &desc.options;
    let a = &o.actuation;
    Top {
        name: &desc.name,
        links: desc.links.iter().map(link).collect(),
        joints: desc.joints.iter().map(joint).collect(),
        platform: PlatformOut {
            kind: o.platform.name(),
            drive_wheels: o.drive_wheels.as_deref(),
            roller_angles: o
                .roller_angles
                .iter()
                .map(|(k, v)| (k.as_str(), *v))
                .collect(),
            wheel_radius: o.wheel_radius,
        },
        lock: o.lock.iter().map(|(k, v)| (k.as_str(), *v)).collect(),
        actuated: &o.actuated,
        actuators: (!a.terms.is_empty() || a.coulomb_velocity != 0.0).then(|| ActuatorsOut {
            terms: a.terms.names(),
            coulomb_velocity: a.coulomb_velocity,
        }),
    }
}

fn link(l: &Link) -> LinkOut<'_> {
    LinkOut {
        name: &l.name,
        inertial: l.inertial.as_ref().map(|i| {
            let t = i.inertia;
            InertialOut {
                mass: i.mass,
                origin: &i.origin,
                inertia: InertiaOut {
                    ixx: t[0],
                    ixy: t[1],
                    ixz: t[2],
                    iyy: t[3],
                    iyz: t[4],
                    izz: t[5],
                },
            }
        }),
        collision: l
            .cylinders
            .iter()
            .map(|c| CollisionOut {
                cylinder: CylinderOut {
                    radius: c.radius,
                    length: c.length,
                },
                origin: &c.origin,
            })
            .collect(),
    }
}

fn joint(j: &Joint) -> JointOut<'_> {
    JointOut {
        name: &j.name,
        kind: j.kind.name(),
        parent: &j.parent,
        child: &j.child,
        origin: &j.origin,
        axis: j.axis,
        limits: j.limits,
        effort: j.effort,
        velocity: j.velocity,
        mimic: j.mimic.as_ref().map(|m| MimicOut {
            joint: &m.joint,
            multiplier: m.multiplier,
            offset: m.offset,
        }),
        // Every value but +0 (the default; -0 is written, so that it reads back the same).
        dynamics: Term::ALL
            .into_iter()
            .filter(|&t| j.dynamics.value(t).to_bits() != 0)
            .map(|t| (field(t), j.dynamics.value(t)))
            .collect(),
    }
}

/// The description as the text of a JSON file (pretty-printed, arrays of numbers on one line,
/// with a final newline).
pub fn to_json_string(desc: &Description) -> Result<String, String> {
    // Checked as a value (for infinities), printed from the structs (in their field order; a
    // value's objects are sorted by key).
    to_json(desc)?;
    let text = serde_json::to_string_pretty(&top(desc)).map_err(|e| e.to_string())?;
    let mut s = one_line_arrays(&text);
    s.push('\n');
    Ok(s)
}

/// Where `v` holds a null (serde_json's rendering of a number that is not finite: JSON has
/// none), as `joint 'x': origin.xyz[0]`; `None` if nowhere.
fn null_at(v: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    fn walk(v: &Value, path: &mut Vec<String>) -> bool {
        match v {
            Value::Null => true,
            Value::Array(items) => items.iter().enumerate().any(|(i, x)| {
                path.push(format!("[{i}]"));
                let found = walk(x, path);
                if !found {
                    path.pop();
                }
                found
            }),
            Value::Object(m) => m.iter().any(|(k, x)| {
                path.push(format!(".{k}"));
                let found = walk(x, path);
                if !found {
                    path.pop();
                }
                found
            }),
            _ => false,
        }
    }
    let mut path = Vec::new();
    if !walk(v, &mut path) {
        return None;
    }
    // `.joints[3].origin.xyz[0]` -> `joint 'name': origin.xyz[0]`.
    let (kind, rest) = match path.first().map(String::as_str) {
        Some(".joints") => ("joint", 2),
        Some(".links") => ("link", 2),
        _ => ("field", 0),
    };
    let item = path
        .get(1)
        .and_then(|i| i.trim_matches(['[', ']']).parse::<usize>().ok());
    let name = item
        .and_then(|i| v[&path[0][1..]][i]["name"].as_str())
        .unwrap_or("?");
    let field = path[rest..].concat();
    let field = field.trim_start_matches('.');
    Some(if rest == 0 {
        format!("{field} is not finite, and JSON has no infinities")
    } else {
        format!("{kind} '{name}': {field} is not finite, and JSON has no infinities")
    })
}

/// `text` (serde_json's pretty output) with every array whose items are all numbers on one
/// line: `[\n  1.0,\n  2.0\n]` becomes `[1.0, 2.0]`.
fn one_line_arrays(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.trim_end().ends_with('[') {
            // The items up to the closing bracket, if they are all numbers.
            let mut items = Vec::new();
            let mut k = i + 1;
            while k < lines.len() {
                let t = lines[k].trim();
                if t.starts_with(']') {
                    break;
                }
                items.push(t.trim_end_matches(','));
                k += 1;
            }
            let numbers = !items.is_empty()
                && k < lines.len()
                && items.iter().all(|t| t.parse::<f64>().is_ok());
            if numbers {
                let close = lines[k].trim();
                out.push_str(line.trim_end());
                out.push_str(&items.join(", "));
                out.push_str(close);
                out.push('\n');
                i = k + 1;
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
        i += 1;
    }
    out.pop();
    out
}

/// The JSON field of a term in `joints[].dynamics`.
fn field(t: Term) -> &'static str {
    match t {
        Term::Viscous => "damping",
        Term::Coulomb => "friction",
        Term::Offset => "offset",
        Term::Armature => "armature",
    }
}
