//! Physically consistent identification (`mm identify --method consistent`): the standard
//! parameters that fit the data best while every body's pseudo-inertia is positive definite
//! (Wensing, Kim and Slotine 2017).
//!
//! A body's standard parameters `[m, h = m c, I about its frame origin]` are those of a physical
//! mass distribution exactly when its pseudo-inertia
//!
//! ```text
//! J = [ Sigma  h ]      Sigma = tr(I)/2 E - I,
//!     [ h^T    m ]
//! ```
//!
//! is positive semidefinite. The fit parameterizes J by its log-Cholesky factor (Rucker and
//! Wensing 2022): `J = U U^T` with U upper triangular, its diagonal `exp(d_i)` and its six
//! off-diagonal entries free, so that every value of the ten numbers is a physical body and every
//! physical body with J positive definite has one. It minimizes
//!
//! ```text
//! f(theta) = |W K a(theta) - y|^2 + rho |a(theta) - a_nom|^2
//! ```
//!
//! (W the stacked base regressor, K the standard-to-base map, `rho = RHO` times the mean
//! diagonal of `K^T W^T W K`: a small pull towards the description's values that fixes the
//! directions the data does not see) by Levenberg-Marquardt from the description's parameters,
//! with the Jacobian of `a(theta)` by central differences, body by body. Friction and actuator
//! parameters follow the bodies' (see `mm_codegen::actuation`): viscous, Coulomb and armature
//! values are `exp(t)` (non-negative), offsets are free. Pure Rust, no solver binary.

use nalgebra::{DMatrix, DVector, Matrix4, SymmetricEigen};

/// The weight of the pull towards the description's values, relative to the data's.
pub const RHO: f64 = 1e-9;

/// Largest number of Levenberg-Marquardt iterations.
pub const MAX_ITERATIONS: usize = 500;

/// A body's pseudo-inertia from its standard parameters.
pub fn pseudo_inertia(p: &[f64]) -> Matrix4<f64> {
    let (m, h) = (p[0], [p[1], p[2], p[3]]);
    let i = mm_codegen::origin_inertia(p);
    let sigma = nalgebra::Matrix3::identity() * (0.5 * i.trace()) - i;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    for k in 0..3 {
        j[(k, 3)] = h[k];
        j[(3, k)] = h[k];
    }
    j[(3, 3)] = m;
    j
}

/// The smallest eigenvalue of a body's pseudo-inertia (>= 0: physically consistent).
pub fn min_eigenvalue(p: &[f64]) -> f64 {
    SymmetricEigen::new(pseudo_inertia(p)).eigenvalues.min()
}

/// The smallest second moment about the mass centre a written body keeps, relative to its
/// largest ([`strictly_physical`]): far above the round-off at which the description loader
/// refuses a principal moment (1e-12 of the largest), far below what a torque fit resolves.
pub const MARGIN: f64 = 1e-8;

/// A body at the boundary of physical consistency (its pseudo-inertia positive semidefinite
/// to round-off, as the consistent fit may leave it: a rod, a point mass) moved strictly inside:
/// the second moment about the mass centre `Sigma_c` raised by `delta E`,
/// `delta = MARGIN sigma_max - sigma_min` (the inertia about the centre by `2 delta E`), so that
/// every principal moment is positive and the triangle inequality strict. A body whose smallest
/// `sigma` is at least `MARGIN / 2` of its largest is left alone, and so is one that is not
/// physical beyond round-off (below `-MARGIN sigma_max`: the loader refuses it by name).
/// Returns the parameters and delta (0 when nothing moved).
pub fn strictly_physical(p: &[f64]) -> ([f64; 10], f64) {
    let mut out = [0.0; 10];
    out.copy_from_slice(&p[..10]);
    let m = p[0];
    if m.is_nan() || m <= 0.0 {
        return (out, 0.0);
    }
    let c = nalgebra::Vector3::new(p[1], p[2], p[3]) / m;
    let shift = (nalgebra::Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    let i_c = mm_codegen::origin_inertia(p) - shift;
    let sigma = nalgebra::Matrix3::identity() * (0.5 * i_c.trace()) - i_c;
    let ev = SymmetricEigen::new(sigma).eigenvalues;
    let (low, high) = (ev.min(), ev.max().max(f64::MIN_POSITIVE));
    // Within half the margin (so that a body once moved is not moved again), not beyond
    // round-off outside.
    if low >= 0.5 * MARGIN * high || low < -MARGIN * high {
        return (out, 0.0);
    }
    let delta = MARGIN * high - low;
    let i_o = i_c + nalgebra::Matrix3::identity() * (2.0 * delta) + shift;
    let h = [p[1], p[2], p[3]];
    (mm_codegen::standard_params(m, h, &i_o), delta)
}

/// The standard parameters of a pseudo-inertia.
fn params_of(j: &Matrix4<f64>) -> [f64; 10] {
    let sigma = j.fixed_view::<3, 3>(0, 0);
    let i = nalgebra::Matrix3::identity() * sigma.trace() - sigma;
    mm_codegen::standard_params(j[(3, 3)], [j[(0, 3)], j[(1, 3)], j[(2, 3)]], &i)
}

/// `U` from the ten log-Cholesky numbers: diagonal `exp(theta[0..4])`, then the entries
/// (0,1), (0,2), (0,3), (1,2), (1,3), (2,3).
fn factor(theta: &[f64]) -> Matrix4<f64> {
    let mut u = Matrix4::zeros();
    for k in 0..4 {
        u[(k, k)] = theta[k].exp();
    }
    let upper = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    for (n, &(r, c)) in upper.iter().enumerate() {
        u[(r, c)] = theta[4 + n];
    }
    u
}

/// A body's standard parameters from its ten log-Cholesky numbers.
fn body_params(theta: &[f64]) -> [f64; 10] {
    let u = factor(theta);
    params_of(&(u * u.transpose()))
}

/// The log-Cholesky numbers of a body's standard parameters; a pseudo-inertia that is not
/// positive definite is first moved by the least multiple of the identity that makes its
/// smallest eigenvalue `1e-9` of its largest.
fn log_cholesky(p: &[f64]) -> [f64; 10] {
    let mut j = pseudo_inertia(p);
    let eig = SymmetricEigen::new(j);
    let floor = 1e-9 * eig.eigenvalues.amax().max(1e-12);
    let low = eig.eigenvalues.min();
    if low < floor {
        j += Matrix4::identity() * (floor - low);
    }
    // J = U U^T with U upper triangular: the Cholesky factor of the reversed matrix, reversed.
    let rev = |m: &Matrix4<f64>| Matrix4::from_fn(|r, c| m[(3 - r, 3 - c)]);
    let l = rev(&j)
        .cholesky()
        .map(|c| c.l())
        .unwrap_or_else(Matrix4::identity);
    let u = rev(&l);
    let mut theta = [0.0; 10];
    for k in 0..4 {
        theta[k] = u[(k, k)].max(1e-300).ln();
    }
    let upper = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    for (n, &(r, c)) in upper.iter().enumerate() {
        theta[4 + n] = u[(r, c)];
    }
    theta
}

/// The consistent fit.
#[derive(Clone, Debug)]
pub struct ConsistentFit {
    /// The standard parameters, every body consistent.
    pub standard: Vec<f64>,
    /// Levenberg-Marquardt iterations taken.
    pub iterations: usize,
    /// The smallest pseudo-inertia eigenvalue over the bodies.
    pub min_eigenvalue: f64,
}

/// Smallest starting value of a non-negative friction or actuator parameter (its log is the
/// start of the fit).
const NON_NEGATIVE_FLOOR: f64 = 1e-8;

/// Fits `a` (10 per body, then one entry per friction or actuator parameter) to
/// `|W K a - y|^2` (given as `h = K^T W^T W K`, `g = K^T W^T y`) with every body consistent
/// and the friction and actuator parameters flagged in `non_negative` at least 0, from `a_nom`.
pub fn fit(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    a_nom: &[f64],
    non_negative: &[bool],
) -> crate::Result<ConsistentFit> {
    let p = a_nom.len();
    let inertial = p.saturating_sub(non_negative.len());
    if !inertial.is_multiple_of(10) || h.nrows() != p || g.len() != p {
        return Err(
            format!("consistent fit: {inertial} inertial parameters, not 10 per body").into(),
        );
    }
    let bodies = inertial / 10;
    let rho = RHO * (0..p).map(|i| h[(i, i)]).sum::<f64>() / p as f64;
    let nom = DVector::from_column_slice(a_nom);
    let actuator = |k: usize, t: f64| if non_negative[k] { t.exp() } else { t };
    let params = |theta: &[f64]| -> DVector<f64> {
        DVector::from_iterator(
            p,
            (0..bodies)
                .flat_map(|b| body_params(&theta[10 * b..10 * b + 10]))
                .chain((0..non_negative.len()).map(|k| actuator(k, theta[inertial + k]))),
        )
    };
    let cost = |a: &DVector<f64>| -> f64 {
        let d = a - &nom;
        (a.transpose() * h * a)[0] - 2.0 * g.dot(a) + rho * d.norm_squared()
    };
    let mut theta: Vec<f64> = (0..bodies)
        .flat_map(|b| log_cholesky(&a_nom[10 * b..10 * b + 10]))
        .chain(non_negative.iter().enumerate().map(|(k, &pos)| {
            let v = a_nom[inertial + k];
            if pos {
                v.max(NON_NEGATIVE_FLOOR).ln()
            } else {
                v
            }
        }))
        .collect();
    let mut a = params(&theta);
    let mut f = cost(&a);
    let mut mu = 1e-3;
    let mut iterations = 0;
    for it in 0..MAX_ITERATIONS {
        iterations = it + 1;
        // Jacobian of a(theta): block diagonal, 10 x 10 per body, by central differences.
        let mut jac = DMatrix::<f64>::zeros(p, p);
        for b in 0..bodies {
            for k in 0..10 {
                let col = 10 * b + k;
                let step = 1e-6 * theta[col].abs().max(1e-3);
                let mut t = theta[10 * b..10 * b + 10].to_vec();
                t[k] += step;
                let plus = body_params(&t);
                t[k] -= 2.0 * step;
                let minus = body_params(&t);
                for r in 0..10 {
                    jac[(10 * b + r, col)] = (plus[r] - minus[r]) / (2.0 * step);
                }
            }
        }
        for (k, &pos) in non_negative.iter().enumerate() {
            let i = inertial + k;
            jac[(i, i)] = if pos { theta[i].exp() } else { 1.0 };
        }
        let resid = h * &a - g + (&a - &nom) * rho;
        let grad = jac.transpose() * &resid;
        let hess = jac.transpose() * (h + DMatrix::identity(p, p) * rho) * &jac;
        let mut improved = false;
        for _ in 0..30 {
            let mut lhs = hess.clone();
            for i in 0..p {
                lhs[(i, i)] += mu * hess[(i, i)].max(1e-300);
            }
            let Some(delta) = lhs.lu().solve(&(-&grad)) else {
                mu *= 10.0;
                continue;
            };
            let trial: Vec<f64> = theta.iter().zip(delta.iter()).map(|(t, d)| t + d).collect();
            let at = params(&trial);
            let ft = cost(&at);
            if ft.is_finite() && ft <= f {
                let gain = (f - ft) / f.abs().max(1e-300);
                theta = trial;
                a = at;
                f = ft;
                mu = (mu / 3.0).max(1e-12);
                improved = gain > 1e-15;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let standard: Vec<f64> = a.iter().copied().collect();
    let min_eigenvalue = (0..bodies)
        .map(|b| min_eigenvalue(&standard[10 * b..10 * b + 10]))
        .fold(f64::INFINITY, f64::min);
    Ok(ConsistentFit {
        standard,
        iterations,
        min_eigenvalue,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loader's test of an inertia about the mass centre: principal moments above 1e-12 of
    /// the largest, and the triangle inequality.
    fn loads(p: &[f64]) -> bool {
        let m = p[0];
        let c = nalgebra::Vector3::new(p[1], p[2], p[3]) / m;
        let shift = (nalgebra::Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        let mut ev: Vec<f64> = (mm_codegen::origin_inertia(p) - shift)
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .collect();
        ev.sort_by(f64::total_cmp);
        ev[0] > 1e-12 * ev[2] && ev[2] <= (ev[0] + ev[1]) * (1.0 + 1e-9)
    }

    #[test]
    fn a_rod_at_the_boundary_is_moved_strictly_inside_by_the_stated_margin() {
        // A thin rod of 1.2 kg, 0.2 m long along x, its centre at (0.1, 0, 0.05): moments
        // about the centre (0, m l^2 / 12, m l^2 / 12), to round-off 1e-15.
        let (m, c, side) = (1.2, [0.1, 0.0, 0.05], 1.2 * 0.04 / 12.0);
        let i_c = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-15, side, side));
        let cv = nalgebra::Vector3::from(c);
        let i_o =
            i_c + (nalgebra::Matrix3::identity() * cv.norm_squared() - cv * cv.transpose()) * m;
        let rod = mm_codegen::standard_params(m, [m * c[0], m * c[1], m * c[2]], &i_o);
        assert!(!loads(&rod), "the rod should be at the loader's boundary");
        let (fixed, delta) = strictly_physical(&rod);
        assert!(loads(&fixed), "{fixed:?}");
        assert!(delta > 0.0 && delta <= MARGIN * side, "delta {delta}");
        // Only the inertia moved, by 2 delta on the diagonal.
        assert_eq!(fixed[..4], rod[..4]);
        for (k, (a, b)) in fixed.iter().zip(&rod).enumerate().skip(4) {
            let want = if [4, 6, 9].contains(&k) {
                2.0 * delta
            } else {
                0.0
            };
            assert!((a - b - want).abs() < 1e-18, "{k}: {a} {b}");
        }
        // A body well inside is left alone, and so is one that is not physical.
        let (same, d0) = strictly_physical(&fixed.map(|x| x * 1.0));
        assert_eq!((same, d0 > 0.0), (fixed, false));
        let mut bad = rod;
        bad[4] -= 0.1;
        assert_eq!(strictly_physical(&bad), (bad, 0.0));
    }
}
