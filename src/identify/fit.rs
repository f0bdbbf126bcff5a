//! The fit of `mm identify`: the stacked base regressor, its identifiable columns, and the
//! estimate by OLS, WLS or the physically consistent method.

use super::data::{derive, Data};
use super::RANK_TOLERANCE;
use mm_codegen::pivoted_qr;
use mm_runtime::{ParamSet, RobotModel};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::path::Path;

/// The identification method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Ordinary least squares.
    Ols,
    /// Least squares with each joint's rows weighted by its inverse residual deviation.
    Wls,
    /// Physically consistent least squares: every body's pseudo-inertia positive
    /// semidefinite ([`crate::consistent`]).
    Consistent,
    /// No fit: an identified description checked against new data (`--validate`).
    Validate,
}

/// The result of an identification (what `mm identify --json` prints).
#[derive(Clone, Debug, Serialize)]
pub struct Identified {
    /// The joints with a `tau:` column, in z order.
    pub joints: Vec<String>,
    /// RMSE of the description's torques on the data, per joint (N m or N).
    pub rmse_nominal: Vec<f64>,
    /// RMSE of the identified torques on the data, per joint.
    pub rmse_identified: Vec<f64>,
    /// The method.
    pub method: Method,
    /// Samples read, and the rows (equations) fitted.
    pub samples: usize,
    /// Rows of the stacked regressor.
    pub rows: usize,
    /// The low-pass cut-off used for derivatives, Hz (none when the file gave every one).
    pub cutoff_hz: Option<f64>,
    /// Whether the data were resampled onto a uniform grid.
    pub resampled: bool,
    /// Base parameter names.
    pub base_names: Vec<String>,
    /// Their description values.
    pub base_nominal: Vec<f64>,
    /// Their identified values (description values where unidentifiable).
    pub base_identified: Vec<f64>,
    /// Their standard deviations (0 where unidentifiable).
    pub base_std: Vec<f64>,
    /// The bodies the written description (`-o`) moved strictly inside the physical set
    /// ([`crate::consistent::strictly_physical`]): at the boundary the fit may reach, the
    /// description loader would refuse a principal moment of 0.
    pub margins: Vec<BodyMargin>,
    /// Where [`Identified::margins`] is not empty: the torque RMSE per joint, on the fitted
    /// data, of the description `-o` wrote (the margins' effect on the fit is its difference
    /// from [`Identified::rmse_identified`]); `None` otherwise (the written description is the
    /// fit's, and `--validate` on the same data gives `rmse_identified` back).
    pub rmse_written: Option<Vec<f64>>,
    /// Why `-o` could not write the identified description (the fit itself stands; `mm
    /// identify` prints its table, then this error).
    #[serde(skip)]
    pub write_error: Option<String>,
    /// The standard deviation relative to the identified value, %; `None` where that has no
    /// meaning: an unidentifiable parameter, or a value at 0 or indistinguishable from it (below
    /// 1e-9 of the larger of its description value and its deviation: an estimate held at a
    /// bound, such as a friction coefficient at 0 in the consistent fit). The table prints `-`.
    pub base_std_percent: Vec<Option<f64>>,
    /// Whether each is identifiable from the data.
    pub identifiable: Vec<bool>,
    /// The rank of the scaled regressor, and the relative tolerance that decided it.
    pub rank: usize,
    /// [`RANK_TOLERANCE`].
    pub rank_tolerance: f64,
    /// Condition number of the (scaled) regressor of the identifiable parameters.
    pub condition: f64,
    /// Per joint, (t, measured force - predicted force) of the description and of the fit, at
    /// every sample that gave a row (for the residual figure).
    #[serde(skip)]
    pub residuals: Vec<[Vec<(f64, f64)>; 2]>,
    /// The consistent method's standard parameters (10 per body, then the friction and actuator
    /// ones) and the smallest eigenvalue of
    /// their pseudo-inertias.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub standard_identified: Option<Vec<f64>>,
    /// The smallest pseudo-inertia eigenvalue of the consistent fit's bodies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_pseudo_inertia_eigenvalue: Option<f64>,
}

/// The stacked regressor W (rows: the used samples times the joints with torques; columns:
/// the base parameters) and the measured generalized forces y = B* u.
fn stack<M: RobotModel + ?Sized>(
    model: &M,
    data: &Data,
    joints: &[usize],
    used: &[usize],
    origin: &Path,
) -> Result<(DMatrix<f64>, DVector<f64>), String> {
    let d = model.dims();
    let (nz, nu, pb) = (d.nz, d.nu, d.p_base);
    let rows = used.len() * joints.len();
    let mut w = DMatrix::<f64>::zeros(rows, pb);
    let mut y = DVector::<f64>::zeros(rows);
    let (mut yk, mut b) = (vec![0.0; nz * pb], vec![0.0; nz * nu]);
    let zero = vec![0.0; nz];
    for (r, &k) in used.iter().enumerate() {
        let (q, z, zdot, tau) = (&data.q[k], &data.z[k], &data.zdot[k], &data.tau[k]);
        model.y_k(ParamSet::Base, zdot, z, &zero, z, q, &mut yk);
        model.b_star(q, &mut b);
        for (j, &i) in joints.iter().enumerate() {
            let row = r * joints.len() + j;
            for c in 0..pb {
                w[(row, c)] = yk[i * pb + c];
            }
            let mut bu = 0.0;
            for c in 0..nu {
                if b[i * nu + c] != 0.0 && !data.given[3][c] {
                    return Err(format!(
                        "{}: the equation of {} needs tau:{} (B* couples them)",
                        origin.display(),
                        model.z_names()[i],
                        model.u_names()[c]
                    ));
                }
                bu += b[i * nu + c] * tau[c];
            }
            y[row] = bu;
        }
    }
    Ok((w, y))
}

/// The columns of `w` that the data excite, ascending: the rank-revealing pivoted QR of `w` with
/// its columns scaled to unit norm keeps the pivots above [`RANK_TOLERANCE`] times the largest.
pub fn excited_columns(w: &DMatrix<f64>) -> Vec<usize> {
    let mut scaled = w.clone();
    for mut c in scaled.column_iter_mut() {
        let n = c.norm();
        if n > 0.0 {
            c /= n;
        }
    }
    let (perm, diag) = pivoted_qr(scaled);
    let top = diag.first().copied().unwrap_or(0.0);
    let rank = diag
        .iter()
        .take_while(|&&v| top > 0.0 && v > RANK_TOLERANCE * top)
        .count();
    let mut cols = perm[..rank].to_vec();
    cols.sort_unstable();
    cols
}

/// The equations of the data: the derivatives filled in, the joints with torques, the samples
/// that give rows, and the stacked regressor with its right-hand side.
pub(super) struct Equations {
    /// The cut-off frequency used, Hz, if any derivative was computed.
    pub(super) fc: Option<f64>,
    /// The entries of z with a torque column, in row order.
    pub(super) joints: Vec<usize>,
    /// The samples that give rows.
    pub(super) used: Vec<usize>,
    /// The stacked base regressor.
    pub(super) w: DMatrix<f64>,
    /// The stacked torques.
    pub(super) y: DVector<f64>,
}

pub(super) fn equations<M: RobotModel + ?Sized>(
    model: &M,
    data: &mut Data,
    cutoff: Option<f64>,
    origin: &Path,
) -> Result<Equations, String> {
    let d = model.dims();
    // The q index of each entry of z: the wheel angles then the joints.
    let zq: Vec<usize> = (0..d.nz).map(|i| d.layout.q_of_z(i)).collect();
    let (fc, edge) = derive(data, cutoff, &zq);
    // One equation per entry of z whose joint's torque is given (B* may couple others in).
    let joints: Vec<usize> = (0..d.nz)
        .filter(|&i| data.given[3][d.layout.u_of_z(i)])
        .collect();
    let m = data.t.len();
    if m <= 2 * edge {
        return Err(format!(
            "{}: {m} samples, all within the filter's {edge}-sample settling at the ends",
            origin.display()
        ));
    }
    let used: Vec<usize> = (edge..m - edge).collect();
    let (w, y) = stack(model, data, &joints, &used, origin)?;
    // Least squares squares the rows: numbers whose squares overflow cannot be fitted (the
    // result would be infinite or NaN, not an error).
    if !(w.norm_squared().is_finite() && y.norm_squared().is_finite()) {
        let largest = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        return Err(format!(
            "{}: the data's numbers are too large to fit in floating point (largest |torque| {:e}, largest regressor entry {:e}): check the file's units and columns",
            origin.display(),
            largest(y.as_slice()),
            largest(w.as_slice())
        ));
    }
    Ok(Equations {
        fc,
        joints,
        used,
        w,
        y,
    })
}

/// Fits the base parameters of `model` to `data`.
pub fn identify<M: RobotModel + ?Sized>(
    model: &M,
    mut data: Data,
    method: Method,
    cutoff: Option<f64>,
    origin: &Path,
) -> crate::Result<Identified> {
    let d = model.dims();
    let pb = d.p_base;
    if let Some(c) = cutoff {
        let nyquist = 0.5 / (data.t[1] - data.t[0]);
        if !(c.is_finite() && c > 0.0 && c < nyquist) {
            return Err(format!(
                "--cutoff {c}: must be a frequency in (0, {nyquist}) Hz (the data's Nyquist frequency)"
            ).into());
        }
    }
    let Equations {
        fc,
        joints,
        used,
        w,
        y,
    } = equations(model, &mut data, cutoff, origin)?;
    let m = data.t.len();
    let rows = used.len() * joints.len();
    let a_nom = model.param_values(ParamSet::Base).to_vec();
    let norms: Vec<f64> = (0..pb).map(|c| w.column(c).norm()).collect();
    let id = excited_columns(&w);
    let rank = id.len();
    let mut identifiable = vec![false; pb];
    for &c in &id {
        identifiable[c] = true;
    }
    if rows <= id.len() {
        return Err(format!(
            "{}: {rows} equations for {} identifiable parameters: too few samples (no residual to estimate the deviations from)",
            origin.display(),
            id.len()
        ).into());
    }
    // Right-hand side without the held (unidentifiable) parameters.
    let mut rhs = y.clone();
    for c in (0..pb).filter(|&c| !identifiable[c]) {
        rhs.axpy(-a_nom[c], &w.column(c).clone_owned(), 1.0);
    }
    let wid = DMatrix::from_fn(rows, id.len(), |r, j| w[(r, id[j])] / norms[id[j]]);
    // (solution, its covariance, condition number, unweighted residual)
    type Solved = (DVector<f64>, DMatrix<f64>, f64, DVector<f64>);
    let solve = |weights: &[f64]| -> Result<Solved, String> {
        let mut a = wid.clone();
        let mut bvec = rhs.clone();
        for r in 0..rows {
            let s = weights[r % joints.len()];
            a.row_mut(r).scale_mut(s);
            bvec[r] *= s;
        }
        let svd = a.clone().svd(true, true);
        let x = svd.solve(&bvec, 0.0).map_err(|e| e.to_string())?;
        let res = &bvec - &a * &x;
        let sigma2 = res.norm_squared() / (rows - id.len()) as f64;
        let s = &svd.singular_values;
        let v = svd.v_t.as_ref().ok_or("the SVD has no V")?.transpose();
        let cov = &v * DMatrix::from_diagonal(&s.map(|x| 1.0 / (x * x))) * v.transpose() * sigma2;
        let cond = s.max() / s.min();
        let unweighted = &rhs - &wid * &x;
        Ok((x, cov, cond, unweighted))
    };
    let ones = vec![1.0; joints.len()];
    let (mut x, mut cov, mut cond, res) = solve(&ones)?;
    if method == Method::Wls {
        let per_joint: Vec<f64> = (0..joints.len())
            .map(|j| {
                let s: f64 = (j..rows)
                    .step_by(joints.len())
                    .map(|r| res[r] * res[r])
                    .sum();
                (s / used.len() as f64).sqrt()
            })
            .collect();
        let floor = per_joint.iter().cloned().fold(0.0, f64::max) * 1e-12 + f64::MIN_POSITIVE;
        let weights: Vec<f64> = per_joint.iter().map(|s| 1.0 / s.max(floor)).collect();
        (x, cov, cond, _) = solve(&weights)?;
    }
    let mut a_id = a_nom.clone();
    let mut std = vec![0.0; pb];
    for (j, &c) in id.iter().enumerate() {
        a_id[c] = x[j] / norms[c];
        std[c] = cov[(j, j)].max(0.0).sqrt() / norms[c];
    }
    let mut consistent = None;
    if method == Method::Consistent {
        let k = DMatrix::from_row_slice(pb, d.p, model.base_map());
        let wk = &w * &k;
        let h = wk.transpose() * &wk;
        let g = wk.transpose() * &y;
        let non_negative: Vec<bool> = model
            .actuator_params()
            .iter()
            .map(|a| a.term.non_negative())
            .collect();
        let c = crate::consistent::fit(
            &h,
            &g,
            model.param_values(ParamSet::Standard),
            &non_negative,
        )?;
        let base = &k * DVector::from_column_slice(&c.standard);
        a_id = base.iter().copied().collect();
        consistent = Some(c);
    }
    let rmse = |a: &[f64]| joint_rmse(&w, &y, a, joints.len(), used.len());
    let residuals = residual_series(&w, &y, [&a_nom, &a_id], &data.t, &used, joints.len());
    Ok(Identified {
        joints: joints
            .iter()
            .map(|&i| model.z_names()[i].to_string())
            .collect(),
        rmse_nominal: rmse(&a_nom),
        rmse_identified: rmse(&a_id),
        method,
        samples: m,
        rows,
        cutoff_hz: fc,
        resampled: data.resampled,
        base_names: model
            .param_names(ParamSet::Base)
            .iter()
            .map(|s| s.to_string())
            .collect(),
        base_std_percent: relative_std(&a_nom, &a_id, &std, &identifiable),
        base_nominal: a_nom,
        base_identified: a_id,
        base_std: std,
        margins: Vec::new(),
        rmse_written: None,
        write_error: None,
        identifiable,
        rank,
        rank_tolerance: RANK_TOLERANCE,
        condition: cond,
        residuals,
        min_pseudo_inertia_eigenvalue: consistent.as_ref().map(|c| c.min_eigenvalue),
        standard_identified: consistent.map(|c| c.standard),
    })
}

/// A body of the written description moved strictly inside the physical set.
#[derive(Clone, Debug, Serialize)]
pub struct BodyMargin {
    /// The body (its first link).
    pub body: String,
    /// delta: the second moment about its mass centre raised by `delta E` (kg m^2), its
    /// inertia about the centre by `2 delta E`.
    pub delta: f64,
}

/// Moves every body of the standard parameters `a` that is at the boundary of physical
/// consistency strictly inside ([`crate::consistent::strictly_physical`]), as `mm identify -o`
/// writes them; returns the bodies moved.
pub fn strictly_physical_bodies(
    mechanism: &mm_codegen::Mechanism,
    a: &mut [f64],
) -> Vec<BodyMargin> {
    let mut moved = Vec::new();
    for (b, body) in mechanism.bodies.iter().enumerate() {
        let (p, delta) = crate::consistent::strictly_physical(&a[10 * b..10 * b + 10]);
        if delta > 0.0 {
            a[10 * b..10 * b + 10].copy_from_slice(&p);
            moved.push(BodyMargin {
                body: body.name.clone(),
                delta,
            });
        }
    }
    moved
}

/// [`Identified::base_std_percent`]: `100 std / |value|` where the value is identifiable and
/// distinguishable from 0.
pub(super) fn relative_std(
    nominal: &[f64],
    value: &[f64],
    std: &[f64],
    identifiable: &[bool],
) -> Vec<Option<f64>> {
    (0..value.len())
        .map(|i| {
            let scale = nominal[i].abs().max(std[i]);
            (identifiable[i] && value[i].abs() > 1e-9 * scale && value[i] != 0.0)
                .then(|| 100.0 * std[i] / value[i].abs())
        })
        .collect()
}

/// Per joint, the residual `y - W a` over time for the two parameter vectors.
pub(super) fn residual_series(
    w: &DMatrix<f64>,
    y: &DVector<f64>,
    a: [&[f64]; 2],
    t: &[f64],
    used: &[usize],
    joints: usize,
) -> Vec<[Vec<(f64, f64)>; 2]> {
    let pred = a.map(|a| w * DVector::from_column_slice(a));
    (0..joints)
        .map(|j| {
            pred.each_ref().map(|p| {
                used.iter()
                    .enumerate()
                    .map(|(r, &k)| (t[k], y[r * joints + j] - p[r * joints + j]))
                    .collect()
            })
        })
        .collect()
}

/// Per-joint RMSE of `W a` against `y` (rows interleaved by joint).
pub(super) fn joint_rmse(
    w: &DMatrix<f64>,
    y: &DVector<f64>,
    a: &[f64],
    joints: usize,
    samples: usize,
) -> Vec<f64> {
    let pred = w * DVector::from_column_slice(a);
    (0..joints)
        .map(|j| {
            let s: f64 = (j..w.nrows())
                .step_by(joints)
                .map(|r| (pred[r] - y[r]).powi(2))
                .sum();
            (s / samples as f64).sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::relative_std;

    #[test]
    fn a_relative_deviation_exists_only_for_a_value_distinguishable_from_zero() {
        let nominal = [0.5, 0.5, 0.0, 2.0, 1.0];
        // Identified at 0 (a bound), at round-off above it, small but real, normal, and one
        // the data cannot see.
        let value = [0.0, 1e-310, 1e-4, 2.1, 1.0];
        let std = [0.01, 0.01, 1e-3, 0.1, 0.0];
        let ok = [true, true, true, true, false];
        let rel = relative_std(&nominal, &value, &std, &ok);
        assert_eq!(rel[0], None);
        assert_eq!(rel[1], None);
        assert!((rel[2].unwrap() - 1000.0).abs() < 1e-9, "{rel:?}");
        assert!((rel[3].unwrap() - 100.0 * 0.1 / 2.1).abs() < 1e-12);
        assert_eq!(rel[4], None);
    }
}
