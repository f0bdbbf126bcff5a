//! A [`RobotModel`] evaluated at run time from a description, for robots that are not compiled
//! in with `robot_model!` (used by `mm simulate` and `mm sweep`).
//!
//! It evaluates the generator's tapes of the same quantities the emitted code computes
//! ([`mm_codegen::model::FormTapes`]: the closed or recursive form per quantity): slower than
//! emitted code, but without a compilation step.

use mm_codegen::actuation::Term;
use mm_codegen::model::FormTapes;
use mm_codegen::Tape;
use mm_codegen::{Model, Quantity};
use mm_runtime::{ActuatorParam, ActuatorTerm, Dims, ParamSet, PlatformGeometry, RobotModel};

/// The runtime's name of a generator's friction term.
pub fn actuator_term(t: Term) -> ActuatorTerm {
    match t {
        Term::Viscous => ActuatorTerm::Viscous,
        Term::Coulomb => ActuatorTerm::Coulomb,
        Term::Offset => ActuatorTerm::Offset,
        Term::Armature => ActuatorTerm::Armature,
    }
}

fn leak(names: &[String]) -> Vec<&'static str> {
    names
        .iter()
        .map(|s| &*Box::leak(s.clone().into_boxed_str()))
        .collect()
}

/// A model evaluated from the generator's expression DAG.
pub struct EvaluatedModel {
    name: &'static str,
    dims: Dims,
    q_names: Vec<&'static str>,
    z_names: Vec<&'static str>,
    u_names: Vec<&'static str>,
    q_units: Vec<&'static str>,
    std_names: Vec<&'static str>,
    base_names: Vec<&'static str>,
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

impl EvaluatedModel {
    /// Compiles the tapes of a generated model.
    pub fn new(model: &Model) -> EvaluatedModel {
        let m = &model.mechanism;
        let layout = model.layout();
        let p = model.param_names.len();
        let pb = model.base.independent.len();
        let pl = &m.platform;
        EvaluatedModel {
            name: Box::leak(m.name.clone().into_boxed_str()),
            dims: Dims {
                n: layout.n_q,
                nz: layout.n_z,
                nu: layout.n_u,
                p,
                p_base: pb,
                layout: mm_runtime::Layout::driven(
                    platform_kind(m.platform.kind),
                    m.platform.wheels.len(),
                    m.p(),
                ),
            },
            q_names: leak(&m.coords),
            z_names: leak(&m.z_names()),
            u_names: leak(&m.u_names()),
            q_units: m.q_units(),
            std_names: leak(&model.param_names),
            base_names: leak(&model.base_param_names()),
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
            tapes: model.form_tapes(),
            all: model.fused_tape(&Quantity::EVAL),
            control: model.fused_tape(&[Quantity::Ya, Quantity::Yte, Quantity::BStar]),
        }
    }

    /// The full input vector of the tapes: `[q, z, zd, zd_dot, e_z, a, u]` from groups
    /// (symbol offset, values); every other input is zero.
    fn inputs(&self, parts: &[(usize, &[f64])]) -> Vec<f64> {
        let mut x = vec![0.0; self.tapes.layout().len_all()];
        for &(start, v) in parts {
            x[start..start + v.len()].copy_from_slice(v);
        }
        x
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
        let l = self.tapes.layout();
        let x = self.inputs(&[
            (0, q),
            (l.z(), z),
            (l.zd(), zd),
            (l.zd_dot(), zd_dot),
            (l.e_z(), e_z),
            (l.a(), a),
        ]);
        let v: Vec<f64> = self.all.eval(&x);
        let (nz, p) = (self.dims.nz, self.dims.p);
        let head = v.len() - nz * p;
        out[..head].copy_from_slice(&v[..head]);
        self.columns_in(set, &v[head..], nz, &mut out[head..]);
    }

    /// Copies `rows` rows of a row-major matrix over the standard parameters (`full`) into
    /// `out` in `set`: as they are, or only the base parameters' columns.
    fn columns_in(&self, set: ParamSet, full: &[f64], rows: usize, out: &mut [f64]) {
        let p = self.dims.p;
        match set {
            ParamSet::Standard => out[..rows * p].copy_from_slice(&full[..rows * p]),
            ParamSet::Base => {
                let pb = self.base_columns.len();
                for r in 0..rows {
                    for (j, &c) in self.base_columns.iter().enumerate() {
                        out[r * pb + j] = full[r * p + c];
                    }
                }
            }
        }
    }

    /// Evaluates quantity `name` with the input groups `parts` (symbol offset, values); every
    /// other input is zero.
    fn eval(&self, q: Quantity, parts: &[(usize, &[f64])], out: &mut [f64]) {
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

impl RobotModel for EvaluatedModel {
    fn name(&self) -> &str {
        self.name
    }
    fn dims(&self) -> Dims {
        self.dims
    }
    fn q_names(&self) -> &[&str] {
        &self.q_names
    }
    fn z_names(&self) -> &[&str] {
        &self.z_names
    }
    fn u_names(&self) -> &[&str] {
        &self.u_names
    }
    fn q_units(&self) -> &[&str] {
        &self.q_units
    }
    fn param_names(&self, set: ParamSet) -> &[&str] {
        match set {
            ParamSet::Standard => &self.std_names,
            ParamSet::Base => &self.base_names,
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
        self.eval(Quantity::Gbar, &[(0, q)], out);
    }
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(Quantity::QStar, &[(0, q), (l.a(), a)], out);
    }
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(Quantity::CStar, &[(0, q), (l.z(), z), (l.a(), a)], out);
    }
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(Quantity::DStar, &[(0, q), (l.a(), a)], out);
    }
    fn f_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(Quantity::FStar, &[(0, q), (l.z(), z), (l.a(), a)], out);
    }
    fn b_star(&self, q: &[f64], out: &mut [f64]) {
        self.eval(Quantity::BStar, &[(0, q)], out);
    }
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(Quantity::Ck, &[(0, q), (l.z(), z), (l.a(), a)], out);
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
        let l = self.tapes.layout();
        let (nz, p) = (self.dims.nz, self.dims.p);
        let parts = [
            (0, q),
            (l.z(), z),
            (l.zd(), zd),
            (l.zd_dot(), zd_dot),
            (l.e_z(), e_z),
        ];
        let mut full = vec![0.0; nz * p];
        self.eval(Quantity::Yk, &parts, &mut full);
        self.columns_in(set, &full, nz, out);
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
        let l = self.tapes.layout();
        let a_std = self.standard(set, a);
        let parts = [
            (0, q),
            (l.z(), z),
            (l.zd(), zd),
            (l.zd_dot(), zd_dot),
            (l.e_z(), e_z),
            (l.a(), &a_std[..]),
        ];
        let x = self.inputs(&parts);
        let v: Vec<f64> = self.control.eval(&x);
        let (nz, p) = (self.dims.nz, self.dims.p);
        y_a[..nz].copy_from_slice(&v[..nz]);
        self.columns_in(set, &v[nz..nz + p], 1, y_t_e);
        b_star[..nz * self.dims.nu].copy_from_slice(&v[nz + p..]);
    }
    fn plant_terms(&self, q: &[f64], z: &[f64], a: &[f64], u: &[f64], zdot: &mut [f64]) {
        let l = self.tapes.layout();
        self.eval(
            Quantity::Zdot,
            &[(0, q), (l.z(), z), (l.a(), a), (l.u(), u)],
            zdot,
        );
    }
}

/// The runtime's name for a description's platform kind.
pub fn platform_kind(k: mm_codegen::PlatformKind) -> mm_runtime::PlatformKind {
    match k {
        mm_codegen::PlatformKind::Differential => mm_runtime::PlatformKind::Differential,
        mm_codegen::PlatformKind::Omnidirectional => mm_runtime::PlatformKind::Omnidirectional,
        mm_codegen::PlatformKind::Fixed => mm_runtime::PlatformKind::Fixed,
    }
}
