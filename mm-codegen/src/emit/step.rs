//! The fused functions (`step_terms`, `control_terms`: several quantities from one body) and the
//! base-parameter variants built on them.

use super::body::{uses_math, Input};
use super::quantities::Spec;
use super::{fn_body, vec_ty, EmitOptions};
use crate::expr::Id;
use crate::model::Model;
use std::fmt::Write;

/// A fused function: several quantities from one body, into the fields of a runtime struct.
pub(super) struct Fused<'s> {
    pub(super) name: &'static str,
    pub(super) doc: &'static str,
    pub(super) inputs: Vec<Input>,
    /// The struct, with its generic arguments.
    pub(super) ty: String,
    /// (field, spec) pairs.
    pub(super) parts: Vec<(&'static str, &'s Spec)>,
}

pub(super) fn emit_fused(
    out: &mut String,
    helpers: &mut String,
    model: &Model,
    f: &Fused,
    o: &EmitOptions,
) {
    let rt = &o.runtime;
    let roots: Vec<Id> = f.parts.iter().flat_map(|(_, s)| s.ids.clone()).collect();
    let prefix = format!("__{}_{}", o.type_name.to_lowercase(), f.name);
    let (fe, code, chunks) = fn_body(model, &f.inputs, &roots, &prefix, rt);
    helpers.push_str(&chunks);
    let typed: Vec<String> = f
        .inputs
        .iter()
        .map(|i| format!("{}: &{}", i.name, vec_ty(rt, i.len)))
        .collect();
    let arrays: Vec<String> = f
        .inputs
        .iter()
        .map(|i| format!("{}: &[f64; {}]", i.name, i.len))
        .collect();
    let pass: Vec<String> = f
        .inputs
        .iter()
        .map(|i| format!("&{}.data.0[0]", i.name))
        .collect();
    let _ = writeln!(
        out,
        "    /// {}\n    #[inline]\n    pub fn {}({}) -> {} {{\n        let mut out = <{}>::default();\n        Self::{}_into({}, &mut out);\n        out\n    }}",
        f.doc,
        f.name,
        typed.join(", "),
        f.ty,
        f.ty,
        f.name,
        pass.join(", ")
    );
    let _ = writeln!(
        out,
        "    /// {} Over fixed-size arrays (see [`Self::{}`]).\n    pub fn {}_into({}, out: &mut {}) {{",
        f.doc,
        f.name,
        f.name,
        arrays.join(", "),
        f.ty
    );
    if uses_math(&code) {
        let _ = writeln!(out, "        use {rt}::math::*;");
    }
    for line in code.lines() {
        let _ = writeln!(out, "        {line}");
    }
    for (field, sp) in &f.parts {
        sp.write_outputs(out, &fe, "        ", &|r, c| {
            format!("out.{field}.data.0[{c}][{r}]")
        });
    }
    let _ = writeln!(out, "    }}");
}

/// The base-parameter variants of the fused functions, from the standard ones: Y_base =
/// Y_std[:, BASE_COLUMNS], and Y_base a_base = Y_std a with a_base placed at BASE_COLUMNS
/// (`y_k_base` itself is emitted as a quantity: `quantities::base_columns`).
pub(super) fn emit_base_variants(out: &mut String, model: &Model, rt: &str) {
    let l = model.layout();
    let (n, nz, nu, p) = (l.n_q, l.n_z, l.n_u, l.n_p);
    let pb = model.base.independent.len();
    let v = |k| vec_ty(rt, k);
    let _ = writeln!(
        out,
        r#"    /// Every model term of one adaptive control step with the regressor in the base parameters
    /// (`a` holds the standard parameters of Q*, C*, D*): [`Self::step_terms`] with Y_k's columns
    /// [`Self::BASE_COLUMNS`].
    #[inline]
    pub fn step_terms_base(q: &{vq}, z: &{vz}, zd: &{vz}, zd_dot: &{vz}, e_z: &{vz}, a: &{vp}) -> {rt}::StepTerms<{n}, {nz}, {nu}, {pb}> {{
        let mut out = <{rt}::StepTerms<{n}, {nz}, {nu}, {pb}>>::default();
        Self::step_terms_base_into(&q.data.0[0], &z.data.0[0], &zd.data.0[0], &zd_dot.data.0[0], &e_z.data.0[0], &a.data.0[0], &mut out);
        out
    }}
    /// [`Self::step_terms_base`] over fixed-size arrays.
    pub fn step_terms_base_into(q: &[f64; {n}], z: &[f64; {nz}], zd: &[f64; {nz}], zd_dot: &[f64; {nz}], e_z: &[f64; {nz}], a: &[f64; {p}], out: &mut {rt}::StepTerms<{n}, {nz}, {nu}, {pb}>) {{
        let mut full = <{rt}::StepTerms<{n}, {nz}, {nu}, {p}>>::default();
        Self::step_terms_into(q, z, zd, zd_dot, e_z, a, &mut full);
        out.gbar = full.gbar;
        out.q_star = full.q_star;
        out.c_star = full.c_star;
        out.d_star = full.d_star;
        out.f_star = full.f_star;
        out.b_star = full.b_star;
        for (j, &c) in Self::BASE_COLUMNS.iter().enumerate() {{
            out.y_k.set_column(j, &full.y_k.column(c));
        }}
    }}
    /// The product forms of one adaptive control step in the base parameters: Y_k_base a_base
    /// (= Y_k a with a_base placed at [`Self::BASE_COLUMNS`]), Y_k_base^T e_z and B*.
    #[inline]
    pub fn control_terms_base(q: &{vq}, z: &{vz}, zd: &{vz}, zd_dot: &{vz}, e_z: &{vz}, a_base: &{vpb}) -> {rt}::ControlTerms<{nz}, {nu}, {pb}> {{
        let mut out = <{rt}::ControlTerms<{nz}, {nu}, {pb}>>::default();
        Self::control_terms_base_into(&q.data.0[0], &z.data.0[0], &zd.data.0[0], &zd_dot.data.0[0], &e_z.data.0[0], &a_base.data.0[0], &mut out);
        out
    }}
    /// [`Self::control_terms_base`] over fixed-size arrays.
    pub fn control_terms_base_into(q: &[f64; {n}], z: &[f64; {nz}], zd: &[f64; {nz}], zd_dot: &[f64; {nz}], e_z: &[f64; {nz}], a_base: &[f64; {pb}], out: &mut {rt}::ControlTerms<{nz}, {nu}, {pb}>) {{
        let mut a = [0.0_f64; {p}];
        for (j, &c) in Self::BASE_COLUMNS.iter().enumerate() {{
            a[c] = a_base[j];
        }}
        let mut full = <{rt}::ControlTerms<{nz}, {nu}, {p}>>::default();
        Self::control_terms_into(q, z, zd, zd_dot, e_z, &a, &mut full);
        out.y_a = full.y_a;
        out.b_star = full.b_star;
        for (j, &c) in Self::BASE_COLUMNS.iter().enumerate() {{
            out.y_t_e[j] = full.y_t_e[c];
        }}
    }}"#,
        vz = v(nz),
        vq = v(n),
        vp = v(p),
        vpb = v(pb),
        nu = nu,
    );
}
