//! The recursive strategy: the reduced model computed by recursive rigid-body algorithms run on
//! symbols, so that the expression DAG has the recursion's structure and size (O(n) or O(n^2)
//! nodes) instead of the expanded closed form's (O(n^3) to O(n^4)).
//!
//! The mechanism is seen as a tree in the velocities z = (eta, qdot_r) directly. Body b's twist
//! in its own frame is `v_b = X_b v_parent + sum_c S_c z_c` over its joint's columns: the
//! platform has two columns, one per drive wheel, the wheel's body-frame twist per unit rate
//! (constant, from the rolling constraints); a wheel or manipulator body has one, the joint's
//! axis. Each body's Jacobian in z, `J_b`, is then the one of `Gbar`'s reduction, and
//!
//! ```text
//! Q* = sum_b J_b^T I_b J_b,      C*(q, z) = sum_b J_b^T (I_b dJ_b/dt + B(I_b, v_b) J_b),
//! B(I, v) w = 1/2 [v x* (I w) + w x* (I v) + I (v x w)]
//! ```
//!
//! (Echeandia and Wensing's Christoffel-consistent form of the body Coriolis matrix). The
//! second identity is what the closed form computes: with C the Christoffel matrix of Q in q,
//! `Gbar^T (C Gbar + Q dGbar/dt) = sum_b J_b^T (I_b (dJ_q/dt Gbar + J_q dGbar/dt) + B J_b)`.
//! Products with vectors then never form a matrix:
//!
//! - `Y_k a = Q* zd_dot + C*(q, z) zd + D*` is one Newton-Euler recursion with two velocities
//!   (Niemeyer and Slotine's form of the Slotine-Li law): forward, `v_b` from z, `w_b` from zd and
//!   `a_b = X a_p + S zd_dot + (X w_p) x (S z_b)` (gravity as an upward acceleration of the
//!   platform); each body's force `f_b = I_b (a_b + 1/2 v_b x w_b) + 1/2 (v_b x* I_b w_b +
//!   w_b x* I_b v_b)`; backward, `tau_c = S_c^T f` accumulated to the root.
//! - `Y_k^T e_z`, the gradient of `e_z^T Y_k a` in a, is the adjoint of the same recursion:
//!   `e_z^T tau = sum_b (J_b e_z)^T f_b`, so with `u_b = J_b e_z` from a forward pass each
//!   body's ten entries are the gradient of `u_b^T f_b` (bilinear forms in I_b).
//! - Q* by the composite-rigid-body algorithm, C* column by column (the recursion with
//!   `zd = e_l`, which the DAG folds to the subtree of l), D* with z = 0, Y_k from the per-body
//!   force regressors carried up the ancestry, and the forward dynamics
//!   `zdot = Q*^-1 (B* u - C* z - D*)` by an unrolled LDL^T factorization.
//!
//! C_k is zero for this factorization (the generator's Property 2 check verifies the closed
//! form it equals).

// Small fixed-size index loops over several parallel arrays read best as index loops.
#![allow(clippy::needless_range_loop)]

use crate::expr::{Graph, Id};
use crate::mechanism::{Mechanism, Motion};
use crate::spatial::{bilinear_gradient, Axis6, Inertia, Transform, S6};
use nalgebra::Vector3;

/// Standard gravity along -z, m/s^2.
use crate::dynamics::GRAVITY;

/// One body of the z-space tree.
#[derive(Clone, Debug)]
pub struct TreeBody {
    /// Parent body (`None` for the platform).
    pub parent: Option<usize>,
    /// The joint's columns: (index into z, unit twist in the body frame).
    pub columns: Vec<(usize, Axis6)>,
    /// The constant part of the parent-to-body transform (the joint origin).
    origin: Option<(nalgebra::Matrix3<f64>, Vector3<f64>)>,
    /// The moving part: the joint's motion, axis and coordinate (symbol) index.
    joint: Option<(Motion, Vector3<f64>, usize)>,
}

/// The mechanism as a tree in z.
#[derive(Clone, Debug)]
pub struct Tree {
    /// Bodies, parents before children; body b's parameters are 10 b .. 10 b + 10.
    pub bodies: Vec<TreeBody>,
    /// Size of z.
    pub nz: usize,
}

impl Tree {
    /// The tree of a mechanism.
    pub fn of(mech: &Mechanism) -> Tree {
        let nz = mech.nz();
        let vm = &mech.platform.velocity_map;
        let mut bodies = Vec::with_capacity(mech.bodies.len());
        for (b, body) in mech.bodies.iter().enumerate() {
            match &body.joint {
                None => {
                    let columns = vm
                        .iter()
                        .enumerate()
                        .map(|(i, &[vx, vy, w])| {
                            (
                                i,
                                Axis6 {
                                    a: Vector3::new(0.0, 0.0, w),
                                    l: Vector3::new(vx, vy, 0.0),
                                },
                            )
                        })
                        .collect();
                    bodies.push(TreeBody {
                        parent: None,
                        columns,
                        origin: None,
                        joint: None,
                    });
                }
                Some(j) => {
                    let parent = body.parent.expect("a jointed body has a parent");
                    assert!(parent < b, "bodies come after their parents");
                    let axis = |c: f64| match j.motion {
                        Motion::Revolute => Axis6 {
                            a: j.axis * c,
                            l: Vector3::zeros(),
                        },
                        Motion::Prismatic => Axis6 {
                            a: Vector3::zeros(),
                            l: j.axis * c,
                        },
                    };
                    bodies.push(TreeBody {
                        parent: Some(parent),
                        columns: mech
                            .rate_in_z(j.coord)
                            .into_iter()
                            .map(|(zi, c)| (zi, axis(c)))
                            .collect(),
                        origin: Some((j.origin.rot, j.origin.pos)),
                        joint: Some((j.motion, j.axis, j.coord)),
                    });
                }
            }
        }
        Tree { bodies, nz }
    }
}

/// The transforms of every body at the symbolic configuration: (origin, joint) stages, applied
/// to a motion vector as `joint(origin(m))`.
pub struct Transforms(Vec<Option<(Transform, Transform)>>);

impl Transforms {
    /// Builds the transforms; coordinate k is symbol k.
    pub fn new(g: &mut Graph, tree: &Tree) -> Transforms {
        Transforms(
            tree.bodies
                .iter()
                .map(|b| {
                    let (rot, pos) = b.origin?;
                    let (motion, axis, coord) = b.joint?;
                    let q = g.sym(coord as u32);
                    let origin = Transform::numeric(g, &rot, &pos);
                    let joint = match motion {
                        Motion::Revolute => Transform::rotation(g, &axis, q),
                        Motion::Prismatic => Transform::translation(g, &axis, q),
                    };
                    Some((origin, joint))
                })
                .collect(),
        )
    }

    /// `X_b m` for a motion vector of b's parent.
    pub fn motion(&self, g: &mut Graph, b: usize, m: &S6) -> S6 {
        let (o, j) = self.0[b].as_ref().expect("the platform has no parent");
        let m = o.motion(g, m);
        j.motion(g, &m)
    }

    /// `X_b^T f` for a force of body b (into its parent's frame).
    pub fn force_back(&self, g: &mut Graph, b: usize, f: &S6) -> S6 {
        let (o, j) = self.0[b].as_ref().expect("the platform has no parent");
        let f = j.force_back(g, f);
        o.force_back(g, &f)
    }

    /// Body b's inertia in its parent's frame.
    pub fn inertia_back(&self, g: &mut Graph, b: usize, i: &Inertia) -> Inertia {
        let (o, j) = self.0[b].as_ref().expect("the platform has no parent");
        let i = i.in_parent(g, j);
        i.in_parent(g, o)
    }
}

/// The symbolic inertias of every body from the parameter symbols starting at `first`.
pub fn param_inertias(g: &mut Graph, tree: &Tree, first: usize) -> Vec<Inertia> {
    (0..tree.bodies.len())
        .map(|b| {
            let p: [Id; 10] = std::array::from_fn(|k| g.sym((first + 10 * b + k) as u32));
            Inertia::of_params(&p)
        })
        .collect()
}

/// `sum_c S_c x_c` over body b's columns.
fn joint_motion(g: &mut Graph, tree: &Tree, b: usize, x: &[Id]) -> S6 {
    let mut m = S6::zero(g);
    for (zi, s) in &tree.bodies[b].columns {
        let t = s.times(g, x[*zi]);
        m = m.add(g, &t);
    }
    m
}

/// Per-body quantities of the forward pass of the two-velocity recursion.
struct Forward {
    /// v_b = J_b z.
    v: Vec<S6>,
    /// w_b = J_b zd.
    w: Vec<S6>,
    /// a_b = J_b zd_dot + dJ_b/dt zd (+ gravity).
    a: Vec<S6>,
}

fn forward(
    g: &mut Graph,
    tree: &Tree,
    xf: &Transforms,
    z: &[Id],
    zd: &[Id],
    zdd: &[Id],
    gravity: bool,
) -> Forward {
    let nb = tree.bodies.len();
    let (mut v, mut w, mut a) = (
        Vec::with_capacity(nb),
        Vec::with_capacity(nb),
        Vec::with_capacity(nb),
    );
    for b in 0..nb {
        let vj = joint_motion(g, tree, b, z);
        let wj = joint_motion(g, tree, b, zd);
        let aj = joint_motion(g, tree, b, zdd);
        match tree.bodies[b].parent {
            None => {
                let mut a0 = aj;
                if gravity {
                    // Gravity as an upward acceleration of the (upright) platform frame.
                    let up = g.num(GRAVITY);
                    a0.l[2] = g.add(a0.l[2], up);
                }
                v.push(vj);
                w.push(wj);
                a.push(a0);
            }
            Some(p) => {
                let xv = xf.motion(g, b, &v[p]);
                let xw = xf.motion(g, b, &w[p]);
                let xa = xf.motion(g, b, &a[p]);
                let vb = xv.add(g, &vj);
                let wb = xw.add(g, &wj);
                let coriolis = xw.cross_motion(g, &vj);
                let ab = xa.add(g, &aj);
                let ab = ab.add(g, &coriolis);
                v.push(vb);
                w.push(wb);
                a.push(ab);
            }
        }
    }
    Forward { v, w, a }
}

/// `a_b + 1/2 v_b x w_b`, the acceleration the inertia multiplies in the body force.
fn effective_acceleration(g: &mut Graph, f: &Forward, b: usize) -> S6 {
    let vw = f.v[b].cross_motion(g, &f.w[b]);
    let half = vw.scale(g, 0.5);
    f.a[b].add(g, &half)
}

/// Body b's force `I (a + 1/2 v x w) + 1/2 (v x* I w + w x* I v)`.
fn body_force(g: &mut Graph, f: &Forward, b: usize, inertia: &Inertia) -> S6 {
    let acc = effective_acceleration(g, f, b);
    let ia = inertia.apply(g, &acc);
    let iw = inertia.apply(g, &f.w[b]);
    let iv = inertia.apply(g, &f.v[b]);
    let t1 = f.v[b].cross_force(g, &iw);
    let t2 = f.w[b].cross_force(g, &iv);
    let t = t1.add(g, &t2);
    let t = t.scale(g, 0.5);
    ia.add(g, &t)
}

/// `Q* zd_dot + C*(q, z) zd + D*(q)` (without D* when `gravity` is off) for the body inertias
/// `inertia`, by the two-velocity Newton-Euler recursion; NZ entries.
#[allow(clippy::too_many_arguments)]
pub fn rnea(
    g: &mut Graph,
    tree: &Tree,
    xf: &Transforms,
    z: &[Id],
    zd: &[Id],
    zdd: &[Id],
    gravity: bool,
    inertia: &[Inertia],
) -> Vec<Id> {
    let fw = forward(g, tree, xf, z, zd, zdd, gravity);
    let nb = tree.bodies.len();
    let mut force: Vec<S6> = (0..nb)
        .map(|b| body_force(g, &fw, b, &inertia[b]))
        .collect();
    let mut tau: Vec<Vec<Id>> = vec![Vec::new(); tree.nz];
    for b in (0..nb).rev() {
        for (zi, s) in &tree.bodies[b].columns {
            let t = s.project(g, &force[b]);
            tau[*zi].push(t);
        }
        if let Some(p) = tree.bodies[b].parent {
            let back = xf.force_back(g, b, &force[b]);
            force[p] = force[p].add(g, &back);
        }
    }
    tau.into_iter().map(|t| g.sum(t)).collect()
}

/// `Y_k^T e_z` in the standard parameters (10 per body, body order): the gradient in a of
/// `e_z^T (Q* zd_dot + C* zd + D*)`, by the adjoint of the recursion.
pub fn regressor_transpose_times(
    g: &mut Graph,
    tree: &Tree,
    xf: &Transforms,
    z: &[Id],
    zd: &[Id],
    zdd: &[Id],
    e_z: &[Id],
) -> Vec<Id> {
    let fw = forward(g, tree, xf, z, zd, zdd, true);
    let nb = tree.bodies.len();
    let mut u: Vec<S6> = Vec::with_capacity(nb);
    let mut out = Vec::with_capacity(10 * nb);
    for b in 0..nb {
        let uj = joint_motion(g, tree, b, e_z);
        let ub = match tree.bodies[b].parent {
            None => uj,
            Some(p) => {
                let xu = xf.motion(g, b, &u[p]);
                xu.add(g, &uj)
            }
        };
        // u^T f = u^T I acc + 1/2 [u^T (v x* I w) + u^T (w x* I v)], and
        // u^T (v x* F) = -(v x u)^T F.
        let acc = effective_acceleration(g, &fw, b);
        let k1 = bilinear_gradient(g, &ub, &acc);
        let vu = fw.v[b].cross_motion(g, &ub);
        let k2 = bilinear_gradient(g, &vu, &fw.w[b]);
        let wu = fw.w[b].cross_motion(g, &ub);
        let k3 = bilinear_gradient(g, &wu, &fw.v[b]);
        for k in 0..10 {
            out.push(g.linear(0.0, [(k1[k], 1.0), (k2[k], -0.5), (k3[k], -0.5)]));
        }
        u.push(ub);
    }
    out
}

/// The unit inertia of standard parameter `k` (0..10 in body order).
fn unit_inertia(g: &mut Graph, k: usize) -> Inertia {
    let p: [Id; 10] = std::array::from_fn(|j| g.num(if j == k { 1.0 } else { 0.0 }));
    Inertia::of_params(&p)
}

/// The full regressor Y_k (NZ x P, row-major, P = 10 per body): each body's 6 x 10 force
/// regressor carried up its ancestry and projected on every ancestor joint's columns; entries
/// of joints that are not ancestors of a body stay structural zeros.
pub fn regressor(
    g: &mut Graph,
    tree: &Tree,
    xf: &Transforms,
    z: &[Id],
    zd: &[Id],
    zdd: &[Id],
) -> Vec<Id> {
    let fw = forward(g, tree, xf, z, zd, zdd, true);
    let nb = tree.bodies.len();
    let p = 10 * nb;
    let mut terms: Vec<Vec<Id>> = vec![Vec::new(); tree.nz * p];
    for b in 0..nb {
        for k in 0..10 {
            let unit = unit_inertia(g, k);
            let mut f = body_force(g, &fw, b, &unit);
            let mut at = b;
            loop {
                for (zi, s) in &tree.bodies[at].columns {
                    let t = s.project(g, &f);
                    terms[zi * p + 10 * b + k].push(t);
                }
                match tree.bodies[at].parent {
                    Some(par) => {
                        f = xf.force_back(g, at, &f);
                        at = par;
                    }
                    None => break,
                }
            }
        }
    }
    terms.into_iter().map(|t| g.sum(t)).collect()
}

/// Q* (NZ x NZ, row-major) by the composite-rigid-body algorithm for the body inertias.
pub fn mass_matrix(g: &mut Graph, tree: &Tree, xf: &Transforms, inertia: &[Inertia]) -> Vec<Id> {
    let nb = tree.bodies.len();
    let nz = tree.nz;
    let mut composite = inertia.to_vec();
    for b in (1..nb).rev() {
        let p = tree.bodies[b]
            .parent
            .expect("non-root bodies have a parent");
        let back = xf.inertia_back(g, b, &composite[b]);
        composite[p] = composite[p].add(g, &back);
    }
    let mut terms: Vec<Vec<Id>> = vec![Vec::new(); nz * nz];
    for b in 0..nb {
        for (zc, s) in &tree.bodies[b].columns {
            let one = g.num(1.0);
            let sx = s.times(g, one);
            let mut f = composite[b].apply(g, &sx);
            for (zc2, s2) in &tree.bodies[b].columns {
                let t = s2.project(g, &f);
                terms[zc2 * nz + zc].push(t);
            }
            let mut at = b;
            while let Some(par) = tree.bodies[at].parent {
                f = xf.force_back(g, at, &f);
                at = par;
                for (zc2, s2) in &tree.bodies[at].columns {
                    let t = s2.project(g, &f);
                    terms[zc2 * nz + zc].push(t);
                    terms[zc * nz + zc2].push(t);
                }
            }
        }
    }
    terms.into_iter().map(|t| g.sum(t)).collect()
}

/// The solution x of `Q x = b` for a symmetric positive definite symbolic Q (row-major, n x n),
/// by an unrolled LDL^T factorization (no square roots; divisions by the pivots d_j).
pub fn ldlt_solve(g: &mut Graph, q: &[Id], b: &[Id]) -> Vec<Id> {
    let n = b.len();
    let zero = g.num(0.0);
    let mut l = vec![zero; n * n];
    let mut d = vec![zero; n];
    let mut dinv = vec![zero; n];
    for j in 0..n {
        let mut terms = vec![(q[j * n + j], 1.0)];
        for k in 0..j {
            let t = g.product([l[j * n + k], l[j * n + k], d[k]]);
            terms.push((t, -1.0));
        }
        d[j] = g.linear(0.0, terms);
        dinv[j] = g.powi(d[j], -1);
        for i in j + 1..n {
            let mut terms = vec![(q[i * n + j], 1.0)];
            for k in 0..j {
                let t = g.product([l[i * n + k], l[j * n + k], d[k]]);
                terms.push((t, -1.0));
            }
            let s = g.linear(0.0, terms);
            l[i * n + j] = g.mul(s, dinv[j]);
        }
    }
    // L y = b, then D L^T x = y.
    let mut y = vec![zero; n];
    for i in 0..n {
        let mut terms = vec![(b[i], 1.0)];
        for k in 0..i {
            terms.push((g.mul(l[i * n + k], y[k]), -1.0));
        }
        y[i] = g.linear(0.0, terms);
    }
    let mut x = vec![zero; n];
    for i in (0..n).rev() {
        let yi = g.mul(y[i], dinv[i]);
        let mut terms = vec![(yi, 1.0)];
        for k in i + 1..n {
            terms.push((g.mul(l[k * n + i], x[k]), -1.0));
        }
        x[i] = g.linear(0.0, terms);
    }
    x
}
