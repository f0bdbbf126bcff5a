//! Passive casters as MuJoCo bodies: the links below each joint the generator locked as a
//! caster (a continuous joint on the platform that is not a drive wheel) become bodies on
//! passive hinges, named as in the description, with their own mass properties, which leave the
//! platform's. The caster wheel touches the ground through its collision cylinder (its radius
//! and axis, narrowed to [`CONTACT_HALF_WIDTH`] of the radius each side) or, where the
//! description gives none, a sphere reaching the ground from its origin, with friction, so that
//! it rolls and swivels as a caster does. The joints are at their lock value (0) in MuJoCo's
//! initial state, where the hub-and-caster composite is the model's platform.

use super::{esc, num, quat, vec3, Mass, CONTACT_HALF_WIDTH};
use crate::description::{Description, JointKind};
use crate::mechanism::{Frame, LockReason, Mechanism};
use nalgebra::Vector3;
use std::collections::HashMap;

/// The casters' XML lines (depth, text), their mass in the root frame (to take out of the
/// platform's) and what could not be exported.
pub(super) struct Casters {
    pub lines: Vec<(usize, String)>,
    pub mass: Mass,
    pub warnings: Vec<String>,
}

struct Ctx<'a> {
    desc: &'a Description,
    frames: &'a HashMap<String, Frame>,
    ground: f64,
    out: Casters,
}

/// The casters below the platform's links, written as bodies at `depth`.
pub(super) fn jointed(
    desc: &Description,
    mech: &Mechanism,
    frames: &HashMap<String, Frame>,
    ground: f64,
    depth: usize,
) -> Casters {
    let caster: Vec<&str> = mech
        .locked
        .iter()
        .filter(|l| l.reason == LockReason::Caster)
        .map(|l| l.joint.as_str())
        .collect();
    let platform = &mech.bodies[0].links;
    let mut ctx = Ctx {
        desc,
        frames,
        ground,
        out: Casters {
            lines: vec![],
            mass: Mass::zero(),
            warnings: vec![],
        },
    };
    for j in &desc.joints {
        // A caster's first joint hangs on a platform link that is not itself in a caster.
        if caster.contains(&j.name.as_str()) && platform.contains(&j.parent) {
            if below(desc, &j.parent, &caster) {
                continue;
            }
            let parent = frames.get(&j.parent).copied().unwrap_or(Frame::identity());
            ctx.body(j, &parent, depth);
        }
    }
    ctx.out
}

/// Whether `link` hangs below one of the joints `names`.
pub(super) fn below(desc: &Description, link: &str, names: &[&str]) -> bool {
    let mut l = link;
    while let Some(j) = desc.joints.iter().find(|j| j.child == l) {
        if names.contains(&j.name.as_str()) {
            return true;
        }
        l = j.parent.as_str();
    }
    false
}

impl Ctx<'_> {
    fn line(&mut self, depth: usize, text: String) {
        self.out.lines.push((depth, text));
    }

    /// The body of joint `j`'s child, its joint frame at `parent` (the parent link's frame in the
    /// enclosing body) composed with the joint's origin.
    fn body(&mut self, j: &crate::description::Joint, parent: &Frame, depth: usize) {
        let frame = parent.then(&Frame::from_pose(&j.origin));
        let name = esc(&j.child);
        self.line(
            depth,
            format!(
                "<body name=\"{name}\" pos=\"{}\" quat=\"{}\">",
                vec3(&frame.pos),
                quat(&frame.rot)
            ),
        );
        let kind = if j.kind == JointKind::Prismatic {
            "slide"
        } else {
            "hinge"
        };
        let axis = Vector3::from(j.axis).normalize();
        self.line(
            depth + 1,
            format!(
                "<joint name=\"{}\" type=\"{kind}\" axis=\"{}\"/>",
                esc(&j.name),
                vec3(&axis)
            ),
        );
        // The child link and the links fixed to it, with their frames in this body.
        let mut links = vec![(j.child.clone(), Frame::identity())];
        let mut i = 0;
        while i < links.len() {
            let (l, f) = links[i].clone();
            for k in self.desc.joints.iter().filter(|k| k.parent == l) {
                if k.kind == JointKind::Fixed {
                    links.push((k.child.clone(), f.then(&Frame::from_pose(&k.origin))));
                }
            }
            i += 1;
        }
        let mut mass = Mass::zero();
        for (l, f) in &links {
            let Some(link) = self.desc.links.iter().find(|k| &k.name == l) else {
                continue;
            };
            if let Some(inertial) = &link.inertial {
                mass = mass.plus(&Mass::link(inertial, f));
                if let Some(root) = self.frames.get(l) {
                    self.out.mass = self.out.mass.plus(&Mass::link(inertial, root));
                }
            }
            if !self.desc.joints.iter().any(|k| &k.parent == l) {
                self.contact(depth + 1, l, f);
            }
        }
        self.line(depth + 1, mass.inertial());
        let moving: Vec<(crate::description::Joint, Frame)> = links
            .iter()
            .flat_map(|(l, f)| {
                self.desc
                    .joints
                    .iter()
                    .filter(move |k| &k.parent == l && k.kind != JointKind::Fixed)
                    .map(move |k| (k.clone(), *f))
            })
            .collect();
        for (k, f) in moving {
            self.body(&k, &f, depth + 1);
        }
        self.line(depth, "</body>".into());
    }

    /// The contact of a caster's leaf link `l` (at `f` in its body): a narrow cylinder of its
    /// collision cylinder's radius and axis, or a sphere reaching the ground from its origin.
    /// A cylinder whose axis is not horizontal at the lock value (it would stand on its face,
    /// not roll) gets a sphere of its radius at its centre instead, with a warning.
    fn contact(&mut self, depth: usize, l: &str, f: &Frame) {
        let Some(link) = self.desc.links.iter().find(|k| k.name == l) else {
            return;
        };
        let (at, radius, axis) = match link.cylinders.first() {
            Some(c) => {
                let origin = Frame::from_pose(&c.origin);
                let cf = f.then(&origin);
                let in_root = self
                    .frames
                    .get(l)
                    .map(|r| r.rot * origin.rot * Vector3::z());
                let level = in_root.is_some_and(|a| a.z.abs() <= 1e-6);
                if !level {
                    self.out.warnings.push(format!(
                        "caster link '{l}': its collision cylinder's axis is not horizontal, so it touches the ground as a sphere of its radius"
                    ));
                }
                (cf.pos, c.radius, level.then(|| cf.rot * Vector3::z()))
            }
            None => {
                let h = self.frames.get(l).map_or(0.0, |r| r.pos.z - self.ground);
                (f.pos, h, None)
            }
        };
        if radius.is_nan() || radius <= 0.0 {
            self.out.warnings.push(format!(
                "caster link '{l}': no collision cylinder and its origin is not above the ground, so it has no contact"
            ));
            return;
        }
        let shape = match axis {
            Some(a) => format!(
                "type=\"cylinder\" size=\"{} {}\" pos=\"{}\" zaxis=\"{}\"",
                num(radius),
                num(CONTACT_HALF_WIDTH * radius),
                vec3(&at),
                vec3(&a)
            ),
            None => format!(
                "type=\"sphere\" size=\"{}\" pos=\"{}\"",
                num(radius),
                vec3(&at)
            ),
        };
        self.line(
            depth,
            format!(
                "<geom name=\"{}\" class=\"contact\" {shape} mass=\"0\"/>",
                esc(l)
            ),
        );
    }
}
