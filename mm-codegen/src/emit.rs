//! The emitter: closed-form Rust for a [`Model`].
//!
//! Each quantity becomes one function over statically sized nalgebra types. Its body is the
//! quantity's sub-DAG walked in arena (topological) order as flat `let` statements with typed
//! float literals; shared nodes are computed once (common-subexpression elimination by
//! construction); `sin` and `cos` of one argument share one `sin_cos` call. A quantity with more
//! than [`CHUNK`] statements is split into `#[inline(never)]` chunk functions that fill a scratch
//! array, so rustc never sees one huge function. The emitted code allocates nothing and has no
//! panicking operation (array indices are constants into fixed-size arrays).
//!
//! The emitted code refers to `::mm_runtime` (for nalgebra, the trigonometry and the
//! `RobotModel` trait); the root path can be changed with [`EmitOptions::runtime`].

use crate::expr::{Graph, Id, Node};
use crate::linear::Lin;
use crate::model::Model;
use std::collections::HashMap;
use std::fmt::Write;

/// Largest number of statements in one emitted function before it is split into chunks.
pub const CHUNK: usize = 1500;

/// Largest number of expression nodes of a fused `step_terms` body. Above it (large models such
/// as a 7-DoF arm on a platform) `step_terms` calls the separate functions instead: fusing saves
/// little run time there and would add tens of thousands of statements to compile.
pub const FUSE_LIMIT: usize = 20_000;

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

/// One input group of a function: its name and the first symbol index.
#[derive(Clone)]
struct Input {
    name: &'static str,
    first: usize,
    len: usize,
}

/// Emits the statements that compute `roots`, returning the code and an expression string for
/// each root.
struct Body {
    code: String,
    chunks: String,
}

/// One emitted quantity: a set of (row, col, expression) outputs.
struct Spec<'s> {
    name: &'static str,
    doc: &'static str,
    inputs: Vec<Input>,
    with_params: bool,
    rows: usize,
    cols: usize,
    /// Either plain expressions or parameter-linear ones.
    plain: Option<&'s [Id]>,
    lin: Option<&'s [Lin]>,
}

impl Spec<'_> {
    /// The expression nodes the outputs read.
    fn roots(&self) -> Vec<Id> {
        let mut roots: Vec<Id> = self.plain.unwrap_or(&[]).to_vec();
        if let Some(lin) = self.lin {
            roots.extend(lin.iter().flat_map(|x| x.ids()));
        }
        roots
    }

    /// Writes one statement per output entry (row-major index `k`), `lvalue(r, c) = ...;`,
    /// explicit zeros included, so that a reused output buffer is overwritten entirely.
    fn write_outputs(
        &self,
        out: &mut String,
        fe: &FnEmitter,
        indent: &str,
        lvalue: &dyn Fn(usize, usize) -> String,
    ) {
        let entry = |k: usize| -> Option<String> {
            if let Some(lin) = self.lin {
                let terms = &lin[k].0;
                if terms.is_empty() {
                    return None;
                }
                Some(
                    terms
                        .iter()
                        .map(|&(pi, id)| format!("a[{pi}] * {}", fe.atom(id)))
                        .collect::<Vec<_>>()
                        .join(" + "),
                )
            } else {
                let id = self.plain.expect("a plain quantity")[k];
                if fe.g.is_zero(id) {
                    None
                } else {
                    Some(fe.atom(id))
                }
            }
        };
        let symmetric = self.name == "q_star";
        for r in 0..self.rows {
            for c in 0..self.cols {
                let k = r * self.cols + c;
                let mirrored = c * self.cols + r;
                if symmetric && c < r && self.lin.is_some_and(|l| l[k] == l[mirrored]) {
                    let _ = writeln!(out, "{indent}{} = {};", lvalue(r, c), lvalue(c, r));
                    continue;
                }
                let e = entry(k).unwrap_or_else(|| "0.0_f64".to_string());
                let _ = writeln!(out, "{indent}{} = {e};", lvalue(r, c));
            }
        }
    }
}

struct FnEmitter<'a> {
    g: &'a Graph,
    inputs: Vec<Input>,
    names: HashMap<Id, String>,
}

impl<'a> FnEmitter<'a> {
    fn sym_name(&self, s: u32) -> String {
        let s = s as usize;
        for inp in &self.inputs {
            if s >= inp.first && s < inp.first + inp.len {
                return format!("{}[{}]", inp.name, s - inp.first);
            }
        }
        unreachable!("symbol {s} is not an input of this function")
    }

    fn atom(&self, id: Id) -> String {
        match self.g.node(id) {
            Node::Num(b) => lit(f64::from_bits(*b)),
            Node::Sym(s) => self.sym_name(*s),
            _ => self.names[&id].clone(),
        }
    }

    fn rhs(&self, id: Id, sincos: &HashMap<Id, (Id, Id)>) -> Option<String> {
        Some(match self.g.node(id) {
            Node::Num(_) | Node::Sym(_) => return None,
            Node::Sin(a) | Node::Cos(a) => {
                if sincos.contains_key(a) {
                    return None;
                }
                let f = if matches!(self.g.node(id), Node::Sin(_)) {
                    "sin"
                } else {
                    "cos"
                };
                format!("{f}({})", self.atom(*a))
            }
            Node::Pow(b, e) => {
                let b = self.atom(*b);
                let n = e.unsigned_abs() as usize;
                let prod = if n <= 4 {
                    vec![b.as_str(); n].join(" * ")
                } else {
                    format!("powi({b}, {n})")
                };
                if *e < 0 {
                    format!("1.0_f64 / ({prod})")
                } else {
                    prod
                }
            }
            Node::Mul(fs) => fs
                .iter()
                .map(|&f| self.atom(f))
                .collect::<Vec<_>>()
                .join(" * "),
            Node::Add(k, ts) => {
                let mut s = String::new();
                for (i, &(t, c)) in ts.iter().enumerate() {
                    let c = f64::from_bits(c);
                    let a = self.atom(t);
                    let (neg, mag) = (c < 0.0, c.abs());
                    if i == 0 {
                        if neg {
                            s.push('-');
                        }
                    } else {
                        s.push_str(if neg { " - " } else { " + " });
                    }
                    if mag == 1.0 {
                        s.push_str(&a);
                    } else {
                        let _ = write!(s, "{} * {a}", lit(mag));
                    }
                }
                let k = f64::from_bits(*k);
                if k != 0.0 {
                    let _ = write!(s, " {} {}", if k < 0.0 { "-" } else { "+" }, lit(k.abs()));
                }
                s
            }
        })
    }

    /// Statements computing every non-atomic node reachable from `roots`.
    fn body(
        &mut self,
        roots: &[Id],
        chunk_prefix: &str,
        signature_args: &str,
        call_args: &str,
        runtime: &str,
    ) -> Body {
        let order = self.g.reachable(roots);
        // sin/cos pairs of one argument share a sin_cos call.
        let mut has_sin: HashMap<Id, Id> = HashMap::new();
        let mut has_cos: HashMap<Id, Id> = HashMap::new();
        for &id in &order {
            match self.g.node(id) {
                Node::Sin(a) => {
                    has_sin.insert(*a, id);
                }
                Node::Cos(a) => {
                    has_cos.insert(*a, id);
                }
                _ => {}
            }
        }
        let sincos: HashMap<Id, (Id, Id)> = has_sin
            .iter()
            .filter_map(|(a, &s)| has_cos.get(a).map(|&c| (*a, (s, c))))
            .collect();
        // Statement units in topological order: one node, or a sin/cos pair sharing sin_cos.
        enum Unit {
            One(Id),
            Pair(Id, Id, Id),
        }
        let mut units: Vec<Unit> = Vec::new();
        let mut emitted_pairs: std::collections::HashSet<Id> = Default::default();
        for &id in &order {
            match self.g.node(id) {
                Node::Num(_) | Node::Sym(_) => {}
                Node::Sin(a) | Node::Cos(a) if sincos.contains_key(a) => {
                    if emitted_pairs.insert(*a) {
                        let (s, c) = sincos[a];
                        units.push(Unit::Pair(*a, s, c));
                    }
                }
                _ => units.push(Unit::One(id)),
            }
        }
        let chunked = units.len() > CHUNK;
        // In chunked mode, a value lives in the scratch array `t` only when a later chunk or the
        // caller reads it; every other value is a local of its chunk.
        let mut exported: std::collections::HashSet<Id> = Default::default();
        if chunked {
            let mut chunk_of: HashMap<Id, usize> = HashMap::new();
            for (i, u) in units.iter().enumerate() {
                match u {
                    Unit::One(id) => {
                        chunk_of.insert(*id, i / CHUNK);
                    }
                    Unit::Pair(_, s, c) => {
                        chunk_of.insert(*s, i / CHUNK);
                        chunk_of.insert(*c, i / CHUNK);
                    }
                }
            }
            for (i, u) in units.iter().enumerate() {
                let operands: Vec<Id> = match u {
                    Unit::Pair(a, _, _) => vec![*a],
                    Unit::One(id) => match self.g.node(*id) {
                        Node::Num(_) | Node::Sym(_) => vec![],
                        Node::Sin(a) | Node::Cos(a) | Node::Pow(a, _) => vec![*a],
                        Node::Mul(fs) => fs.to_vec(),
                        Node::Add(_, ts) => ts.iter().map(|&(t, _)| t).collect(),
                    },
                };
                for o in operands {
                    if chunk_of.get(&o).is_some_and(|&k| k < i / CHUNK) {
                        exported.insert(o);
                    }
                }
            }
            exported.extend(roots.iter().copied().filter(|r| chunk_of.contains_key(r)));
        }
        let mut slot = 0usize;
        for &id in &order {
            if matches!(self.g.node(id), Node::Num(_) | Node::Sym(_)) {
                continue;
            }
            let name = if exported.contains(&id) {
                slot += 1;
                format!("t[{}]", slot - 1)
            } else {
                format!("t{}", id.0)
            };
            self.names.insert(id, name);
        }
        let mut stmts: Vec<String> = Vec::with_capacity(units.len());
        for u in &units {
            match *u {
                Unit::Pair(a, s, c) => {
                    let arg = self.atom(a);
                    let (ls, lc) = (format!("t{}", s.0), format!("t{}", c.0));
                    let mut st = format!("let ({ls}, {lc}) = sin_cos({arg});");
                    for (id, local) in [(s, &ls), (c, &lc)] {
                        if exported.contains(&id) {
                            let _ = write!(st, " {} = {local};", self.names[&id]);
                        }
                    }
                    stmts.push(st);
                }
                Unit::One(id) => {
                    if let Some(rhs) = self.rhs(id, &sincos) {
                        let name = &self.names[&id];
                        if exported.contains(&id) {
                            stmts.push(format!("{name} = {rhs};"));
                        } else {
                            stmts.push(format!("let {name}: f64 = {rhs};"));
                        }
                    }
                }
            }
        }
        let mut code = String::new();
        let mut chunks = String::new();
        if chunked {
            let _ = writeln!(code, "let mut t = [0.0_f64; {slot}];");
            for (k, part) in stmts.chunks(CHUNK).enumerate() {
                let fname = format!("{chunk_prefix}_{k}");
                let _ = writeln!(code, "{fname}(&mut t, {call_args});");
                let _ = writeln!(
                    chunks,
                    "#[inline(never)]\n#[allow(clippy::all, unused_parens, unused_variables)]\nfn {fname}(t: &mut [f64; {slot}], {signature_args}) {{"
                );
                if part.iter().any(|s| uses_math(s)) {
                    let _ = writeln!(chunks, "    use {runtime}::math::*;");
                }
                for s in part {
                    let _ = writeln!(chunks, "    {s}");
                }
                let _ = writeln!(chunks, "}}");
            }
        } else {
            for s in stmts {
                let _ = writeln!(code, "{s}");
            }
        }
        Body { code, chunks }
    }
}

/// Whether emitted statements call the math shims.
fn uses_math(code: &str) -> bool {
    ["sin(", "cos(", "sin_cos(", "powi("]
        .iter()
        .any(|f| code.contains(f))
}

/// The emitted Rust source of a model.
pub fn emit(model: &Model, opts: &EmitOptions) -> String {
    let m = &model.mechanism;
    let l = model.layout();
    let (n, nz) = (l.n_q, l.n_z);
    let p = model.param_names.len();
    let pb = model.base.independent.len();
    let ty = &opts.type_name;
    let rt = &opts.runtime;
    let g = &model.graph;
    let mut out = String::new();
    let mut helpers = String::new();

    let strs = |v: &[String]| -> String {
        v.iter()
            .map(|s| format!("{s:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let floats = |v: &[f64]| -> String { v.iter().map(|&x| lit(x)).collect::<Vec<_>>().join(", ") };
    let base_names = model.base_param_names();
    let base_values = model.base_param_values();
    let map: Vec<f64> = (0..pb)
        .flat_map(|i| (0..p).map(move |j| (i, j)))
        .map(|(i, j)| model.base.map[(i, j)])
        .collect();
    let pl = &m.platform;

    let _ = writeln!(
        out,
        r#"/// The generated dynamics of the mobile manipulator `{name}`.
///
/// Generated by mm-codegen from {source}. Coordinates q = ({qn}); velocities
/// z = (eta, qdot_r) = ({zn}); {p} standard inertial parameters (10 per body) and {pb} base
/// parameters. Every function is closed-form: flat arithmetic, no allocation, no panics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct {ty};

#[allow(clippy::all, clippy::pedantic, unused_parens, non_snake_case, unused_variables)]
impl {ty} {{
    /// Number of generalized coordinates N.
    pub const N: usize = {n};
    /// Size of z = (eta, qdot_r): m + p.
    pub const NZ: usize = {nz};
    /// Number of standard parameters.
    pub const P: usize = {p};
    /// Number of base parameters.
    pub const P_BASE: usize = {pb};
    /// The robot's name.
    pub const NAME: &'static str = {name:?};
    /// Names of q.
    pub const Q_NAMES: [&'static str; {n}] = [{qnames}];
    /// Names of z.
    pub const Z_NAMES: [&'static str; {nz}] = [{znames}];
    /// Units of q (`m` or `rad`; z is in the same units per second).
    pub const Q_UNITS: [&'static str; {n}] = [{qunits}];
    /// Names of the standard parameters a.
    pub const PARAM_NAMES: [&'static str; {p}] = [{pnames}];
    /// The description's standard parameter values.
    pub const PARAM_VALUES: [f64; {p}] = [{pvalues}];
    /// Names of the base parameters.
    pub const BASE_PARAM_NAMES: [&'static str; {pb}] = [{bnames}];
    /// The description's base parameter values (`BASE_MAP * PARAM_VALUES`).
    pub const BASE_PARAM_VALUES: [f64; {pb}] = [{bvalues}];
    /// The standard-to-base map K, row-major ({pb} x {p}): a_base = K a.
    pub const BASE_MAP: [f64; {pbp}] = [{map}];
    /// Drive-wheel radius r.
    pub const WHEEL_RADIUS: f64 = {r};
    /// Distance between the drive-wheel centres (2 b).
    pub const TRACK: f64 = {track};
    /// Root-frame (v_x, v_y, omega) per unit wheel rate, row-major 3 x 2.
    pub const VELOCITY_MAP: [f64; 6] = [{vmap}];
    /// The axle midpoint in the root frame.
    pub const AXLE_MIDPOINT: [f64; 3] = [{axle}];
"#,
        name = m.name,
        source = opts.source,
        qn = m.coords.join(", "),
        zn = m.z_names().join(", "),
        qnames = strs(&m.coords),
        znames = strs(&m.z_names()),
        qunits = strs(
            &m.q_units()
                .iter()
                .map(|u| u.to_string())
                .collect::<Vec<_>>()
        ),
        pnames = strs(&model.param_names),
        pvalues = floats(&model.param_values),
        bnames = strs(&base_names),
        bvalues = floats(&base_values),
        pbp = pb * p,
        map = floats(&map),
        r = lit(pl.radius),
        track = lit(pl.track),
        vmap = floats(
            &pl.velocity_map
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        ),
        axle = floats(&[pl.axle_midpoint.x, pl.axle_midpoint.y, pl.axle_midpoint.z]),
    );

    let q_in = Input {
        name: "q",
        first: 0,
        len: n,
    };
    let z_in = Input {
        name: "z",
        first: l.z(),
        len: nz,
    };
    let zd_in = Input {
        name: "zd",
        first: l.zd(),
        len: nz,
    };
    let zdd_in = Input {
        name: "zd_dot",
        first: l.zd_dot(),
        len: nz,
    };
    let ez_in = Input {
        name: "e_z",
        first: l.e_z(),
        len: nz,
    };
    let all_inputs = vec![
        q_in.clone(),
        z_in.clone(),
        zd_in.clone(),
        zdd_in.clone(),
        ez_in.clone(),
    ];
    let vec_ty = |k: usize| format!("{rt}::nalgebra::SVector<f64, {k}>");
    let mat_ty = |r: usize, c: usize| format!("{rt}::nalgebra::SMatrix<f64, {r}, {c}>");

    let y_base: Vec<Id> = (0..nz)
        .flat_map(|r| {
            model
                .base
                .independent
                .iter()
                .map(move |&c| model.y_k[r * p + c])
        })
        .collect();
    let specs = vec![
        Spec {
            name: "gbar",
            doc: "Gbar(q) (N x (m+p)): qdot = Gbar(q) z, the rolling constraints' null space G in the platform block, the identity for the manipulator (paper (2), (7)).",
            inputs: vec![q_in.clone()],
            with_params: false,
            rows: n,
            cols: nz,
            plain: Some(&model.sym.gbar),
            lin: None,
        },
        Spec {
            name: "q_star",
            doc: "Q*(q, a) = Gbar^T Q Gbar: the reduced inertia matrix of model (6).",
            inputs: vec![q_in.clone()],
            with_params: true,
            rows: nz,
            cols: nz,
            plain: None,
            lin: Some(&model.sym.q_star),
        },
        Spec {
            name: "c_star",
            doc: "C*(q, z, a) = Gbar^T (C Gbar + Q dGbar/dt): the reduced Coriolis matrix of model (6), C from Christoffel symbols (with the Q21 dG/dt term of the lower-left block).",
            inputs: vec![q_in.clone(), z_in.clone()],
            with_params: true,
            rows: nz,
            cols: nz,
            plain: None,
            lin: Some(&model.sym.c_star),
        },
        Spec {
            name: "d_star",
            doc: "D*(q, a) = Gbar^T D: the reduced gravity vector of model (6).",
            inputs: vec![q_in.clone()],
            with_params: true,
            rows: nz,
            cols: 1,
            plain: None,
            lin: Some(&model.sym.d_star),
        },
        Spec {
            name: "b_star",
            doc: "B*(q) = Gbar^T B: the reduced input matrix of model (6) (wheel torques u_m, joint torques u_r).",
            inputs: vec![q_in.clone()],
            with_params: false,
            rows: nz,
            cols: nz,
            plain: Some(&model.sym.b_star),
            lin: None,
        },
        Spec {
            name: "c_k",
            doc: "C_k(q, z, a): the Property 2 correction, dQ*/dt = (C* + C_k) + (C* + C_k)^T.",
            inputs: vec![q_in.clone(), z_in.clone()],
            with_params: true,
            rows: nz,
            cols: nz,
            plain: None,
            lin: Some(&model.c_k),
        },
        Spec {
            name: "y_k",
            doc: "Y_k(zd_dot, zd, e_z, z, q) in the standard parameters: Y_k a = Q* zd_dot + C* zd + D* - C_k e_z (paper section 2.2).",
            inputs: vec![zdd_in.clone(), zd_in.clone(), ez_in.clone(), z_in.clone(), q_in.clone()],
            with_params: false,
            rows: nz,
            cols: p,
            plain: Some(&model.y_k),
            lin: None,
        },
        Spec {
            name: "y_k_base",
            doc: "Y_k in the base parameters: Y_k_base (K a) = Y_k a.",
            inputs: vec![zdd_in, zd_in, ez_in, z_in, q_in],
            with_params: false,
            rows: nz,
            cols: pb,
            plain: Some(&y_base),
            lin: None,
        },
    ];

    for spec in &specs {
        let mut fe = FnEmitter {
            g,
            inputs: spec.inputs.clone(),
            names: HashMap::new(),
        };
        let roots = spec.roots();
        let mut args: Vec<String> = spec
            .inputs
            .iter()
            .map(|i| format!("{}: &[f64; {}]", i.name, i.len))
            .collect();
        if spec.with_params {
            args.push(format!("a: &[f64; {p}]"));
        }
        let sig = args.join(", ");
        let call = spec
            .inputs
            .iter()
            .map(|i| i.name.to_string())
            .chain(spec.with_params.then(|| "a".to_string()))
            .collect::<Vec<_>>()
            .join(", ");
        let body = fe.body(
            &roots,
            &format!("__{}_{}", ty.to_lowercase(), spec.name),
            &sig,
            &call,
            rt,
        );
        helpers.push_str(&body.chunks);
        let ret = if spec.cols == 1 {
            vec_ty(spec.rows)
        } else {
            mat_ty(spec.rows, spec.cols)
        };
        let typed_args: Vec<String> = spec
            .inputs
            .iter()
            .map(|i| format!("{}: &{}", i.name, vec_ty(i.len)))
            .chain(spec.with_params.then(|| format!("a: &{}", vec_ty(p))))
            .collect();
        let _ = writeln!(out, "    /// {}", spec.doc);
        let _ = writeln!(out, "    #[inline]");
        let _ = writeln!(
            out,
            "    pub fn {}({}) -> {ret} {{",
            spec.name,
            typed_args.join(", ")
        );
        let _ = writeln!(
            out,
            "        let mut out = [0.0_f64; {}];",
            spec.rows * spec.cols
        );
        let _ = writeln!(
            out,
            "        Self::{}_into({}, &mut out);",
            spec.name,
            spec.inputs
                .iter()
                .map(|i| format!("&{}.data.0[0]", i.name))
                .chain(spec.with_params.then(|| "&a.data.0[0]".to_string()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(out, "        <{ret}>::from_row_slice(&out)\n    }}");
        let _ = writeln!(out, "    /// {} Row-major output.", spec.doc);
        let _ = writeln!(
            out,
            "    pub fn {}_into({sig}, out: &mut [f64; {}]) {{",
            spec.name,
            spec.rows * spec.cols
        );
        if uses_math(&body.code) {
            let _ = writeln!(out, "        use {rt}::math::*;");
        }
        for line in body.code.lines() {
            let _ = writeln!(out, "        {line}");
        }
        spec.write_outputs(&mut out, &fe, "        ", &|r, c| {
            format!("out[{}]", r * spec.cols + c)
        });
        let _ = writeln!(out, "    }}");
    }
    // The fused step: every term of one control step from one body, so that the trigonometry
    // and the kinematic subexpressions the quantities share are computed once.
    for (fname, y_name, py, which) in [
        ("step_terms", "y_k", p, "the standard parameters"),
        ("step_terms_base", "y_k_base", pb, "the base parameters"),
    ] {
        let spec = |name: &str| {
            specs
                .iter()
                .find(|sp| sp.name == name)
                .expect("every quantity has a spec")
        };
        let parts: Vec<(&str, &Spec)> = vec![
            ("gbar", spec("gbar")),
            ("q_star", spec("q_star")),
            ("c_star", spec("c_star")),
            ("d_star", spec("d_star")),
            ("b_star", spec("b_star")),
            ("y_k", spec(y_name)),
        ];
        let mut fe = FnEmitter {
            g,
            inputs: all_inputs.clone(),
            names: HashMap::new(),
        };
        let roots: Vec<Id> = parts.iter().flat_map(|(_, sp)| sp.roots()).collect();
        let fused = g.reachable(&roots).len() <= FUSE_LIMIT;
        let mut args: Vec<String> = all_inputs
            .iter()
            .map(|i| format!("{}: &[f64; {}]", i.name, i.len))
            .collect();
        args.push(format!("a: &[f64; {p}]"));
        let sig = args.join(", ");
        let call = "q, z, zd, zd_dot, e_z, a";
        let body = if fused {
            fe.body(
                &roots,
                &format!("__{}_{fname}", ty.to_lowercase()),
                &sig,
                call,
                rt,
            )
        } else {
            Body {
                code: String::new(),
                chunks: String::new(),
            }
        };
        helpers.push_str(&body.chunks);
        let terms_ty = format!("{rt}::StepTerms<{n}, {nz}, {py}>");
        let doc = if fused {
            "    /// Every model term of one adaptive control step in one evaluation, the regressor in {which}:\n    /// Gbar(q), Q*(q, a), C*(q, z, a), D*(q, a), B*(q) and Y_k(zd_dot, zd, e_z, z, q) (model (6)-(7),\n    /// section 2.2). Equal to the separate functions; faster, because trigonometry and\n    /// subexpressions shared by the quantities are computed once."
        } else {
            "    /// Every model term of one adaptive control step, the regressor in {which}:\n    /// Gbar(q), Q*(q, a), C*(q, z, a), D*(q, a), B*(q) and Y_k(zd_dot, zd, e_z, z, q) (model (6)-(7),\n    /// section 2.2). This model is too large to fuse (more than `FUSE_LIMIT` expression nodes):\n    /// the separate functions are called."
        };
        let _ = writeln!(out, "{}", doc.replace("{which}", which));
        let typed: Vec<String> = all_inputs
            .iter()
            .map(|i| format!("{}: &{}", i.name, vec_ty(i.len)))
            .chain(std::iter::once(format!("a: &{}", vec_ty(p))))
            .collect();
        let _ = writeln!(out, "    #[inline]");
        let _ = writeln!(
            out,
            "    pub fn {fname}({}) -> {terms_ty} {{",
            typed.join(", ")
        );
        let _ = writeln!(out, "        let mut out = <{terms_ty}>::default();");
        let _ = writeln!(
            out,
            "        Self::{fname}_into(&q.data.0[0], &z.data.0[0], &zd.data.0[0], &zd_dot.data.0[0], &e_z.data.0[0], &a.data.0[0], &mut out);\n        out\n    }}"
        );
        let _ = writeln!(
            out,
            "    /// Every model term of one adaptive control step, the regressor in {which}, over fixed-size arrays (see [`Self::{fname}`])."
        );
        let _ = writeln!(
            out,
            "    pub fn {fname}_into({sig}, out: &mut {terms_ty}) {{"
        );
        if uses_math(&body.code) {
            let _ = writeln!(out, "        use {rt}::math::*;");
        }
        for line in body.code.lines() {
            let _ = writeln!(out, "        {line}");
        }
        for (field, sp) in &parts {
            if fused {
                sp.write_outputs(&mut out, &fe, "        ", &|r, c| {
                    format!("out.{field}.data.0[{c}][{r}]")
                });
                continue;
            }
            let args: Vec<&str> = sp
                .inputs
                .iter()
                .map(|i| i.name)
                .chain(sp.with_params.then_some("a"))
                .collect();
            let _ = writeln!(
                out,
                "        {{\n            let mut o = [0.0_f64; {len}];\n            Self::{name}_into({args}, &mut o);\n            for r in 0..{rows} {{\n                for c in 0..{cols} {{\n                    out.{field}.data.0[c][r] = o[r * {cols} + c];\n                }}\n            }}\n        }}",
                len = sp.rows * sp.cols,
                name = sp.name,
                args = args.join(", "),
                rows = sp.rows,
                cols = sp.cols,
            );
        }
        let _ = writeln!(out, "    }}");
    }
    let _ = writeln!(out, "}}\n");
    out.push_str(&helpers);

    // The runtime trait.
    let _ = writeln!(
        out,
        r#"
impl {rt}::RobotModel for {ty} {{
    fn name(&self) -> &str {{ Self::NAME }}
    fn dims(&self) -> {rt}::Dims {{ {rt}::Dims {{ n: {n}, nz: {nz}, p: {p}, p_base: {pb} }} }}
    fn q_names(&self) -> &[&str] {{ &Self::Q_NAMES }}
    fn z_names(&self) -> &[&str] {{ &Self::Z_NAMES }}
    fn q_units(&self) -> &[&str] {{ &Self::Q_UNITS }}
    fn param_names(&self, set: {rt}::ParamSet) -> &[&str] {{
        match set {{ {rt}::ParamSet::Standard => &Self::PARAM_NAMES, {rt}::ParamSet::Base => &Self::BASE_PARAM_NAMES }}
    }}
    fn param_values(&self, set: {rt}::ParamSet) -> &[f64] {{
        match set {{ {rt}::ParamSet::Standard => &Self::PARAM_VALUES, {rt}::ParamSet::Base => &Self::BASE_PARAM_VALUES }}
    }}
    fn base_map(&self) -> &[f64] {{ &Self::BASE_MAP }}
    fn platform(&self) -> {rt}::PlatformGeometry {{
        {rt}::PlatformGeometry {{ radius: Self::WHEEL_RADIUS, track: Self::TRACK, velocity_map: Self::VELOCITY_MAP, axle_midpoint: Self::AXLE_MIDPOINT }}
    }}
    fn gbar(&self, q: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {gn}];
        Self::gbar_into({rt}::fixed(q), &mut o);
        out[..{gn}].copy_from_slice(&o);
    }}
    fn q_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::q_star_into({rt}::fixed(q), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn c_star(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::c_star_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn d_star(&self, q: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nz}];
        Self::d_star_into({rt}::fixed(q), {rt}::fixed(a), &mut o);
        out[..{nz}].copy_from_slice(&o);
    }}
    fn b_star(&self, q: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::b_star_into({rt}::fixed(q), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn c_k(&self, q: &[f64], z: &[f64], a: &[f64], out: &mut [f64]) {{
        let mut o = [0.0_f64; {nn}];
        Self::c_k_into({rt}::fixed(q), {rt}::fixed(z), {rt}::fixed(a), &mut o);
        out[..{nn}].copy_from_slice(&o);
    }}
    fn y_k(&self, set: {rt}::ParamSet, zd_dot: &[f64], zd: &[f64], e_z: &[f64], z: &[f64], q: &[f64], out: &mut [f64]) {{
        match set {{
            {rt}::ParamSet::Standard => {{
                let mut o = [0.0_f64; {yn}];
                Self::y_k_into({rt}::fixed(zd_dot), {rt}::fixed(zd), {rt}::fixed(e_z), {rt}::fixed(z), {rt}::fixed(q), &mut o);
                out[..{yn}].copy_from_slice(&o);
            }}
            {rt}::ParamSet::Base => {{
                let mut o = [0.0_f64; {ybn}];
                Self::y_k_base_into({rt}::fixed(zd_dot), {rt}::fixed(zd), {rt}::fixed(e_z), {rt}::fixed(z), {rt}::fixed(q), &mut o);
                out[..{ybn}].copy_from_slice(&o);
            }}
        }}
    }}
}}
"#,
        gn = n * nz,
        nn = nz * nz,
        yn = nz * p,
        ybn = nz * pb,
    );
    out
}
