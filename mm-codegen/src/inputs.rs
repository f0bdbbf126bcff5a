//! The input vector of the model's tapes: where q, z, zd, zd_dot, e_z, the parameters a and
//! the torques u sit ([`Layout`]; the runtime's q/z/u layout is `mm_runtime::Layout`).

/// Where each group of input symbols sits in the input vector of the model's tapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Number of generalized coordinates N.
    pub n_q: usize,
    /// Size m + p of z.
    pub n_z: usize,
    /// Number of standard parameters P: 10 per body, then the actuator parameters.
    pub n_p: usize,
    /// Size of u: m + p, or more on an over-actuated platform.
    pub n_u: usize,
}

impl Layout {
    /// Number of state and reference inputs: q, z, zd, zd_dot, e_z. The parameter symbols a
    /// (P) and the input torques u (NU) follow them.
    pub fn len(&self) -> usize {
        self.n_q + 4 * self.n_z
    }

    /// First symbol of the standard parameters a.
    pub fn a(&self) -> usize {
        self.len()
    }

    /// First symbol of the input torques u.
    pub fn u(&self) -> usize {
        self.len() + self.n_p
    }

    /// Number of symbols of every input group, parameters and torques included.
    pub fn len_all(&self) -> usize {
        self.len() + self.n_p + self.n_u
    }

    /// Whether there are no inputs (never, for a valid mechanism).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// First symbol of z.
    pub fn z(&self) -> usize {
        self.n_q
    }

    /// First symbol of zd.
    pub fn zd(&self) -> usize {
        self.n_q + self.n_z
    }

    /// First symbol of zd_dot.
    pub fn zd_dot(&self) -> usize {
        self.n_q + 2 * self.n_z
    }

    /// First symbol of e_z.
    pub fn e_z(&self) -> usize {
        self.n_q + 3 * self.n_z
    }
}
