//! Expressions linear in the inertial parameters: `sum_j a_j E_j(q, ...)`.
//!
//! The Lagrangian of a mechanism is linear in the standard parameters of its bodies, and so are
//! Q, C, D and every reduced quantity. The generator keeps that structure explicit: each model
//! entry is a [`Lin`], a sparse list of (parameter index, coefficient expression). The regressor
//! Y_k is then read off column by column, and evaluation with a parameter vector is a dot
//! product.

use crate::expr::{Graph, Id};
use std::collections::BTreeMap;

/// `sum_j a_j E_j`: parameter indices (sorted, unique) with nonzero coefficient expressions.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Lin(pub Vec<(u32, Id)>);

impl Lin {
    /// The zero expression.
    pub fn zero() -> Lin {
        Lin(Vec::new())
    }

    /// Whether every coefficient is structurally zero.
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// The coefficient of parameter `j`, if nonzero.
    pub fn coef(&self, j: u32) -> Option<Id> {
        self.0
            .binary_search_by_key(&j, |&(p, _)| p)
            .ok()
            .map(|i| self.0[i].1)
    }

    /// The coefficient expressions.
    pub fn ids(&self) -> impl Iterator<Item = Id> + '_ {
        self.0.iter().map(|&(_, id)| id)
    }

    /// `d/ds` of every coefficient.
    pub fn diff(&self, g: &mut Graph, s: u32) -> Lin {
        let mut acc = LinAcc::default();
        for &(p, id) in &self.0 {
            if g.depends_on(id, s) {
                let d = g.diff(id, s);
                acc.add(p, d, 1.0);
            }
        }
        acc.finish(g)
    }
}

/// An accumulator of weighted terms `c * e * a_j`, folded into a [`Lin`] at the end.
#[derive(Default)]
pub struct LinAcc {
    terms: BTreeMap<u32, Vec<(Id, f64)>>,
}

impl LinAcc {
    /// Adds `c * e * a_p`.
    pub fn add(&mut self, p: u32, e: Id, c: f64) {
        self.terms.entry(p).or_default().push((e, c));
    }

    /// Adds `c * e * x` for every term `a_p E_p` of `x`.
    pub fn add_lin(&mut self, x: &Lin, e: Option<Id>, c: f64, g: &mut Graph) {
        for &(p, id) in &x.0 {
            let t = match e {
                Some(e) => g.mul(id, e),
                None => id,
            };
            self.add(p, t, c);
        }
    }

    /// Folds the accumulated terms, dropping parameters whose coefficient cancels to zero.
    pub fn finish(self, g: &mut Graph) -> Lin {
        let mut out = Vec::with_capacity(self.terms.len());
        for (p, ts) in self.terms {
            let e = g.linear(0.0, ts);
            if !g.is_zero(e) {
                out.push((p, e));
            }
        }
        Lin(out)
    }
}
