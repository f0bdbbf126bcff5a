//! The friction and actuator values the model uses: those of the enabled terms on the actuated
//! joints, which must be finite (and non-negative but for the offset). Values the model does not
//! use (a term that is off, a joint that is not actuated) are not checked; the mechanism warns
//! that they are ignored.

use super::Body;
use crate::actuation::{Term, Terms};
use crate::description::Description;
use crate::error::{Element, Error, Result};
use std::collections::HashSet;

/// Checks the used values and returns the warnings about ignored ones.
pub(super) fn check(desc: &Description, bodies: &[Body]) -> Result<Vec<String>> {
    let path = desc.source.as_path();
    let opts = desc.options.actuation;
    let terms: Terms = opts.terms;
    let mut actuated: HashSet<&str> = HashSet::new();
    for j in bodies.iter().filter_map(|b| b.joint.as_ref()) {
        actuated.insert(j.name.as_str());
        for t in terms.iter() {
            let v = j.actuation.value(t);
            if !v.is_finite() || (t.non_negative() && v < 0.0) {
                let bound = if t.non_negative() { " >= 0" } else { "" };
                return Err(Error::invalid(
                    path,
                    Element::Joint(j.name.clone()),
                    format!(
                        "{} = {v}: must be a finite number{bound} (the {} term)",
                        t.field(),
                        t.name()
                    ),
                ));
            }
        }
    }
    let mut ignored: Vec<&str> = Vec::new();
    for j in &desc.joints {
        let unused = Term::ALL.into_iter().any(|t| {
            j.dynamics.value(t) != 0.0 && !(terms.contains(t) && actuated.contains(j.name.as_str()))
        });
        if unused {
            ignored.push(j.name.as_str());
        }
    }
    let mut warnings = Vec::new();
    if !ignored.is_empty() {
        let why = if terms.is_empty() {
            "the model has no friction or actuator terms (the default; list them in a JSON description's actuators.terms)".to_string()
        } else {
            format!(
                "the model's terms are {}, on the actuated joints only",
                terms.names().join(", ")
            )
        };
        warnings.push(format!(
            "friction or actuator values of {} joint(s) are ignored: {why}: {}",
            ignored.len(),
            ignored.join(", ")
        ));
    }
    if opts.coulomb_velocity > 0.0 && !terms.contains(Term::Coulomb) {
        warnings.push(
            "actuators.coulomb_velocity is set but the coulomb term is off: it has no effect"
                .to_string(),
        );
    }
    Ok(warnings)
}
