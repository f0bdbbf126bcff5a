//! The emitter: Rust for a [`Model`].
//!
//! Each quantity becomes one function over statically sized nalgebra types, with an `_into`
//! form over fixed-size arrays; its body is the quantity's sub-DAG as flat statements
//! (the `body` module). The expressions are the model's chosen [`Forms`](crate::strategy::Forms): the
//! closed form or the recursion, per quantity. The fused functions `step_terms` (every matrix
//! of a control step) and `control_terms` (the product forms Y_k a and Y_k^T e_z) compute
//! several quantities from one body, so that trigonometry and shared subexpressions are
//! computed once. The base-parameter variants select or place columns of the standard ones.
//! The emitted code allocates nothing.
//!
//! The emitted code refers to `::mm_runtime` (for nalgebra, the trigonometry and the
//! `RobotModel` trait); the root path can be changed with [`EmitOptions::runtime`].

mod body;
mod header;
mod trait_impl;

pub use body::CHUNK;

use crate::expr::Id;
use crate::model::Model;
use crate::quantity::Quantity;
use body::{uses_math, FnEmitter, Input};
use std::collections::HashMap;
use std::fmt::Write;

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

/// One emitted quantity: `rows x cols` outputs (row-major) of some input groups.
struct Spec {
    name: &'static str,
    doc: String,
    inputs: Vec<Input>,
    rows: usize,
    cols: usize,
    ids: Vec<Id>,
}

impl Spec {
    /// Writes one statement per output entry, `lvalue(r, c) = ...;`, explicit zeros included,
    /// so that a reused output buffer is overwritten entirely; a symmetric entry whose mirror is
    /// the same expression is copied from it.
    fn write_outputs(
        &self,
        out: &mut String,
        fe: &FnEmitter,
        indent: &str,
        lvalue: &dyn Fn(usize, usize) -> String,
    ) {
        for r in 0..self.rows {
            for c in 0..self.cols {
                let k = r * self.cols + c;
                if self.rows == self.cols && c < r && self.ids[k] == self.ids[c * self.cols + r] {
                    let _ = writeln!(out, "{indent}{} = {};", lvalue(r, c), lvalue(c, r));
                    continue;
                }
                let id = self.ids[k];
                let e = if fe.g.is_zero(id) {
                    "0.0_f64".to_string()
                } else {
                    fe.atom(id)
                };
                let _ = writeln!(out, "{indent}{} = {e};", lvalue(r, c));
            }
        }
    }
}

/// The input groups of a model, by name.
struct Groups {
    groups: HashMap<&'static str, Input>,
}

impl Groups {
    fn new(model: &Model) -> Groups {
        let l = model.layout();
        let mk = |name, first, len| (name, Input { name, first, len });
        Groups {
            groups: [
                mk("q", 0, l.n_q),
                mk("z", l.z(), l.n_z),
                mk("zd", l.zd(), l.n_z),
                mk("zd_dot", l.zd_dot(), l.n_z),
                mk("e_z", l.e_z(), l.n_z),
                mk("a", l.a(), l.n_p),
                mk("u", l.u(), l.n_z),
            ]
            .into_iter()
            .collect(),
        }
    }

    fn pick(&self, names: &[&'static str]) -> Vec<Input> {
        names.iter().map(|n| self.groups[n].clone()).collect()
    }
}

/// The specs of every separately emitted quantity ([`Quantity::EMITTED`]).
fn specs(model: &Model, gr: &Groups) -> Vec<Spec> {
    let l = model.layout();
    Quantity::EMITTED
        .into_iter()
        .map(|q| {
            let (rows, cols) = q.shape_in(l);
            Spec {
                name: q.fn_name(),
                doc: q.doc().to_string(),
                inputs: gr.pick(q.inputs()),
                rows,
                cols,
                ids: model.quantity(q).to_vec(),
            }
        })
        .collect()
}

fn vec_ty(rt: &str, k: usize) -> String {
    format!("{rt}::nalgebra::SVector<f64, {k}>")
}

fn mat_ty(rt: &str, r: usize, c: usize) -> String {
    if c == 1 {
        vec_ty(rt, r)
    } else {
        format!("{rt}::nalgebra::SMatrix<f64, {r}, {c}>")
    }
}

/// Statements computing `roots` for a function with `inputs`, and the chunk helpers.
fn fn_body<'g>(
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

/// One quantity as `name(typed) -> Matrix` and `name_into(arrays, out)`.
fn emit_spec(out: &mut String, helpers: &mut String, model: &Model, sp: &Spec, o: &EmitOptions) {
    let rt = &o.runtime;
    let prefix = format!("__{}_{}", o.type_name.to_lowercase(), sp.name);
    let (fe, code, chunks) = fn_body(model, &sp.inputs, &sp.ids, &prefix, rt);
    helpers.push_str(&chunks);
    let ret = mat_ty(rt, sp.rows, sp.cols);
    let typed: Vec<String> = sp
        .inputs
        .iter()
        .map(|i| format!("{}: &{}", i.name, vec_ty(rt, i.len)))
        .collect();
    let arrays: Vec<String> = sp
        .inputs
        .iter()
        .map(|i| format!("{}: &[f64; {}]", i.name, i.len))
        .collect();
    let pass: Vec<String> = sp
        .inputs
        .iter()
        .map(|i| format!("&{}.data.0[0]", i.name))
        .collect();
    let len = sp.rows * sp.cols;
    let _ = writeln!(out, "    /// {}", sp.doc);
    let _ = writeln!(
        out,
        "    #[inline]\n    pub fn {}({}) -> {ret} {{\n        let mut out = [0.0_f64; {len}];\n        Self::{}_into({}, &mut out);\n        <{ret}>::from_row_slice(&out)\n    }}",
        sp.name,
        typed.join(", "),
        sp.name,
        pass.join(", ")
    );
    let _ = writeln!(out, "    /// {} Row-major output.", sp.doc);
    let _ = writeln!(
        out,
        "    pub fn {}_into({}, out: &mut [f64; {len}]) {{",
        sp.name,
        arrays.join(", ")
    );
    if uses_math(&code) {
        let _ = writeln!(out, "        use {rt}::math::*;");
    }
    for line in code.lines() {
        let _ = writeln!(out, "        {line}");
    }
    sp.write_outputs(out, &fe, "        ", &|r, c| {
        format!("out[{}]", r * sp.cols + c)
    });
    let _ = writeln!(out, "    }}");
}

/// A fused function: several quantities from one body, into the fields of a runtime struct.
struct Fused<'s> {
    name: &'static str,
    doc: &'static str,
    inputs: Vec<Input>,
    /// The struct, with its generic arguments.
    ty: String,
    /// (field, spec) pairs.
    parts: Vec<(&'static str, &'s Spec)>,
}

fn emit_fused(out: &mut String, helpers: &mut String, model: &Model, f: &Fused, o: &EmitOptions) {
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

/// The base-parameter variants, from the standard functions: Y_base = Y_std[:, BASE_COLUMNS],
/// and Y_base a_base = Y_std a with a_base placed at BASE_COLUMNS.
fn emit_base_variants(out: &mut String, model: &Model, rt: &str) {
    let l = model.layout();
    let (n, nz, p) = (l.n_q, l.n_z, l.n_p);
    let pb = model.base.independent.len();
    let v = |k| vec_ty(rt, k);
    let _ = writeln!(
        out,
        r#"    /// Y_k in the base parameters: Y_k_base (K a) = Y_k a (the columns [`Self::BASE_COLUMNS`] of Y_k).
    #[inline]
    pub fn y_k_base(zd_dot: &{vz}, zd: &{vz}, e_z: &{vz}, z: &{vz}, q: &{vq}) -> {rt}::nalgebra::SMatrix<f64, {nz}, {pb}> {{
        let mut out = [0.0_f64; {nzpb}];
        Self::y_k_base_into(&zd_dot.data.0[0], &zd.data.0[0], &e_z.data.0[0], &z.data.0[0], &q.data.0[0], &mut out);
        <{rt}::nalgebra::SMatrix<f64, {nz}, {pb}>>::from_row_slice(&out)
    }}
    /// Y_k in the base parameters, row-major (see [`Self::y_k_base`]).
    pub fn y_k_base_into(zd_dot: &[f64; {nz}], zd: &[f64; {nz}], e_z: &[f64; {nz}], z: &[f64; {nz}], q: &[f64; {n}], out: &mut [f64; {nzpb}]) {{
        let mut full = [0.0_f64; {nzp}];
        Self::y_k_into(zd_dot, zd, e_z, z, q, &mut full);
        for r in 0..{nz} {{
            for (j, &c) in Self::BASE_COLUMNS.iter().enumerate() {{
                out[r * {pb} + j] = full[r * {p} + c];
            }}
        }}
    }}
    /// Every model term of one adaptive control step with the regressor in the base parameters
    /// (`a` holds the standard parameters of Q*, C*, D*): [`Self::step_terms`] with Y_k's columns
    /// [`Self::BASE_COLUMNS`].
    #[inline]
    pub fn step_terms_base(q: &{vq}, z: &{vz}, zd: &{vz}, zd_dot: &{vz}, e_z: &{vz}, a: &{vp}) -> {rt}::StepTerms<{n}, {nz}, {pb}> {{
        let mut out = <{rt}::StepTerms<{n}, {nz}, {pb}>>::default();
        Self::step_terms_base_into(&q.data.0[0], &z.data.0[0], &zd.data.0[0], &zd_dot.data.0[0], &e_z.data.0[0], &a.data.0[0], &mut out);
        out
    }}
    /// [`Self::step_terms_base`] over fixed-size arrays.
    pub fn step_terms_base_into(q: &[f64; {n}], z: &[f64; {nz}], zd: &[f64; {nz}], zd_dot: &[f64; {nz}], e_z: &[f64; {nz}], a: &[f64; {p}], out: &mut {rt}::StepTerms<{n}, {nz}, {pb}>) {{
        let mut full = <{rt}::StepTerms<{n}, {nz}, {p}>>::default();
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
    pub fn control_terms_base(q: &{vq}, z: &{vz}, zd: &{vz}, zd_dot: &{vz}, e_z: &{vz}, a_base: &{vpb}) -> {rt}::ControlTerms<{nz}, {pb}> {{
        let mut out = <{rt}::ControlTerms<{nz}, {pb}>>::default();
        Self::control_terms_base_into(&q.data.0[0], &z.data.0[0], &zd.data.0[0], &zd_dot.data.0[0], &e_z.data.0[0], &a_base.data.0[0], &mut out);
        out
    }}
    /// [`Self::control_terms_base`] over fixed-size arrays.
    pub fn control_terms_base_into(q: &[f64; {n}], z: &[f64; {nz}], zd: &[f64; {nz}], zd_dot: &[f64; {nz}], e_z: &[f64; {nz}], a_base: &[f64; {pb}], out: &mut {rt}::ControlTerms<{nz}, {pb}>) {{
        let mut a = [0.0_f64; {p}];
        for (j, &c) in Self::BASE_COLUMNS.iter().enumerate() {{
            a[c] = a_base[j];
        }}
        let mut full = <{rt}::ControlTerms<{nz}, {p}>>::default();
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
        nzpb = nz * pb,
        nzp = nz * p,
    );
}

/// The emitted Rust source of a model.
pub fn emit(model: &Model, opts: &EmitOptions) -> String {
    let gr = Groups::new(model);
    let specs = specs(model, &gr);
    let l = model.layout();
    let (n, nz, p) = (l.n_q, l.n_z, l.n_p);
    let pb = model.base.independent.len();
    let rt = &opts.runtime;
    let mut out = header::header(model, opts);
    let mut helpers = String::new();
    for sp in &specs {
        emit_spec(&mut out, &mut helpers, model, sp, opts);
    }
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
        ty: format!("{rt}::StepTerms<{n}, {nz}, {p}>"),
        parts: step_parts.iter().map(|s| (s.name, s)).collect(),
    };
    emit_fused(&mut out, &mut helpers, model, &step, opts);
    let control = Fused {
        name: "control_terms",
        doc: "The product forms of one adaptive control step (Theorem 1), without forming a matrix of NZ x P: y_a = Y_k(zd_dot, zd, e_z, z, q) a_hat = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z, y_t_e = Y_k^T e_z (the adaptation law (13) is -Gamma^-1 y_t_e) in the standard parameters, and B*(q).",
        inputs: gr.pick(&["q", "z", "zd", "zd_dot", "e_z", "a"]),
        ty: format!("{rt}::ControlTerms<{nz}, {p}>"),
        parts: control_parts.iter().map(|s| (s.name, s)).collect(),
    };
    emit_fused(&mut out, &mut helpers, model, &control, opts);
    emit_base_variants(&mut out, model, rt);
    let _ = writeln!(out, "}}\n");
    out.push_str(&helpers);
    out.push_str(&trait_impl::trait_impl(
        n,
        nz,
        model.mechanism.p(),
        p,
        pb,
        &opts.type_name,
        rt,
    ));
    out
}
