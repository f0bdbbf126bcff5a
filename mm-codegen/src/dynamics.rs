//! The Lagrangian dynamics and their reduction to the paper's model (6):
//! `Q*(q) zdot + C*(q, z) z + D*(q) = B*(q) u`.
//!
//! - Q(q), the mass matrix, is the Hessian of the kinetic energy T in qdot. With the body-frame
//!   Jacobians J_v, J_w of each body origin, and the standard parameters (m, m c, I_o),
//!   `T = sum_b 1/2 m |v|^2 + m c . (v x w) + 1/2 w^T I_o w`, so
//!   `Q_ij = sum_b m Jv_i.Jv_j + m c . (Jv_i x Jw_j + Jv_j x Jw_i) + Jw_i^T I_o Jw_j`.
//! - C(q, qdot) from the Christoffel symbols of Q:
//!   `C_ij = sum_k 1/2 (dQ_ij/dq_k + dQ_ik/dq_j - dQ_jk/dq_i) qdot_k`.
//! - D(q) = dV/dq with `V = g sum_b (m z_b + (R_b^T e_z) . m c)`.
//! - With qdot = Gbar(q) z: `Q* = Gbar^T Q Gbar`, `C* = Gbar^T (C Gbar + Q dGbar/dt)` (erratum 1
//!   in docs/paper-corrections.md: the lower-left block keeps Q21 dG/dt), `D* = Gbar^T D`,
//!   `B* = Gbar^T B`.
//! - Property 2: `C_k = (dQ*/dt - C* - C*^T) / 2` (docs/paper-corrections.md section 4:
//!   identically zero for this factorization; the generator checks it and says so).
//! - Friction and actuator terms (when enabled, [`crate::actuation`], their forms in
//!   [`crate::friction`]): the armature on Q*, and
//!   the reduced friction F*(z) on the left-hand side of model (6).
//! - The regressor: `Y_k(zd_dot, zd, e_z, z, q) a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z`.

use crate::expr::{Graph, Id};
use crate::inputs::Layout;
use crate::kinematics::{cross, dot, gbar, kinematics, Kinematics};
use crate::linear::{Lin, LinAcc};
use crate::mechanism::Mechanism;

/// Standard gravity, m/s^2, along -z.
pub const GRAVITY: f64 = 9.81;

/// The symbolic model, before the Property 2 decision.
pub struct Symbolic {
    /// Input layout.
    pub layout: Layout,
    /// Gbar(q), N x (m+p).
    pub gbar: Vec<Id>,
    /// Q*, (m+p) x (m+p).
    pub q_star: Vec<Lin>,
    /// C*, (m+p) x (m+p).
    pub c_star: Vec<Lin>,
    /// D*, m+p.
    pub d_star: Vec<Lin>,
    /// B*, (m+p) x NU, numeric.
    pub b_star: Vec<Id>,
    /// dQ*/dt along qdot = Gbar z, (m+p) x (m+p) (kept for the tests of the Property 2
    /// decision; the derivation folds it into `c_k`).
    #[cfg(test)]
    pub q_star_dot: Vec<Lin>,
    /// C_k = (dQ*/dt - C* - C*^T)/2 as derived, before the zero check.
    pub c_k: Vec<Lin>,
    /// The armature's part of Q* (included in `q_star`), (m+p) x (m+p).
    pub armature: Vec<Lin>,
    /// F*(z): the reduced friction and offset forces at the rates z, m+p.
    pub friction: Vec<Lin>,
    /// F*(zd) at the reference rates (the regressor's), m+p.
    pub friction_ref: Vec<Lin>,
}

/// `out = A^T X A` with `A` numeric-symbolic (rows x cols, row-major), `X` rows x rows.
fn congruence(g: &mut Graph, a: &[Id], rows: usize, cols: usize, x: &[Lin]) -> Vec<Lin> {
    // First X A (rows x cols), then A^T (X A).
    let mut xa = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for c in 0..cols {
            let mut acc = LinAcc::default();
            for j in 0..rows {
                let ajc = a[j * cols + c];
                if !g.is_zero(ajc) {
                    acc.add_lin(&x[i * rows + j], Some(ajc), 1.0, g);
                }
            }
            xa.push(acc.finish(g));
        }
    }
    transpose_mul(g, a, rows, cols, &xa, cols)
}

/// `A^T Y` with `A` rows x cols (row-major) and `Y` rows x ycols.
fn transpose_mul(
    g: &mut Graph,
    a: &[Id],
    rows: usize,
    cols: usize,
    y: &[Lin],
    ycols: usize,
) -> Vec<Lin> {
    let mut out = Vec::with_capacity(cols * ycols);
    for r in 0..cols {
        for c in 0..ycols {
            let mut acc = LinAcc::default();
            for i in 0..rows {
                let air = a[i * cols + r];
                if !g.is_zero(air) {
                    acc.add_lin(&y[i * ycols + c], Some(air), 1.0, g);
                }
            }
            out.push(acc.finish(g));
        }
    }
    out
}

/// Derives the symbolic model of a mechanism.
pub fn derive(g: &mut Graph, mech: &Mechanism) -> Symbolic {
    let n = mech.n();
    let nz = mech.nz();
    let nu = mech.nu();
    let actuators = mech.actuator_params();
    let layout = Layout {
        n_q: n,
        n_z: nz,
        n_p: 10 * mech.bodies.len() + actuators.len(),
        n_u: nu,
    };
    let kin = kinematics(g, mech);
    let gb = gbar(g, mech);
    let mass = mass_matrix(g, mech, &kin);
    let gravity = gravity(g, mech, &kin);
    let qdot = qdot(g, &gb, layout);
    let coriolis = coriolis(g, &mass, &qdot);
    let gbar_dot = gbar_dot(g, &gb, &qdot);

    // B selects the actuated coordinates: wheels and manipulator joints (after the pose), so
    // B* = Gbar^T B is the rows of Gbar of those coordinates, transposed.
    let b_star: Vec<Id> = (0..nz * nu)
        .map(|rc| {
            let (r, c) = (rc / nu, rc % nu);
            gb[mech.q_of_u(c) * nz + r]
        })
        .collect();
    let act = crate::friction::forms(
        g,
        &b_star,
        &actuators,
        mech.actuation.coulomb_velocity,
        layout,
    );

    // Reduction, with the armature on Q*.
    let q_star: Vec<Lin> = congruence(g, &gb, n, nz, &mass)
        .iter()
        .zip(&act.armature)
        .map(|(q, arm)| {
            let mut acc = LinAcc::default();
            acc.add_lin(q, None, 1.0, g);
            acc.add_lin(arm, None, 1.0, g);
            acc.finish(g)
        })
        .collect();
    // C Gbar + Q dGbar/dt (N x nz), then Gbar^T (...).
    let mut inner = Vec::with_capacity(n * nz);
    for i in 0..n {
        for c in 0..nz {
            let mut acc = LinAcc::default();
            for j in 0..n {
                let a = gb[j * nz + c];
                if !g.is_zero(a) {
                    acc.add_lin(&coriolis[i * n + j], Some(a), 1.0, g);
                }
                let ad = gbar_dot[j * nz + c];
                if !g.is_zero(ad) {
                    acc.add_lin(&mass[i * n + j], Some(ad), 1.0, g);
                }
            }
            inner.push(acc.finish(g));
        }
    }
    let c_star = transpose_mul(g, &gb, n, nz, &inner, nz);
    let d_star = transpose_mul(g, &gb, n, nz, &gravity, 1);

    // dQ*/dt and C_k.
    let mut q_star_dot = Vec::with_capacity(nz * nz);
    for l in &q_star {
        let mut acc = LinAcc::default();
        for (k, &qk) in qdot.iter().enumerate() {
            if g.is_zero(qk) {
                continue;
            }
            let d = l.diff(g, k as u32);
            acc.add_lin(&d, Some(qk), 1.0, g);
        }
        q_star_dot.push(acc.finish(g));
    }
    let mut c_k = Vec::with_capacity(nz * nz);
    for r in 0..nz {
        for c in 0..nz {
            let mut acc = LinAcc::default();
            acc.add_lin(&q_star_dot[r * nz + c], None, 0.5, g);
            acc.add_lin(&c_star[r * nz + c], None, -0.5, g);
            acc.add_lin(&c_star[c * nz + r], None, -0.5, g);
            c_k.push(acc.finish(g));
        }
    }
    Symbolic {
        layout,
        gbar: gb,
        q_star,
        c_star,
        d_star,
        b_star,
        #[cfg(test)]
        q_star_dot,
        c_k,
        armature: act.armature,
        friction: act.friction,
        friction_ref: act.friction_ref,
    }
}

/// Q(q), N x N: the Hessian of T in qdot, body by body.
fn mass_matrix(g: &mut Graph, mech: &Mechanism, kin: &Kinematics) -> Vec<Lin> {
    let n = mech.n();
    let mut mass_acc: Vec<LinAcc> = (0..n * n).map(|_| LinAcc::default()).collect();
    for (b, cols) in kin.jacobian.iter().enumerate() {
        let base = 10 * b as u32;
        for (ii, (ci, vi, wi)) in cols.iter().enumerate() {
            for (cj, vj, wj) in cols.iter().skip(ii) {
                let acc = &mut mass_acc[ci * n + cj];
                let mm = dot(g, vi, vj);
                acc.add(base, mm, 1.0);
                let x1 = cross(g, vi, wj);
                let x2 = cross(g, vj, wi);
                for k in 0..3 {
                    let e = g.add(x1[k], x2[k]);
                    acc.add(base + 1 + k as u32, e, 1.0);
                }
                let w = |a: usize, bb: usize, g: &mut Graph| {
                    if a == bb {
                        g.mul(wi[a], wj[a])
                    } else {
                        let p = g.mul(wi[a], wj[bb]);
                        let q = g.mul(wi[bb], wj[a]);
                        g.add(p, q)
                    }
                };
                // Ixx, Ixy, Iyy, Ixz, Iyz, Izz
                for (k, (a, bb)) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]
                    .into_iter()
                    .enumerate()
                {
                    let e = w(a, bb, g);
                    acc.add(base + 4 + k as u32, e, 1.0);
                }
            }
        }
    }
    let mut mass: Vec<Lin> = Vec::with_capacity(n * n);
    let mut upper: Vec<Option<Lin>> = Vec::with_capacity(n * n);
    for acc in mass_acc {
        upper.push(Some(acc.finish(g)));
    }
    for i in 0..n {
        for j in 0..n {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            mass.push(upper[a * n + b].clone().unwrap_or_default());
        }
    }
    drop(upper);
    mass
}

/// D(q) = dV/dq, N.
fn gravity(g: &mut Graph, mech: &Mechanism, kin: &Kinematics) -> Vec<Lin> {
    let n = mech.n();
    let mut potential: Vec<(u32, Id)> = Vec::new();
    for b in 0..mech.bodies.len() {
        let base = 10 * b as u32;
        let h = g.scale(GRAVITY, kin.height[b]);
        potential.push((base, h));
        for k in 0..3 {
            let u = g.scale(GRAVITY, kin.up[b][k]);
            potential.push((base + 1 + k as u32, u));
        }
    }
    let gravity: Vec<Lin> = (0..n)
        .map(|i| {
            let mut acc = LinAcc::default();
            for &(p, e) in &potential {
                if g.depends_on(e, i as u32) {
                    let d = g.diff(e, i as u32);
                    acc.add(p, d, 1.0);
                }
            }
            acc.finish(g)
        })
        .collect();
    gravity
}

/// qdot = Gbar z, N, in the z symbols of `layout`.
fn qdot(g: &mut Graph, gb: &[Id], layout: Layout) -> Vec<Id> {
    let (n, nz) = (layout.n_q, layout.n_z);
    let qdot: Vec<Id> = (0..n)
        .map(|i| {
            let cols: Vec<usize> = (0..nz).filter(|&c| !g.is_zero(gb[i * nz + c])).collect();
            let terms: Vec<(Id, f64)> = cols
                .into_iter()
                .map(|c| {
                    let zc = g.sym((layout.z() + c) as u32);
                    (g.mul(gb[i * nz + c], zc), 1.0)
                })
                .collect();
            g.linear(0.0, terms)
        })
        .collect();
    qdot
}

/// C(q, qdot), N x N, from the Christoffel symbols of Q:
/// `C_ij = sum_k 1/2 (dQ_ij/dq_k + dQ_ik/dq_j - dQ_jk/dq_i) qdot_k`.
fn coriolis(g: &mut Graph, mass: &[Lin], qdot: &[Id]) -> Vec<Lin> {
    let n = qdot.len();
    let mut dq: Vec<Option<Vec<Lin>>> = vec![None; n];
    for (k, slot) in dq.iter_mut().enumerate() {
        let depends = mass
            .iter()
            .any(|l| l.ids().any(|id| g.depends_on(id, k as u32)));
        if depends {
            *slot = Some(mass.iter().map(|l| l.diff(g, k as u32)).collect());
        }
    }
    // C_ij = sum_k 1/2 (dQ_ij/dq_k + dQ_ik/dq_j - dQ_jk/dq_i) qdot_k.
    let mut coriolis = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let mut acc = LinAcc::default();
            for (k, &qk) in qdot.iter().enumerate() {
                if g.is_zero(qk) {
                    continue;
                }
                if let Some(d) = &dq[k] {
                    acc.add_lin(&d[i * n + j], Some(qk), 0.5, g);
                }
                if let Some(d) = &dq[j] {
                    acc.add_lin(&d[i * n + k], Some(qk), 0.5, g);
                }
                if let Some(d) = &dq[i] {
                    acc.add_lin(&d[j * n + k], Some(qk), -0.5, g);
                }
            }
            coriolis.push(acc.finish(g));
        }
    }
    coriolis
}

/// dGbar/dt = sum_k dGbar/dq_k qdot_k, N x NZ.
fn gbar_dot(g: &mut Graph, gb: &[Id], qdot: &[Id]) -> Vec<Id> {
    let n = qdot.len();
    let gbar_dot: Vec<Id> = gb
        .iter()
        .map(|&e| {
            let ks: Vec<usize> = (0..n).filter(|&k| g.depends_on(e, k as u32)).collect();
            let terms: Vec<(Id, f64)> = ks
                .into_iter()
                .map(|k| {
                    let d = g.diff(e, k as u32);
                    (g.mul(d, qdot[k]), 1.0)
                })
                .collect();
            g.linear(0.0, terms)
        })
        .collect();
    gbar_dot
}

/// The regressor Y_k ((m+p) x P, row-major):
/// `Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z`; `c_k` is `None` when C_k is identically
/// zero.
pub fn regressor(g: &mut Graph, s: &Symbolic, c_k: Option<&[Lin]>, n_params: usize) -> Vec<Id> {
    let nz = s.layout.n_z;
    let mut y = vec![g.num(0.0); nz * n_params];
    for r in 0..nz {
        let mut acc = LinAcc::default();
        for c in 0..nz {
            let zdd = g.sym((s.layout.zd_dot() + c) as u32);
            acc.add_lin(&s.q_star[r * nz + c], Some(zdd), 1.0, g);
            let zd = g.sym((s.layout.zd() + c) as u32);
            acc.add_lin(&s.c_star[r * nz + c], Some(zd), 1.0, g);
            if let Some(ck) = c_k {
                let ez = g.sym((s.layout.e_z() + c) as u32);
                acc.add_lin(&ck[r * nz + c], Some(ez), -1.0, g);
            }
        }
        acc.add_lin(&s.d_star[r], None, 1.0, g);
        acc.add_lin(&s.friction_ref[r], None, 1.0, g);
        for (p, e) in acc.finish(g).0 {
            y[r * n_params + p as usize] = e;
        }
    }
    y
}
