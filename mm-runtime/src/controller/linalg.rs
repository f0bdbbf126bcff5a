//! Small dense linear algebra without allocation.

/// Largest pivot ratio of B* accepted before it counts as ill-conditioned.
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

/// B*^-1 tau into `u` (B* copied into `lu`), with the conditioning check.
pub(crate) fn solve_b_star(
    t: f64,
    b_star: &[f64],
    lu: &mut [f64],
    nz: usize,
    u: &mut [f64],
) -> Result<(), super::Fault> {
    lu.copy_from_slice(b_star);
    let ratio = lu_solve(lu, nz, u);
    if ratio > MAX_B_STAR_CONDITION {
        return Err(super::Fault::SingularInput { t, ratio });
    }
    Ok(())
}
