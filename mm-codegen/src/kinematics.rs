//! Symbolic kinematics of the mechanism: the platform's velocity map Gbar(q), each body's
//! height and vertical axis row (for the potential energy) and each body's body-frame velocity
//! Jacobians (for the kinetic energy).

use crate::expr::{Graph, Id};
use crate::mechanism::{Frame, Mechanism, Motion};
use nalgebra::{Matrix3, Vector3};

/// A vector of three expressions.
pub type V3 = [Id; 3];
/// A 3x3 matrix of expressions, row-major.
pub type M3 = [[Id; 3]; 3];

/// The symbolic kinematics of every body.
pub struct Kinematics {
    /// Per body: the world height of the body origin.
    pub height: Vec<Id>,
    /// Per body: the third row of the body's world rotation (world z in body coordinates).
    pub up: Vec<V3>,
    /// Per body: the body-frame Jacobian columns `(coordinate, linear, angular)` of the body
    /// origin's velocity; only coordinates that move the body appear.
    pub jacobian: Vec<Vec<(usize, V3, V3)>>,
}

fn num3(g: &mut Graph, v: &Vector3<f64>) -> V3 {
    [g.num(v.x), g.num(v.y), g.num(v.z)]
}

fn num33(g: &mut Graph, m: &Matrix3<f64>) -> M3 {
    let mut r = [[g.num(0.0); 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = g.num(m[(i, j)]);
        }
    }
    r
}

/// `a . b`.
pub fn dot(g: &mut Graph, a: &V3, b: &V3) -> Id {
    let t = [g.mul(a[0], b[0]), g.mul(a[1], b[1]), g.mul(a[2], b[2])];
    g.sum(t)
}

/// `a x b`.
pub fn cross(g: &mut Graph, a: &V3, b: &V3) -> V3 {
    let mut r = [g.num(0.0); 3];
    for (i, e) in r.iter_mut().enumerate() {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let p = g.mul(a[j], b[k]);
        let q = g.mul(a[k], b[j]);
        *e = g.sub(p, q);
    }
    r
}

fn add3(g: &mut Graph, a: &V3, b: &V3) -> V3 {
    [g.add(a[0], b[0]), g.add(a[1], b[1]), g.add(a[2], b[2])]
}

/// `m v`.
fn mat_vec(g: &mut Graph, m: &M3, v: &V3) -> V3 {
    [dot(g, &m[0], v), dot(g, &m[1], v), dot(g, &m[2], v)]
}

/// `m^T v`.
fn mat_t_vec(g: &mut Graph, m: &M3, v: &V3) -> V3 {
    let cols = [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ];
    mat_vec(g, &cols, v)
}

fn mat_mat(g: &mut Graph, a: &M3, b: &M3) -> M3 {
    let mut r = [[g.num(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let col = [b[0][j], b[1][j], b[2][j]];
            r[i][j] = dot(g, &a[i], &col);
        }
    }
    r
}

/// `v^T m` for a row vector `v`.
fn row_mat(g: &mut Graph, v: &V3, m: &M3) -> V3 {
    mat_t_vec(g, m, v)
}

/// The rotation by the symbolic angle `q` about the numeric unit `axis` (Rodrigues).
fn rotation(g: &mut Graph, axis: &Vector3<f64>, q: Id) -> M3 {
    let c = g.cos(q);
    let s = g.sin(q);
    let one_minus_c = g.linear(1.0, [(c, -1.0)]);
    let k = axis.cross_matrix();
    let aat = axis * axis.transpose();
    let mut r = [[g.num(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let id = if i == j { 1.0 } else { 0.0 };
            r[i][j] = g.linear(0.0, [(c, id), (s, k[(i, j)]), (one_minus_c, aat[(i, j)])]);
        }
    }
    r
}

pub(crate) use crate::mechanism::gbar;

/// Builds the symbolic kinematics of every body; coordinate k is the graph symbol k.
pub fn kinematics(g: &mut Graph, mech: &Mechanism) -> Kinematics {
    let nb = mech.bodies.len();
    let zero = g.num(0.0);
    let one = g.num(1.0);
    let mut height = vec![zero; nb];
    let mut up = vec![[zero; 3]; nb];
    let mut jacobian: Vec<Vec<(usize, V3, V3)>> = vec![Vec::new(); nb];

    // The platform: pose (x, y, 0, Rz(theta)); a fixed base does not move.
    up[0] = [zero, zero, one];
    if mech.pose_len() == 3 {
        let th = g.sym(2);
        let c = g.cos(th);
        let s = g.sin(th);
        let ms = g.neg(s);
        jacobian[0] = vec![
            (0, [c, ms, zero], [zero; 3]),
            (1, [s, c, zero], [zero; 3]),
            (2, [zero; 3], [zero, zero, one]),
        ];
    }

    for b in 1..nb {
        let body = &mech.bodies[b];
        let joint = body.joint.as_ref().expect("non-root bodies have a joint");
        let parent = body.parent.expect("non-root bodies have a parent");
        let q = g.sym(joint.coord as u32);
        let Frame { rot, pos } = joint.origin;
        let rc = num33(g, &rot);
        let pc = num3(g, &pos);
        let (r_rel, p_rel) = match joint.motion {
            Motion::Revolute => {
                let rj = rotation(g, &joint.axis, q);
                (mat_mat(g, &rc, &rj), pc)
            }
            Motion::Prismatic => {
                let axis = rot * joint.axis;
                let d = [g.scale(axis.x, q), g.scale(axis.y, q), g.scale(axis.z, q)];
                (rc, add3(g, &pc, &d))
            }
        };
        // Potential energy terms: height and world-z row.
        let dz = dot(g, &up[parent], &p_rel);
        height[b] = g.add(height[parent], dz);
        up[b] = row_mat(g, &up[parent], &r_rel);
        // Body-frame Jacobians: propagate the parent's columns, then add the joint's own.
        let mut cols = Vec::with_capacity(jacobian[parent].len() + 1);
        for (k, jv, jw) in jacobian[parent].clone() {
            let wxp = cross(g, &jw, &p_rel);
            let v = add3(g, &jv, &wxp);
            cols.push((k, mat_t_vec(g, &r_rel, &v), mat_t_vec(g, &r_rel, &jw)));
        }
        let axis = num3(g, &joint.axis);
        match joint.motion {
            Motion::Revolute => cols.push((joint.coord, [zero; 3], axis)),
            Motion::Prismatic => cols.push((joint.coord, axis, [zero; 3])),
        }
        jacobian[b] = cols;
    }
    Kinematics {
        height,
        up,
        jacobian,
    }
}
