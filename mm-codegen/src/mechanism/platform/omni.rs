//! The (3,0) platform: three or four wheels with rollers on the root link (named in the
//! description or detected), each with a roller angle, their radius, and the rolling
//! constraints and velocity map.
//!
//! Four wheels (a mecanum base) over-actuate the platform's three degrees of freedom: eta holds
//! the first three wheels' rates, the fourth wheel's rate follows from them, and its torque is a
//! fourth platform column of B* (the controllers allocate with the minimum-norm solution).
//!
//! A wheel with rollers (an omni or Swedish wheel) keeps one no-slip condition: its contact
//! point does not slide along the axis of the roller in contact, which makes the angle gamma with
//! the wheel's rolling direction (0 for an omni wheel, +-pi/4 for a mecanum wheel). The rollers
//! turn freely, so they are not coordinates.

use super::super::{clean, Ctx, Platform};
use crate::description::{JointKind, PlatformKind};
use crate::error::{Element, Error, Result};
use nalgebra::{Matrix3, Vector3};

/// The wheel rates in eta of a (3,0) platform: one per degree of freedom.
const WHEELS: usize = 3;

/// The most wheels of a (3,0) platform (a mecanum base).
const MAX_WHEELS: usize = 4;

/// What an error about more than four wheels adds.
const FIVE: &str = " (a platform with rollers has three wheels, or four like a mecanum base)";

/// Smallest |cos gamma| accepted: a roller along the wheel axis leaves the wheel free to spin.
const MIN_COS_GAMMA: f64 = 1e-3;

/// The wheels, in z order: those the description names, or the three continuous joints with
/// horizontal axes on the platform (in the description's depth-first order).
pub(crate) fn wheels(ctx: &Ctx) -> Result<Vec<usize>> {
    let poses = ctx.platform_poses();
    let horizontal = |k: usize| super::horizontal(&ctx.world_axis(k, &poses).1);
    let names = |ks: &[usize]| super::quoted(ctx, ks);
    let ks: Vec<usize> = match &ctx.desc.options.drive_wheels {
        Some(list) => {
            if !(WHEELS..=MAX_WHEELS).contains(&list.len()) {
                return Err(Error::invalid(
                    ctx.path,
                    Element::DriveWheelList,
                    format!(
                        "names {} joint(s); an omnidirectional platform has {WHEELS} or {MAX_WHEELS} wheels{}",
                        list.len(),
                        if list.len() > MAX_WHEELS { FIVE } else { "" }
                    ),
                ));
            }
            let mut ks = Vec::with_capacity(list.len());
            for n in list {
                let k = super::named_wheel(ctx, n, &poses)?;
                if ks.contains(&k) {
                    return Err(Error::invalid(
                        ctx.path,
                        Element::DriveWheelList,
                        format!("names joint '{n}' twice"),
                    ));
                }
                if !horizontal(k) {
                    return Err(Error::invalid(
                        ctx.path,
                        Element::DriveWheel(n.clone()),
                        "wheel axis is not horizontal",
                    ));
                }
                ks.push(k);
            }
            ks
        }
        None => {
            let ks: Vec<usize> = ctx
                .order
                .iter()
                .copied()
                .filter(|&k| {
                    ctx.infos[k].kind == JointKind::Continuous
                        && ctx.infos[k].lock.is_none()
                        && ctx.on_platform(k, &poses)
                        && !ctx.actuated.contains(ctx.desc.joints[k].name.as_str())
                        && horizontal(k)
                })
                .collect();
            if !(WHEELS..=MAX_WHEELS).contains(&ks.len()) {
                return Err(Error::invalid(
                    ctx.path,
                    Element::Platform,
                    format!(
                        "an omnidirectional platform has {WHEELS} or {MAX_WHEELS} wheels, but {} continuous joints with horizontal axes are attached to the root link '{}'{}{}; name the wheels in platform.drive_wheels{}",
                        ks.len(),
                        ctx.desc.links[ctx.root].name,
                        if ks.is_empty() { "" } else { ": " },
                        names(&ks),
                        if ks.len() > MAX_WHEELS { FIVE } else { "" }
                    ),
                ));
            }
            ks
        }
    };
    Ok(ks)
}

/// Each wheel's roller angle from `platform.roller_angles`: every wheel has one, every entry
/// names a wheel, and |gamma| < pi/2.
fn roller_angles(ctx: &Ctx, wheels: &[usize]) -> Result<Vec<f64>> {
    let given = &ctx.desc.options.roller_angles;
    let wheel_names: Vec<&str> = wheels
        .iter()
        .map(|&k| ctx.desc.joints[k].name.as_str())
        .collect();
    for (n, _) in given {
        if !wheel_names.contains(&n.as_str()) {
            return Err(Error::invalid(
                ctx.path,
                "platform.roller_angles",
                format!(
                    "'{n}' is not a wheel of the platform (the wheels are '{}')",
                    wheel_names.join("', '")
                ),
            ));
        }
    }
    wheel_names
        .iter()
        .map(|&n| {
            let Some(&(_, g)) = given.iter().find(|(k, _)| k == n) else {
                return Err(Error::invalid(
                    ctx.path,
                    Element::DriveWheel(n.to_string()),
                    format!(
                        "has no roller angle: set platform.roller_angles.{n} (radians; 0 for an omni wheel, 0.7853981633974483 or -0.7853981633974483 for a mecanum wheel)"
                    ),
                ));
            };
            if g.is_nan() || g.abs() >= std::f64::consts::FRAC_PI_2 || g.cos() < MIN_COS_GAMMA {
                return Err(Error::invalid(
                    ctx.path,
                    Element::Field(format!("platform.roller_angles.{n}")),
                    format!(
                        "{g}: must be finite, with |gamma| < pi/2 and cos(gamma) >= {MIN_COS_GAMMA} (a roller along the wheel axis does not roll)"
                    ),
                ));
            }
            Ok(g)
        })
        .collect()
}

/// The platform's geometry: the radius, the roller angles, the rolling constraints and the
/// velocity map.
///
/// Wheel i, with centre c_i and axis a_i in the root frame, rolls along n_i = a_i x e_z; its
/// roller in contact has the axis d_i = cos(gamma_i) n_i + sin(gamma_i) a_i. The wheel's
/// material point at the contact moves with `v + omega e_z x c_i - r phidot_i n_i`, and its
/// component along d_i must vanish (the roller turns freely about d_i):
/// `d_i . v + (d_i . (e_z x c_i)) omega - r cos(gamma_i) phidot_i = 0`. The rows give
/// phidot = J (v_x, v_y, omega); eta is the first three wheels' rates, so the velocity map is
/// J_3^-1 (J_3 the first three rows), and a fourth wheel's rate is `J_4 J_3^-1 eta`.
pub(super) fn geometry(
    ctx: &Ctx,
    wheels: &[usize],
    fit: &super::wheel::Wheels,
) -> Result<Platform> {
    let radius = fit.radius;
    let gammas = roller_angles(ctx, wheels)?;
    let ez = Vector3::z();
    let (mut centres, mut axes, mut rows) = (vec![], vec![], vec![]);
    let mut jac = nalgebra::DMatrix::zeros(wheels.len(), 3);
    for (i, &gamma) in gammas.iter().enumerate() {
        let (c, a) = (fit.centres[i], fit.axes[i]);
        let n = a.cross(&ez).normalize();
        let d = n * gamma.cos() + a * gamma.sin();
        let lever = d.dot(&ez.cross(&c));
        let mut row = vec![d.x, d.y, lever];
        row.resize(3 + wheels.len(), 0.0);
        row[3 + i] = -radius * gamma.cos();
        for col in 0..3 {
            jac[(i, col)] = row[col] / (radius * gamma.cos());
        }
        rows.push(row);
        centres.push(c);
        axes.push(a);
    }
    let jac3: Matrix3<f64> = jac.fixed_view::<3, 3>(0, 0).into_owned();
    let scale = jac.abs().max();
    let singular = Error::invalid(
        ctx.path,
        Element::Platform,
        if wheels.len() > WHEELS {
            "the rolling constraints of the first three wheels are degenerate: their rollers' directions do not determine the platform's motion (v_x, v_y, omega); if three other wheels do, list those first in platform.drive_wheels"
        } else {
            "the rolling constraints of the wheels are degenerate: their rollers' directions do not determine the platform's motion (v_x, v_y, omega)"
        },
    );
    let det = jac3.determinant();
    if det.is_nan() || det.abs() <= 1e-9 * scale * scale * scale {
        return Err(singular);
    }
    let Some(inv) = jac3.try_inverse() else {
        return Err(singular);
    };
    if inv.iter().chain(jac.iter()).any(|x| !x.is_finite()) {
        return Err(Error::invalid(
            ctx.path,
            Element::Platform,
            "the wheel geometry is not finite (numbers too large)",
        ));
    }
    let velocity_map = (0..WHEELS)
        .map(|i| std::array::from_fn(|r| clean(inv[(r, i)])))
        .collect();
    let followers = (WHEELS..wheels.len())
        .map(|w| {
            let row = jac.fixed_view::<1, 3>(w, 0) * inv;
            row.iter().map(|&c| clean(c)).collect()
        })
        .collect();
    let mut track = 0.0f64;
    for a in &centres {
        for b in &centres {
            track = track.max((a - b).norm());
        }
    }
    let tracked_point = (centres.iter().sum::<Vector3<f64>>() / wheels.len() as f64).map(clean);
    Ok(Platform {
        kind: PlatformKind::Omnidirectional,
        wheels: wheels
            .iter()
            .map(|&k| ctx.desc.joints[k].name.clone())
            .collect(),
        radius,
        centres,
        centre_from_cylinder: vec![],
        axes,
        roller_angles: gammas,
        track,
        velocity_map,
        followers,
        constraint_rows: rows,
        tracked_point,
    })
}
