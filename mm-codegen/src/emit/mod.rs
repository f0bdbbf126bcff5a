//! The emitter: Rust for a [`Model`].
//!
//! Each quantity becomes one function over statically sized nalgebra types, with an `_into`
//! form over fixed-size arrays; its body is the quantity's sub-DAG as flat statements
//! (the `body` module). The expressions are the model's chosen forms: the
//! closed form or the recursion, per quantity. The fused functions `step_terms` (every matrix
//! of a control step) and `control_terms` (the product forms Y_k a and Y_k^T e_z) compute
//! several quantities from one body, so that trigonometry and shared subexpressions are
//! computed once. The base-parameter variants select or place columns of the standard ones.
//! The emitted code allocates nothing.
//!
//! The emitted code refers to `::mm_runtime` (for nalgebra, the trigonometry and the
//! `RobotModel` trait); the root path can be changed with [`EmitOptions::runtime`].
//!
//! Modules: `header` (the type, its documentation and constants), `body` (function bodies),
//! `quantities` (one function per quantity), `step` (the fused functions and the base-parameter
//! variants), `trait_impl` (the `RobotModel` implementation).

mod body;
mod header;
mod quantities;
mod step;
mod trait_impl;

pub use body::CHUNK;

use crate::expr::Id;
use crate::model::Model;
use crate::quantity::Quantity;
use body::{FnEmitter, Input};
use quantities::{emit_spec, specs, Groups, Spec};
use std::collections::HashMap;
use std::fmt::Write;
use step::{emit_base_variants, emit_fused, Fused};

/// Options of the emitter.
#[derive(Clone, Debug)]
pub struct EmitOptions {
    /// Name of the model type.
    pub type_name: String,
    /// Path of the runtime crate in the emitted code.
    pub runtime: String,
    /// Description of the source, for the doc comment (a path and a hash).
    pub source: String,
}

/// The default type name of a robot: `rtr_2_0` -> `Rtr20`.
pub fn type_name_for(robot: &str) -> String {
    let mut s = String::new();
    for part in robot.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut cs = part.chars();
        if let Some(f) = cs.next() {
            s.push(f.to_ascii_uppercase());
            s.extend(cs);
        }
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "Robot");
    }
    s
}

/// A literal that may be infinite (limits).
fn lit_or_inf(x: f64) -> String {
    if x == f64::INFINITY {
        "f64::INFINITY".into()
    } else if x == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        lit(x)
    }
}

fn lit(x: f64) -> String {
    if x.is_finite() {
        let s = format!("{x:?}");
        if x < 0.0 {
            format!("({s}_f64)")
        } else {
            format!("{s}_f64")
        }
    } else {
        // Never produced by a validated description; keep the code compiling regardless.
        "0.0_f64".to_string()
    }
}

pub(super) fn vec_ty(rt: &str, k: usize) -> String {
    format!("{rt}::nalgebra::SVector<f64, {k}>")
}

pub(super) fn mat_ty(rt: &str, r: usize, c: usize) -> String {
    if c == 1 {
        vec_ty(rt, r)
    } else {
        format!("{rt}::nalgebra::SMatrix<f64, {r}, {c}>")
    }
}

/// Statements computing `roots` for a function with `inputs`, and the chunk helpers.
pub(super) fn fn_body<'g>(
    model: &'g Model,
    inputs: &[Input],
    roots: &[Id],
    prefix: &str,
    rt: &str,
) -> (FnEmitter<'g>, String, String) {
    let mut fe = FnEmitter {
        g: &model.graph,
        inputs: inputs.to_vec(),
        names: HashMap::new(),
    };
    let sig = inputs
        .iter()
        .map(|i| format!("{}: &[f64; {}]", i.name, i.len))
        .collect::<Vec<_>>()
        .join(", ");
    let call = inputs.iter().map(|i| i.name).collect::<Vec<_>>().join(", ");
    let b = fe.body(roots, prefix, &sig, &call, rt);
    (fe, b.code, b.chunks)
}

/// The emitted Rust source of a model.
pub fn emit(model: &Model, opts: &EmitOptions) -> String {
    let gr = Groups::new(model);
    let specs = specs(model, &gr);
    let l = model.layout();
    let (n, nz, nu, p) = (l.n_q, l.n_z, l.n_u, l.n_p);
    let pb = model.base.independent.len();
    let rt = &opts.runtime;
    let mut out = header::header(model, opts);
    let mut helpers = String::new();
    for sp in &specs {
        emit_spec(&mut out, &mut helpers, model, sp, opts);
    }
    emit_spec(
        &mut out,
        &mut helpers,
        model,
        &quantities::base_columns(model, &specs),
        opts,
    );
    // The parts of the fused functions: a field of the runtime struct per quantity, named as
    // the quantity's function.
    let part = |q: Quantity| -> Spec {
        let (rows, cols) = q.shape_in(l);
        Spec {
            name: q.fn_name(),
            doc: String::new(),
            inputs: Vec::new(),
            rows,
            cols,
            ids: model.quantity(q).to_vec(),
        }
    };
    let parts = |qs: &[Quantity]| -> Vec<Spec> { qs.iter().map(|&q| part(q)).collect() };
    let step_parts = parts(&[
        Quantity::Gbar,
        Quantity::QStar,
        Quantity::CStar,
        Quantity::DStar,
        Quantity::FStar,
        Quantity::BStar,
        Quantity::Yk,
    ]);
    let control_parts = parts(&[Quantity::Ya, Quantity::Yte, Quantity::BStar]);
    let step = Fused {
        name: "step_terms",
        doc: "Every model term of one adaptive control step in one evaluation, the regressor in the standard parameters: Gbar(q), Q*(q, a), C*(q, z, a), D*(q, a), F*(q, z, a), B*(q) and Y_k(zd_dot, zd, e_z, z, q) (model (6)-(7), section 2.2). Equal to the separate functions; faster, because trigonometry and subexpressions shared by the quantities are computed once.",
        inputs: gr.pick(&["q", "z", "zd", "zd_dot", "e_z", "a"]),
        ty: format!("{rt}::StepTerms<{n}, {nz}, {nu}, {p}>"),
        parts: step_parts.iter().map(|s| (s.name, s)).collect(),
    };
    emit_fused(&mut out, &mut helpers, model, &step, opts);
    let control = Fused {
        name: "control_terms",
        doc: "The product forms of one adaptive control step (Theorem 1), without forming a matrix of NZ x P: y_a = Y_k(zd_dot, zd, e_z, z, q) a_hat = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z, y_t_e = Y_k^T e_z (the adaptation law (13) is -Gamma^-1 y_t_e) in the standard parameters, and B*(q).",
        inputs: gr.pick(&["q", "z", "zd", "zd_dot", "e_z", "a"]),
        ty: format!("{rt}::ControlTerms<{nz}, {nu}, {p}>"),
        parts: control_parts.iter().map(|s| (s.name, s)).collect(),
    };
    emit_fused(&mut out, &mut helpers, model, &control, opts);
    emit_base_variants(&mut out, model, rt);
    let _ = writeln!(out, "}}\n");
    out.push_str(&helpers);
    let mech = &model.mechanism;
    let layout = if mech.platform.kind == crate::description::PlatformKind::Differential {
        format!("{rt}::Layout::differential({})", mech.p())
    } else {
        format!(
            "{rt}::Layout {{ pose: {}, wheels: {}, wheel_angles: {}, arm: {} }}",
            mech.pose_len(),
            mech.m(),
            mech.platform.wheels.len(),
            mech.p()
        )
    };
    out.push_str(&trait_impl::trait_impl(
        (n, nz, nu),
        &layout,
        p,
        pb,
        &opts.type_name,
        rt,
    ));
    out
}
