//! A body's ten standard parameters `pi = [m, m c, I_o]` (its mass, its first moment and its
//! inertia about the body origin), packed in [`PARAM_SUFFIXES`] order: what the mechanism's
//! bodies carry and every derivation, identification and export reads.

/// Suffixes of the ten standard parameters of a body, in order.
pub const PARAM_SUFFIXES: [&str; 10] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// A body's standard parameters, in [`PARAM_SUFFIXES`] order, from its mass `m`, its first
/// moment `mc` (m times the mass centre) and its inertia `io` about the body origin.
pub fn standard_params(m: f64, mc: [f64; 3], io: &nalgebra::Matrix3<f64>) -> [f64; 10] {
    [
        m,
        mc[0],
        mc[1],
        mc[2],
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ]
}

/// The inertia about the body origin of a body's standard parameters `p` (10 entries, in
/// [`PARAM_SUFFIXES`] order).
pub fn origin_inertia(p: &[f64]) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9])
}
