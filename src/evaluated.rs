//! A [`RobotModel`] evaluated at run time from a description, for robots that are not compiled
//! in with `robot_model!` (used by `mm simulate`).
//!
//! Each quantity has its own tape over the generator's expression DAG, so a call evaluates only
//! what it returns. It is slower than emitted code but needs no compilation step.

use mm_codegen::dynamics::Layout;
use mm_codegen::eval::Tape;
use mm_codegen::expr::Id;
use mm_codegen::linear::Lin;
use mm_codegen::Model;
use mm_runtime::{Dims, ParamSet, PlatformGeometry, RobotModel};

/// A quantity linear in the parameters: its tape and, per output entry, (parameter, tape
/// output) pairs.
struct LinTape {
    tape: Tape,
    entries: Vec<Vec<(u32, usize)>>,
}

impl LinTape {
    fn new(model: &Model, q: &[Lin]) -> LinTape {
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
            tape: Tape::new(&model.graph, &roots),
            entries,
        }
    }

    fn eval(&self, inputs: &[f64], a: &[f64], out: &mut [f64]) {
        let v: Vec<f64> = self.tape.eval(inputs);
        for (o, terms) in out.iter_mut().zip(&self.entries) {
            *o = terms.iter().map(|&(p, i)| a[p as usize] * v[i]).sum();
        }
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
    layout: Layout,
    q_names: Vec<&'static str>,
    z_names: Vec<&'static str>,
    q_units: Vec<&'static str>,
    std_names: Vec<&'static str>,
    base_names: Vec<&'static str>,
    std_values: Vec<f64>,
    base_values: Vec<f64>,
    base_map: Vec<f64>,
    platform: PlatformGeometry,
    gbar: Tape,
    b_star: Tape,
    y_std: Tape,
    y_base: Tape,
    q_star: LinTape,
    c_star: LinTape,
    d_star: LinTape,
    c_k: LinTape,
}

impl EvaluatedModel {
    /// Compiles the tapes of a generated model.
    pub fn new(model: &Model) -> EvaluatedModel {
        let m = &model.mechanism;
        let layout = model.layout();
        let p = model.param_names.len();
        let pb = model.base.independent.len();
        let y_base: Vec<Id> = (0..layout.n_z)
            .flat_map(|r| {
                model
                    .base
                    .independent
                    .iter()
                    .map(move |&c| model.y_k[r * p + c])
            })
            .collect();
        let pl = &m.platform;
        EvaluatedModel {
            name: Box::leak(m.name.clone().into_boxed_str()),
            dims: Dims {
                n: layout.n_q,
                nz: layout.n_z,
                p,
                p_base: pb,
            },
            layout,
            q_names: leak(&m.coords),
            z_names: leak(&m.z_names()),
            q_units: m.q_units(),
            std_names: leak(&model.param_names),
            base_names: leak(&model.base_param_names()),
            std_values: model.param_values.clone(),
            base_values: model.base_param_values(),
            base_map: (0..pb)
                .flat_map(|i| (0..p).map(move |j| (i, j)))
                .map(|(i, j)| model.base.map[(i, j)])
                .collect(),
            platform: PlatformGeometry {
                radius: pl.radius,
                track: pl.track,
                velocity_map: [
                    pl.velocity_map[0][0],
                    pl.velocity_map[0][1],
                    pl.velocity_map[1][0],
                    pl.velocity_map[1][1],
                    pl.velocity_map[2][0],
                    pl.velocity_map[2][1],
                ],
                axle_midpoint: pl.axle_midpoint.into(),
            },
            gbar: Tape::new(&model.graph, &model.sym.gbar),
            b_star: Tape::new(&model.graph, &model.sym.b_star),
            y_std: Tape::new(&model.graph, &model.y_k),
            y_base: Tape::new(&model.graph, &y_base),
            q_star: LinTape::new(model, &model.sym.q_star),
            c_star: LinTape::new(model, &model.sym.c_star),
            d_star: LinTape::new(model, &model.sym.d_star),
            c_k: LinTape::new(model, &model.c_k),
        }
    }

    fn inputs(&self, parts: &[(usize, &[f64])]) -> Vec<f64> {
        let mut v = vec![0.0; self.layout.len()];
        for &(start, x) in parts {
            v[start..start + x.len()].copy_from_slice(x);
        }
        v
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
    fn base_map(&self) -> &[f64] {
        &self.base_map
    }
    fn platform(&self) -> PlatformGeometry {
        self.platform
    }
    fn gbar(&self, q: &[f64], out: &mut [f64]) {
        let v: Vec<f64> = self.gbar.eval(&self.inputs(&[(0, q)]));
        out[..v.len()].copy_from_slice(&v);
    }
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        self.q_star.eval(&self.inputs(&[(0, q)]), a, out);
    }
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let x = self.inputs(&[(0, q), (self.layout.z(), z)]);
        self.c_star.eval(&x, a, out);
    }
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        self.d_star.eval(&self.inputs(&[(0, q)]), a, out);
    }
    fn b_star(&self, q: &[f64], out: &mut [f64]) {
        let v: Vec<f64> = self.b_star.eval(&self.inputs(&[(0, q)]));
        out[..v.len()].copy_from_slice(&v);
    }
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {
        let x = self.inputs(&[(0, q), (self.layout.z(), z)]);
        self.c_k.eval(&x, a, out);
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
        let l = self.layout;
        let x = self.inputs(&[
            (0, q),
            (l.z(), z),
            (l.zd(), zd),
            (l.zd_dot(), zd_dot),
            (l.e_z(), e_z),
        ]);
        let tape = match set {
            ParamSet::Standard => &self.y_std,
            ParamSet::Base => &self.y_base,
        };
        let v: Vec<f64> = tape.eval(&x);
        out[..v.len()].copy_from_slice(&v);
    }
}
