//! The description's checks before any structure is built: links (unique names, finite numbers,
//! valid mass properties) and joints (unique names, existing links, finite numbers, supported
//! types, valid axes, limits and friction values).

use super::{clean, Frame, JointInfo};
use crate::description::{Description, JointKind};
use crate::error::{Element, Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::path::Path;

pub(super) fn check_finite(path: &Path, element: &Element, what: &str, xs: &[f64]) -> Result<()> {
    if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
        return Err(Error::invalid(
            path,
            element,
            format!("{what} must be finite, got {x}"),
        ));
    }
    Ok(())
}

pub(crate) fn tensor(i: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5])
}

/// Checks that an inertia tensor about the mass centre is physically valid.
pub(super) fn check_inertia(path: &Path, element: &Element, i: &Matrix3<f64>) -> Result<()> {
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

/// The links by name, and the links whose own inertia is invalid (an error if such a link is a
/// body on its own, a warning if it is merged into a valid body; decided once bodies are known).
pub(super) type Links<'a> = (HashMap<&'a str, usize>, HashMap<usize, Error>);

/// Checks the links.
pub(super) fn links(desc: &Description) -> Result<Links<'_>> {
    let path = desc.source.as_path();
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    let mut bad_links: HashMap<usize, Error> = HashMap::new();
    for (i, l) in desc.links.iter().enumerate() {
        let el = Element::Link(l.name.clone());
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
            Element::Robot,
            "the description has no links",
        ));
    }
    Ok((link_index, bad_links))
}

/// The joints' tables: by name, the joint whose child each link is, each link's child joints
/// (file order), and each joint's frame, axis and lock.
pub(super) struct Joints<'a> {
    pub joint_index: HashMap<&'a str, usize>,
    pub parent_joint: HashMap<&'a str, usize>,
    pub children: Vec<Vec<usize>>,
    pub infos: Vec<JointInfo>,
}

/// Checks the joints.
pub(super) fn joints<'a>(
    desc: &'a Description,
    link_index: &HashMap<&'a str, usize>,
) -> Result<Joints<'a>> {
    let path = desc.source.as_path();
    let mut joint_index: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); desc.links.len()];
    let mut infos: Vec<JointInfo> = Vec::with_capacity(desc.joints.len());
    for (k, j) in desc.joints.iter().enumerate() {
        let el = Element::Joint(j.name.clone());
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
    Ok(Joints {
        joint_index,
        parent_joint,
        children,
        infos,
    })
}
