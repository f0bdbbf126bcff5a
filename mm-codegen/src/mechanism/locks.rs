//! Locked joints: those the description's lock table names, mimic joints (locked at their
//! leader's relation), and the platform's passive casters.

use super::validate::check_finite;
use super::{Ctx, Frame, JointInfo, LockReason, MAX_LOCK_WILDCARDS};
use crate::description::{pattern_matches, Description, JointKind};
use crate::error::{Element, Error, Result};
use std::collections::{HashMap, HashSet};

/// The lock table: names are looked up, patterns with `*` matched against every joint.
pub(super) fn requested(ctx: &mut Ctx) -> Result<()> {
    let (desc, path) = (ctx.desc, ctx.path);
    let joint_index = &ctx.joint_index;
    let infos = &mut ctx.infos;
    let wildcards = desc
        .options
        .lock
        .iter()
        .filter(|(p, _)| p.contains('*'))
        .count();
    if wildcards > MAX_LOCK_WILDCARDS {
        return Err(Error::invalid(
            path,
            "lock",
            format!(
                "{wildcards} patterns with '*' exceed the limit of {MAX_LOCK_WILDCARDS}; name the joints without '*'"
            ),
        ));
    }
    for (pattern, value) in &desc.options.lock {
        let el = format!("lock '{pattern}'");
        check_finite(path, &Element::Field(el.clone()), "lock value", &[*value])?;
        let matching: Vec<usize> = if pattern.contains('*') {
            (0..desc.joints.len())
                .filter(|&k| pattern_matches(pattern, &desc.joints[k].name))
                .collect()
        } else {
            joint_index
                .get(pattern.as_str())
                .copied()
                .into_iter()
                .collect()
        };
        let any = !matching.is_empty();
        for k in matching {
            if desc.joints[k].kind != JointKind::Fixed {
                infos[k].lock = Some((*value, LockReason::Requested));
            }
        }
        if !any {
            return Err(Error::invalid(path, el, "matches no joint"));
        }
    }
    Ok(())
}

/// Mimic joints: locked at `multiplier * leader + offset` for the leader's locked value, or for a
/// leader at zero when the leader moves (the report lists them with reason Mimic).
pub(super) fn mimic(ctx: &mut Ctx) -> Result<()> {
    let (desc, path) = (ctx.desc, ctx.path);
    let joint_index = &ctx.joint_index;
    let infos = &mut ctx.infos;
    for j in &desc.joints {
        if let Some(m) = &j.mimic {
            let el = Element::Joint(j.name.clone());
            if !joint_index.contains_key(m.joint.as_str()) {
                return Err(Error::invalid(
                    path,
                    el,
                    format!("mimics joint '{}', which does not exist", m.joint),
                ));
            }
            if m.joint == j.name {
                return Err(Error::invalid(path, el, "mimics itself"));
            }
        }
    }
    // Loops of mimic joints. Each joint has at most one leader, so following leaders from each
    // joint in file order, and stopping at joints already known to lead out of any loop
    // (`done`), visits every joint once; the loop reported is the one met from the first joint
    // in file order whose chain of leaders closes.
    let mut done = vec![false; desc.joints.len()];
    let mut on_chain = vec![false; desc.joints.len()];
    for k in 0..desc.joints.len() {
        let mut chain = vec![k];
        on_chain[k] = true;
        while let Some(m) = &desc.joints[*chain.last().expect("chain is not empty")].mimic {
            let leader = joint_index[m.joint.as_str()];
            if done[leader] {
                break;
            }
            if on_chain[leader] {
                let names: Vec<&str> = chain
                    .iter()
                    .chain(std::iter::once(&leader))
                    .map(|&c| desc.joints[c].name.as_str())
                    .collect();
                return Err(Error::invalid(
                    path,
                    Element::Joint(desc.joints[k].name.clone()),
                    format!(
                        "mimic joints follow each other in a loop: '{}'",
                        names.join("' -> '")
                    ),
                ));
            }
            on_chain[leader] = true;
            chain.push(leader);
        }
        for &c in &chain {
            on_chain[c] = false;
            done[c] = true;
        }
    }
    let mut mimic_values: Vec<Option<f64>> = vec![None; desc.joints.len()];
    for (k, j) in desc.joints.iter().enumerate() {
        if j.mimic.is_some() && infos[k].lock.is_none() && j.kind != JointKind::Fixed {
            let v = mimic_value(desc, infos, joint_index, &mut mimic_values, k);
            check_finite(path, &Element::Joint(j.name.clone()), "mimic value", &[v])?;
            infos[k].lock = Some((v, LockReason::Mimic));
        }
    }
    Ok(())
}

/// The values mimic joints are locked at: `multiplier * leader + offset`, the leader at its
/// locked value when the lock table locks it (or when it is itself a mimic), at zero otherwise.
/// Mimic chains are known to be loop-free. Iterative and memoized (`values`), so that a chain of
/// any length takes linear time and no stack.
fn mimic_value(
    desc: &Description,
    infos: &[JointInfo],
    index: &HashMap<&str, usize>,
    values: &mut [Option<f64>],
    k: usize,
) -> f64 {
    if desc.joints[k].mimic.is_none() {
        return 0.0;
    }
    // The chain k -> leader -> ... up to a joint whose value is known.
    let mut chain = vec![k];
    let mut base = 0.0;
    loop {
        let cur = *chain.last().expect("chain is not empty");
        if let Some(v) = values[cur] {
            chain.pop();
            base = v;
            break;
        }
        let m = desc.joints[cur]
            .mimic
            .as_ref()
            .expect("chain holds mimic joints");
        let leader = index[m.joint.as_str()];
        match &infos[leader].lock {
            Some((v, LockReason::Requested)) => {
                base = *v;
                break;
            }
            _ if desc.joints[leader].mimic.is_some() => chain.push(leader),
            _ => break,
        }
    }
    for &c in chain.iter().rev() {
        let m = desc.joints[c]
            .mimic
            .as_ref()
            .expect("chain holds mimic joints");
        base = m.multiplier * base + m.offset;
        values[c] = Some(base);
    }
    base
}

/// The continuous joints on the platform that the description lists as manipulator joints.
pub(super) fn actuated<'a>(
    desc: &'a Description,
    joint_index: &HashMap<&str, usize>,
) -> Result<HashSet<&'a str>> {
    let path = desc.source.as_path();
    let actuated: HashSet<&str> = desc.options.actuated.iter().map(String::as_str).collect();
    for name in &desc.options.actuated {
        if !joint_index.contains_key(name.as_str()) {
            return Err(Error::invalid(
                path,
                format!("actuated '{name}'"),
                "no joint of that name",
            ));
        }
    }
    Ok(actuated)
}

/// Casters: other continuous joints on the platform (not the drive wheels `wheels`), locked at 0.
/// Locking a caster puts the links below it on the platform, which can make casters of the
/// continuous joints there; the depth-first order visits a joint's parent link before the joint,
/// so one pass that extends the platform as it locks finds them all.
pub(super) fn casters(ctx: &mut Ctx, wheels: &[usize]) {
    let (desc, root) = (ctx.desc, ctx.root);
    let (link_index, order, actuated) = (&ctx.link_index, &ctx.order, &ctx.actuated);
    let infos = &mut ctx.infos;
    let mut poses: HashMap<usize, Frame> = HashMap::new();
    poses.insert(root, Frame::identity());
    for &k in order {
        let j = &desc.joints[k];
        let Some(fp) = poses.get(&link_index[j.parent.as_str()]).copied() else {
            continue;
        };
        if infos[k].kind == JointKind::Continuous
            && infos[k].lock.is_none()
            && !wheels.contains(&k)
            && !actuated.contains(j.name.as_str())
        {
            let reason = if desc.options.platform == crate::description::PlatformKind::Fixed {
                LockReason::Parked
            } else {
                LockReason::Caster
            };
            infos[k].lock = Some((0.0, reason));
        }
        if infos[k].is_rigid() {
            let v = infos[k].lock.as_ref().map(|l| l.0).unwrap_or(0.0);
            poses.insert(link_index[j.child.as_str()], fp.then(&infos[k].at(v)));
        }
    }
}
