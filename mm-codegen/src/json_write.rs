//! A description written in the project's JSON format ([`crate::json`]): self-contained (links
//! and joints, never a reference to a URDF), with every option the description carries, so
//! that [`crate::json::parse_json`] reads back the same [`Description`] (its `source` aside).
//! `mm inspect ROBOT --emit-json` prints it; it is how a URDF becomes an editable JSON file.
//!
//! Numbers are written as serde_json writes `f64`: the shortest text that reads back as the
//! same bits, so the round trip is exact.

use crate::actuation::Term;
use crate::description::{Description, Joint, Link, Pose};
use serde_json::{json, Map, Value};

/// The description as a JSON value of the project's format.
pub fn to_json(desc: &Description) -> Value {
    let mut top = Map::new();
    top.insert("name".into(), json!(desc.name));
    top.insert(
        "links".into(),
        Value::Array(desc.links.iter().map(link).collect()),
    );
    top.insert(
        "joints".into(),
        Value::Array(desc.joints.iter().map(joint).collect()),
    );
    let o = &desc.options;
    let mut platform = Map::new();
    platform.insert("kind".into(), json!(o.platform.name()));
    if let Some(w) = &o.drive_wheels {
        platform.insert("drive_wheels".into(), json!(w));
    }
    if !o.roller_angles.is_empty() {
        let m: Map<String, Value> = o
            .roller_angles
            .iter()
            .map(|(k, v)| (k.clone(), json!(v)))
            .collect();
        platform.insert("roller_angles".into(), Value::Object(m));
    }
    if let Some(r) = o.wheel_radius {
        platform.insert("wheel_radius".into(), json!(r));
    }
    top.insert("platform".into(), Value::Object(platform));
    if !o.lock.is_empty() {
        let m: Map<String, Value> = o.lock.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
        top.insert("lock".into(), Value::Object(m));
    }
    if !o.actuated.is_empty() {
        top.insert("actuated".into(), json!(o.actuated));
    }
    let a = &o.actuation;
    if !a.terms.is_empty() || a.coulomb_velocity != 0.0 {
        top.insert(
            "actuators".into(),
            json!({ "terms": a.terms.names(), "coulomb_velocity": a.coulomb_velocity }),
        );
    }
    Value::Object(top)
}

/// The description as the text of a JSON file (pretty-printed, with a final newline).
pub fn to_json_string(desc: &Description) -> String {
    let mut s = serde_json::to_string_pretty(&to_json(desc)).expect("a JSON value serializes");
    s.push('\n');
    s
}

fn pose(p: &Pose) -> Value {
    json!({ "xyz": p.xyz, "rpy": p.rpy })
}

fn link(l: &Link) -> Value {
    let mut m = Map::new();
    m.insert("name".into(), json!(l.name));
    if let Some(i) = &l.inertial {
        let t = i.inertia;
        m.insert(
            "inertial".into(),
            json!({
                "mass": i.mass,
                "origin": pose(&i.origin),
                "inertia": { "ixx": t[0], "ixy": t[1], "ixz": t[2], "iyy": t[3], "iyz": t[4], "izz": t[5] },
            }),
        );
    }
    if !l.cylinders.is_empty() {
        let c: Vec<Value> = l
            .cylinders
            .iter()
            .map(|c| {
                json!({
                    "cylinder": { "radius": c.radius, "length": c.length },
                    "origin": pose(&c.origin),
                })
            })
            .collect();
        m.insert("collision".into(), Value::Array(c));
    }
    Value::Object(m)
}

fn joint(j: &Joint) -> Value {
    let mut m = Map::new();
    m.insert("name".into(), json!(j.name));
    m.insert("type".into(), json!(j.kind.name()));
    m.insert("parent".into(), json!(j.parent));
    m.insert("child".into(), json!(j.child));
    m.insert("origin".into(), pose(&j.origin));
    m.insert("axis".into(), json!(j.axis));
    if let Some(l) = j.limits {
        m.insert("limits".into(), json!(l));
    }
    if let Some(e) = j.effort {
        m.insert("effort".into(), json!(e));
    }
    if let Some(v) = j.velocity {
        m.insert("velocity".into(), json!(v));
    }
    if let Some(mi) = &j.mimic {
        m.insert(
            "mimic".into(),
            json!({ "joint": mi.joint, "multiplier": mi.multiplier, "offset": mi.offset }),
        );
    }
    let d: Map<String, Value> = Term::ALL
        .into_iter()
        // Every value but +0 (the default; -0 is written, so that it reads back the same).
        .filter(|&t| j.dynamics.value(t).to_bits() != 0)
        .map(|t| (field(t).to_string(), json!(j.dynamics.value(t))))
        .collect();
    if !d.is_empty() {
        m.insert("dynamics".into(), Value::Object(d));
    }
    Value::Object(m)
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
