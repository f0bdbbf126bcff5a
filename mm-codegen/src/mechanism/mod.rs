//! From a description to a validated mechanism: the rigid bodies (fixed and locked joints
//! merged), the generalized coordinates, the drive wheels and the platform's rolling geometry.
//!
//! Conventions (the README's Conventions section): q = (x, y, theta, the wheel angles, the
//! manipulator joints in depth-first order of the description), with the two drive wheels of a
//! (2,0) platform right wheel first and the three of a (3,0) one in z order; (x, y, theta) is the
//! planar pose of the root link's frame; a fixed base has the manipulator joints only.
//!
//! The build runs in steps, one module each: `validate` (links and joints), `tree` (the root,
//! loops, the depth-first order), `locks` (the lock table, mimic joints, casters), `platform`
//! (the drive kind: its detection and rolling geometry), `bodies` (merging links into bodies and
//! their parameters), `actuators` (the friction and actuator values the model uses).

mod actuators;
mod bodies;
mod locks;
mod platform;

pub(crate) use platform::gbar;
pub use platform::{pose_names, CENTRE_TOLERANCE};
pub(crate) use validate::tensor as validate_tensor;
mod tree;
mod validate;

use crate::actuation::{actuator_params, ActuationOptions, ActuatorParam, JointActuation};
use crate::description::{Description, JointKind, PlatformKind, Pose};
use crate::error::Result;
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
    /// A wheel or caster of a base declared fixed (`platform.kind = "fixed"`).
    Parked,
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

/// The platform's drive kind and wheel geometry, in the root frame.
#[derive(Clone, Debug)]
pub struct Platform {
    /// The drive kind.
    pub kind: PlatformKind,
    /// The wheel joints in q and u order: the two drive wheels of a (2,0) platform (right wheel
    /// first), the three or four wheels of a (3,0) one; none for a fixed base. The first m
    /// (`velocity_map.len()`) have their rates in z (eta); the rates of the others follow from
    /// them ([`Platform::followers`]).
    pub wheels: Vec<String>,
    /// Wheel radius r (0 for a fixed base).
    pub radius: f64,
    /// Wheel centres in the root frame: the points of the wheels' axes their contact points lie
    /// under (the collision cylinders' centres, or the joint origins; see
    /// [`Platform::centre_from_cylinder`]).
    pub centres: Vec<Vector3<f64>>,
    /// Per wheel: whether its centre is its collision cylinder's (projected onto its axis) or,
    /// where the link has no cylinder along the axis, its joint's origin.
    pub centre_from_cylinder: Vec<bool>,
    /// Unit wheel axes (joints' own positive sense) in the root frame.
    pub axes: Vec<Vector3<f64>>,
    /// Each wheel's roller angle gamma (0 for the drive wheels of a (2,0) platform).
    pub roller_angles: Vec<f64>,
    /// The largest distance between two wheel centres (twice the half track b on a (2,0)
    /// platform).
    pub track: f64,
    /// Root-frame velocity `(v_x, v_y, omega)` per unit wheel rate: entry i belongs to eta_i.
    pub velocity_map: Vec<[f64; 3]>,
    /// The wheels after the first m on an over-actuated platform (the fourth wheel of a
    /// mecanum base): each one's rate per unit rate of each entry of eta (m entries). Empty
    /// otherwise.
    pub followers: Vec<Vec<f64>>,
    /// The rolling constraints in the root frame, rows over `(v_x, v_y, omega, phidot_1, ...)`:
    /// on a (2,0) platform the rolling rows of both wheels and one lateral row, on a (3,0) one
    /// each wheel's no-slip row along its roller axis.
    pub constraint_rows: Vec<Vec<f64>>,
    /// The point the kinematic law tracks, in the root frame: the axle midpoint (the unicycle
    /// point) of a (2,0) platform, the centroid of the wheel centres of a (3,0) one.
    pub tracked_point: Vector3<f64>,
}

impl Platform {
    /// The platform of a fixed base: no wheels.
    pub(crate) fn fixed() -> Platform {
        Platform {
            kind: PlatformKind::Fixed,
            wheels: vec![],
            radius: 0.0,
            centres: vec![],
            centre_from_cylinder: vec![],
            axes: vec![],
            roller_angles: vec![],
            track: 0.0,
            velocity_map: vec![],
            followers: vec![],
            constraint_rows: vec![],
            tracked_point: Vector3::zeros(),
        }
    }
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
    /// Bodies: 0 is the platform, then the wheels, then the manipulator bodies in coordinate
    /// order (body `k >= 1` is moved by coordinate `k - 1` after the pose).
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

    /// Entries of the platform pose at the start of q: 3 (x, y, theta), 0 for a fixed base.
    pub fn pose_len(&self) -> usize {
        pose_names(self.platform.kind).len()
    }

    /// Size of u: one actuated joint per body after the platform (the wheels, then the
    /// manipulator joints).
    pub fn nu(&self) -> usize {
        self.bodies.len() - 1
    }

    /// Size m + p of z: the actuated joints less the wheels whose rates follow from eta.
    pub fn nz(&self) -> usize {
        self.nu() - self.platform.followers.len()
    }

    /// m, the wheel rates in z (eta).
    pub fn m(&self) -> usize {
        self.platform.wheels.len() - self.platform.followers.len()
    }

    /// Number of manipulator joints p.
    pub fn p(&self) -> usize {
        self.nu() - self.platform.wheels.len()
    }

    /// The entry of q that entry `i` of z is the rate of (after the platform pose).
    pub fn q_of_z(&self, i: usize) -> usize {
        let skip = if i < self.m() {
            0
        } else {
            self.platform.followers.len()
        };
        self.pose_len() + i + skip
    }

    /// The rate of coordinate `k` of q (after the pose) as a combination of entries of z:
    /// `(entry, coefficient)` pairs (one pair with coefficient 1, except for a wheel whose
    /// rate follows from eta).
    pub fn rate_in_z(&self, k: usize) -> Vec<(usize, f64)> {
        let (pose, m) = (self.pose_len(), self.m());
        let f = self.platform.followers.len();
        let j = k - pose;
        if j < m {
            vec![(j, 1.0)]
        } else if j < m + f {
            self.platform.followers[j - m]
                .iter()
                .copied()
                .enumerate()
                .filter(|&(_, c)| c != 0.0)
                .collect()
        } else {
            vec![(j - f, 1.0)]
        }
    }

    /// The entry of q that actuator `j` of u drives.
    pub fn q_of_u(&self, j: usize) -> usize {
        self.pose_len() + j
    }

    /// The actuator effort limit (N m or N) per entry of u, infinite where the description
    /// gives none.
    pub fn effort_limits(&self) -> Vec<f64> {
        self.u_limit(|j| j.effort)
    }

    /// The actuator parameters (friction and armature), in the order they follow the inertial
    /// parameters: joint by joint in u order, each joint's enabled terms in order.
    pub fn actuator_params(&self) -> Vec<ActuatorParam> {
        actuator_params(self.nu(), self.actuation.terms)
    }

    /// The description's value of an actuator parameter.
    pub fn actuator_value(&self, p: ActuatorParam) -> f64 {
        self.bodies[1 + p.u]
            .joint
            .as_ref()
            .map_or(0.0, |j| j.actuation.value(p.term))
    }

    /// The velocity limit per entry of z, infinite where the description gives none.
    pub fn velocity_limits(&self) -> Vec<f64> {
        let per_u = self.u_limit(|j| j.velocity);
        (0..self.nz())
            .map(|i| per_u[self.q_of_z(i) - self.pose_len()])
            .collect()
    }

    fn u_limit(&self, f: impl Fn(&BodyJoint) -> Option<f64>) -> Vec<f64> {
        self.bodies[1..]
            .iter()
            .map(|b| b.joint.as_ref().and_then(&f).unwrap_or(f64::INFINITY))
            .collect()
    }

    /// `[lower, upper]` per entry of q: infinite for the platform pose, the wheels and joints
    /// without limits.
    pub fn position_limits(&self) -> Vec<[f64; 2]> {
        let free = [f64::NEG_INFINITY, f64::INFINITY];
        let mut v = vec![free; self.pose_len()];
        v.extend(
            self.bodies[1..]
                .iter()
                .map(|b| b.joint.as_ref().and_then(|j| j.limits).unwrap_or(free)),
        );
        v
    }

    /// Names of the manipulator joints (qdot_r, after the wheels in z).
    pub fn arm_names(&self) -> Vec<String> {
        self.z_names()[self.m()..].to_vec()
    }

    /// Names of z = (eta, qdot_r): the drive-wheel and manipulator joint names.
    pub fn z_names(&self) -> Vec<String> {
        (0..self.nz())
            .map(|i| self.coords[self.q_of_z(i)].clone())
            .collect()
    }

    /// Names of u: every actuated joint (all the wheels, then the manipulator joints).
    pub fn u_names(&self) -> Vec<String> {
        self.coords[self.pose_len()..].to_vec()
    }

    /// The unit of each coordinate of q: `m` for x, y and prismatic joints, `rad` for theta
    /// and revolute joints (the velocities in z are in the same unit per second).
    pub fn q_units(&self) -> Vec<&'static str> {
        let mut u = platform::pose_units(self.platform.kind).to_vec();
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

/// A joint's kind, frame, unit axis and lock, as the build's steps share them.
pub(crate) struct JointInfo {
    pub(crate) kind: JointKind,
    pub(crate) origin: Frame,
    pub(crate) axis: Vector3<f64>,
    pub(crate) lock: Option<(f64, LockReason)>,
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

    /// Whether the joint does not move: fixed, or locked.
    fn is_rigid(&self) -> bool {
        self.kind == JointKind::Fixed || self.lock.is_some()
    }
}

/// What the build's steps share: the description, its links and joints by name, each joint's
/// frame and lock, the root link, the depth-first joint order and the joints listed as
/// actuated.
pub(crate) struct Ctx<'a> {
    desc: &'a Description,
    path: &'a Path,
    link_index: HashMap<&'a str, usize>,
    joint_index: HashMap<&'a str, usize>,
    infos: Vec<JointInfo>,
    root: usize,
    order: Vec<usize>,
    actuated: HashSet<&'a str>,
}

impl Ctx<'_> {
    /// Poses in the root frame of the links rigidly attached to the root.
    fn platform_poses(&self) -> HashMap<usize, Frame> {
        let mut poses = HashMap::new();
        poses.insert(self.root, Frame::identity());
        for &k in &self.order {
            let j = &self.desc.joints[k];
            let p = self.link_index[j.parent.as_str()];
            if let Some(fp) = poses.get(&p).copied() {
                if self.infos[k].is_rigid() {
                    let v = self.infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
                    poses.insert(
                        self.link_index[j.child.as_str()],
                        fp.then(&self.infos[k].at(v)),
                    );
                }
            }
        }
        poses
    }

    /// Whether joint `k`'s parent link is rigidly attached to the root (in `poses`).
    fn on_platform(&self, k: usize, poses: &HashMap<usize, Frame>) -> bool {
        poses.contains_key(&self.link_index[self.desc.joints[k].parent.as_str()])
    }

    /// Joint `k`'s origin and unit axis in the root frame (its parent link in `poses`).
    fn world_axis(&self, k: usize, poses: &HashMap<usize, Frame>) -> (Vector3<f64>, Vector3<f64>) {
        let fp = poses[&self.link_index[self.desc.joints[k].parent.as_str()]];
        let f = fp.then(&self.infos[k].origin);
        (f.pos, (f.rot * self.infos[k].axis).map(clean))
    }
}

/// Builds the mechanism of a description, validating it on the way.
pub fn build(desc: &Description) -> Result<Mechanism> {
    let path = desc.source.as_path();
    let v_s = desc.options.actuation.coulomb_velocity;
    if !v_s.is_finite() || v_s < 0.0 {
        return Err(crate::error::Error::invalid(
            path,
            "actuators.coulomb_velocity",
            format!("{v_s}: must be a finite number >= 0 (0 for sign(v))"),
        ));
    }
    let (link_index, bad_links) = validate::links(desc)?;
    let joints = validate::joints(desc, &link_index)?;
    let (root, order) =
        tree::root_and_order(desc, &link_index, &joints.parent_joint, &joints.children)?;
    let mut ctx = Ctx {
        desc,
        path,
        link_index,
        actuated: HashSet::new(),
        joint_index: joints.joint_index,
        infos: joints.infos,
        root,
        order,
    };
    locks::requested(&mut ctx)?;
    locks::mimic(&mut ctx)?;
    ctx.actuated = locks::actuated(desc, &ctx.joint_index)?;
    let wheels = platform::wheels(&ctx)?;
    locks::casters(&mut ctx, &wheels);
    let (mut bodies, coords, body_of_link) = bodies::assign(&ctx, &wheels)?;
    let mut warnings = bodies::masses(&ctx, &mut bodies, &body_of_link, bad_links)?;
    warnings.extend(actuators::check(desc, &bodies)?);
    let (platform, wheel_warnings) = platform::geometry(&ctx, &wheels)?;
    warnings.extend(wheel_warnings);
    let locked = ctx
        .order
        .iter()
        .filter_map(|&k| {
            ctx.infos[k]
                .lock
                .clone()
                .map(|(value, reason)| LockedJoint {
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
