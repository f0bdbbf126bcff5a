//! The robot description: links, joints and the platform options, as read from a URDF or from
//! the project's JSON format, before any validation.

use crate::actuation::{ActuationOptions, JointActuation};
use std::path::PathBuf;

/// A rigid transform given as a translation and roll-pitch-yaw angles (URDF convention:
/// `R = Rz(yaw) Ry(pitch) Rx(roll)`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Translation, metres.
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw, radians.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// Mass properties of one link, as in URDF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Pose of the mass-centre frame in the link frame.
    pub origin: Pose,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the mass centre, in the mass-centre frame:
    /// `[ixx, ixy, ixz, iyy, iyz, izz]`.
    pub inertia: [f64; 6],
}

/// A collision cylinder of a link (used for the wheel radius).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Pose of the cylinder frame in the link frame; the cylinder's axis is its z axis.
    pub origin: Pose,
    /// Radius, metres.
    pub radius: f64,
    /// Length, metres.
    pub length: f64,
}

/// One link of the description.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// The link's name.
    pub name: String,
    /// Its mass properties; `None` for a massless link (no `<inertial>`).
    pub inertial: Option<Inertial>,
    /// Its collision cylinders.
    pub cylinders: Vec<Cylinder>,
}

/// The joint types of URDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid connection.
    Fixed,
    /// Rotation about the axis, with limits.
    Revolute,
    /// Rotation about the axis, without limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// Six degrees of freedom (unsupported).
    Floating,
    /// Planar motion (unsupported).
    Planar,
    /// Ball joint (unsupported).
    Spherical,
}

impl JointKind {
    /// The URDF name of the joint type.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
        }
    }
}

/// A mimic relation: `q = multiplier * q_leader + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// The leader joint's name.
    pub joint: String,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset.
    pub offset: f64,
}

/// One joint of the description.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// Its type.
    pub kind: JointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint (and child link) frame in the parent link frame at zero joint value.
    pub origin: Pose,
    /// Axis in the joint frame (not necessarily normalized).
    pub axis: [f64; 3],
    /// Position limits `[lower, upper]`, if given.
    pub limits: Option<[f64; 2]>,
    /// Largest |torque| (N m) or |force| (N) of the joint's actuator, if given.
    pub effort: Option<f64>,
    /// Largest |velocity| (rad/s or m/s), if given.
    pub velocity: Option<f64>,
    /// Mimic relation, if any.
    pub mimic: Option<Mimic>,
    /// Friction and actuator values (URDF `<dynamics damping friction>`, and the JSON
    /// format's offset and armature); zero when not given.
    pub dynamics: JointActuation,
}

/// How the platform moves (the JSON format's `platform.kind`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlatformKind {
    /// (2,0): two coaxial drive wheels (the default).
    #[default]
    Differential,
    /// (3,0): three or four wheels with rollers (omni, Swedish, mecanum), each with a roller
    /// angle.
    Omnidirectional,
    /// A fixed base: the root link does not move, the wheels (if any) are locked.
    Fixed,
}

impl PlatformKind {
    /// The kind as the description spells it.
    pub fn name(self) -> &'static str {
        match self {
            PlatformKind::Differential => "differential",
            PlatformKind::Omnidirectional => "omnidirectional",
            PlatformKind::Fixed => "fixed",
        }
    }
}

/// Options of the project's JSON format that steer the platform detection.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// The drive kind.
    pub platform: PlatformKind,
    /// The drive-wheel joints (right wheel first on a (2,0) platform, in z order on a (3,0)
    /// one); detected from the geometry when `None`.
    pub drive_wheels: Option<Vec<String>>,
    /// The roller angle gamma (rad) of each wheel of a (3,0) platform, by joint name: the angle
    /// from the wheel's rolling direction to the axis of the roller in contact (0 for an omni
    /// wheel, +-pi/4 for a mecanum wheel).
    pub roller_angles: Vec<(String, f64)>,
    /// Wheel radius; read from the wheels' collision cylinders when `None`.
    pub wheel_radius: Option<f64>,
    /// Joints to lock, as (name or `*` pattern, value) pairs.
    pub lock: Vec<(String, f64)>,
    /// Continuous joints on the platform that are manipulator joints, not casters.
    pub actuated: Vec<String>,
    /// Which friction and actuator terms the model has (none by default).
    pub actuation: ActuationOptions,
}

/// A whole robot description.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// The robot's name.
    pub name: String,
    /// The file it was read from (error messages name it).
    pub source: PathBuf,
    /// Its links, in file order.
    pub links: Vec<Link>,
    /// Its joints, in file order.
    pub joints: Vec<Joint>,
    /// Platform options.
    pub options: Options,
}

/// Matches a joint name against a lock pattern in which `*` stands for any run of characters.
pub fn pattern_matches(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::pattern_matches;

    #[test]
    fn lock_patterns() {
        assert!(pattern_matches("hand_*", "hand_left_thumb_joint"));
        assert!(pattern_matches("*_joint", "hand_left_thumb_joint"));
        assert!(pattern_matches("hand_*_thumb_*", "hand_left_thumb_joint"));
        assert!(!pattern_matches("hand_*", "arm_1_joint"));
        assert!(pattern_matches("theta1", "theta1"));
        assert!(!pattern_matches("theta1", "theta10"));
        assert!(!pattern_matches("ab*ba", "aba"));
    }
}
