//! Reading URDF files through `urdf-rs`.

use crate::description::{Cylinder, Description, Inertial, Joint, JointKind, Link, Mimic, Pose};
use crate::error::{Error, Result};
use std::path::Path;

fn pose(p: &urdf_rs::Pose) -> Pose {
    Pose {
        xyz: p.xyz.0,
        rpy: p.rpy.0,
    }
}

/// Parses URDF text; `path` is only used in error messages.
pub fn parse_urdf(text: &str, path: &Path) -> Result<Description> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| Error::syntax(path, e))?;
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
            let limited = matches!(kind, JointKind::Revolute | JointKind::Prismatic);
            Joint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose(&j.origin),
                axis: j.axis.xyz.0,
                limits: limited.then_some([j.limit.lower, j.limit.upper]),
                mimic: j.mimic.as_ref().map(|m| Mimic {
                    joint: m.joint.clone(),
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }),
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
