//! The evaluator: a compiled tape over the reachable part of a [`Graph`].
//!
//! A [`Tape`] evaluates a set of output expressions for numeric inputs. It is generic over the
//! scalar, so the same tape runs on `f64` and on forward-mode dual numbers (`num_dual::Dual64`):
//! the checks use that to differentiate the model along a motion without asking the generator.

use crate::expr::{Graph, Id, Node};
use num_dual::DualNum;

#[derive(Clone, Debug)]
enum Op {
    Num(f64),
    Sym(usize),
    Sin(usize),
    Cos(usize),
    Pow(usize, i32),
    Coulomb(usize, f64),
    Mul(Box<[usize]>),
    Add(f64, Box<[(usize, f64)]>),
}

/// A flat evaluation program for some outputs of a graph.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    outputs: Vec<usize>,
    inputs: usize,
}

impl Tape {
    /// Compiles the expressions `roots` of `graph` into a tape. Input symbol `i` is read from
    /// `inputs[i]` at evaluation time.
    pub(crate) fn new(graph: &Graph, roots: &[Id]) -> Tape {
        let order = graph.reachable(roots);
        let mut slot = vec![usize::MAX; graph.len()];
        let mut ops = Vec::with_capacity(order.len());
        let mut inputs = 0;
        for (k, &id) in order.iter().enumerate() {
            slot[id.index()] = k;
            let op = match graph.node(id) {
                Node::Num(b) => Op::Num(f64::from_bits(*b)),
                Node::Sym(s) => {
                    inputs = inputs.max(*s as usize + 1);
                    Op::Sym(*s as usize)
                }
                Node::Sin(a) => Op::Sin(slot[a.index()]),
                Node::Cos(a) => Op::Cos(slot[a.index()]),
                Node::Pow(a, e) => Op::Pow(slot[a.index()], *e),
                Node::Coulomb(a, v_s) => Op::Coulomb(slot[a.index()], f64::from_bits(*v_s)),
                Node::Mul(fs) => Op::Mul(fs.iter().map(|f| slot[f.index()]).collect()),
                Node::Add(c, ts) => Op::Add(
                    f64::from_bits(*c),
                    ts.iter()
                        .map(|&(t, c)| (slot[t.index()], f64::from_bits(c)))
                        .collect(),
                ),
            };
            ops.push(op);
        }
        let outputs = roots.iter().map(|r| slot[r.index()]).collect();
        Tape {
            ops,
            outputs,
            inputs,
        }
    }

    /// Number of input symbols the tape reads (one more than the largest symbol index).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Evaluates every output. `inputs` must hold at least [`Tape::inputs`] values.
    pub fn eval<T: DualNum<Primitive = f64>>(&self, inputs: &[T]) -> Vec<T> {
        assert!(
            inputs.len() >= self.inputs,
            "tape needs {} inputs, got {}",
            self.inputs,
            inputs.len()
        );
        let mut v: Vec<T> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let x = match op {
                Op::Num(c) => T::from(*c),
                Op::Sym(s) => inputs[*s].clone(),
                Op::Sin(a) => v[*a].clone().sin(),
                Op::Cos(a) => v[*a].clone().cos(),
                Op::Pow(a, e) => v[*a].clone().powi(*e),
                Op::Coulomb(a, v_s) => {
                    let x = v[*a].clone();
                    if *v_s > 0.0 {
                        (x / *v_s).tanh()
                    } else {
                        T::from(crate::expr::coulomb_value(x.re(), 0.0))
                    }
                }
                Op::Mul(fs) => {
                    let mut p = v[fs[0]].clone();
                    for &f in &fs[1..] {
                        p *= v[f].clone();
                    }
                    p
                }
                Op::Add(c, ts) => {
                    let mut s = T::from(*c);
                    for &(t, k) in ts.iter() {
                        if k == 1.0 {
                            s += v[t].clone();
                        } else if k == -1.0 {
                            s -= v[t].clone();
                        } else {
                            s += v[t].clone() * k;
                        }
                    }
                    s
                }
            };
            v.push(x);
        }
        self.outputs.iter().map(|&o| v[o].clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn evaluates_values_and_dual_derivatives() {
        let mut g = Graph::new();
        let x = g.sym(0);
        let y = g.sym(1);
        let s = g.sin(x);
        let p = g.product([s, y, y]);
        let e = g.linear(2.0, [(p, 3.0), (x, -1.0)]);
        let d = g.diff(e, 0);
        let tape = Tape::new(&g, &[e, d]);
        let (xv, yv) = (0.7f64, -1.3f64);
        let out: Vec<f64> = tape.eval(&[xv, yv]);
        assert!((out[0] - (2.0 + 3.0 * xv.sin() * yv * yv - xv)).abs() < 1e-15);
        assert!((out[1] - (3.0 * xv.cos() * yv * yv - 1.0)).abs() < 1e-15);
        let dual = tape.eval(&[Dual64::new(xv, 1.0), Dual64::from(yv)]);
        assert!((dual[0].eps - out[1]).abs() < 1e-14);
    }
}
