//! A wheel's rolling geometry, said once: its radius and the centre its contact point lies
//! under, from the wheel link's collision cylinder along the joint's axis.
//!
//! A wheel turns about its joint's axis, so its contact point lies below a point of that axis.
//! Where the link has a collision cylinder along the axis, that point is the cylinder's centre
//! projected onto the axis (a cylinder moved 15 mm along its axis moves the contact point 15 mm
//! with it), whether or not a JSON description sets `platform.wheel_radius`; only a link
//! without one (which then needs `platform.wheel_radius`) has its centre at the joint's origin.
//! A cylinder whose centre lies more than [`CENTRE_TOLERANCE`] from the joint origin is warned
//! about, along the axis (the contact point is not below the joint origin) and off it (an
//! eccentric wheel, which cannot roll with a constant radius: the contact point is taken below
//! the axis), and so is a `platform.wheel_radius` that differs from a cylinder's radius by
//! more than [`CENTRE_TOLERANCE`] (the radius used is the description's).

use super::super::{rpy_matrix, Ctx, Frame};
use crate::description::Cylinder;
use crate::error::{Element, Error, Result};
use nalgebra::Vector3;
use std::collections::HashMap;

/// The distance (m) between a wheel's collision-cylinder centre and its joint origin above
/// which the mechanism warns.
pub const CENTRE_TOLERANCE: f64 = 1e-3;

/// The rolling geometry of a platform's wheels, in the root frame.
pub(super) struct Wheels {
    /// The common radius r.
    pub radius: f64,
    /// Per wheel: the point of its axis that its contact point lies under.
    pub centres: Vec<Vector3<f64>>,
    /// Per wheel: its unit axis (the joint's positive sense).
    pub axes: Vec<Vector3<f64>>,
    /// Per wheel: whether the centre came from a collision cylinder (else the joint origin).
    pub from_cylinder: Vec<bool>,
    /// Warnings about cylinders away from their joint origins.
    pub warnings: Vec<String>,
}

/// The collision cylinder of wheel joint `k` along its axis, if its link has one.
fn cylinder<'d>(ctx: &'d Ctx, k: usize) -> Option<&'d Cylinder> {
    let j = &ctx.desc.joints[k];
    let link = &ctx.desc.links[ctx.link_index[j.child.as_str()]];
    link.cylinders.iter().find(|c| {
        let axis = rpy_matrix(c.origin.rpy) * Vector3::z();
        axis.cross(&ctx.infos[k].axis).norm() < 1e-6
    })
}

/// The wheels' geometry: the radius (the description's `platform.wheel_radius`, or the
/// collision cylinders', which must be equal) and each wheel's centre and axis.
pub(super) fn geometry(
    ctx: &Ctx,
    wheels: &[usize],
    poses: &HashMap<usize, Frame>,
) -> Result<Wheels> {
    let cylinders: Vec<Option<&Cylinder>> = wheels.iter().map(|&k| cylinder(ctx, k)).collect();
    let mut out = Wheels {
        radius: radius(ctx, wheels, &cylinders)?,
        centres: Vec::with_capacity(wheels.len()),
        axes: Vec::with_capacity(wheels.len()),
        from_cylinder: Vec::with_capacity(wheels.len()),
        warnings: Vec::new(),
    };
    for (&k, &cyl) in wheels.iter().zip(&cylinders) {
        let (origin, axis) = ctx.world_axis(k, poses);
        let mut centre = origin;
        if let Some(c) = cyl {
            // The cylinder's centre in the wheel link's (the joint's) frame.
            let d = Vector3::from(c.origin.xyz);
            let local = ctx.infos[k].axis.normalize();
            let along = d.dot(&local);
            let off = (d - local * along).norm();
            centre += axis * along;
            let name = &ctx.desc.joints[k].name;
            if along.abs() > CENTRE_TOLERANCE {
                out.warnings.push(format!(
                    "drive wheel '{name}': its collision cylinder's centre is {:.1} mm from the joint origin along the axis; the contact point is taken below the cylinder's centre",
                    along * 1e3
                ));
            }
            if off > CENTRE_TOLERANCE {
                out.warnings.push(format!(
                    "drive wheel '{name}': its collision cylinder's centre is {:.1} mm off the joint's axis (an eccentric wheel); the contact point is taken below the axis",
                    off * 1e3
                ));
            }
            if (c.radius - out.radius).abs() > CENTRE_TOLERANCE {
                out.warnings.push(format!(
                    "drive wheel '{name}': platform.wheel_radius = {} differs from its collision cylinder's radius {}; the description's {} is used",
                    out.radius, c.radius, out.radius
                ));
            }
        }
        out.centres.push(centre);
        out.axes.push(axis);
        out.from_cylinder.push(cyl.is_some());
    }
    Ok(out)
}

/// The wheel radius: the description's, or the wheels' collision cylinders along their axes
/// (`cylinders`, one per wheel; all equal).
fn radius(ctx: &Ctx, wheels: &[usize], cylinders: &[Option<&Cylinder>]) -> Result<f64> {
    let (desc, path) = (ctx.desc, ctx.path);
    if let Some(r) = desc.options.wheel_radius {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(
                path,
                "platform.wheel_radius",
                format!("must be positive and finite, got {r}"),
            ));
        }
        return Ok(r);
    }
    let mut radii = Vec::with_capacity(wheels.len());
    for (&k, cyl) in wheels.iter().zip(cylinders) {
        let j = &desc.joints[k];
        let link = &desc.links[ctx.link_index[j.child.as_str()]];
        let Some(cyl) = cyl else {
            return Err(Error::invalid(
                path,
                Element::Link(link.name.clone()),
                format!(
                    "drive wheel '{}' has no collision cylinder along its axis to take the radius from; set platform.wheel_radius in a JSON description",
                    j.name
                ),
            ));
        };
        if cyl.radius.is_nan() || cyl.radius <= 0.0 {
            return Err(Error::invalid(
                path,
                Element::Link(link.name.clone()),
                format!("wheel radius must be positive, got {}", cyl.radius),
            ));
        }
        radii.push(cyl.radius);
    }
    let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| {
        (lo.min(r), hi.max(r))
    });
    if hi - lo > 1e-9 * hi {
        let names: Vec<String> = wheels
            .iter()
            .map(|&k| desc.joints[k].name.clone())
            .collect();
        let list: Vec<String> = radii.iter().map(|r| r.to_string()).collect();
        let el = match <[String; 2]>::try_from(names) {
            Ok(pair) => Element::DriveWheels(pair),
            Err(_) => Element::Platform,
        };
        return Err(Error::invalid(
            path,
            el,
            format!(
                "unequal wheel radii {}; set platform.wheel_radius to override",
                list.join(" and ")
            ),
        ));
    }
    Ok(radii[0])
}
