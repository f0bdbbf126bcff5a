//! The complete generated model of a mobile manipulator: its symbolic quantities, the Property 2
//! verdict, the standard and base parameters (its evaluators, `Model::evaluator`, are in the
//! evaluator module).

use crate::base_params::{base_parameters, BaseParams};
use crate::dynamics::{derive, regressor, Symbolic};
use crate::eval::Tape;
use crate::expr::{Graph, Id, OpCount};
use crate::inputs::Layout;
use crate::linear::Lin;
use crate::mechanism::Mechanism;
use crate::params::PARAM_SUFFIXES;
use crate::quantity::Quantity;
use crate::sampling::{random_inputs, SplitMix};
use crate::strategy::{choose, closed_forms, recursive_forms, Choice, Forms, Strategy};
use nalgebra::{DMatrix, DVector};
use num_dual::DualNum;
use std::time::{Duration, Instant};

/// Which parameter vector a regressor is expressed in (the runtime's).
pub use mm_runtime::ParamSet;

/// The outcome of the Property 2 check.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Property2 {
    /// Whether `dQ*/dt = (C* + C_k) + (C* + C_k)^T` holds for the emitted factorization: the
    /// largest residual over the samples is at most [`Property2::tolerance`].
    pub holds: bool,
    /// Whether the emitted C_k is the zero matrix (the derived
    /// `C_k = (dQ*/dt - C* - C*^T)/2` vanishes, and the identity holds without it).
    pub c_k_is_zero: bool,
    /// Number of random (q, z, a) samples the check evaluated.
    pub samples: usize,
    /// Largest |C_k| entry of the derived C_k over the samples, relative to the largest |C*|
    /// entry.
    pub max_relative_c_k: f64,
    /// Largest `|dQ*/dt - (C* + C_k) - (C* + C_k)^T|` entry over the samples for the emitted
    /// C_k, relative to the largest |dQ*/dt| or |C*| entry. dQ*/dt is taken by forward-mode
    /// dual numbers through Q*(q) along qdot = Gbar(q) z, independently of the symbolic
    /// derivation of C*.
    pub residual: f64,
    /// The largest residual accepted.
    pub tolerance: f64,
}

/// Largest relative Property 2 residual accepted ([`Property2::tolerance`]).
pub const PROPERTY2_TOLERANCE: f64 = 1e-9;

/// Below this relative size the derived C_k counts as identically zero.
pub const C_K_ZERO_TOLERANCE: f64 = 1e-10;

/// Wall-clock time of each generation stage.
#[derive(Clone, Debug, Default)]
pub struct Timings {
    /// Symbolic derivation of Q, C, D and the reduction.
    pub derive: Duration,
    /// The Property 2 check.
    pub property2: Duration,
    /// The regressor.
    pub regressor: Duration,
    /// The base parameters.
    pub base_params: Duration,
    /// Both strategies' forms and the choice.
    pub strategies: Duration,
    /// Everything.
    pub total: Duration,
}

/// A generated model.
pub struct Model {
    /// The mechanism it was derived from.
    pub mechanism: Mechanism,
    /// The expression arena.
    pub(crate) graph: Graph,
    /// The symbolic quantities.
    pub(crate) sym: Symbolic,
    /// The emitted C_k (the derived one, or all zero when it vanishes identically) as
    /// expressions in the parameter symbols.
    pub(crate) c_k_expr: Vec<Id>,
    /// Names of the standard parameters (`body.m`, `body.mx`, ..., `body.Izz`, then the
    /// actuator parameters `joint.fv`, `joint.fc`, `joint.fo`, `joint.Ia`).
    pub param_names: Vec<String>,
    /// The description's values of the standard parameters.
    pub param_values: Vec<f64>,
    /// The Property 2 verdict.
    pub property2: Property2,
    /// The base parameters.
    pub base: BaseParams,
    /// The quantities in closed form (the parameters as symbols).
    pub(crate) closed: Forms,
    /// The quantities by the recursive algorithms (`None` when C_k is not zero).
    pub(crate) recursive: Option<Forms>,
    /// The emitted quantities: per quantity the closed or the recursive form.
    pub(crate) forms: Forms,
    /// The strategy asked for.
    pub strategy: Strategy,
    /// The operation counts of both forms and the choice, per quantity.
    pub choices: Vec<Choice>,
    /// Generation times.
    pub timings: Timings,
}

/// Evaluated model quantities at one state; matrices are row-major.
#[derive(Clone, Debug)]
pub struct Evaluation<T> {
    /// Gbar, N x (m+p).
    pub gbar: Vec<T>,
    /// Q*, (m+p) x (m+p).
    pub q_star: Vec<T>,
    /// C*, (m+p) x (m+p).
    pub c_star: Vec<T>,
    /// D*, m+p.
    pub d_star: Vec<T>,
    /// F*(z): the reduced friction and offset forces, m+p.
    pub f_star: Vec<T>,
    /// B*, (m+p) x NU.
    pub b_star: Vec<T>,
    /// C_k, (m+p) x (m+p).
    pub c_k: Vec<T>,
    /// Y_k, (m+p) x P (P standard or base parameters).
    pub y_k: Vec<T>,
}

impl<T> Evaluation<T> {
    /// The values of a quantity of [`Quantity::EVAL`] (row-major); `None` for the product forms
    /// and the forward dynamics, which the evaluator does not compute.
    pub fn get(&self, q: Quantity) -> Option<&[T]> {
        Some(match q {
            Quantity::Gbar => &self.gbar,
            Quantity::QStar => &self.q_star,
            Quantity::CStar => &self.c_star,
            Quantity::DStar => &self.d_star,
            Quantity::FStar => &self.f_star,
            Quantity::BStar => &self.b_star,
            Quantity::Ck => &self.c_k,
            Quantity::Yk => &self.y_k,
            Quantity::Ya | Quantity::Yte | Quantity::Zdot => return None,
        })
    }
}

/// Operation counts of one fused function in each form.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FusedOps {
    /// The function: `control_terms` or `step_terms`.
    pub function: &'static str,
    /// With every quantity in closed form.
    pub closed: OpCount,
    /// With every quantity recursive (`None` when the recursion does not apply).
    pub recursive: Option<OpCount>,
    /// As emitted (the chosen forms).
    pub emitted: OpCount,
}

/// Which forms of the quantities of [`Quantity::FORMS`] an evaluator computes (Gbar, B* and C_k
/// have one form).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Form {
    /// The forms the emitted code computes (the strategy's choice per quantity).
    Emitted,
    /// Every quantity in closed form (the derivation's expressions).
    Closed,
    /// Every quantity by the recursion (when Property 2 lets it apply: C_k = 0).
    Recursive,
}

/// Tapes of a model's quantities ([`Quantity::ALL`]) in one [`Form`], with Gbar, B* and C_k as
/// emitted, each evaluated over the full input vector `[q, z, zd, zd_dot, e_z, a, u]`
/// ([`Layout::len_all`]).
pub(crate) struct FormTapes {
    layout: Layout,
    tapes: Vec<(Quantity, Tape)>,
}

impl FormTapes {
    /// The input layout.
    pub(crate) fn layout(&self) -> Layout {
        self.layout
    }

    /// Evaluates one quantity (row-major) at `inputs` (at least [`Layout::len_all`] values).
    ///
    /// # Panics
    /// On short inputs (a programming error).
    pub(crate) fn eval<T: DualNum<Primitive = f64>>(&self, q: Quantity, inputs: &[T]) -> Vec<T> {
        let (_, tape) = self
            .tapes
            .iter()
            .find(|(n, _)| *n == q)
            .expect("every quantity has a tape");
        tape.eval(inputs)
    }
}

impl Model {
    /// The expressions of a quantity, the one of [`Quantity::FORMS`] in its emitted form.
    pub(crate) fn quantity(&self, q: Quantity) -> &[Id] {
        match q {
            Quantity::Gbar => &self.sym.gbar,
            Quantity::BStar => &self.sym.b_star,
            Quantity::Ck => &self.c_k_expr,
            other => self.forms.get(other).unwrap_or_default(),
        }
    }

    /// The forms of a [`Form`]; `None` for the recursive ones when the recursion does not apply
    /// (C_k not zero).
    fn forms_of(&self, form: Form) -> Option<&Forms> {
        match form {
            Form::Emitted => Some(&self.forms),
            Form::Closed => Some(&self.closed),
            Form::Recursive => self.recursive.as_ref(),
        }
    }

    /// The expressions of a quantity in a set of forms (Gbar, B* and C_k as emitted).
    fn quantity_in<'a>(&'a self, forms: &'a Forms, q: Quantity) -> &'a [Id] {
        forms.get(q).unwrap_or_else(|| self.quantity(q))
    }

    /// Tapes of every quantity in `form` (what [`Evaluator`] evaluates one by one).
    pub(crate) fn tapes_of(&self, form: Form) -> Option<FormTapes> {
        let forms = self.forms_of(form)?;
        let tapes = Quantity::ALL
            .into_iter()
            .map(|q| (q, Tape::new(&self.graph, self.quantity_in(forms, q))))
            .collect();
        Some(FormTapes {
            layout: self.layout(),
            tapes,
        })
    }

    /// One tape of several quantities in `form`, their outputs concatenated in order:
    /// subexpressions they share (the kinematics, the trigonometry) are evaluated once.
    pub(crate) fn fused_tape(&self, form: Form, quantities: &[Quantity]) -> Option<Tape> {
        let forms = self.forms_of(form)?;
        let roots: Vec<Id> = quantities
            .iter()
            .flat_map(|&q| self.quantity_in(forms, q).iter().copied())
            .collect();
        Some(Tape::new(&self.graph, &roots))
    }

    /// Derives the model of a mechanism, choosing each quantity's form by operation count.
    pub fn build(mechanism: Mechanism) -> Model {
        Model::build_with(mechanism, Strategy::Auto)
    }

    /// Derives the model of a mechanism with a strategy for the emitted forms.
    pub fn build_with(mechanism: Mechanism, strategy: Strategy) -> Model {
        let t0 = Instant::now();
        let mut graph = Graph::new();
        let sym = derive(&mut graph, &mechanism);
        let t_derive = t0.elapsed();

        let nb = mechanism.bodies.len();
        let mut param_names = Vec::with_capacity(10 * nb);
        let mut param_values = Vec::with_capacity(10 * nb);
        for b in &mechanism.bodies {
            for (s, v) in PARAM_SUFFIXES.iter().zip(b.params) {
                param_names.push(format!("{}.{}", b.name, s));
                param_values.push(v);
            }
        }
        let u_names = mechanism.u_names();
        for ap in mechanism.actuator_params() {
            param_names.push(format!("{}.{}", u_names[ap.u], ap.term.suffix()));
            param_values.push(mechanism.actuator_value(ap));
        }
        let n_params = param_names.len();

        // Property 2: evaluate the derived C_k at random states and parameters.
        let t1 = Instant::now();
        let (c_k, property2) =
            choose_c_k(&graph, &mechanism, &sym, &sym.c_star, &sym.c_k, n_params);
        let t_p2 = t1.elapsed();

        let t2 = Instant::now();
        let ck_arg = (!property2.c_k_is_zero).then_some(c_k.as_slice());
        let y_k = regressor(&mut graph, &sym, ck_arg, n_params);
        let t_reg = t2.elapsed();

        let t3 = Instant::now();
        let base = {
            let tape = Tape::new(&graph, &y_k);
            let nz = sym.layout.n_z;
            let samples = (2 * n_params).div_ceil(nz) + 8;
            let mut rng = SplitMix::new(0x5eed_ba5e);
            let mut rows = DMatrix::zeros(samples * nz, n_params);
            for s in 0..samples {
                let inputs = random_inputs(&mechanism, sym.layout, &mut rng);
                let v = tape.eval(&inputs);
                for r in 0..nz {
                    for c in 0..n_params {
                        rows[(s * nz + r, c)] = v[r * n_params + c];
                    }
                }
            }
            base_parameters(&rows)
        };
        let t_base = t3.elapsed();

        let t4 = Instant::now();
        let closed = closed_forms(&mut graph, &sym, &y_k);
        let recursive = property2
            .c_k_is_zero
            .then(|| recursive_forms(&mut graph, &mechanism, &sym));
        let (forms, choices) = choose(&graph, &closed, recursive.as_ref(), strategy);
        let layout = sym.layout;
        let c_k_expr = c_k
            .iter()
            .map(|x| crate::strategy::lin_expr(&mut graph, x, layout))
            .collect();
        let t_strategies = t4.elapsed();

        Model {
            mechanism,
            graph,
            sym,
            c_k_expr,
            param_names,
            param_values,
            property2,
            base,
            closed,
            recursive,
            forms,
            strategy,
            choices,
            timings: Timings {
                derive: t_derive,
                property2: t_p2,
                regressor: t_reg,
                base_params: t_base,
                strategies: t_strategies,
                total: t0.elapsed(),
            },
        }
    }

    /// The input layout `[q, z, zd, zd_dot, e_z]`.
    pub fn layout(&self) -> Layout {
        self.sym.layout
    }

    /// Names of the base parameters (each is named after the standard parameter whose column
    /// it keeps).
    pub fn base_param_names(&self) -> Vec<String> {
        self.base
            .independent
            .iter()
            .map(|&j| self.param_names[j].clone())
            .collect()
    }

    /// The description's values of the base parameters: `K a`.
    pub fn base_param_values(&self) -> Vec<f64> {
        let a = DVector::from_column_slice(&self.param_values);
        (&self.base.map * a).iter().copied().collect()
    }

    /// Each base parameter written as a combination of standard parameters (coefficients shown
    /// with 12 significant digits).
    pub fn base_param_definitions(&self) -> Vec<String> {
        let show = |c: f64| -> String {
            let s = format!("{:.11e}", c);
            // Round to 12 significant digits, then print in the shortest plain form.
            let v: f64 = s.parse().unwrap_or(c);
            format!("{v}")
        };
        (0..self.base.map.nrows())
            .map(|i| {
                let mut s = String::new();
                for j in 0..self.base.map.ncols() {
                    let c = self.base.map[(i, j)];
                    if c == 0.0 {
                        continue;
                    }
                    let name = &self.param_names[j];
                    let mag = show(c.abs());
                    let term = if mag == "1" {
                        name.clone()
                    } else {
                        format!("{mag}*{name}")
                    };
                    if s.is_empty() {
                        if c < 0.0 {
                            s.push('-');
                        }
                        s.push_str(&term);
                    } else {
                        s.push_str(if c < 0.0 { " - " } else { " + " });
                        s.push_str(&term);
                    }
                }
                s
            })
            .collect()
    }

    /// Parameter names of a parameter set.
    pub fn params(&self, set: ParamSet) -> (Vec<String>, Vec<f64>) {
        match set {
            ParamSet::Standard => (self.param_names.clone(), self.param_values.clone()),
            ParamSet::Base => (self.base_param_names(), self.base_param_values()),
        }
    }

    /// Operation counts of the fused functions (shared subexpressions counted once in each):
    /// `control_terms` (Y_k a, Y_k^T e_z, B*) and `step_terms` (Gbar, Q*, C*, D*, F*, B*, Y_k), for
    /// the closed forms, the recursive ones (when they apply) and the emitted ones.
    pub fn fused_op_counts(&self) -> Vec<FusedOps> {
        let g = &self.graph;
        let control = |f: &Forms| -> OpCount {
            let roots: Vec<Id> = f
                .y_a
                .iter()
                .chain(&f.y_t_e)
                .chain(&self.sym.b_star)
                .copied()
                .collect();
            g.ops(&roots)
        };
        let step = |f: &Forms| -> OpCount {
            let roots: Vec<Id> = self
                .sym
                .gbar
                .iter()
                .chain(&f.q_star)
                .chain(&f.c_star)
                .chain(&f.d_star)
                .chain(&f.f_star)
                .chain(&self.sym.b_star)
                .chain(&f.y_k)
                .copied()
                .collect();
            g.ops(&roots)
        };
        [
            ("control_terms", &control as &dyn Fn(&Forms) -> OpCount),
            ("step_terms", &step),
        ]
        .into_iter()
        .map(|(name, f)| FusedOps {
            function: name,
            closed: f(&self.closed),
            recursive: self.recursive.as_ref().map(f),
            emitted: f(&self.forms),
        })
        .collect()
    }

    /// Operation counts of each emitted quantity (shared subexpressions counted once within a
    /// quantity): Gbar, B*, C_k and the chosen forms of [`Quantity::FORMS`].
    pub fn op_counts(&self) -> Vec<(Quantity, OpCount)> {
        let g = &self.graph;
        [Quantity::Gbar, Quantity::BStar, Quantity::Ck]
            .into_iter()
            .chain(Quantity::FORMS)
            .map(|q| (q, g.ops(self.quantity(q))))
            .collect()
    }
}

/// Evaluates parameter-linear quantities (`sum_j a_j E_j` per entry) at inputs, for any
/// dual-number scalar.
struct LinTape {
    tape: Tape,
    entries: Vec<Vec<(u32, usize)>>,
}

impl LinTape {
    fn new(g: &Graph, q: &[Lin]) -> LinTape {
        let mut roots: Vec<Id> = Vec::new();
        let entries = q
            .iter()
            .map(|l| {
                l.0.iter()
                    .map(|&(p, id)| {
                        roots.push(id);
                        (p, roots.len() - 1)
                    })
                    .collect()
            })
            .collect();
        LinTape {
            tape: Tape::new(g, &roots),
            entries,
        }
    }

    fn eval<T: DualNum<Primitive = f64>>(&self, inputs: &[T], a: &[f64]) -> Vec<T> {
        let v = self.tape.eval(inputs);
        self.entries
            .iter()
            .map(|terms| {
                let mut s = T::from(0.0);
                for &(p, i) in terms {
                    s += v[i].clone() * a[p as usize];
                }
                s
            })
            .collect()
    }
}

/// Checks Property 2, `dQ*/dt = (C* + C_k) + (C* + C_k)^T`, for the factorization
/// (`c_star`, `c_k`) at random states and parameter vectors. dQ*/dt comes from dual numbers
/// through `q_star` along qdot = Gbar(q) z, so the check does not trust the symbolic
/// derivation it verifies. `derived_c_k` is the derived correction, whose size is reported.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_property2(
    g: &Graph,
    mech: &Mechanism,
    layout: Layout,
    gbar: &[Id],
    q_star: &[Lin],
    c_star: &[Lin],
    c_k: &[Lin],
    derived_c_k: &[Lin],
    n_params: usize,
) -> Property2 {
    use num_dual::Dual64;
    let samples = 8;
    let nz = layout.n_z;
    let n = layout.n_q;
    let gbar_tape = Tape::new(g, gbar);
    let qs = LinTape::new(g, q_star);
    let cs = LinTape::new(g, c_star);
    let ck = LinTape::new(g, c_k);
    let dck = LinTape::new(g, derived_c_k);
    let mut rng = SplitMix::new(0x0c0f_fee5);
    let (mut max_dck, mut max_cs, mut max_qd, mut max_res) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..samples {
        let inputs = random_inputs(mech, layout, &mut rng);
        let a: Vec<f64> = (0..n_params).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let gb: Vec<f64> = gbar_tape.eval(&inputs);
        let z = &inputs[layout.z()..layout.z() + nz];
        let dual: Vec<Dual64> = inputs
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let qdot = if i < n {
                    (0..nz).map(|c| gb[i * nz + c] * z[c]).sum()
                } else {
                    0.0
                };
                Dual64::new(x, qdot)
            })
            .collect();
        let q_dot: Vec<f64> = qs.eval(&dual, &a).iter().map(|d| d.eps).collect();
        let c: Vec<f64> = cs.eval(&inputs, &a);
        let k: Vec<f64> = ck.eval(&inputs, &a);
        for v in dck.eval(&inputs, &a) {
            max_dck = max_dck.max(v.abs());
        }
        for r in 0..nz {
            for col in 0..nz {
                let (i, t) = (r * nz + col, col * nz + r);
                let res = q_dot[i] - (c[i] + k[i]) - (c[t] + k[t]);
                max_res = max_res.max(res.abs());
                max_cs = max_cs.max(c[i].abs());
                max_qd = max_qd.max(q_dot[i].abs());
            }
        }
    }
    let scale = max_cs.max(max_qd).max(f64::MIN_POSITIVE);
    let residual = max_res / scale;
    Property2 {
        holds: residual <= PROPERTY2_TOLERANCE,
        c_k_is_zero: c_k.iter().all(Lin::is_zero),
        samples,
        max_relative_c_k: max_dck / max_cs.max(f64::MIN_POSITIVE),
        residual,
        tolerance: PROPERTY2_TOLERANCE,
    }
}

/// Decides the emitted C_k: zero when the derived C_k vanishes and the identity holds without
/// it, otherwise the derived C_k; returns it with the Property 2 verdict for it.
pub(crate) fn choose_c_k(
    g: &Graph,
    mech: &Mechanism,
    s: &Symbolic,
    c_star: &[Lin],
    derived_c_k: &[Lin],
    n_params: usize,
) -> (Vec<Lin>, Property2) {
    let zero = vec![Lin::zero(); derived_c_k.len()];
    let check = |c_k: &[Lin]| {
        check_property2(
            g,
            mech,
            s.layout,
            &s.gbar,
            &s.q_star,
            c_star,
            c_k,
            derived_c_k,
            n_params,
        )
    };
    let p = check(&zero);
    if p.holds && p.max_relative_c_k < C_K_ZERO_TOLERANCE {
        return (zero, p);
    }
    let p = check(derived_c_k);
    (derived_c_k.to_vec(), p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::LinAcc;

    /// A factorization C' = C* + N(z) with N(z) z = 0 gives the same Coriolis forces C' z = C* z
    /// but is not the Christoffel one: Property 2 must fail for it without a correction, and
    /// hold with the derived C_k.
    #[test]
    fn property2_fails_for_a_non_christoffel_factorization() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/rtr_2_0.urdf");
        let mut model = crate::load_model(path).unwrap();
        assert!(model.property2.holds && model.property2.c_k_is_zero);
        assert!(model.property2.residual < 1e-12, "{:?}", model.property2);
        let l = model.layout();
        let nz = l.n_z;
        let p = model.param_names.len();
        let g = &mut model.graph;
        // Row 0 of N is a_0 (z_1, -z_0, 0, ...): (N z)_0 = a_0 (z_1 z_0 - z_0 z_1) = 0.
        let z0 = g.sym(l.z() as u32);
        let z1 = g.sym(l.z() as u32 + 1);
        let mut c2 = model.sym.c_star.clone();
        for (col, e, sign) in [(0, z1, 1.0), (1, z0, -1.0)] {
            let mut acc = LinAcc::default();
            acc.add_lin(&c2[col], None, 1.0, g);
            acc.add(0, e, sign);
            c2[col] = acc.finish(g);
        }
        // The same Coriolis forces at random states.
        let (cs, cs2) = (LinTape::new(g, &model.sym.c_star), LinTape::new(g, &c2));
        let mut rng = SplitMix::new(3);
        for _ in 0..4 {
            let x = random_inputs(&model.mechanism, l, &mut rng);
            let a: Vec<f64> = (0..p).map(|_| rng.uniform(0.5, 2.0)).collect();
            let (m1, m2) = (cs.eval(&x, &a), cs2.eval(&x, &a));
            let z = &x[l.z()..l.z() + nz];
            for r in 0..nz {
                let f1: f64 = (0..nz).map(|c| m1[r * nz + c] * z[c]).sum();
                let f2: f64 = (0..nz).map(|c| m2[r * nz + c] * z[c]).sum();
                assert!((f1 - f2).abs() <= 1e-12 * f1.abs().max(1.0), "{f1} {f2}");
            }
            assert!((m1[1] - m2[1]).abs() > 1e-3, "the matrices differ");
        }
        let zero = vec![Lin::zero(); nz * nz];
        let s = &model.sym;
        let bad = check_property2(
            g,
            &model.mechanism,
            l,
            &s.gbar,
            &s.q_star,
            &c2,
            &zero,
            &zero,
            p,
        );
        assert!(!bad.holds, "{bad:?}");
        assert!(bad.residual > 1e-3, "{bad:?}");
        // The derived correction C_k' = (dQ*/dt - C' - C'^T)/2 restores the identity, and is
        // what would be emitted.
        let mut ck2 = Vec::with_capacity(nz * nz);
        for r in 0..nz {
            for c in 0..nz {
                let mut acc = LinAcc::default();
                acc.add_lin(&s.q_star_dot[r * nz + c], None, 0.5, g);
                acc.add_lin(&c2[r * nz + c], None, -0.5, g);
                acc.add_lin(&c2[c * nz + r], None, -0.5, g);
                ck2.push(acc.finish(g));
            }
        }
        let (emitted, good) = choose_c_k(g, &model.mechanism, s, &c2, &ck2, p);
        assert!(good.holds && !good.c_k_is_zero, "{good:?}");
        assert!(good.max_relative_c_k > 1e-3, "{good:?}");
        assert_eq!(emitted, ck2);
    }
}
