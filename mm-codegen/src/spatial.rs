//! Symbolic spatial algebra (Featherstone's conventions) over the expression DAG, for the
//! recursive algorithms of [`crate::recursive`].
//!
//! A motion vector (twist, acceleration) is `(w, v)`: angular part, then the linear velocity of
//! the frame's origin, both in the frame's coordinates; a force vector is `(n, f)`: moment about
//! the origin, then force. A [`Transform`] maps motion vectors from a parent frame to a child
//! frame: with the child's axes `R` and origin `r` in parent coordinates,
//! `w_c = R^T w_p`, `v_c = R^T (v_p - r x w_p)`; its transpose maps forces back,
//! `f_p = R f_c`, `n_p = R n_c + r x (R f_c)`.
//!
//! A rigid body's spatial inertia about a frame's origin is held as its ten standard
//! parameters ([`Inertia`]): mass m, first moment h = m c, and the rotational inertia about the
//! origin. Every operation builds DAG nodes, so numeric zeros and ones (of axes, of constant
//! rotations that are signed permutations) fold away and shared terms are shared.

// Small fixed-size index loops over several arrays read best as index loops.
#![allow(clippy::needless_range_loop)]

use crate::expr::{Graph, Id};
use nalgebra::{Matrix3, Vector3};

/// Three expressions.
pub type V3 = [Id; 3];

/// A motion or force vector: (angular, linear) or (moment, force).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct S6 {
    /// Angular velocity or moment.
    pub a: V3,
    /// Linear velocity of the origin, or force.
    pub l: V3,
}

/// The zero vector.
pub fn zero3(g: &mut Graph) -> V3 {
    let z = g.num(0.0);
    [z; 3]
}

/// A numeric vector.
pub fn num3(g: &mut Graph, v: &Vector3<f64>) -> V3 {
    [g.num(v.x), g.num(v.y), g.num(v.z)]
}

/// `a + b`.
pub fn add3(g: &mut Graph, a: &V3, b: &V3) -> V3 {
    [g.add(a[0], b[0]), g.add(a[1], b[1]), g.add(a[2], b[2])]
}

/// `a - b`.
pub fn sub3(g: &mut Graph, a: &V3, b: &V3) -> V3 {
    [g.sub(a[0], b[0]), g.sub(a[1], b[1]), g.sub(a[2], b[2])]
}

/// `c a`.
pub fn scale3(g: &mut Graph, c: f64, a: &V3) -> V3 {
    [g.scale(c, a[0]), g.scale(c, a[1]), g.scale(c, a[2])]
}

/// `s a` for an expression `s`.
pub fn mul3(g: &mut Graph, s: Id, a: &V3) -> V3 {
    [g.mul(s, a[0]), g.mul(s, a[1]), g.mul(s, a[2])]
}

/// `a . b`.
pub fn dot3(g: &mut Graph, a: &V3, b: &V3) -> Id {
    let t = [g.mul(a[0], b[0]), g.mul(a[1], b[1]), g.mul(a[2], b[2])];
    g.sum(t)
}

/// `a x b`.
pub fn cross3(g: &mut Graph, a: &V3, b: &V3) -> V3 {
    let mut r = zero3(g);
    for (i, e) in r.iter_mut().enumerate() {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let p = g.mul(a[j], b[k]);
        let q = g.mul(a[k], b[j]);
        *e = g.sub(p, q);
    }
    r
}

impl S6 {
    /// The zero vector.
    pub fn zero(g: &mut Graph) -> S6 {
        S6 {
            a: zero3(g),
            l: zero3(g),
        }
    }

    /// `self + o`.
    pub fn add(&self, g: &mut Graph, o: &S6) -> S6 {
        S6 {
            a: add3(g, &self.a, &o.a),
            l: add3(g, &self.l, &o.l),
        }
    }

    /// `c self`.
    pub fn scale(&self, g: &mut Graph, c: f64) -> S6 {
        S6 {
            a: scale3(g, c, &self.a),
            l: scale3(g, c, &self.l),
        }
    }

    /// The motion cross product `self x m`: `(w x w_m, w x v_m + v x w_m)`.
    pub fn cross_motion(&self, g: &mut Graph, m: &S6) -> S6 {
        let a = cross3(g, &self.a, &m.a);
        let l1 = cross3(g, &self.a, &m.l);
        let l2 = cross3(g, &self.l, &m.a);
        S6 {
            a,
            l: add3(g, &l1, &l2),
        }
    }

    /// The force cross product `self x* f`: `(w x n + v x f, w x f)`.
    pub fn cross_force(&self, g: &mut Graph, f: &S6) -> S6 {
        let a1 = cross3(g, &self.a, &f.a);
        let a2 = cross3(g, &self.l, &f.l);
        S6 {
            a: add3(g, &a1, &a2),
            l: cross3(g, &self.a, &f.l),
        }
    }
}

/// A numeric motion subspace column: a unit twist in the child frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis6 {
    /// Angular part.
    pub a: Vector3<f64>,
    /// Linear part.
    pub l: Vector3<f64>,
}

impl Axis6 {
    /// `s S` for an expression `s`.
    pub fn times(&self, g: &mut Graph, s: Id) -> S6 {
        S6 {
            a: [
                g.scale(self.a.x, s),
                g.scale(self.a.y, s),
                g.scale(self.a.z, s),
            ],
            l: [
                g.scale(self.l.x, s),
                g.scale(self.l.y, s),
                g.scale(self.l.z, s),
            ],
        }
    }

    /// `S^T f`.
    pub fn project(&self, g: &mut Graph, f: &S6) -> Id {
        let terms: Vec<(Id, f64)> = (0..3)
            .map(|i| (f.a[i], self.a[i]))
            .chain((0..3).map(|i| (f.l[i], self.l[i])))
            .collect();
        g.linear(0.0, terms)
    }
}

/// A parent-to-child transform of motion vectors, `R` (child axes in the parent) and `r`
/// (child origin in the parent), symbolic or numeric entries.
#[derive(Clone, Debug)]
pub struct Transform {
    /// `R^T`, row-major: rows are the child axes in parent coordinates.
    pub rt: [[Id; 3]; 3],
    /// The child origin in parent coordinates.
    pub r: V3,
}

impl Transform {
    /// A numeric transform.
    pub fn numeric(g: &mut Graph, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Transform {
        let mut rt = [[g.num(0.0); 3]; 3];
        for (i, row) in rt.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = g.num(rot[(j, i)]);
            }
        }
        Transform {
            rt,
            r: num3(g, pos),
        }
    }

    /// The rotation by the symbolic angle `q` about the numeric unit `axis` (Rodrigues), no
    /// translation.
    pub fn rotation(g: &mut Graph, axis: &Vector3<f64>, q: Id) -> Transform {
        let c = g.cos(q);
        let s = g.sin(q);
        let one_minus_c = g.linear(1.0, [(c, -1.0)]);
        let k = axis.cross_matrix();
        let aat = axis * axis.transpose();
        let mut rt = [[g.num(0.0); 3]; 3];
        for (i, row) in rt.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                // (R^T)_ij = R_ji.
                let id = if i == j { 1.0 } else { 0.0 };
                *e = g.linear(0.0, [(c, id), (s, k[(j, i)]), (one_minus_c, aat[(j, i)])]);
            }
        }
        let z = zero3(g);
        Transform { rt, r: z }
    }

    /// The translation by `q` along the numeric unit `axis`, no rotation.
    pub fn translation(g: &mut Graph, axis: &Vector3<f64>, q: Id) -> Transform {
        let rt = Transform::numeric(g, &Matrix3::identity(), &Vector3::zeros()).rt;
        Transform {
            rt,
            r: [g.scale(axis.x, q), g.scale(axis.y, q), g.scale(axis.z, q)],
        }
    }

    fn rot_t(&self, g: &mut Graph, v: &V3) -> V3 {
        let mut r = zero3(g);
        for (i, e) in r.iter_mut().enumerate() {
            *e = dot3(g, &self.rt[i], v);
        }
        r
    }

    fn rot(&self, g: &mut Graph, v: &V3) -> V3 {
        let mut r = zero3(g);
        for (i, e) in r.iter_mut().enumerate() {
            let col = [self.rt[0][i], self.rt[1][i], self.rt[2][i]];
            *e = dot3(g, &col, v);
        }
        r
    }

    /// `X m` for a motion vector of the parent frame.
    pub fn motion(&self, g: &mut Graph, m: &S6) -> S6 {
        let rxw = cross3(g, &self.r, &m.a);
        let v = sub3(g, &m.l, &rxw);
        S6 {
            a: self.rot_t(g, &m.a),
            l: self.rot_t(g, &v),
        }
    }

    /// `X^T f` for a force of the child frame (into the parent frame).
    pub fn force_back(&self, g: &mut Graph, f: &S6) -> S6 {
        let fl = self.rot(g, &f.l);
        let na = self.rot(g, &f.a);
        let rxf = cross3(g, &self.r, &fl);
        S6 {
            a: add3(g, &na, &rxf),
            l: fl,
        }
    }
}

/// A rigid body's inertia about a frame's origin, in that frame: mass, first moment
/// `h = m c`, and the rotational inertia `[Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` (the order of the
/// standard parameters).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Inertia {
    /// m.
    pub m: Id,
    /// h = m c.
    pub h: V3,
    /// `[Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` about the origin.
    pub i: [Id; 6],
}

/// The 3x3 index of each entry of [`Inertia::i`].
pub const INERTIA_ENTRIES: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

impl Inertia {
    /// The inertia of ten parameter expressions `[m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`.
    pub fn of_params(p: &[Id; 10]) -> Inertia {
        Inertia {
            m: p[0],
            h: [p[1], p[2], p[3]],
            i: [p[4], p[5], p[6], p[7], p[8], p[9]],
        }
    }

    fn entry(&self, r: usize, c: usize) -> Id {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        let k = INERTIA_ENTRIES
            .iter()
            .position(|&e| e == (r, c))
            .expect("an upper-triangle entry");
        self.i[k]
    }

    /// `I x = (Ibar w + h x v, m v - h x w)` for a motion vector `x = (w, v)`.
    pub fn apply(&self, g: &mut Graph, x: &S6) -> S6 {
        let mut iw = zero3(g);
        for (r, e) in iw.iter_mut().enumerate() {
            let t = [
                g.mul(self.entry(r, 0), x.a[0]),
                g.mul(self.entry(r, 1), x.a[1]),
                g.mul(self.entry(r, 2), x.a[2]),
            ];
            *e = g.sum(t);
        }
        let hv = cross3(g, &self.h, &x.l);
        let hw = cross3(g, &self.h, &x.a);
        let mv = mul3(g, self.m, &x.l);
        S6 {
            a: add3(g, &iw, &hv),
            l: sub3(g, &mv, &hw),
        }
    }

    /// `self + o`.
    pub fn add(&self, g: &mut Graph, o: &Inertia) -> Inertia {
        let mut i = self.i;
        for (k, e) in i.iter_mut().enumerate() {
            *e = g.add(self.i[k], o.i[k]);
        }
        Inertia {
            m: g.add(self.m, o.m),
            h: add3(g, &self.h, &o.h),
            i,
        }
    }

    /// The same inertia about the parent's origin in the parent's axes, `X^T I X`: with
    /// `h' = R h`, `Ibar' = R Ibar R^T + m S(r) + 2 (r . h') 1 - r h'^T - h' r^T`,
    /// `S(r) = |r|^2 1 - r r^T`.
    pub fn in_parent(&self, g: &mut Graph, x: &Transform) -> Inertia {
        // R Ibar R^T, column by column: R (Ibar R^T e_j) with R^T e_j the j-th column of R^T.
        let mut rirt = [[g.num(0.0); 3]; 3];
        for j in 0..3 {
            let col = [x.rt[0][j], x.rt[1][j], x.rt[2][j]];
            let mut ic = zero3(g);
            for (r, e) in ic.iter_mut().enumerate() {
                let t = [
                    g.mul(self.entry(r, 0), col[0]),
                    g.mul(self.entry(r, 1), col[1]),
                    g.mul(self.entry(r, 2), col[2]),
                ];
                *e = g.sum(t);
            }
            let rc = x.rot(g, &ic);
            for (i, v) in rc.into_iter().enumerate() {
                rirt[i][j] = v;
            }
        }
        let hp = x.rot(g, &self.h);
        let r = x.r;
        let rr = dot3(g, &r, &r);
        let rh = dot3(g, &r, &hp);
        let mut i = [g.num(0.0); 6];
        for (k, &(a, b)) in INERTIA_ENTRIES.iter().enumerate() {
            let mut terms: Vec<(Id, f64)> = vec![(rirt[a][b], 1.0)];
            let rarb = g.mul(r[a], r[b]);
            if a == b {
                let s = g.sub(rr, rarb);
                terms.push((g.mul(self.m, s), 1.0));
                terms.push((rh, 2.0));
            } else {
                terms.push((g.mul(self.m, rarb), -1.0));
            }
            terms.push((g.mul(r[a], hp[b]), -1.0));
            terms.push((g.mul(hp[a], r[b]), -1.0));
            i[k] = g.linear(0.0, terms);
        }
        let mr = mul3(g, self.m, &r);
        Inertia {
            m: self.m,
            h: add3(g, &hp, &mr),
            i,
        }
    }
}

/// The gradient with respect to the ten standard parameters of `x^T I y` (bilinear in two
/// motion vectors, linear in the parameters): `[v_x . v_y, v_y x w_x + v_x x w_y,` the
/// symmetric products of `w_x` and `w_y` in the order of [`Inertia::i`]`]`.
pub fn bilinear_gradient(g: &mut Graph, x: &S6, y: &S6) -> [Id; 10] {
    let m = dot3(g, &x.l, &y.l);
    let h1 = cross3(g, &y.l, &x.a);
    let h2 = cross3(g, &x.l, &y.a);
    let h = add3(g, &h1, &h2);
    let mut out = [m, h[0], h[1], h[2], m, m, m, m, m, m];
    for (k, &(a, b)) in INERTIA_ENTRIES.iter().enumerate() {
        out[4 + k] = if a == b {
            g.mul(x.a[a], y.a[a])
        } else {
            let p = g.mul(x.a[a], y.a[b]);
            let q = g.mul(x.a[b], y.a[a]);
            g.add(p, q)
        };
    }
    out
}
