//! The project's JSON description format.
//!
//! A JSON description either describes a robot on its own (`links` and `joints`) or references
//! a URDF file (`urdf`, relative to the JSON file) and adds overrides. Either way it may set the
//! platform options. Unknown fields are errors.
//!
//! ```json
//! {
//!   "name": "tiago_dual",
//!   "urdf": "tiago_dual.urdf",
//!   "platform": {
//!     "drive_wheels": ["wheel_right_joint", "wheel_left_joint"],
//!     "wheel_radius": 0.0985
//!   },
//!   "lock": { "suspension_right_joint": 0.0, "hand_left_*": 0.0 },
//!   "actuated": [],
//!   "inertials": {
//!     "base_link": { "mass": 28.0, "origin": { "xyz": [0, 0, 0.1] },
//!                    "inertia": { "ixx": 1, "iyy": 1, "izz": 1 } }
//!   }
//! }
//! ```
//!
//! A self-contained description lists the links and joints in the same vocabulary as URDF:
//!
//! ```json
//! {
//!   "name": "two_wheels",
//!   "links": [
//!     { "name": "base", "inertial": { "mass": 10, "inertia": { "ixx": 1, "iyy": 1, "izz": 1 } } },
//!     { "name": "wheel", "inertial": { "mass": 1, "inertia": { "ixx": 0.1, "iyy": 0.2, "izz": 0.1 } },
//!       "collision": [ { "cylinder": { "radius": 0.1, "length": 0.02 },
//!                        "origin": { "rpy": [1.5707963267948966, 0, 0] } } ] }
//!   ],
//!   "joints": [
//!     { "name": "wheel_joint", "type": "continuous", "parent": "base", "child": "wheel",
//!       "origin": { "xyz": [0, -0.2, 0.1] }, "axis": [0, 1, 0] }
//!   ]
//! }
//! ```
//!
//! Fields: `links[].inertial` has `mass`, `origin` (pose of the mass-centre frame) and
//! `inertia` (`ixx ixy ixz iyy iyz izz`, missing entries are zero); `links[].collision[]` has a
//! `cylinder` (`radius`, `length`) and an `origin`; `joints[]` has `name`, `type` (`fixed`,
//! `revolute`, `continuous`, `prismatic`), `parent`, `child`, `origin`, `axis` (default x),
//! `limits` (`[lower, upper]`), `effort` (the actuator's largest |torque| in N m, or |force|
//! in N), `velocity` (the largest |rate|) and `mimic` (`joint`, `multiplier`, `offset`).
//! `platform.kind` is the drive kind: `differential` ((2,0), the default), `omnidirectional`
//! ((3,0): three omni or Swedish wheels, or four mecanum wheels) or `fixed` (the root link does not move: an arm alone,
//! or a base parked with its wheels locked); `platform.drive_wheels` names the drive-wheel
//! joints (the two of a (2,0) platform, right wheel first; the three or four of a (3,0) one, in
//! the order they take in q, the first three being eta); `platform.roller_angles` maps each wheel of a (3,0) platform to its
//! roller angle gamma in radians (the angle from the wheel's rolling direction to the axis of
//! the roller in contact with the ground: 0 for an omni wheel, +-pi/4 for a mecanum wheel; every
//! wheel must have one); `platform.wheel_radius` overrides the radius read from the collision
//! cylinders; `lock` maps
//! joint names (with `*` wildcards) to the value they are locked at; `actuated` lists continuous
//! joints on the platform that belong to the manipulator rather than to a caster; `inertials`
//! replaces the inertial of named links of a referenced URDF; `effort` and `velocity` map joint
//! names to actuator limits that replace the URDF's `<limit effort velocity>`.
//!
//! Friction and actuator terms (off unless listed, see [`crate::actuation`]): `joints[].dynamics`
//! has `damping` (viscous f_v), `friction` (Coulomb f_c), `offset` (f_o) and `armature` (I_a),
//! as URDF's `<dynamics damping friction>` has the first two; the top-level `actuators` block
//! has `terms` (any of `viscous`, `coulomb`, `offset`, `armature`: the parameter columns the
//! model gets), `coulomb_velocity` (v_s: 0 for sign(v), positive for tanh(v / v_s)) and
//! `joints`, a map from joint names to the same four fields, replacing the description's values:
//!
//! ```json
//! { "urdf": "rtr_2_0.urdf",
//!   "actuators": { "terms": ["viscous", "coulomb", "armature"], "coulomb_velocity": 0.01,
//!                  "joints": { "theta1": { "damping": 0.5, "friction": 1.2, "armature": 0.02 } } } }
//! ```

use crate::actuation::{ActuationOptions, JointActuation, Term, Terms};
use crate::description::{
    Cylinder, Description, Inertial, Joint, JointKind, Link, Mimic, Options, Pose,
};
use crate::error::{Element, Error, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDescription {
    name: Option<String>,
    urdf: Option<String>,
    #[serde(default)]
    links: Vec<JsonLink>,
    #[serde(default)]
    joints: Vec<JsonJoint>,
    #[serde(default)]
    platform: JsonPlatform,
    #[serde(default)]
    lock: BTreeMap<String, f64>,
    #[serde(default)]
    actuated: Vec<String>,
    #[serde(default)]
    inertials: BTreeMap<String, JsonInertial>,
    #[serde(default)]
    effort: BTreeMap<String, f64>,
    #[serde(default)]
    velocity: BTreeMap<String, f64>,
    #[serde(default)]
    actuators: Option<JsonActuators>,
}

/// The `actuators` block: which friction and actuator terms the model has, the Coulomb
/// smoothing, and per-joint values that replace the description's.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct JsonActuators {
    #[serde(default)]
    terms: Vec<String>,
    #[serde(default)]
    coulomb_velocity: f64,
    #[serde(default)]
    joints: BTreeMap<String, JsonDynamics>,
}

/// Friction and actuator values of a joint; absent fields keep the description's value.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct JsonDynamics {
    damping: Option<f64>,
    friction: Option<f64>,
    offset: Option<f64>,
    armature: Option<f64>,
}

impl JsonDynamics {
    fn apply(&self, to: &mut JointActuation) {
        for (t, v) in [
            (Term::Viscous, self.damping),
            (Term::Coulomb, self.friction),
            (Term::Offset, self.offset),
            (Term::Armature, self.armature),
        ] {
            if let Some(v) = v {
                to.set(t, v);
            }
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct JsonPlatform {
    #[serde(default)]
    kind: crate::description::PlatformKind,
    drive_wheels: Option<Vec<String>>,
    #[serde(default)]
    roller_angles: BTreeMap<String, f64>,
    wheel_radius: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonLink {
    name: String,
    inertial: Option<JsonInertial>,
    #[serde(default)]
    collision: Vec<JsonCollision>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonInertial {
    mass: f64,
    #[serde(default)]
    origin: Pose,
    inertia: JsonInertia,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonInertia {
    #[serde(default)]
    ixx: f64,
    #[serde(default)]
    ixy: f64,
    #[serde(default)]
    ixz: f64,
    #[serde(default)]
    iyy: f64,
    #[serde(default)]
    iyz: f64,
    #[serde(default)]
    izz: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonCollision {
    cylinder: JsonCylinder,
    #[serde(default)]
    origin: Pose,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonCylinder {
    radius: f64,
    length: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonJoint {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    parent: String,
    child: String,
    #[serde(default)]
    origin: Pose,
    axis: Option<[f64; 3]>,
    limits: Option<[f64; 2]>,
    effort: Option<f64>,
    velocity: Option<f64>,
    mimic: Option<JsonMimic>,
    #[serde(default)]
    dynamics: JsonDynamics,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonMimic {
    joint: String,
    #[serde(default = "one")]
    multiplier: f64,
    #[serde(default)]
    offset: f64,
}

fn one() -> f64 {
    1.0
}

/// A serde_json error as `line L, column C: message`, the position first as for XML.
fn syntax_error(path: &Path, e: &serde_json::Error) -> Error {
    let full = e.to_string();
    if e.line() == 0 {
        return Error::syntax(path, full);
    }
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = full.strip_suffix(&suffix).unwrap_or(&full);
    let message = match e.classify() {
        serde_json::error::Category::Eof => format!("{message} (the file is cut short)"),
        _ => message.to_string(),
    };
    Error::syntax(
        path,
        format!("line {}, column {}: {message}", e.line(), e.column()),
    )
}

impl JsonInertial {
    fn to_inertial(&self) -> Inertial {
        let t = &self.inertia;
        Inertial {
            origin: self.origin,
            mass: self.mass,
            inertia: [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz],
        }
    }
}

/// Parses a JSON description; `path` locates a referenced URDF and names the file in errors.
/// `read` reads a referenced file.
pub fn parse_json(
    text: &str,
    path: &Path,
    read: &dyn Fn(&Path) -> Result<String>,
) -> Result<Description> {
    let d: JsonDescription = serde_json::from_str(text).map_err(|e| syntax_error(path, &e))?;
    let mut desc = if let Some(urdf) = &d.urdf {
        if !d.links.is_empty() || !d.joints.is_empty() {
            return Err(Error::invalid(
                path,
                "field 'urdf'",
                "a description that references a URDF cannot also list links or joints",
            ));
        }
        let urdf_path = path.parent().unwrap_or(Path::new(".")).join(urdf);
        // A referenced file that cannot be read is a fault of the JSON file's `urdf` field;
        // faults inside the URDF name the URDF.
        let text = read(&urdf_path).map_err(|e| match e {
            Error::Io { path: p, message } => Error::invalid(
                path,
                "field 'urdf'",
                format!("cannot read '{}': {message}", p.display()),
            ),
            e => e,
        })?;
        crate::urdf::parse_urdf(&text, &urdf_path)?
    } else {
        let links = d
            .links
            .iter()
            .map(|l| Link {
                name: l.name.clone(),
                inertial: l.inertial.as_ref().map(JsonInertial::to_inertial),
                cylinders: l
                    .collision
                    .iter()
                    .map(|c| Cylinder {
                        origin: c.origin,
                        radius: c.cylinder.radius,
                        length: c.cylinder.length,
                    })
                    .collect(),
            })
            .collect();
        let mut joints = Vec::new();
        for j in &d.joints {
            let kind = match j.kind.as_str() {
                "fixed" => JointKind::Fixed,
                "revolute" => JointKind::Revolute,
                "continuous" => JointKind::Continuous,
                "prismatic" => JointKind::Prismatic,
                "floating" => JointKind::Floating,
                "planar" => JointKind::Planar,
                "spherical" => JointKind::Spherical,
                other => {
                    return Err(Error::invalid(
                        path,
                        Element::Joint(j.name.clone()),
                        format!("unknown joint type '{other}'"),
                    ))
                }
            };
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent: j.parent.clone(),
                child: j.child.clone(),
                origin: j.origin,
                axis: j.axis.unwrap_or([1.0, 0.0, 0.0]),
                limits: j.limits,
                effort: j.effort,
                velocity: j.velocity,
                mimic: j.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier,
                    offset: m.offset,
                }),
                dynamics: {
                    let mut d = JointActuation::default();
                    j.dynamics.apply(&mut d);
                    d
                },
            });
        }
        Description {
            name: String::new(),
            source: path.to_path_buf(),
            links,
            joints,
            options: Options::default(),
        }
    };
    if let Some(name) = d.name {
        desc.name = name;
    }
    if desc.name.is_empty() {
        desc.name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "robot".into());
    }
    // The first link of each name (a duplicate is the mechanism's error to report).
    let mut index: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for (i, l) in desc.links.iter().enumerate() {
        index.entry(l.name.clone()).or_insert(i);
    }
    for (link, inertial) in &d.inertials {
        let Some(&i) = index.get(link) else {
            return Err(Error::invalid(
                path,
                format!("inertials '{link}'"),
                "no link of that name in the description",
            ));
        };
        desc.links[i].inertial = Some(inertial.to_inertial());
    }
    for (field, map) in [("effort", &d.effort), ("velocity", &d.velocity)] {
        for (joint, &v) in map {
            let Some(j) = desc.joints.iter_mut().find(|j| &j.name == joint) else {
                return Err(Error::invalid(
                    path,
                    format!("{field} '{joint}'"),
                    "no joint of that name in the description",
                ));
            };
            if field == "effort" {
                j.effort = Some(v);
            } else {
                j.velocity = Some(v);
            }
        }
    }
    let actuation = match &d.actuators {
        None => ActuationOptions::default(),
        Some(a) => apply_actuators(&mut desc, a, path)?,
    };
    desc.options = Options {
        platform: d.platform.kind,
        drive_wheels: d.platform.drive_wheels,
        roller_angles: d.platform.roller_angles.into_iter().collect(),
        wheel_radius: d.platform.wheel_radius,
        lock: d.lock.into_iter().collect(),
        actuated: d.actuated,
        actuation,
    };
    // Errors about the model name the JSON file, which is what the user pointed us at.
    desc.source = path.to_path_buf();
    Ok(desc)
}

/// Applies the `actuators` block: per-joint values onto the joints, and the options.
fn apply_actuators(
    desc: &mut Description,
    a: &JsonActuators,
    path: &Path,
) -> Result<ActuationOptions> {
    let mut terms = Terms::NONE;
    for t in &a.terms {
        let term: Term = t
            .parse()
            .map_err(|e: String| Error::invalid(path, "field 'actuators.terms'", e))?;
        terms = terms.with(term);
    }
    for (joint, dynamics) in &a.joints {
        let Some(j) = desc.joints.iter_mut().find(|j| &j.name == joint) else {
            return Err(Error::invalid(
                path,
                format!("actuators.joints '{joint}'"),
                "no joint of that name in the description",
            ));
        };
        dynamics.apply(&mut j.dynamics);
    }
    Ok(ActuationOptions {
        terms,
        coulomb_velocity: a.coulomb_velocity,
    })
}
