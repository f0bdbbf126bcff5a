//! The kinematic tree: the root link (the one that is nobody's child), kinematic loops, and the
//! depth-first order of the joints.

use crate::description::Description;
use crate::error::{Element, Error, Result};
use std::collections::{HashMap, HashSet};

/// The root link and the joints in depth-first order (iterative, children in file order).
pub(super) fn root_and_order(
    desc: &Description,
    link_index: &HashMap<&str, usize>,
    parent_joint: &HashMap<&str, usize>,
    children: &[Vec<usize>],
) -> Result<(usize, Vec<usize>)> {
    let path = desc.source.as_path();
    let roots: Vec<&str> = desc
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_joint.contains_key(n))
        .collect();
    // The links of the loop above `link`, if its chain of parents closes on itself.
    let loop_above = |link: usize| -> Option<String> {
        let mut seen: Vec<usize> = Vec::new();
        let mut position: HashMap<usize, usize> = HashMap::new();
        let mut l = link;
        while let Some(&k) = parent_joint.get(desc.links[l].name.as_str()) {
            if let Some(&i) = position.get(&l) {
                let mut names: Vec<&str> = seen[i..]
                    .iter()
                    .map(|&s| desc.links[s].name.as_str())
                    .collect();
                names.reverse();
                names.push(names[0]);
                return Some(format!("'{}'", names.join("' -> '")));
            }
            position.insert(l, seen.len());
            seen.push(l);
            l = link_index[desc.joints[k].parent.as_str()];
        }
        None
    };
    let root = match roots.as_slice() {
        [r] => link_index[r],
        [] => {
            let detail = loop_above(0).unwrap_or_default();
            return Err(Error::invalid(
                path,
                Element::Robot,
                format!(
                    "every link is the child of a joint: kinematic loop through links {detail}"
                ),
            ));
        }
        _ => {
            return Err(Error::invalid(
                path,
                Element::Robot,
                format!(
                    "several root links ({}): the links must form one tree",
                    roots.join(", ")
                ),
            ))
        }
    };
    // Depth-first order of the joints (iterative, children in file order); also catches links
    // that cannot be reached, which only happens with a loop elsewhere.
    let mut order: Vec<usize> = Vec::with_capacity(desc.joints.len());
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    while let Some(k) = stack.pop() {
        order.push(k);
        let c = link_index[desc.joints[k].child.as_str()];
        stack.extend(children[c].iter().rev().copied());
    }
    if order.len() != desc.joints.len() {
        let reached: HashSet<usize> = order.iter().copied().collect();
        let k = (0..desc.joints.len())
            .find(|k| !reached.contains(k))
            .unwrap_or(0);
        let detail = loop_above(link_index[desc.joints[k].child.as_str()])
            .map(|l| format!(" through links {l}"))
            .unwrap_or_default();
        return Err(Error::invalid(
            path,
            Element::Joint(desc.joints[k].name.clone()),
            format!(
                "is part of a kinematic loop{detail}, not connected to the root link '{}'",
                desc.links[root].name
            ),
        ));
    }
    Ok((root, order))
}
