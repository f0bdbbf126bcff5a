//! The rigid bodies: the platform, the drive wheels, then one body per moving joint in
//! depth-first order, each with the links its fixed and locked joints merge into it, and their
//! standard inertial parameters.

use super::validate::{check_inertia, tensor};
use super::{Body, BodyJoint, Ctx, Frame, Motion, MAX_COORDINATES};
use crate::description::{Inertial, JointKind};
use crate::error::{Element, Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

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
        crate::params::standard_params(self.m, self.mc.into(), &self.io)
    }

    /// Inertia about the mass centre.
    fn central(&self) -> Matrix3<f64> {
        let c = self.mc / self.m;
        self.io - (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.m
    }
}

/// Each link's body and its pose in the body frame.
pub(super) type BodyOfLink = HashMap<usize, (usize, Frame)>;

/// The bodies (without their mass properties), the coordinates q and each link's body.
pub(super) fn assign(ctx: &Ctx, wheels: &[usize]) -> Result<(Vec<Body>, Vec<String>, BodyOfLink)> {
    let (desc, path, root) = (ctx.desc, ctx.path, ctx.root);
    let (link_index, order, infos) = (&ctx.link_index, &ctx.order, &ctx.infos);
    let mut body_of_link: HashMap<usize, (usize, Frame)> = HashMap::new();
    let mut bodies: Vec<Body> = Vec::new();
    let pose = super::platform::pose_names(ctx.desc.options.platform);
    let mut coords: Vec<String> = pose.iter().map(|s| s.to_string()).collect();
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
            .filter(|&k| !infos[k].is_rigid() && !wheels.contains(&k)),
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
    for &k in order {
        let j = &desc.joints[k];
        let p = link_index[j.parent.as_str()];
        let c = link_index[j.child.as_str()];
        let (pb, pf) = body_of_link[&p];
        if infos[k].is_rigid() {
            let v = infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
            body_of_link.insert(c, (pb, pf.then(&infos[k].at(v))));
            bodies[pb].links.push(j.child.clone());
        } else {
            let b = body_number[&k];
            if (1..=wheels.len()).contains(&pb) {
                return Err(Error::invalid(
                    path,
                    Element::Joint(j.name.clone()),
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
                    // Body b >= 1 is entry b - 1 of z, after the platform pose in q.
                    coord: pose.len() + b - 1,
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
            Element::Robot,
            format!(
                "{} generalized coordinates exceed the generator's limit of {MAX_COORDINATES}; lock joints in a JSON description",
                coords.len()
            ),
        ));
    }
    Ok((bodies, coords, body_of_link))
}

/// The bodies' standard parameters from their links' mass properties; returns the warnings
/// about invalid links merged into valid bodies (`bad_links`, an error for a link that is a body
/// on its own).
pub(super) fn masses(
    ctx: &Ctx,
    bodies: &mut [Body],
    body_of_link: &BodyOfLink,
    bad_links: HashMap<usize, crate::error::Error>,
) -> Result<Vec<String>> {
    let (desc, path) = (ctx.desc, ctx.path);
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
            Element::Body {
                name: body.name.clone(),
                links: body.links.clone(),
            }
        } else {
            Element::Link(body.name.clone())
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
    Ok(warnings)
}
