//! The mobile platform: its detection from the description, its rolling constraints and the
//! geometry the kinematic controller needs. One file per drive kind: `differential` ((2,0)),
//! `omni` ((3,0)); a fixed base has no wheels and no pose.

mod differential;
mod omni;
mod wheel;

pub use wheel::CENTRE_TOLERANCE;

use super::{Ctx, Frame, Platform};
use crate::description::{JointKind, PlatformKind};
use crate::error::{Element, Error, Result};
use crate::expr::{Graph, Id};
use crate::mechanism::Mechanism;
use nalgebra::Vector3;
use std::collections::HashMap;

/// The platform pose at the start of q: the planar pose of the root link's frame, or nothing
/// for a fixed base.
pub fn pose_names(kind: PlatformKind) -> &'static [&'static str] {
    match kind {
        PlatformKind::Fixed => &[],
        _ => &["x", "y", "theta"],
    }
}

/// The units of [`pose_names`].
pub(crate) fn pose_units(kind: PlatformKind) -> &'static [&'static str] {
    match kind {
        PlatformKind::Fixed => &[],
        _ => &["m", "m", "rad"],
    }
}

/// The wheel joints of the platform, in z order.
pub(crate) fn wheels(ctx: &Ctx) -> Result<Vec<usize>> {
    let o = &ctx.desc.options;
    if o.platform != PlatformKind::Omnidirectional && !o.roller_angles.is_empty() {
        return Err(Error::invalid(
            ctx.path,
            "platform.roller_angles",
            format!(
                "only an omnidirectional platform has roller angles; this one is {}",
                o.platform.name()
            ),
        ));
    }
    match o.platform {
        PlatformKind::Differential => Ok(differential::drive_wheels(ctx)?.to_vec()),
        PlatformKind::Omnidirectional => omni::wheels(ctx),
        PlatformKind::Fixed => {
            if let Some(w) = &o.drive_wheels {
                return Err(Error::invalid(
                    ctx.path,
                    Element::DriveWheelList,
                    format!(
                        "names {} wheel(s), but a fixed base has none (its wheels are locked)",
                        w.len()
                    ),
                ));
            }
            Ok(vec![])
        }
    }
}

/// The platform's geometry for the wheels `wheels` of [`wheels`], with the warnings about its
/// wheels' collision cylinders ([`wheel`]).
pub(crate) fn geometry(ctx: &Ctx, wheels: &[usize]) -> Result<(Platform, Vec<String>)> {
    if ctx.desc.options.platform == PlatformKind::Fixed {
        return Ok((Platform::fixed(), vec![]));
    }
    let poses = ctx.platform_poses();
    let fit = wheel::geometry(ctx, wheels, &poses)?;
    let mut platform = match ctx.desc.options.platform {
        PlatformKind::Differential => differential::geometry(ctx, [wheels[0], wheels[1]], &fit),
        _ => omni::geometry(ctx, wheels, &fit),
    }?;
    platform.centre_from_cylinder = fit.from_cylinder;
    Ok((platform, fit.warnings))
}

/// Whether a world-frame axis is horizontal.
fn horizontal(a: &Vector3<f64>) -> bool {
    a.z.abs() < 1e-6
}

/// The names of joints `ks`, quoted and comma-separated: `'a', 'b'`.
fn quoted(ctx: &Ctx, ks: &[usize]) -> String {
    ks.iter()
        .map(|&k| format!("'{}'", ctx.desc.joints[k].name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The joint of a wheel the description names, checked: a continuous (or revolute) joint, not
/// locked, on a link rigidly attached to the root.
fn named_wheel(ctx: &Ctx, name: &str, poses: &HashMap<usize, Frame>) -> Result<usize> {
    let (desc, path, infos) = (ctx.desc, ctx.path, &ctx.infos);
    let el = Element::DriveWheel(name.to_string());
    let Some(&k) = ctx.joint_index.get(name) else {
        let candidates: Vec<usize> = (0..desc.joints.len())
            .filter(|&k| infos[k].kind == JointKind::Continuous)
            .collect();
        let hint = if candidates.is_empty() {
            "the description has no continuous joint".to_string()
        } else {
            format!("the continuous joints: {}", quoted(ctx, &candidates))
        };
        return Err(Error::invalid(
            path,
            el,
            format!("no joint of that name ({hint})"),
        ));
    };
    if infos[k].kind != JointKind::Continuous && infos[k].kind != JointKind::Revolute {
        return Err(Error::invalid(
            path,
            el,
            format!(
                "is a {} joint; a drive wheel must be continuous or revolute",
                infos[k].kind.name()
            ),
        ));
    }
    if infos[k].lock.is_some() {
        return Err(Error::invalid(path, el, "is locked"));
    }
    if !ctx.on_platform(k, poses) {
        return Err(Error::invalid(
            path,
            el,
            format!(
                "its parent link '{}' is not rigidly attached to the root link '{}'",
                desc.joints[k].parent, desc.links[ctx.root].name
            ),
        ));
    }
    Ok(k)
}

/// The symbolic velocity map Gbar(q) (N x (m+p), row-major) of a mechanism: qdot = Gbar z.
///
/// The platform rows rotate the root-frame velocity map of the wheel geometry by theta:
/// `(xdot, ydot) = Rot(Z, theta) (v_x, v_y)`, `thetadot = omega`; the wheel and manipulator rows
/// are the identity (all of Gbar for a fixed base), except that the row of a wheel whose rate
/// follows from eta (on an over-actuated platform) holds that combination.
pub fn gbar(g: &mut Graph, mech: &Mechanism) -> Vec<Id> {
    let n = mech.n();
    let nz = mech.nz();
    let mut out;
    if mech.pose_len() == 3 {
        let th = g.sym(2);
        let c = g.cos(th);
        let s = g.sin(th);
        out = vec![g.num(0.0); n * nz];
        for (i, &[vx, vy, w]) in mech.platform.velocity_map.iter().enumerate() {
            out[i] = g.linear(0.0, [(c, vx), (s, -vy)]);
            out[nz + i] = g.linear(0.0, [(s, vx), (c, vy)]);
            out[2 * nz + i] = g.num(w);
        }
    } else {
        out = vec![g.num(0.0); n * nz];
    }
    for k in mech.pose_len()..n {
        for (i, c) in mech.rate_in_z(k) {
            out[k * nz + i] = g.num(c);
        }
    }
    out
}
