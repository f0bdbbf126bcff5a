//! Closed form or recursion, per quantity.
//!
//! Every quantity the emitter writes exists in two forms in one expression DAG: the closed form
//! of the Lagrangian derivation ([`crate::dynamics`]) and the recursive one
//! (the `recursive` module). Both are lists of expressions in the input symbols q, z, zd, zd_dot,
//! e_z, the standard parameters a and the torques u ([`Layout`]). [`choose`] counts the
//! operations of each (shared subexpressions once within a quantity) and keeps the cheaper one,
//! unless a [`Strategy`] forces one.

use crate::dynamics::Symbolic;
use crate::expr::{Graph, Id, OpCount};
use crate::inputs::Layout;
use crate::linear::Lin;
use crate::mechanism::Mechanism;
use crate::quantity::Quantity;
use crate::recursive::{self, Transforms, Tree};

/// How the generator chooses between the closed form and the recursion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// The expanded closed form for every quantity.
    Closed,
    /// The recursive algorithms for every quantity that has one.
    Recursive,
    /// Per quantity, the form with fewer counted operations.
    #[default]
    Auto,
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "closed" => Ok(Strategy::Closed),
            "recursive" => Ok(Strategy::Recursive),
            "auto" => Ok(Strategy::Auto),
            other => Err(format!(
                "unknown strategy '{other}' (closed, recursive, auto)"
            )),
        }
    }
}

/// The emitted quantities as plain expressions (row-major matrices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Forms {
    /// Q*(q, a), NZ x NZ.
    pub q_star: Vec<Id>,
    /// C*(q, z, a), NZ x NZ.
    pub c_star: Vec<Id>,
    /// D*(q, a), NZ.
    pub d_star: Vec<Id>,
    /// F*(z, a): the reduced friction and offset forces, NZ.
    pub f_star: Vec<Id>,
    /// Y_k(zd_dot, zd, e_z, z, q), NZ x P (standard parameters).
    pub y_k: Vec<Id>,
    /// Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z, NZ.
    pub y_a: Vec<Id>,
    /// Y_k^T e_z, P.
    pub y_t_e: Vec<Id>,
    /// The forward dynamics zdot = Q*^-1 (B* u - C* z - D* - F*(z)), NZ.
    pub zdot: Vec<Id>,
}

impl Forms {
    /// The expressions of a quantity of [`Quantity::FORMS`]; `None` for the others (Gbar, B*
    /// and C_k have one form).
    pub fn get(&self, q: Quantity) -> Option<&[Id]> {
        Some(match q {
            Quantity::QStar => &self.q_star,
            Quantity::CStar => &self.c_star,
            Quantity::DStar => &self.d_star,
            Quantity::FStar => &self.f_star,
            Quantity::Yk => &self.y_k,
            Quantity::Ya => &self.y_a,
            Quantity::Yte => &self.y_t_e,
            Quantity::Zdot => &self.zdot,
            Quantity::Gbar | Quantity::BStar | Quantity::Ck => return None,
        })
    }

    fn get_mut(&mut self, q: Quantity) -> Option<&mut Vec<Id>> {
        Some(match q {
            Quantity::QStar => &mut self.q_star,
            Quantity::CStar => &mut self.c_star,
            Quantity::DStar => &mut self.d_star,
            Quantity::FStar => &mut self.f_star,
            Quantity::Yk => &mut self.y_k,
            Quantity::Ya => &mut self.y_a,
            Quantity::Yte => &mut self.y_t_e,
            Quantity::Zdot => &mut self.zdot,
            Quantity::Gbar | Quantity::BStar | Quantity::Ck => return None,
        })
    }
}

/// The choice for one quantity.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Choice {
    /// The quantity (one of [`Quantity::FORMS`]).
    pub quantity: Quantity,
    /// Operations of the closed form.
    pub closed: OpCount,
    /// Operations of the recursive form (`None` where it does not apply).
    pub recursive: Option<OpCount>,
    /// The form emitted: `closed` or `recursive`.
    pub chosen: Strategy,
}

fn syms(g: &mut Graph, first: usize, len: usize) -> Vec<Id> {
    (first..first + len).map(|s| g.sym(s as u32)).collect()
}

/// `sum_p a_p E_p` with the parameter symbols of `layout`.
pub(crate) fn lin_expr(g: &mut Graph, l: &Lin, layout: Layout) -> Id {
    let terms: Vec<(Id, f64)> =
        l.0.iter()
            .map(|&(p, e)| {
                let a = g.sym((layout.a() + p as usize) as u32);
                (g.mul(a, e), 1.0)
            })
            .collect();
    g.linear(0.0, terms)
}

/// `x - A y` for a row-major n x n matrix A.
fn minus_mat_vec(g: &mut Graph, x: &[Id], a: &[Id], y: &[Id]) -> Vec<Id> {
    let n = x.len();
    (0..n)
        .map(|r| {
            let mut terms = vec![(x[r], 1.0)];
            for c in 0..n {
                terms.push((g.mul(a[r * n + c], y[c]), -1.0));
            }
            g.linear(0.0, terms)
        })
        .collect()
}

/// `B* u` for the numeric B*.
fn b_times_u(g: &mut Graph, b_star: &[Id], layout: Layout) -> Vec<Id> {
    let (nz, nu) = (layout.n_z, layout.n_u);
    let u = syms(g, layout.u(), nu);
    (0..nz)
        .map(|r| {
            let t: Vec<Id> = (0..nu).map(|c| g.mul(b_star[r * nu + c], u[c])).collect();
            g.sum(t)
        })
        .collect()
}

/// The closed forms: the derivation's quantities with the parameters as symbols.
pub fn closed_forms(g: &mut Graph, s: &Symbolic, y_k: &[Id]) -> Forms {
    let l = s.layout;
    let (nz, p) = (l.n_z, l.n_p);
    let q_star: Vec<Id> = s.q_star.iter().map(|x| lin_expr(g, x, l)).collect();
    let c_star: Vec<Id> = s.c_star.iter().map(|x| lin_expr(g, x, l)).collect();
    let d_star: Vec<Id> = s.d_star.iter().map(|x| lin_expr(g, x, l)).collect();
    let f_star: Vec<Id> = s.friction.iter().map(|x| lin_expr(g, x, l)).collect();
    let a = syms(g, l.a(), p);
    let e = syms(g, l.e_z(), nz);
    let z = syms(g, l.z(), nz);
    let y_a = (0..nz)
        .map(|r| {
            let t: Vec<Id> = (0..p).map(|j| g.mul(y_k[r * p + j], a[j])).collect();
            g.sum(t)
        })
        .collect();
    let y_t_e = (0..p)
        .map(|j| {
            let t: Vec<Id> = (0..nz).map(|r| g.mul(y_k[r * p + j], e[r])).collect();
            g.sum(t)
        })
        .collect();
    let bu = b_times_u(g, &s.b_star, l);
    let rhs = minus_mat_vec(g, &bu, &c_star, &z);
    let rhs: Vec<Id> = (0..nz)
        .map(|r| g.linear(0.0, [(rhs[r], 1.0), (d_star[r], -1.0), (f_star[r], -1.0)]))
        .collect();
    let zdot = recursive::ldlt_solve(g, &q_star, &rhs);
    Forms {
        q_star,
        c_star,
        d_star,
        f_star,
        y_k: y_k.to_vec(),
        y_a,
        y_t_e,
        zdot,
    }
}

/// The recursive forms (valid when the emitted C_k is zero, which Property 2 decides).
pub fn recursive_forms(g: &mut Graph, mech: &Mechanism, s: &Symbolic) -> Forms {
    let l = s.layout;
    let nz = l.n_z;
    let tree = Tree::of(mech);
    let xf = Transforms::new(g, &tree);
    let inertia = recursive::param_inertias(g, &tree, l.a());
    let z = syms(g, l.z(), nz);
    let zd = syms(g, l.zd(), nz);
    let zdd = syms(g, l.zd_dot(), nz);
    let e = syms(g, l.e_z(), nz);
    let zero = vec![g.num(0.0); nz];
    let q_star: Vec<Id> = recursive::mass_matrix(g, &tree, &xf, &inertia)
        .into_iter()
        .zip(&s.armature)
        .map(|(q, arm)| {
            let arm = lin_expr(g, arm, l);
            g.add(q, arm)
        })
        .collect();
    // The actuator terms of the regressor, `armature zd_dot + F*(zd)`, parameter-linear.
    let act_ref: Vec<Lin> = (0..nz)
        .map(|r| {
            let mut acc = crate::linear::LinAcc::default();
            for (arm, &zc) in s.armature[r * nz..(r + 1) * nz].iter().zip(&zdd) {
                acc.add_lin(arm, Some(zc), 1.0, g);
            }
            acc.add_lin(&s.friction_ref[r], None, 1.0, g);
            acc.finish(g)
        })
        .collect();
    let f_star: Vec<Id> = s.friction.iter().map(|x| lin_expr(g, x, l)).collect();
    let mut c_cols = Vec::with_capacity(nz);
    for col in 0..nz {
        let unit: Vec<Id> = (0..nz)
            .map(|i| g.num(if i == col { 1.0 } else { 0.0 }))
            .collect();
        c_cols.push(recursive::rnea(
            g, &tree, &xf, &z, &unit, &zero, false, &inertia,
        ));
    }
    let c_star = (0..nz * nz).map(|k| c_cols[k % nz][k / nz]).collect();
    let d_star = recursive::rnea(g, &tree, &xf, &zero, &zero, &zero, true, &inertia);
    // The inertial columns by recursion, the actuator columns from act_ref.
    let inertial = 10 * tree.bodies.len();
    let y_inertial = recursive::regressor(g, &tree, &xf, &z, &zd, &zdd);
    let mut y_k = Vec::with_capacity(nz * l.n_p);
    for (r, act) in act_ref.iter().enumerate() {
        y_k.extend_from_slice(&y_inertial[r * inertial..(r + 1) * inertial]);
        for j in inertial..l.n_p {
            y_k.push(act.coef(j as u32).unwrap_or_else(|| g.num(0.0)));
        }
    }
    let y_a: Vec<Id> = recursive::rnea(g, &tree, &xf, &z, &zd, &zdd, true, &inertia)
        .into_iter()
        .zip(&act_ref)
        .map(|(y, act)| {
            let act = lin_expr(g, act, l);
            g.add(y, act)
        })
        .collect();
    let mut y_t_e = recursive::regressor_transpose_times(g, &tree, &xf, &z, &zd, &zdd, &e);
    for j in inertial..l.n_p {
        let terms: Vec<Id> = (0..nz)
            .filter_map(|r| act_ref[r].coef(j as u32).map(|c| g.mul(c, e[r])))
            .collect();
        y_t_e.push(g.sum(terms));
    }
    let h = recursive::rnea(g, &tree, &xf, &z, &z, &zero, true, &inertia);
    let bu = b_times_u(g, &s.b_star, l);
    let rhs: Vec<Id> = (0..nz)
        .map(|r| g.linear(0.0, [(bu[r], 1.0), (h[r], -1.0), (f_star[r], -1.0)]))
        .collect();
    let zdot = recursive::ldlt_solve(g, &q_star, &rhs);
    Forms {
        q_star,
        c_star,
        d_star,
        f_star,
        y_k,
        y_a,
        y_t_e,
        zdot,
    }
}

/// Picks each quantity's form. `recursive` is `None` when the recursion does not apply (a
/// nonzero C_k); then every quantity is closed.
pub fn choose(
    g: &Graph,
    closed: &Forms,
    recursive: Option<&Forms>,
    strategy: Strategy,
) -> (Forms, Vec<Choice>) {
    let mut chosen = closed.clone();
    let mut choices = Vec::with_capacity(Quantity::FORMS.len());
    for name in Quantity::FORMS {
        let c_ops = g.ops(closed.get(name).unwrap_or_default());
        let r_ops = recursive.map(|r| g.ops(r.get(name).unwrap_or_default()));
        let pick = match (strategy, r_ops) {
            (_, None) | (Strategy::Closed, _) => Strategy::Closed,
            (Strategy::Recursive, Some(_)) => Strategy::Recursive,
            (Strategy::Auto, Some(r)) => {
                if r.total() < c_ops.total() {
                    Strategy::Recursive
                } else {
                    Strategy::Closed
                }
            }
        };
        if pick == Strategy::Recursive {
            if let (Some(r), Some(slot)) = (recursive, chosen.get_mut(name)) {
                *slot = r.get(name).unwrap_or_default().to_vec();
            }
        }
        choices.push(Choice {
            quantity: name,
            closed: c_ops,
            recursive: r_ops,
            chosen: pick,
        });
    }
    (chosen, choices)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Tape;
    use crate::sampling::{random_inputs, SplitMix};

    /// Every recursive form equals the closed form to 1e-12 relative at random states,
    /// parameter vectors and torques.
    fn recursive_equals_closed(path: &str) {
        let model = crate::load_model(path).unwrap();
        let rec = model.recursive.as_ref().expect("C_k is zero");
        let l = model.layout();
        let mut rng = SplitMix::new(11);
        for name in Quantity::FORMS {
            let (c, r) = (model.closed.get(name).unwrap(), rec.get(name).unwrap());
            assert_eq!(c.len(), r.len(), "{name}");
            let tc = Tape::new(&model.graph, c);
            let tr = Tape::new(&model.graph, r);
            for _ in 0..4 {
                let mut x = random_inputs(&model.mechanism, l, &mut rng);
                // Parameters around the description's (a positive definite Q*), torques.
                for &v in &model.param_values {
                    x.push(v * rng.uniform(0.5, 1.5));
                }
                while x.len() < l.len_all() {
                    x.push(rng.uniform(-5.0, 5.0));
                }
                let (vc, vr): (Vec<f64>, Vec<f64>) = (tc.eval(&x), tr.eval(&x));
                let scale = vc.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
                for (i, (a, b)) in vc.iter().zip(&vr).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-12 * scale,
                        "{path} {name}[{i}]: closed {a} recursive {b} (scale {scale})"
                    );
                }
            }
        }
    }

    #[test]
    fn recursive_forms_equal_the_closed_forms_rtr() {
        recursive_equals_closed(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../robots/rtr_2_0.urdf"
        ));
    }

    #[test]
    fn recursive_forms_equal_the_closed_forms_with_friction_and_armature() {
        // Every term on TIAGo (sign Coulomb), and on rtr_2_0 with the tanh smoothing.
        recursive_equals_closed(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../robots/tiago_friction.json"
        ));
        recursive_equals_closed(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../robots/rtr_2_0_friction.json"
        ));
    }

    #[test]
    fn recursive_forms_equal_the_closed_forms_tiago() {
        recursive_equals_closed(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../robots/tiago_no_hand.urdf"
        ));
    }
}
