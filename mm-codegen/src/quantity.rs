//! The model's quantities, one list for the generator, the evaluator, the emitter and the CLI:
//! their names (as `mm eval` and the Python package key them), the emitted function names and
//! documentation, their inputs and their shapes.

use crate::inputs::Layout;

/// One quantity of the reduced model (6)-(7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    /// Gbar(q), N x (m+p): qdot = Gbar z.
    Gbar,
    /// Q*(q, a), (m+p) x (m+p).
    QStar,
    /// C*(q, z, a), (m+p) x (m+p).
    CStar,
    /// D*(q, a), m+p.
    DStar,
    /// F*(q, z, a), m+p: the friction and offset forces.
    FStar,
    /// B*(q), (m+p) x NU.
    BStar,
    /// C_k(q, z, a), (m+p) x (m+p): the Property 2 correction.
    Ck,
    /// Y_k(zd_dot, zd, e_z, z, q), (m+p) x P.
    Yk,
    /// Y_k a, m+p.
    Ya,
    /// Y_k^T e_z, P.
    Yte,
    /// The forward dynamics zdot, m+p.
    Zdot,
}

impl Quantity {
    /// Every quantity.
    pub const ALL: [Quantity; 11] = [
        Quantity::Gbar,
        Quantity::QStar,
        Quantity::CStar,
        Quantity::DStar,
        Quantity::FStar,
        Quantity::BStar,
        Quantity::Ck,
        Quantity::Yk,
        Quantity::Ya,
        Quantity::Yte,
        Quantity::Zdot,
    ];

    /// The quantities with a closed and a recursive form, between which the strategy chooses.
    pub const FORMS: [Quantity; 8] = [
        Quantity::QStar,
        Quantity::CStar,
        Quantity::DStar,
        Quantity::FStar,
        Quantity::Yk,
        Quantity::Ya,
        Quantity::Yte,
        Quantity::Zdot,
    ];

    /// The quantities `mm eval` prints and the Python `eval` returns, in order.
    pub const EVAL: [Quantity; 8] = [
        Quantity::Gbar,
        Quantity::QStar,
        Quantity::CStar,
        Quantity::DStar,
        Quantity::FStar,
        Quantity::BStar,
        Quantity::Ck,
        Quantity::Yk,
    ];

    /// The quantities the emitter writes as functions of their own, in order.
    pub const EMITTED: [Quantity; 9] = [
        Quantity::Gbar,
        Quantity::QStar,
        Quantity::CStar,
        Quantity::DStar,
        Quantity::FStar,
        Quantity::BStar,
        Quantity::Ck,
        Quantity::Yk,
        Quantity::Zdot,
    ];

    /// The name `mm eval`, `mm inspect` and the Python package use: `G`, `Q_star`, ...
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Gbar => "G",
            Quantity::QStar => "Q_star",
            Quantity::CStar => "C_star",
            Quantity::DStar => "D_star",
            Quantity::FStar => "F_star",
            Quantity::BStar => "B_star",
            Quantity::Ck => "C_k",
            Quantity::Yk => "Y_k",
            Quantity::Ya => "Y_a",
            Quantity::Yte => "Y_t_e",
            Quantity::Zdot => "zdot",
        }
    }

    /// The quantity of a name.
    pub fn from_name(name: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == name)
    }

    /// The emitted function (and `RobotModel` method) that computes it.
    pub fn fn_name(self) -> &'static str {
        match self {
            Quantity::Gbar => "gbar",
            Quantity::QStar => "q_star",
            Quantity::CStar => "c_star",
            Quantity::DStar => "d_star",
            Quantity::FStar => "f_star",
            Quantity::BStar => "b_star",
            Quantity::Ck => "c_k",
            Quantity::Yk => "y_k",
            Quantity::Ya => "y_a",
            Quantity::Yte => "y_t_e",
            Quantity::Zdot => "plant_terms",
        }
    }

    /// The input groups of its emitted function, in order.
    pub fn inputs(self) -> &'static [&'static str] {
        match self {
            Quantity::Gbar | Quantity::BStar => &["q"],
            Quantity::QStar | Quantity::DStar => &["q", "a"],
            Quantity::CStar | Quantity::FStar | Quantity::Ck => &["q", "z", "a"],
            Quantity::Yk => &["zd_dot", "zd", "e_z", "z", "q"],
            Quantity::Ya | Quantity::Yte => &["q", "z", "zd", "zd_dot", "e_z", "a"],
            Quantity::Zdot => &["q", "z", "a", "u"],
        }
    }

    /// (rows, columns) for N coordinates, m+p velocities, NU actuators and P parameters.
    pub fn shape(self, n: usize, nz: usize, nu: usize, p: usize) -> (usize, usize) {
        match self {
            Quantity::Gbar => (n, nz),
            Quantity::BStar => (nz, nu),
            Quantity::QStar | Quantity::CStar | Quantity::Ck => (nz, nz),
            Quantity::DStar | Quantity::FStar | Quantity::Ya | Quantity::Zdot => (nz, 1),
            Quantity::Yk => (nz, p),
            Quantity::Yte => (p, 1),
        }
    }

    /// Whether it is a vector (one column), not a matrix.
    pub fn is_vector(self) -> bool {
        matches!(
            self,
            Quantity::DStar | Quantity::FStar | Quantity::Ya | Quantity::Yte | Quantity::Zdot
        )
    }

    /// [`Quantity::shape`] for a model's layout (P the standard parameters).
    pub fn shape_in(self, l: Layout) -> (usize, usize) {
        self.shape(l.n_q, l.n_z, l.n_u, l.n_p)
    }

    /// The doc comment of its emitted function.
    pub fn doc(self) -> &'static str {
        match self {
            Quantity::Gbar => "Gbar(q) (N x (m+p)): qdot = Gbar(q) z, the rolling constraints' null space G in the platform block, the identity for the manipulator (paper (2), (7)).",
            Quantity::QStar => "Q*(q, a) = Gbar^T Q Gbar: the reduced inertia matrix of model (6).",
            Quantity::CStar => "C*(q, z, a) = Gbar^T (C Gbar + Q dGbar/dt): the reduced Coriolis matrix of model (6), C from Christoffel symbols (with the Q21 dG/dt term of the lower-left block).",
            Quantity::DStar => "D*(q, a) = Gbar^T D: the reduced gravity vector of model (6).",
            Quantity::FStar => "F*(q, z, a) = B* (f_v v + f_c s(v) + f_o), v = B*^T z: the reduced friction and offset forces of the actuated joints (zero without friction terms); model (6) reads Q* zdot + C* z + D* + F* = B* u.",
            Quantity::BStar => "B*(q) = Gbar^T B ((m+p) x NU): the reduced input matrix of model (6) (wheel torques u_m, joint torques u_r; more columns than rows on an over-actuated platform).",
            Quantity::Ck => "C_k(q, z, a): the Property 2 correction, dQ*/dt = (C* + C_k) + (C* + C_k)^T.",
            Quantity::Yk => "Y_k(zd_dot, zd, e_z, z, q) in the standard parameters: Y_k a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z (paper section 2.2, with the friction terms at the reference rates).",
            Quantity::Ya => "Y_k(zd_dot, zd, e_z, z, q) a.",
            Quantity::Yte => "Y_k(zd_dot, zd, e_z, z, q)^T e_z.",
            Quantity::Zdot => "The reduced forward dynamics of the plant, zdot = Q*(q, a)^-1 (B*(q) u - C*(q, z, a) z - D*(q, a) - F*(q, z, a)) (model (6)), the solve by an unrolled LDL^T factorization of Q*. A Q* that is not positive definite (a physically impossible a) gives non-finite values.",
        }
    }
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Quantity {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::Quantity;

    #[test]
    fn names_are_unique_and_round_trip() {
        for q in Quantity::ALL {
            assert_eq!(Quantity::from_name(q.name()), Some(q));
            assert_eq!(
                Quantity::ALL
                    .iter()
                    .filter(|o| o.name() == q.name())
                    .count(),
                1
            );
            assert_eq!(
                Quantity::ALL
                    .iter()
                    .filter(|o| o.fn_name() == q.fn_name())
                    .count(),
                1
            );
        }
        assert_eq!(Quantity::from_name("Q"), None);
    }
}
