//! The generator's one evaluator of a model's quantities, in a chosen set of forms: a
//! [`RobotModel`] evaluated at run time from a description (what `mm simulate`, `mm sweep`,
//! `mm identify` and Python's `mm.load` run for a robot that is not compiled in), and the
//! reference the tests compare the emitted code and Pinocchio's values with.
//!
//! It evaluates tapes of the model's expressions ([`Form::Emitted`]: the closed or recursive
//! form per quantity, as `robot_model!` emits them; [`Form::Closed`] or [`Form::Recursive`]
//! for every quantity of [`Quantity::FORMS`]): slower than emitted code, but without a
//! compilation step, and over any dual-number scalar ([`Evaluator::eval`]).

use crate::actuation::Term;
use crate::eval::Tape;
use crate::inputs::Layout;
use crate::model::{Evaluation, Form, FormTapes, Model};
use crate::Quantity;
use mm_runtime::{ActuatorParam, ActuatorTerm, Dims, ParamSet, PlatformGeometry, RobotModel};
use num_dual::DualNum;

/// The runtime's name of a generator's friction term.
pub fn actuator_term(t: Term) -> ActuatorTerm {
    match t {
        Term::Viscous => ActuatorTerm::Viscous,
        Term::Coulomb => ActuatorTerm::Coulomb,
        Term::Offset => ActuatorTerm::Offset,
        Term::Armature => ActuatorTerm::Armature,
    }
}

/// The runtime's name for a description's platform kind.
pub fn platform_kind(k: crate::PlatformKind) -> mm_runtime::PlatformKind {
    match k {
        crate::PlatformKind::Differential => mm_runtime::PlatformKind::Differential,
        crate::PlatformKind::Omnidirectional => mm_runtime::PlatformKind::Omnidirectional,
        crate::PlatformKind::Fixed => mm_runtime::PlatformKind::Fixed,
    }
}

/// The names an evaluator hands out (`RobotModel` returns `&[&str]`), owned by it: the
/// strings, and the slices of `&str` into them, freed with the evaluator (a program that loads
/// descriptions in a loop keeps no name of a dropped one).
mod names {
    self_cell::self_cell!(
        /// The strings (`owner`, one list per [`NameKind`](super::NameKind)) and the views of
        /// them that [`super::Evaluator`] returns.
        pub(super) struct Names {
            owner: Vec<Vec<String>>,
            #[covariant]
            dependent: Views,
        }
    );

    /// Each list of `owner` as `&str`s.
    pub(super) type Views<'a> = Vec<Vec<&'a str>>;

    impl Names {
        /// The names, owned.
        pub(super) fn of(lists: Vec<Vec<String>>) -> Names {
            Names::new(lists, |o| {
                o.iter()
                    .map(|l| l.iter().map(String::as_str).collect())
                    .collect()
            })
        }

        /// One list.
        pub(super) fn get(&self, k: super::NameKind) -> &[&str] {
            &self.borrow_dependent()[k as usize]
        }
    }
}

/// Which names list of [`names::Names`].
#[derive(Clone, Copy)]
enum NameKind {
    /// The robot's name (one entry).
    Robot,
    /// q.
    Q,
    /// z.
    Z,
    /// u.
    U,
    /// The standard parameters.
    Standard,
    /// The base parameters.
    Base,
}

/// A compiled evaluator of a model's quantities in one set of forms.
pub struct Evaluator {
    form: Form,
    names: names::Names,
    dims: Dims,
    q_units: Vec<&'static str>,
    std_values: Vec<f64>,
    base_values: Vec<f64>,
    base_map: Vec<f64>,
    base_columns: Vec<usize>,
    platform: PlatformGeometry,
    effort_limits: Vec<f64>,
    velocity_limits: Vec<f64>,
    position_limits: Vec<[f64; 2]>,
    actuator_params: Vec<ActuatorParam>,
    tapes: FormTapes,
    // The quantities of Quantity::EVAL (Y_k in the standard parameters) in one tape.
    all: Tape,
    // Y_k a, Y_k^T e_z (standard parameters) and B* in one tape.
    control: Tape,
}

impl Model {
    /// The evaluator of the emitted forms: what the emitted code computes, at run time.
    pub fn evaluator(&self) -> Evaluator {
        Evaluator::new(self, Form::Emitted).expect("the emitted forms always exist")
    }

    /// The evaluator of the closed forms (the derivation's expressions for every quantity).
    pub fn closed_evaluator(&self) -> Evaluator {
        Evaluator::new(self, Form::Closed).expect("the closed forms always exist")
    }
}

impl Evaluator {
    /// Compiles the tapes of a model's quantities in `form`; `None` for [`Form::Recursive`]
    /// when the recursion does not apply (C_k not zero).
    pub fn new(model: &Model, form: Form) -> Option<Evaluator> {
        let m = &model.mechanism;
        let layout = model.layout();
        let p = model.param_names.len();
        let pb = model.base.independent.len();
        let pl = &m.platform;
        let tapes = model.tapes_of(form)?;
        Some(Evaluator {
            form,
            names: names::Names::of(vec![
                vec![m.name.clone()],
                m.coords.clone(),
                m.z_names(),
                m.u_names(),
                model.param_names.clone(),
                model.base_param_names(),
            ]),
            dims: Dims {
                n: layout.n_q,
                nz: layout.n_z,
                nu: layout.n_u,
                p,
                p_base: pb,
                layout: mm_runtime::Layout::driven(platform_kind(pl.kind), pl.wheels.len(), m.p()),
            },
            q_units: m.q_units(),
            std_values: model.param_values.clone(),
            base_values: model.base_param_values(),
            base_map: (0..pb)
                .flat_map(|i| (0..p).map(move |j| (i, j)))
                .map(|(i, j)| model.base.map[(i, j)])
                .collect(),
            base_columns: model.base.independent.clone(),
            effort_limits: m.effort_limits(),
            velocity_limits: m.velocity_limits(),
            position_limits: m.position_limits(),
            actuator_params: m
                .actuator_params()
                .iter()
                .map(|a| ActuatorParam {
                    u: a.u,
                    term: actuator_term(a.term),
                })
                .collect(),
            platform: PlatformGeometry {
                kind: platform_kind(pl.kind),
                radius: pl.radius,
                track: pl.track,
                velocity_map: std::array::from_fn(|i| {
                    pl.velocity_map.get(i).copied().unwrap_or([0.0; 3])
                }),
                tracked_point: pl.tracked_point.into(),
            },
            all: model.fused_tape(form, &Quantity::EVAL)?,
            control: model.fused_tape(form, &[Quantity::Ya, Quantity::Yte, Quantity::BStar])?,
            tapes,
        })
    }

    /// The forms it evaluates.
    pub fn form(&self) -> Form {
        self.form
    }

    /// The input layout of the tapes: `[q, z, zd, zd_dot, e_z, a, u]`.
    pub fn layout(&self) -> Layout {
        self.tapes.layout()
    }

    /// Number of columns of Y_k in a parameter set.
    pub fn y_cols(&self, set: ParamSet) -> usize {
        self.dims.params(set)
    }

    /// Every quantity of [`Quantity::EVAL`] at the state inputs `[q, z, zd, zd_dot, e_z]`
    /// ([`Layout::len`] values, any dual-number scalar) and standard parameters `a`, with Y_k
    /// in `set`.
    ///
    /// # Panics
    /// On inputs of the wrong length (a programming error).
    pub fn eval<T: DualNum<Primitive = f64>>(
        &self,
        set: ParamSet,
        inputs: &[T],
        a: &[f64],
    ) -> Evaluation<T> {
        let l = self.layout();
        assert_eq!(inputs.len(), l.len(), "wrong number of inputs");
        let mut x = inputs.to_vec();
        x.extend(a[..l.n_p].iter().map(|&v| T::from(v)));
        x.resize(l.len_all(), T::from(0.0));
        let v = self.all.eval(&x);
        let (n, nz, nu) = (l.n_q, l.n_z, l.n_u);
        let mut rest = &v[..];
        let mut take = |len: usize| {
            let (head, tail) = rest.split_at(len);
            rest = tail;
            head.to_vec()
        };
        let (gbar, q_star, c_star, d_star, f_star) = (
            take(n * nz),
            take(nz * nz),
            take(nz * nz),
            take(nz),
            take(nz),
        );
        let (b_star, c_k) = (take(nz * nu), take(nz * nz));
        let full = take(nz * l.n_p);
        let mut y_k = vec![T::from(0.0); nz * self.y_cols(set)];
        self.columns_in(set, &full, nz, &mut y_k);
        Evaluation {
            gbar,
            q_star,
            c_star,
            d_star,
            f_star,
            b_star,
            c_k,
            y_k,
        }
    }

    /// One quantity (row-major) at the full inputs `[q, z, zd, zd_dot, e_z, a, u]` (at least
    /// [`Layout::len_all`] values), any dual-number scalar.
    pub fn eval_quantity<T: DualNum<Primitive = f64>>(&self, q: Quantity, inputs: &[T]) -> Vec<T> {
        self.tapes.eval(q, inputs)
    }

    /// The full input vector of the tapes from groups (symbol offset, values); every other
    /// input is zero.
    fn inputs(&self, parts: &[(usize, &[f64])]) -> Vec<f64> {
        let mut x = vec![0.0; self.layout().len_all()];
        for &(start, v) in parts {
            x[start..start + v.len()].copy_from_slice(v);
        }
        x
    }

    /// The full input vector of a state `[q, z, zd, zd_dot, e_z]` and standard parameters `a`
    /// (empty: zero), with zero torques.
    fn state(&self, [q, z, zd, zd_dot, e_z]: [&[f64]; 5], a: &[f64]) -> Vec<f64> {
        let l = self.layout();
        self.inputs(&[
            (0, q),
            (l.z(), z),
            (l.zd(), zd),
            (l.zd_dot(), zd_dot),
            (l.e_z(), e_z),
            (l.a(), a),
        ])
    }

    /// Every quantity of [`Quantity::EVAL`] at one state in one evaluation, concatenated
    /// row-major into `out`: Gbar (N x NZ), Q*, C*, D*, F*, B* (NZ x NU), C_k, and Y_k (NZ x P)
    /// in `set` (with e_z), for standard parameters `a`. `out` needs
    /// `N NZ + 3 NZ^2 + NZ NU + 2 NZ + NZ P` entries.
    #[allow(clippy::too_many_arguments)]
    pub fn eval_all(
        &self,
        set: ParamSet,
        q: &[f64],
        z: &[f64],
        zd: &[f64],
        zd_dot: &[f64],
        e_z: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) {
        let x = self.state([q, z, zd, zd_dot, e_z], a);
        let v: Vec<f64> = self.all.eval(&x);
        let (nz, p) = (self.dims.nz, self.dims.p);
        let head = v.len() - nz * p;
        out[..head].copy_from_slice(&v[..head]);
        self.columns_in(set, &v[head..], nz, &mut out[head..]);
    }

    /// Copies `rows` rows of a row-major matrix over the standard parameters (`full`) into
    /// `out` in `set`: as they are, or only the base parameters' columns.
    fn columns_in<T: Clone>(&self, set: ParamSet, full: &[T], rows: usize, out: &mut [T]) {
        let p = self.dims.p;
        match set {
            ParamSet::Standard => out[..rows * p].clone_from_slice(&full[..rows * p]),
            ParamSet::Base => {
                let pb = self.base_columns.len();
                for r in 0..rows {
                    for (j, &c) in self.base_columns.iter().enumerate() {
                        out[r * pb + j] = full[r * p + c].clone();
                    }
                }
            }
        }
    }

    /// Evaluates quantity `q` with the input groups `parts` (symbol offset, values); every
    /// other input is zero.
    fn eval_into(&self, q: Quantity, parts: &[(usize, &[f64])], out: &mut [f64]) {
        let x = self.inputs(parts);
        let v: Vec<f64> = self.tapes.eval(q, &x);
        out[..v.len()].copy_from_slice(&v);
    }

    /// Standard parameters from `a` in `set` (base parameters placed at their columns).
    fn standard(&self, set: ParamSet, a: &[f64]) -> Vec<f64> {
        match set {
            ParamSet::Standard => a[..self.dims.p].to_vec(),
            ParamSet::Base => {
                let mut s = vec![0.0; self.dims.p];
                for (j, &c) in self.base_columns.iter().enumerate() {
                    s[c] = a[j];
                }
                s
            }
        }
    }
}

impl RobotModel for Evaluator {
    fn name(&self) -> &str {
        self.names.get(NameKind::Robot)[0]
    }
    fn dims(&self) -> Dims {
        self.dims
    }
    fn q_names(&self) -> &[&str] {
        self.names.get(NameKind::Q)
    }
    fn z_names(&self) -> &[&str] {
        self.names.get(NameKind::Z)
    }
    fn u_names(&self) -> &[&str] {
        self.names.get(NameKind::U)
    }
    fn q_units(&self) -> &[&str] {
        &self.q_units
    }
    fn param_names(&self, set: ParamSet) -> &[&str] {
        match set {
            ParamSet::Standard => self.names.get(NameKind::Standard),
            ParamSet::Base => self.names.get(NameKind::Base),
        }
    }
    fn param_values(&self, set: ParamSet) -> &[f64] {
        match set {
            ParamSet::Standard => &self.std_values,
            ParamSet::Base => &self.base_values,
        }
    }
    fn effort_limits(&self) -> &[f64] {
        &self.effort_limits
    }
    fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }
    fn position_limits(&self) -> &[[f64; 2]] {
        &self.position_limits
    }
    fn actuator_params(&self) -> &[ActuatorParam] {
        &self.actuator_params
    }
    fn base_map(&self) -> &[f64] {
        &self.base_map
    }
    fn platform(&self) -> PlatformGeometry {
        self.platform
    }
    fn gbar(&self, q: &[f64], out: &mut [f64]) {
        self.eval_into(Quantity::Gbar, &[(0, q)], out);
    }
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.layout();
        self.eval_into(Quantity::QStar, &[(0, q), (l.a(), a)], out);
    }
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.layout();
        self.eval_into(Quantity::CStar, &[(0, q), (l.z(), z), (l.a(), a)], out);
    }
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.layout();
        self.eval_into(Quantity::DStar, &[(0, q), (l.a(), a)], out);
    }
    fn f_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.layout();
        self.eval_into(Quantity::FStar, &[(0, q), (l.z(), z), (l.a(), a)], out);
    }
    fn b_star(&self, q: &[f64], out: &mut [f64]) {
        self.eval_into(Quantity::BStar, &[(0, q)], out);
    }
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.layout();
        self.eval_into(Quantity::Ck, &[(0, q), (l.z(), z), (l.a(), a)], out);
    }
    fn y_k(
        &self,
        set: ParamSet,
        zd_dot: &[f64],
        zd: &[f64],
        e_z: &[f64],
        z: &[f64],
        q: &[f64],
        out: &mut [f64],
    ) {
        let (nz, p) = (self.dims.nz, self.dims.p);
        let x = self.state([q, z, zd, zd_dot, e_z], &[]);
        let full: Vec<f64> = self.tapes.eval(Quantity::Yk, &x);
        self.columns_in(set, &full[..nz * p], nz, out);
    }
    fn control_terms(
        &self,
        set: ParamSet,
        q: &[f64],
        z: &[f64],
        zd: &[f64],
        zd_dot: &[f64],
        e_z: &[f64],
        a: &[f64],
        y_a: &mut [f64],
        y_t_e: &mut [f64],
        b_star: &mut [f64],
    ) {
        let x = self.state([q, z, zd, zd_dot, e_z], &self.standard(set, a));
        let v: Vec<f64> = self.control.eval(&x);
        let (nz, p) = (self.dims.nz, self.dims.p);
        y_a[..nz].copy_from_slice(&v[..nz]);
        self.columns_in(set, &v[nz..nz + p], 1, y_t_e);
        b_star[..nz * self.dims.nu].copy_from_slice(&v[nz + p..]);
    }
    fn plant_terms(&self, q: &[f64], z: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]) {
        let l = self.layout();
        self.eval_into(
            Quantity::Zdot,
            &[(0, q), (l.z(), z), (l.a(), a), (l.u(), u)],
            zdot,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An evaluator's names are its own: equal to the model's, and not shared with another
    /// evaluator's (each is freed with its evaluator; nothing is kept for the process).
    #[test]
    fn an_evaluator_owns_its_names() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots/omni_3_0.json");
        let model = crate::load_model(&path).unwrap();
        let e = Evaluator::new(&model, Form::Closed).unwrap();
        assert_eq!(e.name(), model.mechanism.name);
        assert_eq!(e.q_names(), model.mechanism.coords);
        assert_eq!(e.z_names(), model.mechanism.z_names());
        assert_eq!(e.u_names(), model.mechanism.u_names());
        assert_eq!(e.param_names(ParamSet::Standard), model.param_names);
        assert_eq!(e.param_names(ParamSet::Base), model.base_param_names());
        let other = Evaluator::new(&model, Form::Closed).unwrap();
        for (a, b) in e.q_names().iter().zip(other.q_names()) {
            assert!(!std::ptr::eq(a.as_ptr(), b.as_ptr()), "{a} is shared");
        }
    }
}
