//! From a description to a validated mechanism: the rigid bodies (fixed and locked joints
//! merged), the generalized coordinates, the drive wheels and the platform's rolling geometry.
//!
//! Conventions (the README's Conventions section): q = (x, y, theta, the two drive-wheel angles, right wheel
//! first, the manipulator joints in depth-first order of the description); (x, y, theta) is the
//! planar pose of the root link's frame.

use crate::actuation::{actuator_params, ActuationOptions, ActuatorParam, JointActuation, Term};
use crate::description::{pattern_matches, Description, Inertial, JointKind, Pose};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Largest number of generalized coordinates the generator accepts.
pub const MAX_COORDINATES: usize = 100;

/// Largest number of continuous joints with horizontal axes on the platform among which the
/// drive wheels are detected (every pair is compared); beyond it the description must name them.
pub const MAX_WHEEL_CANDIDATES: usize = 1000;

/// Largest number of `lock` patterns with a `*` (each is matched against every joint name);
/// patterns without one are looked up by name and not limited.
pub const MAX_LOCK_WILDCARDS: usize = 1000;

/// Geometric residues below this are rounded to zero (URDF angles such as 1.57079632679 leave
/// 1e-12 residues in rotation matrices).
pub const GEOMETRY_EPS: f64 = 1e-10;

/// Snaps numerical residues of geometry to exact values: near 0 to 0, near +-1 to +-1.
pub fn clean(x: f64) -> f64 {
    if x.abs() < GEOMETRY_EPS {
        0.0
    } else if (x.abs() - 1.0).abs() < GEOMETRY_EPS {
        x.signum()
    } else {
        x
    }
}

/// The rotation matrix of URDF roll-pitch-yaw angles, residues snapped.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let m = Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    );
    m.map(clean)
}

/// Rotation by `angle` about the unit vector `axis`.
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = axis.cross_matrix();
    Matrix3::identity() * c + k * s + axis * axis.transpose() * (1.0 - c)
}

/// A rigid transform: rotation and translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Rotation.
    pub rot: Matrix3<f64>,
    /// Translation.
    pub pos: Vector3<f64>,
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Frame {
        Frame {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// The transform of a URDF pose.
    pub fn from_pose(p: &Pose) -> Frame {
        Frame {
            rot: rpy_matrix(p.rpy),
            pos: Vector3::from(p.xyz).map(clean),
        }
    }

    /// `self * other`.
    pub fn then(&self, other: &Frame) -> Frame {
        Frame {
            rot: (self.rot * other.rot).map(clean),
            pos: (self.pos + self.rot * other.pos).map(clean),
        }
    }
}

/// How a body moves relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Rotation about the joint axis (revolute and continuous joints).
    Revolute,
    /// Translation along the joint axis.
    Prismatic,
}

/// The movable joint that carries a body.
#[derive(Clone, Debug)]
pub struct BodyJoint {
    /// The joint's name (also the coordinate's name).
    pub name: String,
    /// Revolute or prismatic.
    pub motion: Motion,
    /// Index of the joint's coordinate in q.
    pub coord: usize,
    /// Pose of the joint frame (at zero joint value) in the parent body's frame.
    pub origin: Frame,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Position limits, if the description gives them.
    pub limits: Option<[f64; 2]>,
    /// The actuator's largest |torque| or |force|, if the description gives it.
    pub effort: Option<f64>,
    /// The largest |velocity|, if the description gives it.
    pub velocity: Option<f64>,
    /// Friction and actuator values (used for the terms the mechanism enables).
    pub actuation: JointActuation,
}

/// One rigid body after merging fixed and locked joints.
#[derive(Clone, Debug)]
pub struct Body {
    /// The name of the link whose frame is the body frame.
    pub name: String,
    /// Parent body index (`None` for the platform).
    pub parent: Option<usize>,
    /// The joint that carries it (`None` for the platform, which moves by x, y, theta).
    pub joint: Option<BodyJoint>,
    /// The links merged into this body, the body's own link first.
    pub links: Vec<String>,
    /// Standard inertial parameters `[m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`,
    /// inertia about the body frame origin, in the body frame.
    pub params: [f64; 10],
}

/// Why a joint was locked.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LockReason {
    /// A passive continuous joint of the platform (a caster).
    Caster,
    /// Named in the description's `lock` table.
    Requested,
    /// A mimic joint, locked at its value for a leader at zero.
    Mimic,
}

/// A joint locked at a value and merged into its parent body.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LockedJoint {
    /// Joint name.
    pub joint: String,
    /// The value it is locked at.
    pub value: f64,
    /// Why.
    pub reason: LockReason,
}

/// The drive-wheel geometry of the (2,0) platform, in the root frame.
#[derive(Clone, Debug)]
pub struct Platform {
    /// The two drive-wheel joints, right wheel first.
    pub wheels: [String; 2],
    /// Wheel radius r.
    pub radius: f64,
    /// Wheel centres (joint origins) in the root frame.
    pub centres: [Vector3<f64>; 2],
    /// Unit wheel axes (joints' own positive sense) in the root frame.
    pub axes: [Vector3<f64>; 2],
    /// Distance between the wheel centres (twice the half track b).
    pub track: f64,
    /// Root-frame velocity `(v_x, v_y, omega)` per unit wheel rate: column i belongs to eta_i.
    pub velocity_map: [[f64; 2]; 3],
    /// The three rolling constraints in the root frame, rows over
    /// `(v_x, v_y, omega, phi_1 dot, phi_2 dot)`: the rolling rows of both wheels and one lateral
    /// row.
    pub constraint_rows: [[f64; 5]; 3],
    /// The axle midpoint in the root frame (the unicycle point of the kinematic controller).
    pub axle_midpoint: Vector3<f64>,
}

/// A validated mechanism: bodies, coordinates and platform.
#[derive(Clone, Debug)]
pub struct Mechanism {
    /// The robot's name.
    pub name: String,
    /// The description file.
    pub source: PathBuf,
    /// The root link.
    pub root_link: String,
    /// Bodies: 0 is the platform, 1 and 2 the drive wheels, then the manipulator bodies in
    /// coordinate order (body `k >= 1` is moved by coordinate `k + 2`).
    pub bodies: Vec<Body>,
    /// Names of the generalized coordinates q.
    pub coords: Vec<String>,
    /// The drive-wheel geometry.
    pub platform: Platform,
    /// Locked joints.
    pub locked: Vec<LockedJoint>,
    /// The friction and actuator terms of the actuated joints.
    pub actuation: ActuationOptions,
    /// Problems that do not invalidate the model (such as a part with an invalid inertia
    /// merged into a valid body).
    pub warnings: Vec<String>,
}

impl Mechanism {
    /// Number of generalized coordinates N.
    pub fn n(&self) -> usize {
        self.coords.len()
    }

    /// Number of manipulator joints p.
    pub fn p(&self) -> usize {
        self.coords.len() - 5
    }

    /// The actuator effort limit (N m or N) per entry of z, infinite where the description
    /// gives none.
    pub fn effort_limits(&self) -> Vec<f64> {
        self.z_limit(|j| j.effort)
    }

    /// The actuator parameters (friction and armature), in the order they follow the inertial
    /// parameters: joint by joint in z order, each joint's enabled terms in order.
    pub fn actuator_params(&self) -> Vec<ActuatorParam> {
        actuator_params(self.n() - 3, self.actuation.terms)
    }

    /// The description's value of an actuator parameter.
    pub fn actuator_value(&self, p: ActuatorParam) -> f64 {
        self.bodies[1 + p.z]
            .joint
            .as_ref()
            .map_or(0.0, |j| j.actuation.value(p.term))
    }

    /// The velocity limit per entry of z, infinite where the description gives none.
    pub fn velocity_limits(&self) -> Vec<f64> {
        self.z_limit(|j| j.velocity)
    }

    fn z_limit(&self, f: impl Fn(&BodyJoint) -> Option<f64>) -> Vec<f64> {
        self.bodies[1..]
            .iter()
            .map(|b| b.joint.as_ref().and_then(&f).unwrap_or(f64::INFINITY))
            .collect()
    }

    /// `[lower, upper]` per entry of q: infinite for the platform pose, the wheels and joints
    /// without limits.
    pub fn position_limits(&self) -> Vec<[f64; 2]> {
        let free = [f64::NEG_INFINITY, f64::INFINITY];
        let mut v = vec![free; 3];
        v.extend(
            self.bodies[1..]
                .iter()
                .map(|b| b.joint.as_ref().and_then(|j| j.limits).unwrap_or(free)),
        );
        v
    }

    /// Names of z = (eta, qdot_r): the drive-wheel and manipulator joint names.
    pub fn z_names(&self) -> Vec<String> {
        self.coords[3..].to_vec()
    }

    /// The unit of each coordinate of q: `m` for x, y and prismatic joints, `rad` for theta
    /// and revolute joints (the velocities in z are in the same unit per second).
    pub fn q_units(&self) -> Vec<&'static str> {
        let mut u = vec!["m", "m", "rad"];
        u.extend(
            self.bodies
                .iter()
                .skip(1)
                .map(|b| match b.joint.as_ref().map(|j| j.motion) {
                    Some(Motion::Prismatic) => "m",
                    _ => "rad",
                }),
        );
        u
    }
}

fn check_finite(path: &Path, element: &str, what: &str, xs: &[f64]) -> Result<()> {
    if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
        return Err(Error::invalid(
            path,
            element,
            format!("{what} must be finite, got {x}"),
        ));
    }
    Ok(())
}

fn tensor(i: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5])
}

/// Checks that an inertia tensor about the mass centre is physically valid.
fn check_inertia(path: &Path, element: &str, i: &Matrix3<f64>) -> Result<()> {
    let mut ev: Vec<f64> = i.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| a.total_cmp(b));
    let scale = ev[2].abs().max(f64::MIN_POSITIVE);
    if ev[0] <= 1e-12 * scale {
        return Err(Error::invalid(
            path,
            element,
            format!(
                "inertia is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e})",
                ev[0], ev[1], ev[2]
            ),
        ));
    }
    if ev[2] > (ev[0] + ev[1]) * (1.0 + 1e-9) {
        return Err(Error::invalid(
            path,
            element,
            format!(
                "inertia breaks the triangle inequality (principal moments {:.6e}, {:.6e}, {:.6e}: the largest exceeds the sum of the others)",
                ev[0], ev[1], ev[2]
            ),
        ));
    }
    Ok(())
}

/// Mass properties of a link in its own frame: (m, m c, inertia about the link origin).
fn link_params(inertial: &Inertial) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let m = inertial.mass;
    let f = Frame::from_pose(&inertial.origin);
    let c = f.pos;
    let ic = f.rot * tensor(&inertial.inertia) * f.rot.transpose();
    let io = ic + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
    (m, c * m, io)
}

/// Accumulated mass properties of a body: (m, m c, inertia about the body origin).
#[derive(Clone, Copy)]
struct MassAcc {
    m: f64,
    mc: Vector3<f64>,
    io: Matrix3<f64>,
}

impl MassAcc {
    fn zero() -> Self {
        MassAcc {
            m: 0.0,
            mc: Vector3::zeros(),
            io: Matrix3::zeros(),
        }
    }

    /// Adds a link with properties `(m, mc, io)` in its frame, which sits at `f` in the body.
    fn add(&mut self, f: &Frame, m: f64, mc: Vector3<f64>, io: Matrix3<f64>) {
        // Inertia about the link origin -> about the link's mass centre -> rotated -> about the
        // body origin (parallel-axis theorem twice).
        let c = if m > 0.0 { mc / m } else { Vector3::zeros() };
        let ic = io - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
        let cb = f.pos + f.rot * c;
        let icb = f.rot * ic * f.rot.transpose();
        self.m += m;
        self.mc += cb * m;
        self.io += icb + (Matrix3::identity() * cb.dot(&cb) - cb * cb.transpose()) * m;
    }

    fn params(&self) -> [f64; 10] {
        let i = &self.io;
        [
            self.m,
            self.mc.x,
            self.mc.y,
            self.mc.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// Inertia about the mass centre.
    fn central(&self) -> Matrix3<f64> {
        let c = self.mc / self.m;
        self.io - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.m
    }
}

struct JointInfo {
    kind: JointKind,
    origin: Frame,
    axis: Vector3<f64>,
    lock: Option<(f64, LockReason)>,
}

impl JointInfo {
    /// Transform from the parent link frame to the child link frame at joint value `q`.
    fn at(&self, q: f64) -> Frame {
        let motion = match self.kind {
            JointKind::Revolute | JointKind::Continuous => Frame {
                rot: axis_angle(&self.axis, q).map(clean),
                pos: Vector3::zeros(),
            },
            JointKind::Prismatic => Frame {
                rot: Matrix3::identity(),
                pos: self.axis * q,
            },
            _ => Frame::identity(),
        };
        self.origin.then(&motion)
    }
}

/// The values mimic joints are locked at: `multiplier * leader + offset`, the leader at its
/// locked value when the lock table locks it (or when it is itself a mimic), at zero otherwise.
/// Mimic chains are known to be loop-free. Iterative and memoized (`values`), so that a chain of
/// any length takes linear time and no stack.
fn mimic_value(
    desc: &Description,
    infos: &[JointInfo],
    index: &HashMap<&str, usize>,
    values: &mut [Option<f64>],
    k: usize,
) -> f64 {
    if desc.joints[k].mimic.is_none() {
        return 0.0;
    }
    // The chain k -> leader -> ... up to a joint whose value is known.
    let mut chain = vec![k];
    let mut base = 0.0;
    loop {
        let cur = *chain.last().expect("chain is not empty");
        if let Some(v) = values[cur] {
            chain.pop();
            base = v;
            break;
        }
        let m = desc.joints[cur]
            .mimic
            .as_ref()
            .expect("chain holds mimic joints");
        let leader = index[m.joint.as_str()];
        match &infos[leader].lock {
            Some((v, LockReason::Requested)) => {
                base = *v;
                break;
            }
            _ if desc.joints[leader].mimic.is_some() => chain.push(leader),
            _ => break,
        }
    }
    for &c in chain.iter().rev() {
        let m = desc.joints[c]
            .mimic
            .as_ref()
            .expect("chain holds mimic joints");
        base = m.multiplier * base + m.offset;
        values[c] = Some(base);
    }
    base
}

/// Builds the mechanism of a description, validating it on the way.
pub fn build(desc: &Description) -> Result<Mechanism> {
    let path = desc.source.as_path();
    let v_s = desc.options.actuation.coulomb_velocity;
    if !v_s.is_finite() || v_s < 0.0 {
        return Err(Error::invalid(
            path,
            "actuators.coulomb_velocity",
            format!("{v_s}: must be a finite number >= 0 (0 for sign(v))"),
        ));
    }

    // Links: unique names, finite numbers, valid mass properties.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    let mut bad_links: HashMap<usize, Error> = HashMap::new();
    for (i, l) in desc.links.iter().enumerate() {
        let el = format!("link '{}'", l.name);
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::invalid(path, el, "duplicate link name"));
        }
        if let Some(inr) = &l.inertial {
            check_finite(path, &el, "mass", &[inr.mass])?;
            check_finite(path, &el, "inertia", &inr.inertia)?;
            check_finite(path, &el, "inertial origin", &inr.origin.xyz)?;
            check_finite(path, &el, "inertial origin", &inr.origin.rpy)?;
            if inr.mass < 0.0 || (inr.mass == 0.0 && inr.inertia.iter().any(|&x| x != 0.0)) {
                return Err(Error::invalid(
                    path,
                    el,
                    format!("mass must be positive, got {}", inr.mass),
                ));
            }
            if inr.mass > 0.0 {
                if let Err(e) = check_inertia(path, &el, &tensor(&inr.inertia)) {
                    // Decided once the bodies are known: an error for a link that is a body
                    // on its own, a warning for a part merged into a valid body.
                    bad_links.insert(i, e);
                }
            }
        }
        for c in &l.cylinders {
            check_finite(path, &el, "collision cylinder", &[c.radius, c.length])?;
            check_finite(path, &el, "collision origin", &c.origin.xyz)?;
            check_finite(path, &el, "collision origin", &c.origin.rpy)?;
        }
    }
    if desc.links.is_empty() {
        return Err(Error::invalid(
            path,
            "robot",
            "the description has no links",
        ));
    }

    // Joints: unique names, existing links, finite numbers, supported types, valid axes.
    let mut joint_index: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); desc.links.len()];
    let mut infos: Vec<JointInfo> = Vec::with_capacity(desc.joints.len());
    for (k, j) in desc.joints.iter().enumerate() {
        let el = format!("joint '{}'", j.name);
        if joint_index.insert(j.name.as_str(), k).is_some() {
            return Err(Error::invalid(path, el, "duplicate joint name"));
        }
        let Some(&pi) = link_index.get(j.parent.as_str()) else {
            return Err(Error::invalid(
                path,
                el,
                format!("parent link '{}' does not exist", j.parent),
            ));
        };
        if !link_index.contains_key(j.child.as_str()) {
            return Err(Error::invalid(
                path,
                el,
                format!("child link '{}' does not exist", j.child),
            ));
        }
        if j.parent == j.child {
            return Err(Error::invalid(
                path,
                el,
                format!("link '{}' is its own parent: kinematic loop", j.child),
            ));
        }
        if let Some(&other) = parent_joint.get(j.child.as_str()) {
            return Err(Error::invalid(
                path,
                el,
                format!(
                    "link '{}' is already the child of joint '{}': kinematic loops are not supported",
                    j.child, desc.joints[other].name
                ),
            ));
        }
        parent_joint.insert(j.child.as_str(), k);
        children[pi].push(k);
        check_finite(path, &el, "origin", &j.origin.xyz)?;
        check_finite(path, &el, "origin", &j.origin.rpy)?;
        check_finite(path, &el, "axis", &j.axis)?;
        if let Some(m) = &j.mimic {
            check_finite(path, &el, "mimic", &[m.multiplier, m.offset])?;
        }
        if matches!(
            j.kind,
            JointKind::Floating | JointKind::Planar | JointKind::Spherical
        ) {
            return Err(Error::invalid(
                path,
                el,
                format!(
                    "unsupported joint type '{}' (supported: fixed, revolute, continuous, prismatic)",
                    j.kind.name()
                ),
            ));
        }
        let axis = Vector3::from(j.axis);
        let unit = if j.kind == JointKind::Fixed {
            Vector3::x()
        } else {
            let n = axis.norm();
            if n < 1e-12 {
                return Err(Error::invalid(path, el, "joint axis has zero length"));
            }
            (axis / n).map(clean)
        };
        if let Some([lo, hi]) = j.limits {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::invalid(
                    path,
                    el,
                    format!("invalid limits [{lo}, {hi}]"),
                ));
            }
        }
        for t in Term::ALL {
            let v = j.dynamics.value(t);
            if !v.is_finite() || (t.non_negative() && v < 0.0) {
                let bound = if t.non_negative() { " >= 0" } else { "" };
                return Err(Error::invalid(
                    path,
                    el.clone(),
                    format!("{} = {v}: must be a finite number{bound}", t.field()),
                ));
            }
        }
        for (what, v) in [("effort", j.effort), ("velocity", j.velocity)] {
            if let Some(v) = v {
                if v.is_nan() || v <= 0.0 {
                    return Err(Error::invalid(
                        path,
                        el.clone(),
                        format!("{what} limit = {v}: must be a number > 0 (or infinite)"),
                    ));
                }
            }
        }
        infos.push(JointInfo {
            kind: j.kind,
            origin: Frame::from_pose(&j.origin),
            axis: unit,
            lock: None,
        });
    }

    // The root: the one link that is nobody's child.
    let roots: Vec<&str> = desc
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_joint.contains_key(n))
        .collect();
    // The links of the loop above `link`, if its chain of parents closes on itself.
    let loop_above = |link: usize| -> Option<String> {
        let mut seen: Vec<usize> = Vec::new();
        let mut position: HashMap<usize, usize> = HashMap::new();
        let mut l = link;
        while let Some(&k) = parent_joint.get(desc.links[l].name.as_str()) {
            if let Some(&i) = position.get(&l) {
                let mut names: Vec<&str> = seen[i..]
                    .iter()
                    .map(|&s| desc.links[s].name.as_str())
                    .collect();
                names.reverse();
                names.push(names[0]);
                return Some(format!("'{}'", names.join("' -> '")));
            }
            position.insert(l, seen.len());
            seen.push(l);
            l = link_index[desc.joints[k].parent.as_str()];
        }
        None
    };
    let root = match roots.as_slice() {
        [r] => link_index[r],
        [] => {
            let detail = loop_above(0).unwrap_or_default();
            return Err(Error::invalid(
                path,
                "robot",
                format!(
                    "every link is the child of a joint: kinematic loop through links {detail}"
                ),
            ));
        }
        _ => {
            return Err(Error::invalid(
                path,
                "robot",
                format!(
                    "several root links ({}): the links must form one tree",
                    roots.join(", ")
                ),
            ))
        }
    };
    // Depth-first order of the joints (iterative, children in file order); also catches links
    // that cannot be reached, which only happens with a loop elsewhere.
    let mut order: Vec<usize> = Vec::with_capacity(desc.joints.len());
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    while let Some(k) = stack.pop() {
        order.push(k);
        let c = link_index[desc.joints[k].child.as_str()];
        stack.extend(children[c].iter().rev().copied());
    }
    if order.len() != desc.joints.len() {
        let reached: HashSet<usize> = order.iter().copied().collect();
        let k = (0..desc.joints.len())
            .find(|k| !reached.contains(k))
            .unwrap_or(0);
        let detail = loop_above(link_index[desc.joints[k].child.as_str()])
            .map(|l| format!(" through links {l}"))
            .unwrap_or_default();
        return Err(Error::invalid(
            path,
            format!("joint '{}'", desc.joints[k].name),
            format!(
                "is part of a kinematic loop{detail}, not connected to the root link '{}'",
                desc.links[root].name
            ),
        ));
    }

    // Requested locks: names are looked up, patterns with `*` matched against every joint.
    let wildcards = desc
        .options
        .lock
        .iter()
        .filter(|(p, _)| p.contains('*'))
        .count();
    if wildcards > MAX_LOCK_WILDCARDS {
        return Err(Error::invalid(
            path,
            "lock",
            format!(
                "{wildcards} patterns with '*' exceed the limit of {MAX_LOCK_WILDCARDS}; name the joints without '*'"
            ),
        ));
    }
    for (pattern, value) in &desc.options.lock {
        let el = format!("lock '{pattern}'");
        check_finite(path, &el, "lock value", &[*value])?;
        let matching: Vec<usize> = if pattern.contains('*') {
            (0..desc.joints.len())
                .filter(|&k| pattern_matches(pattern, &desc.joints[k].name))
                .collect()
        } else {
            joint_index
                .get(pattern.as_str())
                .copied()
                .into_iter()
                .collect()
        };
        let any = !matching.is_empty();
        for k in matching {
            if desc.joints[k].kind != JointKind::Fixed {
                infos[k].lock = Some((*value, LockReason::Requested));
            }
        }
        if !any {
            return Err(Error::invalid(path, el, "matches no joint"));
        }
    }
    // Mimic joints: locked at `multiplier * leader + offset` for the leader's locked value, or
    // for a leader at zero when the leader moves (the report lists them with reason Mimic).
    for j in &desc.joints {
        if let Some(m) = &j.mimic {
            let el = format!("joint '{}'", j.name);
            if !joint_index.contains_key(m.joint.as_str()) {
                return Err(Error::invalid(
                    path,
                    el,
                    format!("mimics joint '{}', which does not exist", m.joint),
                ));
            }
            if m.joint == j.name {
                return Err(Error::invalid(path, el, "mimics itself"));
            }
        }
    }
    // Loops of mimic joints. Each joint has at most one leader, so following leaders from each
    // joint in file order, and stopping at joints already known to lead out of any loop
    // (`done`), visits every joint once; the loop reported is the one met from the first joint
    // in file order whose chain of leaders closes.
    let mut done = vec![false; desc.joints.len()];
    let mut on_chain = vec![false; desc.joints.len()];
    for k in 0..desc.joints.len() {
        let mut chain = vec![k];
        on_chain[k] = true;
        while let Some(m) = &desc.joints[*chain.last().expect("chain is not empty")].mimic {
            let leader = joint_index[m.joint.as_str()];
            if done[leader] {
                break;
            }
            if on_chain[leader] {
                let names: Vec<&str> = chain
                    .iter()
                    .chain(std::iter::once(&leader))
                    .map(|&c| desc.joints[c].name.as_str())
                    .collect();
                return Err(Error::invalid(
                    path,
                    format!("joint '{}'", desc.joints[k].name),
                    format!(
                        "mimic joints follow each other in a loop: '{}'",
                        names.join("' -> '")
                    ),
                ));
            }
            on_chain[leader] = true;
            chain.push(leader);
        }
        for &c in &chain {
            on_chain[c] = false;
            done[c] = true;
        }
    }
    let mut mimic_values: Vec<Option<f64>> = vec![None; desc.joints.len()];
    for (k, j) in desc.joints.iter().enumerate() {
        if j.mimic.is_some() && infos[k].lock.is_none() && j.kind != JointKind::Fixed {
            let v = mimic_value(desc, &infos, &joint_index, &mut mimic_values, k);
            check_finite(path, &format!("joint '{}'", j.name), "mimic value", &[v])?;
            infos[k].lock = Some((v, LockReason::Mimic));
        }
    }
    let actuated: HashSet<&str> = desc.options.actuated.iter().map(String::as_str).collect();
    for name in &desc.options.actuated {
        if !joint_index.contains_key(name.as_str()) {
            return Err(Error::invalid(
                path,
                format!("actuated '{name}'"),
                "no joint of that name",
            ));
        }
    }

    let rigid = |infos: &Vec<JointInfo>, k: usize| -> bool {
        infos[k].kind == JointKind::Fixed || infos[k].lock.is_some()
    };
    // Poses in the root frame of the links rigidly attached to the root.
    let platform_links = |infos: &Vec<JointInfo>| -> HashMap<usize, Frame> {
        let mut poses = HashMap::new();
        poses.insert(root, Frame::identity());
        for &k in &order {
            let j = &desc.joints[k];
            let p = link_index[j.parent.as_str()];
            if let Some(fp) = poses.get(&p).copied() {
                if rigid(infos, k) {
                    let v = infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
                    poses.insert(link_index[j.child.as_str()], fp.then(&infos[k].at(v)));
                }
            }
        }
        poses
    };

    // Drive wheels.
    let poses = platform_links(&infos);
    let on_platform = |k: usize, poses: &HashMap<usize, Frame>| {
        poses.contains_key(&link_index[desc.joints[k].parent.as_str()])
    };
    let frames: Vec<(Frame, Vector3<f64>)> = infos.iter().map(|i| (i.origin, i.axis)).collect();
    let world_axis = |k: usize, poses: &HashMap<usize, Frame>| -> (Vector3<f64>, Vector3<f64>) {
        let fp = poses[&link_index[desc.joints[k].parent.as_str()]];
        let f = fp.then(&frames[k].0);
        (f.pos, (f.rot * frames[k].1).map(clean))
    };
    let horizontal = |a: &Vector3<f64>| a.z.abs() < 1e-6;
    let coaxial = |(c1, a1): &(Vector3<f64>, Vector3<f64>),
                   (c2, a2): &(Vector3<f64>, Vector3<f64>)| {
        let d = c2 - c1;
        a1.cross(a2).norm() < 1e-6
            && d.norm() > 1e-6
            && d.cross(a1).norm() < 1e-6 * d.norm().max(1.0)
    };
    let wheels: [usize; 2] = if let Some(names) = &desc.options.drive_wheels {
        let mut ks = [0usize; 2];
        for (i, n) in names.iter().enumerate() {
            let el = format!("drive wheel '{n}'");
            let Some(&k) = joint_index.get(n.as_str()) else {
                return Err(Error::invalid(path, el, "no joint of that name"));
            };
            if infos[k].kind != JointKind::Continuous && infos[k].kind != JointKind::Revolute {
                return Err(Error::invalid(
                    path,
                    el,
                    format!(
                        "is a {} joint; a drive wheel must be continuous",
                        infos[k].kind.name()
                    ),
                ));
            }
            if infos[k].lock.is_some() {
                return Err(Error::invalid(path, el, "is locked"));
            }
            if !on_platform(k, &poses) {
                return Err(Error::invalid(
                    path,
                    el,
                    format!(
                        "its parent link '{}' is not rigidly attached to the root link '{}'",
                        desc.joints[k].parent, desc.links[root].name
                    ),
                ));
            }
            ks[i] = k;
        }
        if ks[0] == ks[1] {
            return Err(Error::invalid(
                path,
                "platform.drive_wheels",
                format!(
                    "names joint '{}' twice; name the right and the left wheel",
                    names[0]
                ),
            ));
        }
        let (w1, w2) = (world_axis(ks[0], &poses), world_axis(ks[1], &poses));
        if !horizontal(&w1.1) || !horizontal(&w2.1) {
            return Err(Error::invalid(
                path,
                format!(
                    "drive wheel '{}'",
                    names[if horizontal(&w1.1) { 1 } else { 0 }]
                ),
                "wheel axis is not horizontal",
            ));
        }
        if !coaxial(&w1, &w2) {
            return Err(Error::invalid(
                path,
                format!("drive wheels '{}' and '{}'", names[0], names[1]),
                "wheel axes are not collinear",
            ));
        }
        ks
    } else {
        let cands: Vec<usize> = order
            .iter()
            .copied()
            .filter(|&k| {
                infos[k].kind == JointKind::Continuous
                    && infos[k].lock.is_none()
                    && on_platform(k, &poses)
                    && !actuated.contains(desc.joints[k].name.as_str())
            })
            .collect();
        let horiz: Vec<usize> = cands
            .iter()
            .copied()
            .filter(|&k| horizontal(&world_axis(k, &poses).1))
            .collect();
        // Every pair is compared: bound the quadratic work.
        if horiz.len() > MAX_WHEEL_CANDIDATES {
            return Err(Error::invalid(
                path,
                "platform",
                format!(
                    "{} continuous joints with horizontal axes are attached to the root link '{}', more than the {MAX_WHEEL_CANDIDATES} the drive-wheel detection compares; name the two in platform.drive_wheels of a JSON description",
                    horiz.len(),
                    desc.links[root].name
                ),
            ));
        }
        let horiz_axes: Vec<(Vector3<f64>, Vector3<f64>)> =
            horiz.iter().map(|&k| world_axis(k, &poses)).collect();
        let mut pairs = Vec::new();
        for (i, a) in horiz_axes.iter().enumerate() {
            for (j, b) in horiz_axes.iter().enumerate().skip(i + 1) {
                if coaxial(a, b) {
                    pairs.push([horiz[i], horiz[j]]);
                }
            }
        }
        let names = |ks: &[usize]| -> String {
            ks.iter()
                .map(|&k| format!("'{}'", desc.joints[k].name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match pairs.as_slice() {
            [pair] => {
                let (ca, cb) = (world_axis(pair[0], &poses).0, world_axis(pair[1], &poses).0);
                if ca.y <= cb.y {
                    *pair
                } else {
                    [pair[1], pair[0]]
                }
            }
            [] => {
                let detail = if cands.is_empty() {
                    // Say where the continuous joints are, if there are any.
                    let continuous = |f: &dyn Fn(usize) -> bool| -> Vec<usize> {
                        order
                            .iter()
                            .copied()
                            .filter(|&k| infos[k].kind == JointKind::Continuous && f(k))
                            .collect()
                    };
                    let mut notes = Vec::new();
                    let locked = continuous(&|k| {
                        on_platform(k, &poses)
                            && matches!(infos[k].lock, Some((_, LockReason::Requested)))
                    });
                    if !locked.is_empty() {
                        notes.push(format!("locked by the lock table: {}", names(&locked)));
                    }
                    let listed = continuous(&|k| {
                        on_platform(k, &poses) && actuated.contains(desc.joints[k].name.as_str())
                    });
                    if !listed.is_empty() {
                        notes.push(format!("listed as actuated: {}", names(&listed)));
                    }
                    let elsewhere = continuous(&|k| !on_platform(k, &poses));
                    if !elsewhere.is_empty() {
                        notes.push(format!(
                            "on links that move relative to the root: {}",
                            elsewhere
                                .iter()
                                .map(|&k| format!(
                                    "'{}' (on '{}')",
                                    desc.joints[k].name, desc.joints[k].parent
                                ))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ));
                    }
                    let notes = if notes.is_empty() {
                        String::new()
                    } else {
                        format!(" (continuous joints {})", notes.join("; "))
                    };
                    format!(
                        "no continuous joint is attached to the root link '{}'{notes}",
                        desc.links[root].name
                    )
                } else if cands.len() == 1 {
                    format!(
                        "only one continuous joint is attached to the root link '{}': {}",
                        desc.links[root].name,
                        names(&cands)
                    )
                } else if horiz.len() < 2 {
                    format!(
                        "continuous joints attached to the root link '{}': {}, {} with a horizontal axis",
                        desc.links[root].name,
                        names(&cands),
                        if horiz.is_empty() {
                            "none".to_string()
                        } else {
                            format!("only {}", names(&horiz))
                        }
                    )
                } else if let Some((a, b)) = horiz.iter().enumerate().find_map(|(i, &a)| {
                    horiz[i + 1..]
                        .iter()
                        .find(|&&b| {
                            (world_axis(a, &poses).0 - world_axis(b, &poses).0).norm() <= 1e-6
                        })
                        .map(|&b| (a, b))
                }) {
                    format!(
                        "continuous joints {} attached to the root link '{}' are at the same place",
                        names(&[a, b]),
                        desc.links[root].name
                    )
                } else {
                    format!(
                        "continuous joints attached to the root link '{}' with horizontal axes: {}, no two of them coaxial",
                        desc.links[root].name,
                        names(&horiz)
                    )
                };
                return Err(Error::invalid(
                    path,
                    "platform",
                    format!("no pair of coaxial drive wheels: {detail}"),
                ));
            }
            _ => {
                let mut flat: Vec<usize> = Vec::new();
                let mut listed: HashSet<usize> = HashSet::new();
                for &k in pairs.iter().flatten() {
                    if listed.insert(k) {
                        flat.push(k);
                    }
                }
                return Err(Error::invalid(
                    path,
                    "platform",
                    format!(
                        "ambiguous drive wheels: {} coaxial pairs among {}; name the two in platform.drive_wheels of a JSON description",
                        pairs.len(),
                        names(&flat)
                    ),
                ));
            }
        }
    };

    // Casters: other continuous joints on the platform, locked at 0. Locking a caster puts the
    // links below it on the platform, which can make casters of the continuous joints there;
    // the depth-first order visits a joint's parent link before the joint, so one pass that
    // extends the platform as it locks finds them all.
    {
        let mut poses: HashMap<usize, Frame> = HashMap::new();
        poses.insert(root, Frame::identity());
        for &k in &order {
            let j = &desc.joints[k];
            let Some(fp) = poses.get(&link_index[j.parent.as_str()]).copied() else {
                continue;
            };
            if infos[k].kind == JointKind::Continuous
                && infos[k].lock.is_none()
                && !wheels.contains(&k)
                && !actuated.contains(j.name.as_str())
            {
                infos[k].lock = Some((0.0, LockReason::Caster));
            }
            if rigid(&infos, k) {
                let v = infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
                poses.insert(link_index[j.child.as_str()], fp.then(&infos[k].at(v)));
            }
        }
    }

    // Bodies: the platform, the wheels, then the manipulator bodies in depth-first order.
    let mut body_of_link: HashMap<usize, (usize, Frame)> = HashMap::new();
    let mut bodies: Vec<Body> = Vec::new();
    let mut coords: Vec<String> = vec!["x".into(), "y".into(), "theta".into()];
    bodies.push(Body {
        name: desc.links[root].name.clone(),
        parent: None,
        joint: None,
        links: vec![desc.links[root].name.clone()],
        params: [0.0; 10],
    });
    body_of_link.insert(root, (0, Frame::identity()));
    let mut movable: Vec<usize> = wheels.to_vec();
    movable.extend(
        order
            .iter()
            .copied()
            .filter(|&k| !rigid(&infos, k) && !wheels.contains(&k)),
    );
    // Assign bodies by walking the joints in depth-first order, so a parent's body exists
    // before its children's. Wheel bodies are numbered first.
    let body_number: HashMap<usize, usize> = movable
        .iter()
        .enumerate()
        .map(|(i, &k)| (k, i + 1))
        .collect();
    bodies.resize(
        movable.len() + 1,
        Body {
            name: String::new(),
            parent: None,
            joint: None,
            links: vec![],
            params: [0.0; 10],
        },
    );
    for &k in &order {
        let j = &desc.joints[k];
        let p = link_index[j.parent.as_str()];
        let c = link_index[j.child.as_str()];
        let (pb, pf) = body_of_link[&p];
        if rigid(&infos, k) {
            let v = infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
            body_of_link.insert(c, (pb, pf.then(&infos[k].at(v))));
            bodies[pb].links.push(j.child.clone());
        } else {
            let b = body_number[&k];
            if (1..=2).contains(&pb) {
                return Err(Error::invalid(
                    path,
                    format!("joint '{}'", j.name),
                    format!(
                        "is mounted on drive wheel '{}': movable joints on a wheel are not supported",
                        bodies[pb].name
                    ),
                ));
            }
            let motion = match infos[k].kind {
                JointKind::Prismatic => Motion::Prismatic,
                _ => Motion::Revolute,
            };
            bodies[b] = Body {
                name: j.child.clone(),
                parent: Some(pb),
                joint: Some(BodyJoint {
                    name: j.name.clone(),
                    motion,
                    coord: b + 2,
                    origin: pf.then(&infos[k].origin),
                    axis: infos[k].axis,
                    limits: j.limits,
                    effort: j.effort,
                    velocity: j.velocity,
                    actuation: j.dynamics,
                }),
                links: vec![j.child.clone()],
                params: [0.0; 10],
            };
            body_of_link.insert(c, (b, Frame::identity()));
        }
    }
    for b in &bodies[1..] {
        coords.push(b.joint.as_ref().map(|j| j.name.clone()).unwrap_or_default());
    }
    if coords.len() > MAX_COORDINATES {
        return Err(Error::invalid(
            path,
            "robot",
            format!(
                "{} generalized coordinates exceed the generator's limit of {MAX_COORDINATES}; lock joints in a JSON description",
                coords.len()
            ),
        ));
    }

    // Mass properties of each body.
    let mut acc = vec![MassAcc::zero(); bodies.len()];
    // In link order, so that the sums (and so the parameter values) are deterministic.
    let mut members: Vec<(usize, (usize, Frame))> =
        body_of_link.iter().map(|(&l, &bf)| (l, bf)).collect();
    members.sort_by_key(|&(l, _)| l);
    for (l, (b, f)) in members {
        if let Some(inr) = &desc.links[l].inertial {
            let (m, mc, io) = link_params(inr);
            acc[b].add(&f, m, mc, io);
        }
    }
    let mut warnings = Vec::new();
    let mut bad: Vec<(usize, Error)> = bad_links.into_iter().collect();
    bad.sort_by_key(|(l, _)| *l);
    for (l, e) in bad {
        let (b, _) = body_of_link[&l];
        if bodies[b].links.len() == 1 {
            return Err(e);
        }
        warnings.push(format!(
            "{e} (merged into body '{}', whose total inertia is valid)",
            bodies[b].name
        ));
    }
    for (b, body) in bodies.iter_mut().enumerate() {
        let el = if body.links.len() > 1 {
            format!("body '{}' (links {})", body.name, body.links.join(", "))
        } else {
            format!("link '{}'", body.name)
        };
        if acc[b].m <= 0.0 {
            return Err(Error::invalid(
                path,
                el,
                "a moving body must have positive mass (missing or empty inertial)",
            ));
        }
        let params = acc[b].params();
        if params.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(
                path,
                el,
                "mass properties are not finite once expressed in the body frame (numbers too large)",
            ));
        }
        check_inertia(path, &el, &acc[b].central())?;
        body.params = params;
    }

    // Platform geometry.
    let poses = platform_links(&infos);
    let (c1, a1) = world_axis(wheels[0], &poses);
    let (c2, a2) = world_axis(wheels[1], &poses);
    let wheel_names = [
        desc.joints[wheels[0]].name.clone(),
        desc.joints[wheels[1]].name.clone(),
    ];
    let radius = match desc.options.wheel_radius {
        Some(r) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::invalid(
                    path,
                    "platform.wheel_radius",
                    format!("must be positive and finite, got {r}"),
                ));
            }
            r
        }
        None => {
            let mut radii = [0.0; 2];
            for (i, &k) in wheels.iter().enumerate() {
                let j = &desc.joints[k];
                let link = &desc.links[link_index[j.child.as_str()]];
                let cyl = link.cylinders.iter().find(|c| {
                    let axis = rpy_matrix(c.origin.rpy) * Vector3::z();
                    axis.cross(&infos[k].axis).norm() < 1e-6
                });
                let Some(cyl) = cyl else {
                    return Err(Error::invalid(
                        path,
                        format!("link '{}'", link.name),
                        format!(
                            "drive wheel '{}' has no collision cylinder along its axis to take the radius from; set platform.wheel_radius in a JSON description",
                            j.name
                        ),
                    ));
                };
                if cyl.radius.is_nan() || cyl.radius <= 0.0 {
                    return Err(Error::invalid(
                        path,
                        format!("link '{}'", link.name),
                        format!("wheel radius must be positive, got {}", cyl.radius),
                    ));
                }
                radii[i] = cyl.radius;
            }
            if (radii[0] - radii[1]).abs() > 1e-9 * radii[0].max(radii[1]) {
                return Err(Error::invalid(
                    path,
                    format!("drive wheels '{}' and '{}'", wheel_names[0], wheel_names[1]),
                    format!(
                        "unequal wheel radii {} and {}; set platform.wheel_radius to override",
                        radii[0], radii[1]
                    ),
                ));
            }
            radii[0]
        }
    };
    let platform = platform_geometry(path, wheel_names, radius, [c1, c2], [a1, a2])?;

    let locked = order
        .iter()
        .filter_map(|&k| {
            infos[k].lock.clone().map(|(value, reason)| LockedJoint {
                joint: desc.joints[k].name.clone(),
                value,
                reason,
            })
        })
        .collect();

    Ok(Mechanism {
        name: desc.name.clone(),
        source: desc.source.clone(),
        root_link: desc.links[root].name.clone(),
        bodies,
        coords,
        platform,
        locked,
        actuation: desc.options.actuation,
        warnings,
    })
}

/// Rolling without slip from the wheel geometry.
///
/// The contact point of wheel i is its centre c_i minus r e_z; the wheel's material point there
/// moves with `v + omega e_z x c_i - r phidot_i (a_i x e_z)` in the root frame, which must vanish.
/// Projecting onto the rolling direction n_i = a_i x e_z of each wheel and onto the first wheel's
/// axis gives three independent rows; their solution for (v_x, v_y, omega) is the velocity map.
fn platform_geometry(
    path: &Path,
    wheels: [String; 2],
    radius: f64,
    centres: [Vector3<f64>; 2],
    axes: [Vector3<f64>; 2],
) -> Result<Platform> {
    let ez = Vector3::z();
    let mut rows = [[0.0; 5]; 3];
    let mut m3 = Matrix3::zeros();
    for i in 0..2 {
        let n = axes[i].cross(&ez).normalize();
        let lever = ez.cross(&centres[i]);
        rows[i] = [n.x, n.y, n.dot(&lever), 0.0, 0.0];
        rows[i][3 + i] = -radius * axes[i].cross(&ez).dot(&n);
    }
    let lever = ez.cross(&centres[0]);
    let a = axes[0];
    rows[2] = [a.x, a.y, a.dot(&lever), 0.0, 0.0];
    for r in 0..3 {
        for c in 0..3 {
            m3[(r, c)] = rows[r][c];
        }
    }
    let Some(inv) = m3.try_inverse() else {
        return Err(Error::invalid(
            path,
            "platform",
            "the rolling constraints of the drive wheels are degenerate",
        ));
    };
    if rows
        .iter()
        .flatten()
        .chain(inv.iter())
        .any(|x| !x.is_finite())
    {
        return Err(Error::invalid(
            path,
            "platform",
            "the drive-wheel geometry is not finite (numbers too large)",
        ));
    }
    let mut velocity_map = [[0.0; 2]; 3];
    for (r, row) in velocity_map.iter_mut().enumerate() {
        for (i, v) in row.iter_mut().enumerate() {
            // Column i: right-hand side -rows[.][3 + i].
            *v = clean(-(inv[(r, i)] * rows[i][3 + i]));
        }
    }
    let track = (centres[1] - centres[0]).norm();
    Ok(Platform {
        wheels,
        radius,
        centres,
        axes,
        track,
        velocity_map,
        constraint_rows: rows,
        axle_midpoint: (centres[0] + centres[1]) / 2.0,
    })
}
