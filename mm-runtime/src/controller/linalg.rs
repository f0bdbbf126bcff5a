//! Small dense linear algebra without allocation.

/// Largest pivot ratio of B* accepted before it counts as ill-conditioned (on an over-actuated
/// platform, the square root of the pivot ratio of B* B*^T).
pub const MAX_B_STAR_CONDITION: f64 = 1e12;

/// Solves `A x = b` in place by LU with partial pivoting (A row-major n x n, overwritten).
/// Returns the ratio of the largest to the smallest pivot (a cheap condition estimate; infinite
/// when A is singular).
pub(crate) fn lu_solve(a: &mut [f64], n: usize, b: &mut [f64]) -> f64 {
    let (mut pmax, mut pmin) = (0.0f64, f64::INFINITY);
    for k in 0..n {
        let mut piv = k;
        for i in k + 1..n {
            if libm::fabs(a[i * n + k]) > libm::fabs(a[piv * n + k]) {
                piv = i;
            }
        }
        let pv = libm::fabs(a[piv * n + k]);
        if pv < 1e-300 || !pv.is_finite() {
            return f64::INFINITY;
        }
        pmax = pmax.max(pv);
        pmin = pmin.min(pv);
        if piv != k {
            for c in 0..n {
                a.swap(k * n + c, piv * n + c);
            }
            b.swap(k, piv);
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for c in k..n {
                a[i * n + c] -= f * a[k * n + c];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[k * n + c] * b[c];
        }
        b[k] = s / a[k * n + k];
    }
    pmax / pmin
}

/// `out = M v` for a row-major `rows x cols` matrix.
pub(crate) fn mat_vec(m: &[f64], rows: usize, cols: usize, v: &[f64], out: &mut [f64]) {
    for r in 0..rows {
        let mut s = 0.0;
        for c in 0..cols {
            s += m[r * cols + c] * v[c];
        }
        out[r] = s;
    }
}

/// The actuator command u with `B* u = tau` into `u` (NU entries), with the conditioning check.
/// B* is NZ x NU (row-major). When it is square (NU = NZ) this is `u = B*^-1 tau` (B* copied
/// into `lu`, NZ x NZ); on an over-actuated platform (NU > NZ) it is the minimum-norm allocation
/// `u = B*^T (B* B*^T)^-1 tau`, the smallest |u| that produces tau, with `B* B*^T` in `lu`.
/// `tau` (NZ) is overwritten.
pub(crate) fn solve_b_star(
    t: f64,
    b_star: &[f64],
    lu: &mut [f64],
    (nz, nu): (usize, usize),
    tau: &mut [f64],
    u: &mut [f64],
) -> Result<(), crate::fault::Fault> {
    let ratio = if nu == nz {
        lu.copy_from_slice(&b_star[..nz * nz]);
        u[..nz].copy_from_slice(tau);
        lu_solve(lu, nz, u)
    } else {
        for r in 0..nz {
            for c in 0..nz {
                let mut s = 0.0;
                for k in 0..nu {
                    s += b_star[r * nu + k] * b_star[c * nu + k];
                }
                lu[r * nz + c] = s;
            }
        }
        // The pivots of B* B*^T scale as the squares of B*'s: their ratio's square root is
        // comparable with the square case's.
        let ratio = libm::sqrt(lu_solve(lu, nz, tau));
        for (j, uj) in u.iter_mut().enumerate().take(nu) {
            let mut s = 0.0;
            for r in 0..nz {
                s += b_star[r * nu + j] * tau[r];
            }
            *uj = s;
        }
        ratio
    };
    if ratio > MAX_B_STAR_CONDITION {
        return Err(crate::fault::Fault::SingularInput { t, ratio });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_norm_allocation_produces_tau_with_the_smallest_u() {
        // Two rows, three actuators: u = B^T (B B^T)^-1 tau solves B u = tau, and any other
        // solution (u + a null vector of B) is longer.
        let b = [1.0, 0.0, 1.0, 0.0, 1.0, -1.0];
        let tau = [2.0, -1.0];
        let (mut lu, mut t, mut u) = ([0.0; 4], tau, [0.0; 3]);
        solve_b_star(0.0, &b, &mut lu, (2, 3), &mut t, &mut u).unwrap();
        let mut bu = [0.0; 2];
        mat_vec(&b, 2, 3, &u, &mut bu);
        assert!((bu[0] - tau[0]).abs() < 1e-14 && (bu[1] - tau[1]).abs() < 1e-14);
        let null = [-1.0, 1.0, 1.0];
        for s in [-0.5, 0.1, 0.3] {
            let v: Vec<f64> = u.iter().zip(null).map(|(a, n)| a + s * n).collect();
            let norm = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>();
            assert!(norm(&v) > norm(&u));
        }
        // Square: the plain solve.
        let (mut lu, mut t, mut u) = ([0.0; 4], [3.0, 4.0], [0.0; 2]);
        solve_b_star(0.0, &[2.0, 0.0, 0.0, 4.0], &mut lu, (2, 2), &mut t, &mut u).unwrap();
        assert_eq!(u, [1.5, 1.0]);
    }
}
