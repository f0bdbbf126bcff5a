//! The mechanism written as a MuJoCo model (MJCF): the same bodies, masses, mass centres and
//! inertia tensors as the generated model (after merging fixed joints and locking), every joint
//! named as in the description, for trying a controller against a physics engine that knows
//! nothing of rolling constraints. `mm export ROBOT --mjcf -o robot.xml` and Python's
//! `Model.to_mjcf()` write it.
//!
//! What the file holds:
//!
//! - **The platform** is a body whose frame is the description's root frame, on a free joint
//!   named `root` (MuJoCo's `qpos` holds its position and quaternion), placed so that the drive
//!   wheels touch the ground plane z = 0. [`BaseJoint::Held`] replaces the free joint by the
//!   model's own coordinates: slides `x`, `y` and a hinge `theta`, so that MuJoCo's `qpos` starts
//!   with the model's (x, y, theta) and its mass matrix can be compared with the model's.
//!   A fixed base is welded to the world.
//! - **Drive wheels** are hinges. The tyre is seen as a cylinder of the model's wheel radius
//!   and the description's width, and touches the ground through a collision cylinder of the
//!   same radius about the wheel axis, centred where the model puts the wheel, with sliding
//!   friction 1 and a half-width of [`CONTACT_HALF_WIDTH`] r: its two contact points with the
//!   plane (MuJoCo puts them at the cylinder's edges) then lie under the centre. (At the tyre's
//!   own width, MuJoCo's soft friction between the two edge points resists turning in place so
//!   much that TIAGo, 4 cm wide tyres, does not turn at 1 N m a wheel.)
//! - **Wheels with rollers** (omni, Swedish, mecanum): the hub is a hinge; around it sit
//!   [`ROLLERS`] passive rollers, each a hinge about the roller axis of its place on the rim
//!   (the model's axis d = cos(gamma) n + sin(gamma) a, turned about the wheel axis), carrying a
//!   collision sphere of radius [`ROLLER_RADIUS`] r whose outside reaches the wheel radius. A
//!   sphere turning about d leaves the contact free across d and holds it along d, which is the
//!   model's rolling condition; the spheres' envelope is round to 1.3 % of r
//!   ([`envelope_dip`]). The rollers carry 1 % of the wheel's mass, taken out of the hub, so
//!   that the hub and its rollers at rest have the wheel's mass properties exactly. (MuJoCo's sliding friction is isotropic, which is why
//!   the rollers are bodies and not an anisotropic friction.)
//! - **Passive casters** on joints the generator locks (rtr_2_0's swivel and wheel) are bodies
//!   on passive hinges with their own mass properties, taken out of the platform's, and a
//!   frictional contact on the caster wheel: a collision cylinder of its collision cylinder's
//!   radius and axis, [`CONTACT_HALF_WIDTH`] of that radius wide each side (module
//!   `casters`). Casters the description fixes (leaf links below fixed joints named
//!   `caster*`, as TIAGo's) stay merged, as in the
//!   model, each with a frictionless collision sphere (`condim = 1`, with a priority over the
//!   ground's `condim = 3`) reaching the ground under it, so that it never resists the
//!   platform's motion. That contact is soft (`solref = "0.1 1"`, five times the default time
//!   constant): the drive wheels carry most of the weight, as sprung drive wheels do, instead
//!   of leaving it to the casters and slipping. Its sphere is centred on the link's collision
//!   cylinder, or on its origin.
//! - **The manipulator**'s joints are hinges and slides with the description's position limits;
//!   every actuated joint (the model's u) has a motor of gear 1 whose control range is the
//!   description's effort limit where it gives one. The friction terms the model enables map to
//!   MuJoCo's `damping` (viscous), `frictionloss` (Coulomb) and `armature`; the constant offset has
//!   no MuJoCo counterpart and is left out with a warning.
//! - Gravity is 9.81 m/s^2 along -z, as in the model. Only wheels, rollers and casters collide,
//!   and only with the ground; every body has a visual box at its mass centre.
//!
//! MuJoCo's settings are written into the file: the time step given, the `implicitfast`
//! integrator, elliptic friction cones with `impratio = 10` and five no-slip iterations (which
//! make rolling contacts slip less).

mod casters;
mod mass;
mod wheels;

use mass::Mass;

use crate::actuation::Term;
use crate::description::{Description, JointKind};
use crate::dynamics::GRAVITY;
use crate::error::{Element, Error, Result};
use crate::mechanism::{axis_angle, Body, Frame, LockReason, Mechanism, Motion};
use crate::PlatformKind;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::fmt::Write;

/// Rollers around each wheel with rollers.
pub const ROLLERS: usize = 16;

/// Half the width of a rolling contact's collision cylinder (a drive wheel's tyre, a caster
/// wheel), as a fraction of its radius: narrow, so that the two points of MuJoCo's
/// cylinder-plane contact lie together under the wheel's centre and do not resist turning.
pub const CONTACT_HALF_WIDTH: f64 = 0.002;

/// A roller sphere's radius, as a fraction of the wheel radius.
pub const ROLLER_RADIUS: f64 = 0.3;

/// How far the rollers' envelope dips inside the wheel radius between two rollers, as a
/// fraction of r: 1 - ((1 - rho) cos(pi / n) + rho) for n spheres of radius rho r.
pub fn envelope_dip() -> f64 {
    let rho = ROLLER_RADIUS;
    1.0 - ((1.0 - rho) * (std::f64::consts::PI / ROLLERS as f64).cos() + rho)
}

/// The rollers' share of their wheel's mass.
const ROLLER_MASS_SHARE: f64 = 0.01;

/// How the platform is joined to the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BaseJoint {
    /// A free joint `root` (position and quaternion): the platform rolls on its wheels.
    #[default]
    Free,
    /// The model's coordinates: slides `x`, `y` and a hinge `theta` (for comparing MuJoCo's
    /// mass matrix and bias forces with the model's).
    Held,
}

/// Options of [`write()`].
#[derive(Clone, Copy, Debug)]
pub struct MjcfOptions {
    /// The platform's joint to the world.
    pub base: BaseJoint,
    /// MuJoCo's time step, s.
    pub timestep: f64,
}

impl MjcfOptions {
    /// The options, the platform `held` or free; `timestep` (s) must be finite and > 0 (the
    /// error is the value and the rule, for the caller to prefix with its argument's name).
    pub fn new(held: bool, timestep: f64) -> std::result::Result<MjcfOptions, String> {
        check_timestep(timestep)?;
        Ok(MjcfOptions {
            base: if held {
                BaseJoint::Held
            } else {
                BaseJoint::Free
            },
            timestep,
        })
    }
}

/// A MuJoCo time step must be finite and > 0 (s).
fn check_timestep(timestep: f64) -> std::result::Result<(), String> {
    if timestep.is_finite() && timestep > 0.0 {
        Ok(())
    } else {
        Err(format!("{timestep}: must be finite and > 0 (seconds)"))
    }
}

impl Default for MjcfOptions {
    fn default() -> Self {
        MjcfOptions {
            base: BaseJoint::Free,
            timestep: 1e-3,
        }
    }
}

/// A written MJCF model.
#[derive(Clone, Debug)]
pub struct Mjcf {
    /// The XML text.
    pub xml: String,
    /// What the export approximated or left out.
    pub warnings: Vec<String>,
}

/// A number as MJCF text: the shortest decimal that reads back as the same `f64`.
fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// A rotation as MJCF's `quat` (w x y z).
fn quat(r: &Matrix3<f64>) -> String {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let q = q.quaternion();
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// XML attribute text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The frame of every link of the description in the root frame, at zero joint values
/// (locked joints at their values).
fn link_frames(desc: &Description, mech: &Mechanism) -> HashMap<String, Frame> {
    let locked: HashMap<&str, f64> = mech
        .locked
        .iter()
        .map(|l| (l.joint.as_str(), l.value))
        .collect();
    let mut frames = HashMap::from([(mech.root_link.clone(), Frame::identity())]);
    // Parents come before children in no particular order: sweep until nothing changes.
    let mut changed = true;
    while changed {
        changed = false;
        for j in &desc.joints {
            if frames.contains_key(&j.child) {
                continue;
            }
            let Some(parent) = frames.get(&j.parent).copied() else {
                continue;
            };
            let v = locked.get(j.name.as_str()).copied().unwrap_or(0.0);
            let axis = Vector3::from(j.axis);
            let motion = match j.kind {
                JointKind::Prismatic => Frame {
                    rot: Matrix3::identity(),
                    pos: axis * v,
                },
                JointKind::Fixed => Frame::identity(),
                _ => Frame {
                    rot: axis_angle(&axis.normalize(), v),
                    pos: Vector3::zeros(),
                },
            };
            let f = parent.then(&Frame::from_pose(&j.origin)).then(&motion);
            frames.insert(j.child.clone(), f);
            changed = true;
        }
    }
    frames
}

/// The caster wheels fixed to the platform: leaf links of the platform below a fixed joint named
/// `caster*` (casters the description does not let turn, such as TIAGo's), with their frames in
/// the root frame. (Casters on joints the generator locked are bodies of their own:
/// `casters::jointed`.)
fn caster_wheels(
    desc: &Description,
    mech: &Mechanism,
    frames: &HashMap<String, Frame>,
) -> Vec<(String, Frame, Option<f64>)> {
    let locked: Vec<&str> = mech
        .locked
        .iter()
        .filter(|l| l.reason == LockReason::Caster)
        .map(|l| l.joint.as_str())
        .collect();
    let named: Vec<&str> = desc
        .joints
        .iter()
        .filter(|j| j.name.starts_with("caster"))
        .map(|j| j.name.as_str())
        .collect();
    let has_child = |l: &str| desc.joints.iter().any(|j| j.parent == l);
    mech.bodies[0]
        .links
        .iter()
        .filter(|l| {
            !has_child(l) && casters::below(desc, l, &named) && !casters::below(desc, l, &locked)
        })
        .filter_map(|l| {
            let link = desc.links.iter().find(|k| &k.name == l)?;
            let f = *frames.get(l)?;
            let cyl = link.cylinders.first();
            let frame = match cyl {
                Some(c) => f.then(&Frame::from_pose(&c.origin)),
                None => f,
            };
            Some((l.clone(), frame, cyl.map(|c| c.radius)))
        })
        .collect()
}

/// The mechanism as MJCF, with what it approximated or left out.
pub fn write(desc: &Description, mech: &Mechanism, opts: &MjcfOptions) -> Result<Mjcf> {
    let path = mech.source.as_path();
    check_timestep(opts.timestep)
        .map_err(|e| Error::invalid(path, Element::Field("timestep".into()), e))?;
    for b in &mech.bodies {
        let eig = Mass::of(&b.params).ic.symmetric_eigenvalues();
        if b.params[0] <= 0.0 || eig.min() <= 0.0 {
            return Err(Error::invalid(
                path,
                Element::Body {
                    name: b.name.clone(),
                    links: b.links.clone(),
                },
                format!(
                    "MuJoCo needs a positive mass and positive-definite inertia for every body, and this one has mass {} and principal inertias {:.3e}, {:.3e}, {:.3e}",
                    b.params[0], eig[0], eig[1], eig[2]
                ),
            ));
        }
    }
    let plat = &mech.platform;
    let mut warnings = Vec::new();
    // The ground under the drive wheels, in the root frame.
    let ground = plat
        .centres
        .iter()
        .map(|c| c.z - plat.radius)
        .fold(f64::INFINITY, f64::min);
    let ground = if ground.is_finite() { ground } else { 0.0 };
    let mut w = Writer {
        mech,
        desc,
        out: String::new(),
        warnings: &mut warnings,
        children: children(&mech.bodies),
    };
    w.header(opts);
    w.platform(opts, ground)?;
    w.line(1, "</worldbody>");
    w.actuators();
    w.line(0, "</mujoco>");
    let xml = w.out;
    Ok(Mjcf { xml, warnings })
}

fn children(bodies: &[Body]) -> Vec<Vec<usize>> {
    let mut c = vec![vec![]; bodies.len()];
    for (i, b) in bodies.iter().enumerate() {
        if let Some(p) = b.parent {
            c[p].push(i);
        }
    }
    c
}

struct Writer<'a> {
    mech: &'a Mechanism,
    desc: &'a Description,
    out: String,
    warnings: &'a mut Vec<String>,
    children: Vec<Vec<usize>>,
}

impl Writer<'_> {
    fn line(&mut self, depth: usize, text: &str) {
        let _ = writeln!(self.out, "{}{text}", "  ".repeat(depth));
    }

    fn header(&mut self, opts: &MjcfOptions) {
        let name = esc(&self.mech.name);
        self.line(0, &format!("<mujoco model=\"{name}\">"));
        self.line(
            1,
            "<!-- Written by `mm export --mjcf` from the project's validated mechanism: the bodies, masses, mass centres and inertias of the generated model. -->",
        );
        self.line(1, "<compiler angle=\"radian\" autolimits=\"true\"/>");
        self.line(
            1,
            &format!(
                "<option timestep=\"{}\" gravity=\"0 0 {}\" integrator=\"implicitfast\" cone=\"elliptic\" impratio=\"10\" noslip_iterations=\"5\"/>",
                num(opts.timestep),
                num(-GRAVITY)
            ),
        );
        self.line(1, "<default>");
        self.line(
            2,
            "<geom contype=\"0\" conaffinity=\"0\" group=\"1\" rgba=\"0.6 0.6 0.7 1\"/>",
        );
        self.line(2, "<default class=\"contact\">");
        self.line(
            3,
            "<geom contype=\"1\" conaffinity=\"0\" group=\"3\" condim=\"3\" friction=\"1 0.005 0.0001\" rgba=\"0.2 0.2 0.2 1\"/>",
        );
        self.line(2, "</default>");
        self.line(2, "<default class=\"caster\">");
        self.line(
            3,
            // (priority: the caster's condim and solref hold against the ground's.)
            "<geom contype=\"1\" conaffinity=\"0\" group=\"3\" condim=\"1\" priority=\"1\" solref=\"0.1 1\" rgba=\"0.3 0.3 0.3 1\"/>",
        );
        self.line(2, "</default>");
        self.line(1, "</default>");
        self.line(1, "<worldbody>");
        self.line(
            2,
            "<geom name=\"ground\" type=\"plane\" size=\"0 0 1\" contype=\"0\" conaffinity=\"1\" condim=\"3\" friction=\"1 0.005 0.0001\" group=\"0\" rgba=\"0.8 0.8 0.8 1\"/>",
        );
        self.line(
            2,
            "<light name=\"sun\" pos=\"0 0 10\" dir=\"0 0 -1\" directional=\"true\"/>",
        );
    }

    /// The platform body, with everything below it.
    fn platform(&mut self, opts: &MjcfOptions, ground: f64) -> Result<()> {
        let fixed = self.mech.platform.kind == PlatformKind::Fixed;
        let name = esc(&self.mech.bodies[0].name);
        let pos = Vector3::new(0.0, 0.0, -ground);
        self.line(2, &format!("<body name=\"{name}\" pos=\"{}\">", vec3(&pos)));
        if !fixed {
            match opts.base {
                BaseJoint::Free => self.line(3, "<freejoint name=\"root\"/>"),
                BaseJoint::Held => {
                    self.line(3, "<joint name=\"x\" type=\"slide\" axis=\"1 0 0\"/>");
                    self.line(3, "<joint name=\"y\" type=\"slide\" axis=\"0 1 0\"/>");
                    self.line(3, "<joint name=\"theta\" type=\"hinge\" axis=\"0 0 1\"/>");
                }
            }
        }
        let frames = link_frames(self.desc, self.mech);
        let jointed = casters::jointed(self.desc, self.mech, &frames, ground, 3);
        let mass = Mass::of(&self.mech.bodies[0].params).less(&jointed.mass);
        self.mass_and_visual(3, &mass);
        self.casters(ground, !jointed.lines.is_empty(), &frames);
        for (depth, text) in &jointed.lines {
            self.line(*depth, text);
        }
        self.warnings.extend(jointed.warnings);
        for c in self.children[0].clone() {
            self.body(c, 3)?;
        }
        self.line(2, "</body>");
        Ok(())
    }

    fn mass_and_visual(&mut self, depth: usize, mass: &Mass) {
        self.line(depth, &mass.inertial());
        // A cube of the body's mass at 1000 kg/m^3, between 1 cm and 10 cm across (half sizes).
        let half = ((mass.m / 1000.0).cbrt() / 2.0).clamp(0.005, 0.05);
        self.line(
            depth,
            &format!(
                "<geom type=\"box\" size=\"{h} {h} {h}\" pos=\"{}\" mass=\"0\"/>",
                vec3(&mass.c),
                h = num(half)
            ),
        );
    }

    /// The casters fixed to the platform (named `caster*`): frictionless soft spheres.
    fn casters(&mut self, ground: f64, jointed: bool, frames: &HashMap<String, Frame>) {
        if self.mech.platform.kind == PlatformKind::Fixed {
            return;
        }
        let casters = caster_wheels(self.desc, self.mech, frames);
        if casters.is_empty() && !jointed && self.mech.platform.kind == PlatformKind::Differential {
            self.warnings.push(format!(
                "the platform has no caster wheel (a leaf link below a caster joint): '{}' rests on its two drive wheels alone and can tip in MuJoCo",
                self.mech.name
            ));
        }
        for (link, f, radius) in casters {
            let height = f.pos.z - ground;
            let r = radius.unwrap_or(height);
            if r.is_nan() || r <= 0.0 || (height - r).abs() > 1e-3 {
                self.warnings.push(format!(
                    "caster link '{link}': its centre is {height:.4} m above the ground and its radius {r:.4} m, so it is left without a contact sphere"
                ));
                continue;
            }
            self.line(
                3,
                &format!(
                    "<geom name=\"{}\" class=\"caster\" type=\"sphere\" size=\"{}\" pos=\"{}\" mass=\"0\"/>",
                    esc(&link),
                    num(r),
                    vec3(&f.pos)
                ),
            );
        }
    }

    /// Body `i` (a wheel or an arm body) with its joint, and its children.
    fn body(&mut self, i: usize, depth: usize) -> Result<()> {
        let b = &self.mech.bodies[i];
        let Some(j) = b.joint.clone() else {
            return Ok(());
        };
        let name = esc(&b.name);
        self.line(
            depth,
            &format!(
                "<body name=\"{name}\" pos=\"{}\" quat=\"{}\">",
                vec3(&j.origin.pos),
                quat(&j.origin.rot)
            ),
        );
        let (kind, unit) = match j.motion {
            Motion::Revolute => ("hinge", "rad"),
            Motion::Prismatic => ("slide", "m"),
        };
        let mut attrs = format!(
            "name=\"{}\" type=\"{kind}\" axis=\"{}\"",
            esc(&j.name),
            vec3(&j.axis)
        );
        if let Some([lo, hi]) = j.limits {
            let _ = write!(attrs, " range=\"{} {}\"", num(lo), num(hi));
        }
        let terms = self.mech.actuation.terms;
        for (term, attr) in [
            (Term::Viscous, "damping"),
            (Term::Coulomb, "frictionloss"),
            (Term::Armature, "armature"),
        ] {
            let v = j.actuation.value(term);
            if terms.contains(term) && v != 0.0 {
                let _ = write!(attrs, " {attr}=\"{}\"", num(v));
            }
        }
        if terms.contains(Term::Offset) && j.actuation.offset != 0.0 {
            self.warnings.push(format!(
                "joint '{}': the constant offset f_o = {} {unit} has no MuJoCo counterpart and is left out",
                j.name, j.actuation.offset
            ));
        }
        self.line(depth + 1, &format!("<joint {attrs}/>"));
        let mass = Mass::of(&b.params);
        let wheel = self.mech.platform.wheels.iter().position(|w| *w == j.name);
        match wheel {
            Some(k) if self.mech.platform.kind == PlatformKind::Omnidirectional => {
                self.rollers(depth + 1, k, &mass)
            }
            Some(k) => {
                self.mass_and_visual(depth + 1, &mass);
                self.wheel_cylinder(depth + 1, k);
            }
            None => self.mass_and_visual(depth + 1, &mass),
        }
        for c in self.children[i].clone() {
            self.body(c, depth + 1)?;
        }
        self.line(depth, "</body>");
        Ok(())
    }

    fn actuators(&mut self) {
        self.line(1, "<actuator>");
        let u_names = self.mech.u_names();
        let efforts = self.mech.effort_limits();
        for (name, effort) in u_names.iter().zip(efforts) {
            let range = if effort.is_finite() && effort > 0.0 {
                format!(" ctrlrange=\"{} {}\"", num(-effort), num(effort))
            } else {
                String::new()
            };
            let n = esc(name);
            self.line(
                2,
                &format!("<motor name=\"{n}\" joint=\"{n}\" gear=\"1\"{range}/>"),
            );
        }
        self.line(1, "</actuator>");
    }
}

#[cfg(test)]
mod tests {
    use super::mass::steiner;
    use super::*;

    #[test]
    fn numbers_read_back_as_the_same_bits() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-9,
            4.0e-6,
            123456789.0,
            -2.5e-17,
            0.0985,
        ] {
            let back: f64 = num(x).parse().unwrap();
            assert_eq!(
                back.to_bits(),
                if x == 0.0 { 0 } else { x.to_bits() },
                "{x}"
            );
        }
    }

    #[test]
    fn the_rollers_envelope_dips_by_1_3_percent_of_the_radius() {
        // 16 spheres of 0.3 r on a circle of 0.7 r: between two, the surface is at
        // 0.7 r cos(pi / 16) + 0.3 r from the axis.
        let dip = envelope_dip();
        assert!((dip - (1.0 - (0.7 * (std::f64::consts::PI / 16.0).cos() + 0.3))).abs() < 1e-15);
        assert!((0.013..0.014).contains(&dip), "{dip}");
    }

    #[test]
    fn the_timestep_is_checked() {
        assert!(MjcfOptions::new(true, 1e-3).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = MjcfOptions::new(false, bad).unwrap_err();
            assert!(e.ends_with("must be finite and > 0 (seconds)"), "{e}");
        }
    }

    #[test]
    fn removing_a_sphere_then_adding_it_back_gives_the_body() {
        let p = [2.0, 0.2, -0.1, 0.4, 0.5, 0.01, 0.6, -0.02, 0.03, 0.7];
        let m = Mass::of(&p);
        let c = Vector3::new(0.1, 0.2, -0.3);
        let less = m.less_sphere(0.05, 0.02, &c);
        let io =
            less.origin() + Matrix3::identity() * (0.4 * 0.05 * 0.02 * 0.02) + steiner(0.05, &c);
        assert!((less.m + 0.05 - 2.0).abs() < 1e-15);
        assert!((io - m.origin()).norm() < 1e-15);
        assert!(((less.c * less.m + c * 0.05) - m.c * 2.0).norm() < 1e-15);
    }
}
