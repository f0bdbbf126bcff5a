//! The (2,0) platform: two coaxial drive wheels on the root link (named in the description or
//! detected from the geometry), the wheel radius, and the rolling constraints and velocity map.

use super::super::{clean, Ctx, Frame, LockReason, Platform, MAX_WHEEL_CANDIDATES};
use super::horizontal;
use crate::description::{JointKind, PlatformKind};
use crate::error::{Element, Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// Whether two (centre, axis) pairs are one line through distinct centres.
fn coaxial(
    (c1, a1): &(Vector3<f64>, Vector3<f64>),
    (c2, a2): &(Vector3<f64>, Vector3<f64>),
) -> bool {
    let d = c2 - c1;
    a1.cross(a2).norm() < 1e-6 && d.norm() > 1e-6 && d.cross(a1).norm() < 1e-6 * d.norm().max(1.0)
}

/// The drive-wheel joints, right wheel first: those the description names, or the one coaxial
/// pair of horizontal continuous joints on the platform.
pub(crate) fn drive_wheels(ctx: &Ctx) -> Result<[usize; 2]> {
    let poses = ctx.platform_poses();
    match &ctx.desc.options.drive_wheels {
        Some(names) => named(ctx, names, &poses),
        None => detect(ctx, &poses),
    }
}

/// The wheels the description names, checked.
fn named(ctx: &Ctx, list: &[String], poses: &HashMap<usize, Frame>) -> Result<[usize; 2]> {
    let Ok(names) = <&[String; 2]>::try_from(list) else {
        return Err(Error::invalid(
            ctx.path,
            Element::DriveWheelList,
            format!(
                "names {} joint(s); a differential platform has two drive wheels, right wheel first",
                list.len()
            ),
        ));
    };
    let path = ctx.path;
    let world_axis = |k: usize, poses: &HashMap<usize, Frame>| ctx.world_axis(k, poses);
    let ks = [
        super::named_wheel(ctx, &names[0], poses)?,
        super::named_wheel(ctx, &names[1], poses)?,
    ];
    if ks[0] == ks[1] {
        return Err(Error::invalid(
            path,
            Element::DriveWheelList,
            format!(
                "names joint '{}' twice; name the right and the left wheel",
                names[0]
            ),
        ));
    }
    let (w1, w2) = (world_axis(ks[0], poses), world_axis(ks[1], poses));
    if !horizontal(&w1.1) || !horizontal(&w2.1) {
        return Err(Error::invalid(
            path,
            Element::DriveWheel(names[if horizontal(&w1.1) { 1 } else { 0 }].clone()),
            "wheel axis is not horizontal",
        ));
    }
    if !coaxial(&w1, &w2) {
        return Err(Error::invalid(
            path,
            Element::DriveWheels(names.clone()),
            "wheel axes are not collinear",
        ));
    }
    Ok(ks)
}

/// The one coaxial pair of horizontal continuous joints on the platform.
fn detect(ctx: &Ctx, poses: &HashMap<usize, Frame>) -> Result<[usize; 2]> {
    let (desc, path, root) = (ctx.desc, ctx.path, ctx.root);
    let infos = &ctx.infos;
    let on_platform = |k: usize, poses: &HashMap<usize, Frame>| ctx.on_platform(k, poses);
    let world_axis = |k: usize, poses: &HashMap<usize, Frame>| ctx.world_axis(k, poses);
    let (order, actuated) = (&ctx.order, &ctx.actuated);
    let cands: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&k| {
            infos[k].kind == JointKind::Continuous
                && infos[k].lock.is_none()
                && on_platform(k, poses)
                && !actuated.contains(desc.joints[k].name.as_str())
        })
        .collect();
    let horiz: Vec<usize> = cands
        .iter()
        .copied()
        .filter(|&k| horizontal(&world_axis(k, poses).1))
        .collect();
    // Every pair is compared: bound the quadratic work.
    if horiz.len() > MAX_WHEEL_CANDIDATES {
        return Err(Error::invalid(
            path,
            Element::Platform,
            format!(
                "{} continuous joints with horizontal axes are attached to the root link '{}', more than the {MAX_WHEEL_CANDIDATES} the drive-wheel detection compares; name the two in platform.drive_wheels of a JSON description",
                horiz.len(),
                desc.links[root].name
            ),
        ));
    }
    let horiz_axes: Vec<(Vector3<f64>, Vector3<f64>)> =
        horiz.iter().map(|&k| world_axis(k, poses)).collect();
    let mut pairs = Vec::new();
    for (i, a) in horiz_axes.iter().enumerate() {
        for (j, b) in horiz_axes.iter().enumerate().skip(i + 1) {
            if coaxial(a, b) {
                pairs.push([horiz[i], horiz[j]]);
            }
        }
    }
    let names = |ks: &[usize]| super::quoted(ctx, ks);
    match pairs.as_slice() {
        [pair] => {
            let (ca, cb) = (world_axis(pair[0], poses).0, world_axis(pair[1], poses).0);
            if ca.y <= cb.y {
                Ok(*pair)
            } else {
                Ok([pair[1], pair[0]])
            }
        }
        [] => {
            let detail = no_pair_detail(ctx, poses, &cands, &horiz);
            Err(Error::invalid(
                path,
                Element::Platform,
                format!("no pair of coaxial drive wheels: {detail}"),
            ))
        }
        _ => {
            let mut flat: Vec<usize> = Vec::new();
            let mut listed: HashSet<usize> = HashSet::new();
            for &k in pairs.iter().flatten() {
                if listed.insert(k) {
                    flat.push(k);
                }
            }
            Err(Error::invalid(
                path,
                Element::Platform,
                format!(
                    "ambiguous drive wheels: {} coaxial pairs among {}; name the two in platform.drive_wheels of a JSON description",
                    pairs.len(),
                    names(&flat)
                ),
            ))
        }
    }
}

/// Why no pair of coaxial drive wheels was found, from the candidates (`cands`: unlocked
/// continuous joints on the platform) and those with a horizontal axis (`horiz`).
fn no_pair_detail(
    ctx: &Ctx,
    poses: &HashMap<usize, Frame>,
    cands: &[usize],
    horiz: &[usize],
) -> String {
    let (desc, root, infos) = (ctx.desc, ctx.root, &ctx.infos);
    let (order, actuated) = (&ctx.order, &ctx.actuated);
    let on_platform = |k: usize, poses: &HashMap<usize, Frame>| ctx.on_platform(k, poses);
    let world_axis = |k: usize, poses: &HashMap<usize, Frame>| ctx.world_axis(k, poses);
    let names = |ks: &[usize]| super::quoted(ctx, ks);
    if cands.is_empty() {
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
            on_platform(k, poses) && matches!(infos[k].lock, Some((_, LockReason::Requested)))
        });
        if !locked.is_empty() {
            notes.push(format!("locked by the lock table: {}", names(&locked)));
        }
        let listed = continuous(&|k| {
            on_platform(k, poses) && actuated.contains(desc.joints[k].name.as_str())
        });
        if !listed.is_empty() {
            notes.push(format!("listed as actuated: {}", names(&listed)));
        }
        let elsewhere = continuous(&|k| !on_platform(k, poses));
        if !elsewhere.is_empty() {
            notes.push(format!(
                "on links that move relative to the root: {}",
                elsewhere
                    .iter()
                    .map(|&k| format!("'{}' (on '{}')", desc.joints[k].name, desc.joints[k].parent))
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
            "no continuous joint is attached to the root link '{}'{notes} (for an arm without a mobile base, set platform.kind = \"fixed\" in a JSON description)",
            desc.links[root].name
        )
    } else if cands.len() == 1 {
        format!(
            "only one continuous joint is attached to the root link '{}': {}",
            desc.links[root].name,
            names(cands)
        )
    } else if horiz.len() < 2 {
        format!(
            "continuous joints attached to the root link '{}': {}, {} with a horizontal axis",
            desc.links[root].name,
            names(cands),
            if horiz.is_empty() {
                "none".to_string()
            } else {
                format!("only {}", names(horiz))
            }
        )
    } else if let Some((a, b)) = horiz.iter().enumerate().find_map(|(i, &a)| {
        horiz[i + 1..]
            .iter()
            .find(|&&b| (world_axis(a, poses).0 - world_axis(b, poses).0).norm() <= 1e-6)
            .map(|&b| (a, b))
    }) {
        format!(
            "continuous joints {} attached to the root link '{}' are at the same place",
            names(&[a, b]),
            desc.links[root].name
        )
    } else {
        format!(
            "continuous joints attached to the root link '{}' with horizontal axes: {}, no two of them coaxial (for omnidirectional wheels, set platform.kind = \"omnidirectional\" in a JSON description)",
            desc.links[root].name,
            names(horiz)
        )
    }
}

/// The platform's geometry: the rolling constraints of the wheels `wheels`, whose radius,
/// centres and axes are `fit`.
pub(super) fn geometry(
    ctx: &Ctx,
    wheels: [usize; 2],
    fit: &super::wheel::Wheels,
) -> Result<Platform> {
    let wheel_names = [
        ctx.desc.joints[wheels[0]].name.clone(),
        ctx.desc.joints[wheels[1]].name.clone(),
    ];
    let centres = [fit.centres[0], fit.centres[1]];
    let axes = [fit.axes[0], fit.axes[1]];
    platform_geometry(ctx.path, wheel_names, fit.radius, centres, axes)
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
            Element::Platform,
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
            Element::Platform,
            "the drive-wheel geometry is not finite (numbers too large)",
        ));
    }
    // Column i: right-hand side -rows[.][3 + i].
    let velocity_map = (0..2)
        .map(|i| std::array::from_fn(|r| clean(-(inv[(r, i)] * rows[i][3 + i]))))
        .collect();
    let track = (centres[1] - centres[0]).norm();
    Ok(Platform {
        kind: PlatformKind::Differential,
        wheels: wheels.to_vec(),
        radius,
        centres: centres.to_vec(),
        centre_from_cylinder: vec![],
        axes: axes.to_vec(),
        roller_angles: vec![0.0; 2],
        track,
        velocity_map,
        followers: vec![],
        constraint_rows: rows.iter().map(|r| r.to_vec()).collect(),
        tracked_point: (centres[0] + centres[1]) / 2.0,
    })
}
