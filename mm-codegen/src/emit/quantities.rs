//! The separately emitted quantities: one function per quantity of [`Quantity::EMITTED`], in a
//! typed form over nalgebra vectors and an `_into` form over fixed-size arrays.

use super::body::{uses_math, FnEmitter, Input};
use super::{fn_body, mat_ty, vec_ty, EmitOptions};
use crate::expr::Id;
use crate::model::Model;
use crate::quantity::Quantity;
use std::collections::HashMap;
use std::fmt::Write;

/// One emitted quantity: `rows x cols` outputs (row-major) of some input groups.
pub(super) struct Spec {
    pub(super) name: &'static str,
    pub(super) doc: String,
    pub(super) inputs: Vec<Input>,
    pub(super) rows: usize,
    pub(super) cols: usize,
    pub(super) ids: Vec<Id>,
}

impl Spec {
    /// Writes one statement per output entry, `lvalue(r, c) = ...;`, explicit zeros included,
    /// so that a reused output buffer is overwritten entirely; a symmetric entry whose mirror is
    /// the same expression is copied from it.
    pub(super) fn write_outputs(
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
pub(super) struct Groups {
    groups: HashMap<&'static str, Input>,
}

impl Groups {
    pub(super) fn new(model: &Model) -> Groups {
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
                mk("u", l.u(), l.n_u),
            ]
            .into_iter()
            .collect(),
        }
    }

    pub(super) fn pick(&self, names: &[&'static str]) -> Vec<Input> {
        names.iter().map(|n| self.groups[n].clone()).collect()
    }
}

/// The specs of every separately emitted quantity ([`Quantity::EMITTED`]).
pub(super) fn specs(model: &Model, gr: &Groups) -> Vec<Spec> {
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

/// Y_k in the base parameters as a quantity of its own, `y_k_base`: the columns
/// `model.base.independent` of Y_k's spec, so that its body computes only what those columns
/// need (Y_k's other columns are the base parameters' dependent ones).
pub(super) fn base_columns(model: &Model, specs: &[Spec]) -> Spec {
    let yk = specs
        .iter()
        .find(|s| s.name == Quantity::Yk.fn_name())
        .expect("Y_k is emitted");
    let cols = &model.base.independent;
    Spec {
        name: "y_k_base",
        doc: concat!(
            "Y_k in the base parameters: the columns [`Self::BASE_COLUMNS`] of ",
            "Y_k(zd_dot, zd, e_z, z, q), computed on their own.",
        )
        .to_string(),
        inputs: yk.inputs.clone(),
        rows: yk.rows,
        cols: cols.len(),
        ids: (0..yk.rows)
            .flat_map(|r| cols.iter().map(move |&c| yk.ids[r * yk.cols + c]))
            .collect(),
    }
}

/// One quantity as `name(typed) -> Matrix` and `name_into(arrays, out)`.
pub(super) fn emit_spec(
    out: &mut String,
    helpers: &mut String,
    model: &Model,
    sp: &Spec,
    o: &EmitOptions,
) {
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
