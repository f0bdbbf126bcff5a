//! The symbolic engine: a hash-consed expression DAG.
//!
//! Every expression lives in one arena ([`Graph`]) and is named by an [`Id`]. Nodes are interned,
//! so structurally equal expressions share one node: common subexpressions are shared by
//! construction, and the arena order (children always come before their parents) is a valid
//! evaluation and emission order.
//!
//! Canonical forms keep the DAG small without a general-purpose `simplify`:
//! - constants are folded and stored once (`-0.0` is stored as `0.0`);
//! - a sum is `c0 + sum_i c_i t_i` with its terms sorted by id, like terms merged and zero
//!   coefficients dropped; nested sums are flattened;
//! - a product is coefficient-free (the coefficient lives in the enclosing sum), its factors are
//!   sorted, and repeated factors are merged into integer powers;
//! - `0 * x = 0`, `1 * x = x`, `x + 0 = x`, `x^0 = 1`, `x^1 = x`.
//!
//! Products of sums are never expanded. Derivatives are memoized per (node, symbol), and each node
//! records which of the first [`MAX_DIFF_SYMBOLS`] symbols it depends on, so a derivative of an
//! expression that does not involve the symbol is an immediate zero.

use std::collections::HashMap;

/// Index of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

impl Id {
    /// The arena index of this node.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Symbols with an index below this can be differentiated with respect to (the generator puts
/// the generalized coordinates q there).
pub const MAX_DIFF_SYMBOLS: usize = 128;

/// One node of the DAG. Floats are stored as their bit patterns so that nodes can be hashed.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant.
    Num(u64),
    /// An input symbol, by index.
    Sym(u32),
    /// `sin(arg)`.
    Sin(Id),
    /// `cos(arg)`.
    Cos(Id),
    /// `base^exp` with an integer exponent other than 0 and 1.
    Pow(Id, i32),
    /// The Coulomb friction shape of a velocity: `sign(v)` (0 at 0) when the smoothing
    /// velocity v_s (stored as bits) is 0, `tanh(v / v_s)` otherwise.
    Coulomb(Id, u64),
    /// A product of at least two factors (sorted, no constants, no nested products).
    Mul(Box<[Id]>),
    /// `constant + sum coef_i * term_i`, terms sorted by id, no constant or sum terms.
    Add(u64, Box<[(Id, u64)]>),
}

/// Operation counts of an expression or a set of expressions, with shared nodes counted once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications (a division counts as one).
    pub muls: usize,
    /// Calls to `sin`, `cos` and the Coulomb friction shape.
    pub trig: usize,
}

impl std::ops::Add for OpCount {
    type Output = OpCount;
    fn add(self, o: OpCount) -> OpCount {
        OpCount {
            adds: self.adds + o.adds,
            muls: self.muls + o.muls,
            trig: self.trig + o.trig,
        }
    }
}

impl OpCount {
    /// Total number of operations.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.trig
    }
}

fn bits(x: f64) -> u64 {
    if x == 0.0 {
        0.0f64.to_bits()
    } else {
        x.to_bits()
    }
}

fn val(b: u64) -> f64 {
    f64::from_bits(b)
}

/// The value of the expression graph's Coulomb node: `sign(v)` (0 at 0) for `v_s = 0`, `tanh(v / v_s)`
/// otherwise. The emitted code calls the runtime's `math::coulomb`, the same function.
pub fn coulomb_value(v: f64, v_s: f64) -> f64 {
    if v_s > 0.0 {
        (v / v_s).tanh()
    } else if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The arena of interned expression nodes.
#[derive(Default)]
pub struct Graph {
    nodes: Vec<Node>,
    deps: Vec<u128>,
    interned: HashMap<Node, Id>,
    derivatives: HashMap<(Id, u32), Id>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.interned.get(&node) {
            return id;
        }
        let deps = match &node {
            Node::Num(_) => 0,
            Node::Sym(s) => {
                if (*s as usize) < MAX_DIFF_SYMBOLS {
                    1u128 << s
                } else {
                    0
                }
            }
            Node::Sin(a) | Node::Cos(a) | Node::Pow(a, _) | Node::Coulomb(a, _) => {
                self.deps[a.index()]
            }
            Node::Mul(fs) => fs.iter().fold(0, |m, f| m | self.deps[f.index()]),
            Node::Add(_, ts) => ts.iter().fold(0, |m, (t, _)| m | self.deps[t.index()]),
        };
        let id = Id(u32::try_from(self.nodes.len()).expect("expression graph exceeds 2^32 nodes"));
        self.nodes.push(node.clone());
        self.deps.push(deps);
        self.interned.insert(node, id);
        id
    }

    /// The constant `x`.
    pub fn num(&mut self, x: f64) -> Id {
        self.intern(Node::Num(bits(x)))
    }

    /// The input symbol with index `i`.
    pub fn sym(&mut self, i: u32) -> Id {
        self.intern(Node::Sym(i))
    }

    /// The constant value of `id`, if it is a constant.
    pub fn as_num(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Num(b) => Some(val(*b)),
            _ => None,
        }
    }

    /// Whether `id` is the constant zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id) == Some(0.0)
    }

    /// Whether `id` depends on the differentiable symbol `s`.
    pub fn depends_on(&self, id: Id, s: u32) -> bool {
        (s as usize) < MAX_DIFF_SYMBOLS && self.deps[id.index()] & (1u128 << s) != 0
    }

    /// `c * id` split into its coefficient and its coefficient-free part.
    fn split_coef(&self, id: Id) -> (f64, Option<Id>) {
        match self.node(id) {
            Node::Num(b) => (val(*b), None),
            Node::Add(c, ts) if *c == bits(0.0) && ts.len() == 1 => (val(ts[0].1), Some(ts[0].0)),
            _ => (1.0, Some(id)),
        }
    }

    /// The canonical sum `constant + sum coef_i * term_i`.
    pub fn linear(&mut self, constant: f64, terms: impl IntoIterator<Item = (Id, f64)>) -> Id {
        let mut k = constant;
        let mut flat: Vec<(Id, f64)> = Vec::new();
        for (id, c) in terms {
            if c == 0.0 {
                continue;
            }
            match self.node(id) {
                Node::Num(b) => k += c * val(*b),
                Node::Add(k2, ts) => {
                    k += c * val(*k2);
                    flat.extend(ts.iter().map(|&(t, tc)| (t, c * val(tc))));
                }
                _ => flat.push((id, c)),
            }
        }
        flat.sort_by_key(|&(id, _)| id);
        let mut merged: Vec<(Id, u64)> = Vec::with_capacity(flat.len());
        let mut i = 0;
        while i < flat.len() {
            let id = flat[i].0;
            let mut c = 0.0;
            while i < flat.len() && flat[i].0 == id {
                c += flat[i].1;
                i += 1;
            }
            if c != 0.0 {
                merged.push((id, bits(c)));
            }
        }
        match merged.len() {
            0 => self.num(k),
            1 if k == 0.0 && val(merged[0].1) == 1.0 => merged[0].0,
            _ => self.intern(Node::Add(bits(k), merged.into_boxed_slice())),
        }
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.linear(0.0, [(a, 1.0), (b, 1.0)])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        self.linear(0.0, [(a, 1.0), (b, -1.0)])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.linear(0.0, [(a, -1.0)])
    }

    /// `c * a`.
    pub fn scale(&mut self, c: f64, a: Id) -> Id {
        self.linear(0.0, [(a, c)])
    }

    /// The sum of all `ids`.
    pub fn sum(&mut self, ids: impl IntoIterator<Item = Id>) -> Id {
        let terms: Vec<(Id, f64)> = ids.into_iter().map(|id| (id, 1.0)).collect();
        self.linear(0.0, terms)
    }

    /// The product of all `ids`.
    pub fn product(&mut self, ids: impl IntoIterator<Item = Id>) -> Id {
        let mut coef = 1.0;
        let mut factors: Vec<(Id, i32)> = Vec::new();
        for id in ids {
            let (c, rest) = self.split_coef(id);
            coef *= c;
            let Some(rest) = rest else { continue };
            match self.node(rest) {
                Node::Mul(fs) => {
                    for &f in fs.iter() {
                        match self.node(f) {
                            Node::Pow(b, e) => factors.push((*b, *e)),
                            _ => factors.push((f, 1)),
                        }
                    }
                }
                Node::Pow(b, e) => factors.push((*b, *e)),
                _ => factors.push((rest, 1)),
            }
        }
        if coef == 0.0 {
            return self.num(0.0);
        }
        factors.sort_by_key(|&(b, _)| b);
        let mut merged: Vec<Id> = Vec::with_capacity(factors.len());
        let mut i = 0;
        while i < factors.len() {
            let b = factors[i].0;
            let mut e = 0;
            while i < factors.len() && factors[i].0 == b {
                e += factors[i].1;
                i += 1;
            }
            match e {
                0 => {}
                1 => merged.push(b),
                _ => merged.push(self.intern(Node::Pow(b, e))),
            }
        }
        let mono = match merged.len() {
            0 => return self.num(coef),
            1 => merged[0],
            _ => self.intern(Node::Mul(merged.into_boxed_slice())),
        };
        self.scale(coef, mono)
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.product([a, b])
    }

    /// `a^e` for an integer `e`.
    pub fn powi(&mut self, a: Id, e: i32) -> Id {
        if e == 0 {
            return self.num(1.0);
        }
        if e == 1 {
            return a;
        }
        let (c, rest) = self.split_coef(a);
        let Some(rest) = rest else {
            return self.num(c.powi(e));
        };
        let core = match self.node(rest).clone() {
            Node::Pow(b, e0) => self.powi(b, e0 * e),
            Node::Mul(fs) => {
                let ps: Vec<Id> = fs.iter().map(|&f| self.powi(f, e)).collect();
                self.product(ps)
            }
            _ => self.intern(Node::Pow(rest, e)),
        };
        self.scale(c.powi(e), core)
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_num(a) {
            Some(x) => self.num(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos(a)`.
    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_num(a) {
            Some(x) => self.num(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// The Coulomb friction shape of `v` with smoothing velocity `v_s >= 0`: `sign(v)` (0 at 0)
    /// for `v_s = 0`, `tanh(v / v_s)` otherwise ([`coulomb_value`]).
    pub fn coulomb(&mut self, v: Id, v_s: f64) -> Id {
        match self.as_num(v) {
            Some(x) => self.num(coulomb_value(x, v_s)),
            None => self.intern(Node::Coulomb(v, bits(v_s))),
        }
    }

    /// The derivative of `id` with respect to the symbol `s` (memoized).
    pub fn diff(&mut self, id: Id, s: u32) -> Id {
        assert!(
            (s as usize) < MAX_DIFF_SYMBOLS,
            "differentiation symbol out of range"
        );
        if !self.depends_on(id, s) {
            return self.num(0.0);
        }
        if let Some(&d) = self.derivatives.get(&(id, s)) {
            return d;
        }
        let d = match self.node(id).clone() {
            Node::Num(_) => self.num(0.0),
            Node::Sym(t) => self.num(if t == s { 1.0 } else { 0.0 }),
            Node::Sin(a) => {
                let da = self.diff(a, s);
                let c = self.cos(a);
                self.mul(c, da)
            }
            Node::Cos(a) => {
                let da = self.diff(a, s);
                let sn = self.sin(a);
                let p = self.mul(sn, da);
                self.neg(p)
            }
            Node::Coulomb(a, v_s) => {
                // d sign/dv = 0 away from 0; d tanh(v/v_s)/dv = (1 - tanh^2) / v_s.
                let v_s = val(v_s);
                if v_s == 0.0 {
                    self.num(0.0)
                } else {
                    let da = self.diff(a, s);
                    let c = self.intern(Node::Coulomb(a, bits(v_s)));
                    let c2 = self.mul(c, c);
                    let one_minus = self.linear(1.0, [(c2, -1.0)]);
                    let t = self.mul(one_minus, da);
                    self.scale(1.0 / v_s, t)
                }
            }
            Node::Pow(b, e) => {
                let db = self.diff(b, s);
                let p = self.powi(b, e - 1);
                let t = self.mul(p, db);
                self.scale(e as f64, t)
            }
            Node::Mul(fs) => {
                let mut terms = Vec::new();
                for i in 0..fs.len() {
                    if !self.depends_on(fs[i], s) {
                        continue;
                    }
                    let di = self.diff(fs[i], s);
                    let mut parts: Vec<Id> = Vec::with_capacity(fs.len());
                    parts.push(di);
                    parts.extend(
                        fs.iter()
                            .enumerate()
                            .filter(|&(j, _)| j != i)
                            .map(|(_, &f)| f),
                    );
                    terms.push((self.product(parts), 1.0));
                }
                self.linear(0.0, terms)
            }
            Node::Add(_, ts) => {
                let mut terms = Vec::with_capacity(ts.len());
                for &(t, c) in ts.iter() {
                    if self.depends_on(t, s) {
                        let dt = self.diff(t, s);
                        terms.push((dt, val(c)));
                    }
                }
                self.linear(0.0, terms)
            }
        };
        self.derivatives.insert((id, s), d);
        d
    }

    /// Every node reachable from `roots`, in arena (topological) order.
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            match self.node(id) {
                Node::Num(_) | Node::Sym(_) => {}
                Node::Sin(a) | Node::Cos(a) | Node::Pow(a, _) | Node::Coulomb(a, _) => {
                    stack.push(*a)
                }
                Node::Mul(fs) => stack.extend(fs.iter().copied()),
                Node::Add(_, ts) => stack.extend(ts.iter().map(|&(t, _)| t)),
            }
        }
        seen.iter()
            .enumerate()
            .filter(|(_, &s)| s)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }

    /// Operation count of one node on its own (its children are counted separately).
    pub fn node_ops(&self, id: Id) -> OpCount {
        match self.node(id) {
            Node::Num(_) | Node::Sym(_) => OpCount::default(),
            Node::Sin(_) | Node::Cos(_) | Node::Coulomb(..) => OpCount {
                trig: 1,
                ..Default::default()
            },
            Node::Pow(_, e) => {
                // Square-and-multiply, plus one division for a negative exponent.
                let n = e.unsigned_abs();
                let muls = (31 - n.leading_zeros()) + n.count_ones() - 1;
                OpCount {
                    muls: muls as usize + usize::from(*e < 0),
                    ..Default::default()
                }
            }
            Node::Mul(fs) => OpCount {
                muls: fs.len() - 1,
                ..Default::default()
            },
            Node::Add(k, ts) => {
                let scaled = ts.iter().filter(|&&(_, c)| val(c).abs() != 1.0).count();
                let adds = ts.len() - 1 + usize::from(val(*k) != 0.0);
                OpCount {
                    adds,
                    muls: scaled,
                    trig: 0,
                }
            }
        }
    }

    /// Operation count of evaluating all `roots` together, shared nodes counted once.
    pub fn ops(&self, roots: &[Id]) -> OpCount {
        self.reachable(roots)
            .into_iter()
            .fold(OpCount::default(), |acc, id| acc + self.node_ops(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_equal_expressions() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let y = g.sym(1);
        let a = g.add(x, y);
        let b = g.add(y, x);
        assert_eq!(a, b);
        let s1 = g.sin(a);
        let s2 = g.sin(b);
        assert_eq!(s1, s2);
    }

    #[test]
    fn canonical_forms_fold_and_prune() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let zero = g.num(0.0);
        let one = g.num(1.0);
        assert_eq!(g.add(x, zero), x);
        assert_eq!(g.mul(x, one), x);
        let p = g.mul(x, zero);
        assert!(g.is_zero(p));
        let d = g.sub(x, x);
        assert!(g.is_zero(d));
        let xx = g.mul(x, x);
        assert_eq!(xx, g.powi(x, 2));
        let x3 = g.mul(xx, x);
        assert_eq!(x3, g.powi(x, 3));
        let two_x = g.add(x, x);
        assert_eq!(two_x, g.scale(2.0, x));
        let inv = g.powi(x, -1);
        assert_eq!(g.mul(inv, x), one);
        let n = g.num(-0.0);
        assert_eq!(n, zero);
    }

    #[test]
    fn derivatives_are_correct_and_memoized() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let y = g.sym(1);
        let s = g.sin(x);
        let e = g.mul(s, y);
        let e = g.mul(e, x);
        // d/dx (x y sin x) = y sin x + x y cos x
        let d = g.diff(e, 0);
        let d2 = g.diff(e, 0);
        assert_eq!(d, d2);
        let c = g.cos(x);
        let t1 = g.mul(y, s);
        let t2 = g.product([x, y, c]);
        let expected = g.add(t1, t2);
        assert_eq!(d, expected);
        let dy = g.diff(s, 1);
        assert!(g.is_zero(dy));
        assert!(!g.depends_on(s, 1));
    }

    #[test]
    fn op_counts_count_shared_nodes_once() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let s = g.sin(x);
        let a = g.mul(s, s);
        let b = g.scale(3.0, s);
        let c = g.add(a, b);
        let ops = g.ops(&[c, a]);
        assert_eq!(ops.trig, 1);
        assert_eq!(ops.muls, 2); // s^2 and 3*s
        assert_eq!(ops.adds, 1);
    }
}
