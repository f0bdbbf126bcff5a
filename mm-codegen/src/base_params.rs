//! Base (minimal) parameters: the independent column combinations of the regressor.
//!
//! Y_k is sampled at random arguments, its columns are scaled to unit norm, and a
//! column-pivoted Householder QR (Businger-Golub: the pivot is the remaining column of largest
//! norm, which makes the factorization rank-revealing) picks the independent columns: column k of
//! the pivoted order is independent when `|R_kk| > BASE_TOLERANCE * |R_00|`. The dependent
//! columns are then written as combinations of the independent ones by least squares, which gives
//! the standard-to-base map: `a_base = K a`, with `Y_base = Y_k[:, independent]` and
//! `Y_k a == Y_base (K a)` for every `a`.
//!
//! (nalgebra's `ColPivQR` pivots on the largest single entry, which does not reveal rank
//! reliably, hence the small factorization here.)

use nalgebra::DMatrix;

/// Relative tolerance on the pivoted QR diagonal for a column to count as independent.
pub const BASE_TOLERANCE: f64 = 1e-8;

/// Coefficients of the map smaller than this are rounded to zero.
pub const MAP_EPS: f64 = 1e-10;

/// The base parameters of a regressor.
#[derive(Clone, Debug)]
pub struct BaseParams {
    /// Indices of the standard parameters whose columns form the base regressor (ascending).
    pub independent: Vec<usize>,
    /// The map K (base x standard): `a_base = K a`.
    pub map: DMatrix<f64>,
    /// The relative tolerance used.
    pub tolerance: f64,
    /// Largest residual of the least-squares fit of the dependent columns, relative to the
    /// largest column norm.
    pub fit_residual: f64,
}

/// Column-pivoted Householder QR (rank-revealing: the pivot is the remaining column of largest
/// norm); returns the pivot order and |R_kk| in that order. Used for the base parameters and for
/// the identifiable parameters of measured data.
pub fn pivoted_qr(mut a: DMatrix<f64>) -> (Vec<usize>, Vec<f64>) {
    let (m, n) = a.shape();
    let mut perm: Vec<usize> = (0..n).collect();
    let mut diag = Vec::with_capacity(n.min(m));
    for k in 0..n.min(m) {
        // Pivot: the remaining column with the largest norm below row k.
        let (mut best, mut best_norm) = (k, -1.0);
        for j in k..n {
            let nj = a.view((k, j), (m - k, 1)).norm_squared();
            if nj > best_norm {
                best = j;
                best_norm = nj;
            }
        }
        a.swap_columns(k, best);
        perm.swap(k, best);
        let norm = best_norm.sqrt();
        diag.push(norm);
        if norm == 0.0 {
            break;
        }
        // Householder reflection that zeroes column k below the diagonal.
        let mut v = a.view((k, k), (m - k, 1)).clone_owned();
        let alpha = if v[0] >= 0.0 { -norm } else { norm };
        v[0] -= alpha;
        let vn = v.norm_squared();
        if vn > 0.0 {
            for j in k..n {
                let mut col = a.view_mut((k, j), (m - k, 1));
                let f = 2.0 * v.dot(&col) / vn;
                col -= &v * f;
            }
        }
    }
    (perm, diag)
}

/// Columns of `a` kept in order when independent of those kept before (Gram-Schmidt with
/// re-orthogonalization; a column is independent when its residual norm exceeds `tol`).
fn natural_order_columns(a: &DMatrix<f64>, tol: f64) -> Vec<usize> {
    let mut basis: Vec<nalgebra::DVector<f64>> = Vec::new();
    let mut kept = Vec::new();
    for j in 0..a.ncols() {
        let mut r = a.column(j).clone_owned();
        for _ in 0..2 {
            for b in &basis {
                let c = b.dot(&r);
                r.axpy(-c, b, 1.0);
            }
        }
        let n = r.norm();
        if n > tol {
            basis.push(r / n);
            kept.push(j);
        }
    }
    kept
}

/// Finds the base parameters of a regressor sampled as the rows of `y` (samples x P).
pub fn base_parameters(y: &DMatrix<f64>) -> BaseParams {
    let p = y.ncols();
    let norms: Vec<f64> = (0..p).map(|j| y.column(j).norm()).collect();
    let scale = norms
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut scaled = y.clone();
    for (j, &nj) in norms.iter().enumerate() {
        if nj > 1e-14 * scale {
            scaled.column_mut(j).unscale_mut(nj);
        } else {
            scaled.column_mut(j).fill(0.0);
        }
    }
    let scaled_copy = scaled.clone();
    let (perm, diag) = pivoted_qr(scaled);
    let r00 = diag.first().copied().unwrap_or(0.0);
    let rank = diag
        .iter()
        .take_while(|&&d| r00 > 0.0 && d > BASE_TOLERANCE * r00)
        .count();
    // The rank comes from the pivoted QR; the columns themselves are chosen in the natural
    // parameter order (a column is kept when it is independent of the columns kept before
    // it), so that each base parameter is named after the first standard parameter of its
    // group, as identification tools usually present them. Should the greedy pass disagree
    // with the rank, the pivoted set is used.
    let greedy = natural_order_columns(&scaled_copy, BASE_TOLERANCE * r00);
    let mut independent: Vec<usize> = if greedy.len() == rank {
        greedy
    } else {
        perm[..rank].to_vec()
    };
    independent.sort_unstable();
    let dependent: Vec<usize> = (0..p).filter(|j| !independent.contains(j)).collect();

    let yb = y.select_columns(independent.iter());
    let mut map = DMatrix::zeros(rank, p);
    for (i, &j) in independent.iter().enumerate() {
        map[(i, j)] = 1.0;
    }
    let mut fit_residual: f64 = 0.0;
    if !dependent.is_empty() && rank > 0 {
        let yd = y.select_columns(dependent.iter());
        let svd = yb.clone().svd(true, true);
        let beta = svd
            .solve(&yd, 1e-14 * svd.singular_values.max())
            .unwrap_or_else(|_| DMatrix::zeros(rank, dependent.len()));
        let beta = beta.map(|x| if x.abs() < MAP_EPS { 0.0 } else { x });
        let resid = &yb * &beta - &yd;
        fit_residual = resid.amax() / scale;
        for (c, &j) in dependent.iter().enumerate() {
            for i in 0..rank {
                map[(i, j)] = beta[(i, c)];
            }
        }
    }
    BaseParams {
        independent,
        map,
        tolerance: BASE_TOLERANCE,
        fit_residual,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_dependent_columns_and_their_map() {
        // Columns: c0, c1, c2 = 2 c0 - c1, c3 = 0, c4.
        let mut y = DMatrix::zeros(6, 5);
        for r in 0..6 {
            let t = r as f64 + 1.0;
            y[(r, 0)] = t.sin();
            y[(r, 1)] = t.cos() * 3.0;
            y[(r, 2)] = 2.0 * y[(r, 0)] - y[(r, 1)];
            y[(r, 4)] = t * t;
        }
        let b = base_parameters(&y);
        assert_eq!(b.independent.len(), 3);
        assert!(b.independent.contains(&4));
        let a = nalgebra::DVector::from_vec(vec![1.0, -2.0, 0.5, 7.0, 3.0]);
        let base_a = &b.map * &a;
        let y_base = y.select_columns(b.independent.iter());
        let lhs = &y * &a;
        let rhs = &y_base * &base_a;
        assert!((lhs - rhs).amax() < 1e-12);
        assert!(b.fit_residual < 1e-12);
    }
}
