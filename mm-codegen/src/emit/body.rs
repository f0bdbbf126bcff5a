//! Function bodies: the sub-DAG of a set of expressions, walked in arena (topological) order as
//! flat `let` statements with typed float literals; shared nodes are computed once; `sin` and
//! `cos` of one argument share one `sin_cos` call; a body of more than [`CHUNK`] statements is
//! split into `#[inline(never)]` chunk functions that fill a scratch array.

use super::lit;
use crate::expr::{Graph, Id, Node};
use std::collections::HashMap;
use std::fmt::Write;

/// Largest number of statements in one emitted function before it is split into chunks.
pub const CHUNK: usize = 1500;

/// One input group of a function: its name, first symbol index and length.
#[derive(Clone)]
pub(crate) struct Input {
    pub name: &'static str,
    pub first: usize,
    pub len: usize,
}

/// The statements of a body, and its chunk functions (empty when it is not split).
pub(crate) struct Body {
    pub code: String,
    pub chunks: String,
}

pub(crate) struct FnEmitter<'a> {
    pub g: &'a Graph,
    pub inputs: Vec<Input>,
    pub names: HashMap<Id, String>,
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

    pub fn atom(&self, id: Id) -> String {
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
            Node::Coulomb(v, v_s) => {
                format!("coulomb({}, {})", self.atom(*v), lit(f64::from_bits(*v_s)))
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
    pub fn body(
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
                        Node::Sin(a) | Node::Cos(a) | Node::Pow(a, _) | Node::Coulomb(a, _) => {
                            vec![*a]
                        }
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
pub(crate) fn uses_math(code: &str) -> bool {
    ["sin(", "cos(", "sin_cos(", "powi(", "coulomb("]
        .iter()
        .any(|f| code.contains(f))
}
