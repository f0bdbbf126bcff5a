//! Identification of the base inertial parameters from measured data (`mm identify`).
//!
//! **Data.** A CSV file with a header: column `t` (s, strictly increasing), then any of
//! `q:<name>` (a coordinate of q: `x`, `y`, `theta` or a joint), `qd:<joint>` and
//! `qdd:<joint>` (rates and accelerations of the entries of z: the drive wheels and the
//! manipulator joints) and `tau:<joint>` (the actuator's torque in N m, or force in N), in SI
//! units. Coordinates that are absent are at rest at 0, so an arm identified with the base parked
//! is one file. Every field must be a finite number: an empty field, `NaN` or text is an error
//! naming the file, line and column, and nothing is fitted.
//!
//! **Derivatives.** A rate or acceleration that the file does not give comes from the position
//! (or the rate): the signal is low-pass filtered without phase lag (a second-order Butterworth
//! filter run forward and backward, so fourth order in magnitude, cut-off `--cutoff`, default
//! the smaller of 10 Hz and a fifth of the sampling rate) and differentiated by central
//! differences; the `ceil(fs / cutoff)` samples at either end, where the filter has not
//! settled, give no rows. The measured torques are filtered the same way when any derivative is
//! computed, so that the equations see one delay-free bandwidth. Non-uniform sampling is first
//! resampled by linear interpolation onto the uniform grid of the same span and count.
//!
//! **Rows.** At every sample the model gives `Y_base(zdot, z, 0, z, q) a_base = B* u`
//! (Q* zdot + C* z + D* + F*(z) = B* u with z_d = z and e_z = 0); only the entries of z with a `tau:`
//! column give rows.
//!
//! **Identifiability.** The stacked regressor's columns are scaled to unit norm and factored by
//! the generator's rank-revealing pivoted QR; a base parameter is identifiable when its pivot
//! exceeds `RANK_TOLERANCE` times the largest. The others are reported as unidentifiable and
//! held at their description values.
//!
//! **Methods.** `ols`: least squares on the identifiable base parameters. `wls`: each joint's
//! rows weighted by the inverse of that joint's residual standard deviation from a first OLS
//! fit. Standard deviations come from the residual covariance, `sigma^2 (W^T W)^-1`.
//! `consistent`: the standard parameters with every body physical ([`crate::consistent`]); the
//! deviations reported are the unconstrained fit's.
//!
//! **Output.** The identified description (`-o`, [`identified_description`]) is the description
//! with `inertials` overrides; its standard parameters are the consistent fit's, or for least
//! squares the description's moved by the least change that gives the identified base
//! parameters ([`standard_estimate`]). A body that is not physical is refused.

use mm_codegen::pivoted_qr;
use mm_runtime::{ParamSet, RobotModel};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::path::Path;

/// Relative pivot below which a base parameter counts as unidentifiable from the data.
pub const RANK_TOLERANCE: f64 = 1e-8;

/// The default cut-off frequency, Hz (or a fifth of the sampling rate, if lower).
pub const DEFAULT_CUTOFF: f64 = 10.0;

/// What a column measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Q,
    Qd,
    Qdd,
    Tau,
}

/// The measured data, on a uniform time grid.
#[derive(Clone, Debug)]
pub struct Data {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// q per sample (N entries; absent coordinates 0).
    q: Vec<Vec<f64>>,
    /// Which entries of q, z, zdot and tau the file gave.
    given: [Vec<bool>; 4],
    /// z and zdot per sample (NZ entries each), tau (NU entries, one per actuated joint).
    z: Vec<Vec<f64>>,
    zdot: Vec<Vec<f64>>,
    tau: Vec<Vec<f64>>,
    /// Whether the samples were resampled onto a uniform grid.
    pub resampled: bool,
}

fn field_error(path: &Path, line: usize, column: usize, msg: impl std::fmt::Display) -> String {
    format!("{}: line {line}, column {column}: {msg}", path.display())
}

/// The header's columns (`None` for `t`) and the index of `t`.
#[allow(clippy::type_complexity)]
fn parse_header(
    header: &str,
    path: &Path,
    q_names: &[&str],
    (z_names, u_names): (&[&str], &[&str]),
) -> Result<(Vec<Option<(Kind, usize)>>, usize), String> {
    let mut cols: Vec<Option<(Kind, usize)>> = Vec::new();
    let mut t_col = None;
    for (c, name) in header.split(',').map(str::trim).enumerate() {
        let col = c + 1;
        if name == "t" {
            if t_col.replace(c).is_some() {
                return Err(field_error(path, 1, col, "a second column `t`"));
            }
            cols.push(None);
            continue;
        }
        let (prefix, joint) = name.split_once(':').ok_or_else(|| {
            field_error(
                path,
                1,
                col,
                format!(
                    "unknown column `{name}` (t, q:<name>, qd:<joint>, qdd:<joint>, tau:<joint>)"
                ),
            )
        })?;
        let (kind, names) = match prefix {
            "q" => (Kind::Q, q_names),
            "qd" => (Kind::Qd, z_names),
            "qdd" => (Kind::Qdd, z_names),
            "tau" => (Kind::Tau, u_names),
            _ => {
                return Err(field_error(
                    path,
                    1,
                    col,
                    format!(
                    "unknown column `{name}` (t, q:<name>, qd:<joint>, qdd:<joint>, tau:<joint>)"
                ),
                ))
            }
        };
        if matches!(kind, Kind::Qd | Kind::Qdd)
            && !z_names.contains(&joint)
            && u_names.contains(&joint)
        {
            // The fourth wheel of a mecanum base: its rates follow from eta; not used.
            cols.push(None);
            continue;
        }
        let Some(i) = names.iter().position(|n| *n == joint) else {
            let what = if kind != Kind::Q && ["x", "y", "theta"].contains(&joint) {
                "the platform pose has positions only (q:x, q:y, q:theta); its rates follow from the wheels'".to_string()
            } else {
                format!(
                    "no coordinate `{joint}` in the model ({})",
                    names.join(", ")
                )
            };
            return Err(field_error(
                path,
                1,
                col,
                format!("column `{name}`: {what}"),
            ));
        };
        if cols.iter().flatten().any(|&(k, j)| k == kind && j == i) {
            return Err(field_error(
                path,
                1,
                col,
                format!("a second column `{name}`"),
            ));
        }
        cols.push(Some((kind, i)));
    }
    let Some(t_col) = t_col else {
        return Err(format!("{}: line 1: no column `t`", path.display()));
    };
    if !cols.iter().flatten().any(|(k, _)| *k == Kind::Tau) {
        return Err(format!(
            "{}: line 1: no `tau:` column, so nothing to fit",
            path.display()
        ));
    }
    Ok((cols, t_col))
}

/// Reads a data file for `model`; every problem is one line naming the file, line and column.
pub fn read_csv<M: RobotModel + ?Sized>(path: &Path, model: &M) -> crate::Result<Data> {
    let text = std::fs::read_to_string(path).map_err(crate::Error::io(path, "cannot read file"))?;
    parse_csv(&text, path, model)
}

/// [`read_csv`] of text already read (`path` names it in errors).
pub fn parse_csv<M: RobotModel + ?Sized>(
    text: &str,
    path: &Path,
    model: &M,
) -> crate::Result<Data> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(format!("{}: the file is empty (no header)", path.display()).into());
    };
    let (q_names, z_names, u_names) = (model.q_names(), model.z_names(), model.u_names());
    let (cols, t_col) = parse_header(header, path, q_names, (z_names, u_names))?;
    let (n, nz, nu) = (q_names.len(), z_names.len(), u_names.len());
    let mut given = [
        vec![false; n],
        vec![false; nz],
        vec![false; nz],
        vec![false; nu],
    ];
    for &(k, i) in cols.iter().flatten() {
        given[k as usize][i] = true;
    }
    let mut t = Vec::new();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (l, line) in lines {
        let line_no = l + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(format!(
                "{}: line {line_no}: {} fields, the header has {}",
                path.display(),
                fields.len(),
                cols.len()
            )
            .into());
        }
        let mut vals = Vec::with_capacity(fields.len());
        for (c, f) in fields.iter().enumerate() {
            if f.is_empty() {
                return Err(crate::Error::Invalid(field_error(
                    path,
                    line_no,
                    c + 1,
                    "empty field",
                )));
            }
            let v: f64 = f
                .parse()
                .map_err(|_| field_error(path, line_no, c + 1, format!("`{f}` is not a number")))?;
            if !v.is_finite() {
                return Err(crate::Error::Invalid(field_error(
                    path,
                    line_no,
                    c + 1,
                    format!("{v} is not a finite number"),
                )));
            }
            vals.push(v);
        }
        let tv = vals[t_col];
        if let Some(&prev) = t.last() {
            if tv <= prev {
                return Err(crate::Error::Invalid(field_error(
                    path,
                    line_no,
                    t_col + 1,
                    format!("t = {tv} is not after the previous sample's {prev}"),
                )));
            }
        }
        t.push(tv);
        rows.push(vals);
    }
    if t.len() < 3 {
        return Err(format!(
            "{}: {} samples: at least 3 are needed",
            path.display(),
            t.len()
        )
        .into());
    }
    // Onto a uniform grid.
    let span = t[t.len() - 1] - t[0];
    let dt = span / (t.len() - 1) as f64;
    let resampled = t
        .iter()
        .enumerate()
        .any(|(k, &tk)| (tk - (t[0] + k as f64 * dt)).abs() > 1e-6 * dt);
    let grid: Vec<f64> = (0..t.len()).map(|k| t[0] + k as f64 * dt).collect();
    let column = |c: usize| -> Vec<f64> {
        let v: Vec<f64> = rows.iter().map(|r| r[c]).collect();
        if resampled {
            interpolate(&t, &v, &grid)
        } else {
            v
        }
    };
    let m = grid.len();
    let mut data = Data {
        t: grid.clone(),
        q: vec![vec![0.0; n]; m],
        given,
        z: vec![vec![0.0; nz]; m],
        zdot: vec![vec![0.0; nz]; m],
        tau: vec![vec![0.0; nu]; m],
        resampled,
    };
    for (c, col) in cols.iter().enumerate() {
        let Some((kind, i)) = *col else { continue };
        let v = column(c);
        for (k, x) in v.into_iter().enumerate() {
            match kind {
                Kind::Q => data.q[k][i] = x,
                Kind::Qd => data.z[k][i] = x,
                Kind::Qdd => data.zdot[k][i] = x,
                Kind::Tau => data.tau[k][i] = x,
            }
        }
    }
    Ok(data)
}

/// Linear interpolation of (t, v) at `at` (inside [t_0, t_last]).
fn interpolate(t: &[f64], v: &[f64], at: &[f64]) -> Vec<f64> {
    let mut j = 0;
    at.iter()
        .map(|&x| {
            while j + 2 < t.len() && t[j + 1] < x {
                j += 1;
            }
            let w = ((x - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
            v[j] + w * (v[j + 1] - v[j])
        })
        .collect()
}

/// A second-order Butterworth low-pass at `fc` for sampling step `dt`, run forward then
/// backward (zero phase). The signal is first extended at both ends by its odd reflection
/// (`2 x_0 - x_k`) over three settling lengths (`3 ceil(1 / (fc dt))` samples, at most the signal's
/// length), so that a ramp or a slope at the ends passes without a start-up transient; each pass
/// starts at rest at its first value.
pub fn filtfilt(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let n = x.len();
    let pad = (3.0 * (1.0 / (fc * dt)).ceil()).min((n - 1) as f64) as usize;
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));
    let y = filtfilt_raw(&ext, dt, fc);
    y[pad..pad + n].to_vec()
}

/// [`filtfilt`] without the end extension.
fn filtfilt_raw(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let k = (std::f64::consts::PI * fc * dt).tan();
    let q = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + q * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - q * k + k * k) * norm;
    let pass = |x: &mut Vec<f64>| {
        let (mut x1, mut x2) = (x[0], x[0]);
        let (mut y1, mut y2) = (x[0], x[0]);
        for v in x.iter_mut() {
            let x0 = *v;
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            *v = y0;
        }
    };
    let mut y = x.to_vec();
    pass(&mut y);
    y.reverse();
    pass(&mut y);
    y.reverse();
    y
}

/// Central differences (one-sided at the ends).
fn derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            if k == 0 {
                (x[1] - x[0]) / dt
            } else if k == n - 1 {
                (x[n - 1] - x[n - 2]) / dt
            } else {
                (x[k + 1] - x[k - 1]) / (2.0 * dt)
            }
        })
        .collect()
}

/// Fills the rates and accelerations the file did not give; returns the cut-off used (Hz) and
/// the samples to drop at either end (`None` and 0 when nothing was derived).
fn derive(
    data: &mut Data,
    cutoff: Option<f64>,
    wheel_and_joint_q: &[usize],
) -> (Option<f64>, usize) {
    let nz = data.z[0].len();
    let g = &data.given;
    let needs = (0..nz).any(|i| {
        let q = g[0][wheel_and_joint_q[i]];
        // Something to differentiate, and a derivative missing.
        (q || g[1][i]) && !(g[1][i] && g[2][i])
    });
    if !needs {
        return (None, 0);
    }
    let dt = data.t[1] - data.t[0];
    let fs = 1.0 / dt;
    let fc = cutoff.unwrap_or(DEFAULT_CUTOFF.min(fs / 5.0));
    let series = |v: &Vec<Vec<f64>>, i: usize| -> Vec<f64> { v.iter().map(|r| r[i]).collect() };
    for (i, &qi) in wheel_and_joint_q.iter().enumerate() {
        if !data.given[1][i] && data.given[0][qi] {
            let d = derivative(&filtfilt(&series(&data.q, qi), dt, fc), dt);
            for (k, v) in d.into_iter().enumerate() {
                data.z[k][i] = v;
            }
        }
        if !data.given[2][i] && (data.given[1][i] || data.given[0][qi]) {
            let z = if data.given[1][i] {
                filtfilt(&series(&data.z, i), dt, fc)
            } else {
                series(&data.z, i)
            };
            let d = derivative(&z, dt);
            for (k, v) in d.into_iter().enumerate() {
                data.zdot[k][i] = v;
            }
        }
    }
    for j in 0..data.tau[0].len() {
        if data.given[3][j] {
            let f = filtfilt(&series(&data.tau, j), dt, fc);
            for (k, v) in f.into_iter().enumerate() {
                data.tau[k][j] = v;
            }
        }
    }
    (Some(fc), (fs / fc).ceil() as usize)
}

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
struct Equations {
    fc: Option<f64>,
    joints: Vec<usize>,
    used: Vec<usize>,
    w: DMatrix<f64>,
    y: DVector<f64>,
}

fn equations<M: RobotModel + ?Sized>(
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
fn relative_std(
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

/// The identification as the text `mm identify` prints.
pub fn to_text(r: &Identified) -> String {
    let mut s = format!(
        "{} samples, {} equations ({} joints with torques), method {:?}{}{}\n",
        r.samples,
        r.rows,
        r.joints.len(),
        r.method,
        r.cutoff_hz
            .map(|c| format!(", derivatives low-pass filtered at {c:.3} Hz"))
            .unwrap_or_default(),
        if r.resampled { ", resampled" } else { "" }
    );
    if r.method != Method::Validate {
        s.push_str(&format!(
            "rank {} of {} base parameters (relative tolerance {:e}), condition number {:.3e}\n\n",
            r.rank,
            r.base_names.len(),
            r.rank_tolerance,
            r.condition
        ));
    }
    s.push_str(&format!(
        "{:<28} {:>14} {:>14} {:>12} {:>8}\n",
        "base parameter", "description", "identified", "std", "std %"
    ));
    for i in 0..r.base_names.len() {
        if r.identifiable[i] {
            let rel = match r.base_std_percent[i] {
                Some(p) => format!("{p:.2}"),
                None => "-".into(),
            };
            s.push_str(&format!(
                "{:<28} {:>14.6e} {:>14.6e} {:>12.3e} {:>8}\n",
                r.base_names[i], r.base_nominal[i], r.base_identified[i], r.base_std[i], rel
            ));
        } else {
            s.push_str(&format!(
                "{:<28} {:>14.6e} {:>14} {:>12} {:>8}\n",
                r.base_names[i], r.base_nominal[i], "unidentifiable", "-", "-"
            ));
        }
    }
    for b in &r.margins {
        s.push_str(&format!(
            "\nbody '{}' is at the boundary of physical consistency: the written description raises its second moment about the mass centre by {:.3e} kg m^2 ({} of its largest), so that every principal moment is positive\n",
            b.body,
            b.delta,
            crate::consistent::MARGIN
        ));
    }
    s.push_str(&format!(
        "\n{:<24} {:>14} {:>14}\n",
        "torque RMSE", "description", "identified"
    ));
    for (j, name) in r.joints.iter().enumerate() {
        s.push_str(&format!(
            "{:<24} {:>14.4e} {:>14.4e}\n",
            name, r.rmse_nominal[j], r.rmse_identified[j]
        ));
    }
    if let Some(w) = &r.rmse_written {
        let each: Vec<String> = w.iter().map(|e| format!("{e:.4e}")).collect();
        s.push_str(&format!(
            "torque RMSE of the written description, with its margins: {}\n",
            each.join(", ")
        ));
    }
    s
}

/// A standard parameter vector with the identified base parameters: the description's values
/// moved by the least change that gives them, `a = a_nom + K^+ (a_base - K a_nom)` (K the
/// standard-to-base map). The base parameters fix only combinations of the standard ones; this
/// picks the combination nearest the description.
pub fn standard_estimate<M: RobotModel + ?Sized>(
    model: &M,
    base: &[f64],
) -> crate::Result<Vec<f64>> {
    let d = model.dims();
    let k = DMatrix::from_row_slice(d.p_base, d.p, model.base_map());
    let a_nom = DVector::from_column_slice(model.param_values(ParamSet::Standard));
    let delta = DVector::from_column_slice(base) - &k * &a_nom;
    let k_pinv = k.pseudo_inverse(1e-12).map_err(|e| e.to_string())?;
    let a = a_nom + k_pinv * delta;
    Ok(a.iter().copied().collect())
}

/// One body's standard parameters `[m, m c, I about the body origin]` as a JSON inertial (mass,
/// mass centre, inertia about it); an error names the body if they are not physical.
fn inertial_json(body: &str, p: &[f64]) -> Result<serde_json::Value, String> {
    let m = p[0];
    let low = crate::consistent::min_eigenvalue(p);
    let scale = crate::consistent::pseudo_inertia(p).amax();
    if low < -1e-9 * scale {
        return Err(format!(
            "body '{body}': the identified parameters are not those of a physical body (its pseudo-inertia has the eigenvalue {low:.3e} < 0); use --method consistent"
        ));
    }
    if !(m > 0.0 && m.is_finite()) {
        return Err(format!(
            "body '{body}': the identified mass is {m}, not positive: the least-squares estimate is not physical (more exciting data, or a physically consistent method, is needed)"
        ));
    }
    let c = [p[1] / m, p[2] / m, p[3] / m];
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    // I_c = I_o - m (|c|^2 E - c c^T), in the order ixx, ixy, iyy, ixz, iyz, izz of p[4..].
    let ixx = p[4] - m * (cc - c[0] * c[0]);
    let ixy = p[5] + m * c[0] * c[1];
    let iyy = p[6] - m * (cc - c[1] * c[1]);
    let ixz = p[7] + m * c[0] * c[2];
    let iyz = p[8] + m * c[1] * c[2];
    let izz = p[9] - m * (cc - c[2] * c[2]);
    Ok(serde_json::json!({
        "mass": m,
        "origin": { "xyz": c },
        "inertia": { "ixx": ixx, "ixy": ixy, "ixz": ixz, "iyy": iyy, "iyz": iyz, "izz": izz },
    }))
}

/// The identified description in the project's JSON format: the description `robot` (a URDF,
/// referenced by its absolute path, or a JSON description, copied) with `inertials` overrides
/// that give every body the standard parameters `a` (the body's own link carries the body's
/// mass properties, the other links merged into it none), and, when the model has friction and
/// actuator terms, an `actuators` block with those terms and every joint's identified values.
pub fn identified_description(
    robot: &Path,
    mechanism: &mm_codegen::Mechanism,
    a: &[f64],
) -> crate::Result<serde_json::Value> {
    let abs =
        std::fs::canonicalize(robot).map_err(crate::Error::io(robot, "cannot resolve the path"))?;
    let mut out = if robot.extension().is_some_and(|e| e == "json") {
        let text =
            std::fs::read_to_string(robot).map_err(crate::Error::io(robot, "cannot read file"))?;
        let mut v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", robot.display()))?;
        if let Some(u) = v.get("urdf").and_then(|u| u.as_str()) {
            let dir = abs.parent().unwrap_or(Path::new("/"));
            v["urdf"] = serde_json::Value::String(dir.join(u).display().to_string());
        }
        v
    } else {
        serde_json::json!({ "urdf": abs.display().to_string() })
    };
    let mut inertials = serde_json::Map::new();
    for (b, body) in mechanism.bodies.iter().enumerate() {
        let p = &a[10 * b..10 * b + 10];
        inertials.insert(body.name.clone(), inertial_json(&body.name, p)?);
        for link in &body.links[1..] {
            inertials.insert(
                link.clone(),
                serde_json::json!({ "mass": 0.0, "inertia": {} }),
            );
        }
    }
    if let Some(old) = out.get("inertials").and_then(|v| v.as_object()) {
        for (k, v) in old {
            inertials.entry(k.clone()).or_insert_with(|| v.clone());
        }
    }
    out["inertials"] = serde_json::Value::Object(inertials);
    let actuators = mechanism.actuator_params();
    match out.as_object_mut() {
        // The identified values replace the description's block; a model without terms
        // (identified with `--friction none`) drops it, so that no term comes back unfitted.
        Some(o) if actuators.is_empty() => {
            o.remove("actuators");
        }
        _ => out["actuators"] = actuators_json(mechanism, &a[a.len() - actuators.len()..])?,
    }
    Ok(out)
}

/// The `actuators` block of an identified description: the enabled terms, the Coulomb
/// smoothing, and each joint's values `values` (in [`mm_codegen::Mechanism::actuator_params`]
/// order); an error names a negative friction or armature.
fn actuators_json(
    mechanism: &mm_codegen::Mechanism,
    values: &[f64],
) -> Result<serde_json::Value, String> {
    let u_names = mechanism.u_names();
    let mut joints = serde_json::Map::new();
    for (ap, &v) in mechanism.actuator_params().iter().zip(values) {
        let name = &u_names[ap.u];
        if ap.term.non_negative() && v < 0.0 {
            return Err(format!(
                "joint '{name}': the identified {} = {v:.6e} (the {} term) is negative, not physical; use --method consistent",
                ap.term.field(),
                ap.term.name(),
            ));
        }
        let entry = joints
            .entry(name.clone())
            .or_insert_with(|| serde_json::json!({}));
        entry[ap.term.field()] = serde_json::json!(v);
    }
    Ok(serde_json::json!({
        "terms": mechanism.actuation.terms.names(),
        "coulomb_velocity": mechanism.actuation.coulomb_velocity,
        "joints": joints,
    }))
}

/// The same table for new data without fitting: the description's base parameters (`model`)
/// against those of an identified model (`identified`, the same robot), on `data`.
pub fn validate<M: RobotModel + ?Sized, N: RobotModel + ?Sized>(
    model: &M,
    identified: &N,
    mut data: Data,
    cutoff: Option<f64>,
    origin: &Path,
) -> crate::Result<Identified> {
    let d = model.dims();
    if identified.dims() != d
        || identified.param_names(ParamSet::Base) != model.param_names(ParamSet::Base)
    {
        return Err(format!(
            "the identified description is not of this robot: its base parameters ({}, {} friction and actuator parameters) differ from the robot's ({}, {}; --friction sets the robot's terms)",
            identified.param_names(ParamSet::Base).len(),
            identified.actuator_params().len(),
            d.p_base,
            model.actuator_params().len()
        ).into());
    }
    let Equations {
        fc,
        joints,
        used,
        w,
        y,
    } = equations(model, &mut data, cutoff, origin)?;
    let m = data.t.len();
    let a_nom = model.param_values(ParamSet::Base).to_vec();
    let a_id = identified.param_values(ParamSet::Base).to_vec();
    let rows = w.nrows();
    let residuals = residual_series(&w, &y, [&a_nom, &a_id], &data.t, &used, joints.len());
    Ok(Identified {
        joints: joints
            .iter()
            .map(|&i| model.z_names()[i].to_string())
            .collect(),
        rmse_nominal: joint_rmse(&w, &y, &a_nom, joints.len(), used.len()),
        rmse_identified: joint_rmse(&w, &y, &a_id, joints.len(), used.len()),
        method: Method::Validate,
        samples: m,
        rows,
        cutoff_hz: fc,
        resampled: data.resampled,
        base_names: model
            .param_names(ParamSet::Base)
            .iter()
            .map(|s| s.to_string())
            .collect(),
        base_std_percent: vec![None; d.p_base],
        base_nominal: a_nom,
        base_identified: a_id,
        base_std: vec![0.0; d.p_base],
        margins: Vec::new(),
        rmse_written: None,
        write_error: None,
        identifiable: vec![true; d.p_base],
        rank: d.p_base,
        rank_tolerance: RANK_TOLERANCE,
        condition: f64::NAN,
        residuals,
        standard_identified: None,
        min_pseudo_inertia_eigenvalue: None,
    })
}

/// Per joint, the residual `y - W a` over time for the two parameter vectors.
fn residual_series(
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

/// The residual figure: one panel per joint, the description's and the fit's residuals.
pub fn residual_figure(r: &Identified, path: &Path) -> crate::Result<()> {
    use mm_runtime::plot::{Figure, Panel, Series};
    // Each joint's traces clipped at RESIDUAL_CLIP times its larger RMSE, so that a few
    // outliers (a filter's edge, a spike in the data) do not flatten the rest: (the clipped
    // traces, the limit, whether any point was cut), once per joint.
    let clipped: Vec<(Traces, f64, bool)> = r
        .residuals
        .iter()
        .enumerate()
        .map(|(j, pair)| {
            let lim = clip_limit(r, j);
            let cut = pair.iter().flatten().any(|p| p.1.abs() > lim);
            let traces = pair.clone().map(|s| {
                s.into_iter()
                    .map(|(t, e)| (t, e.clamp(-lim, lim)))
                    .collect()
            });
            (traces, lim, cut)
        })
        .collect();
    let panels = r
        .joints
        .iter()
        .zip(&clipped)
        .enumerate()
        .map(|(j, (name, ([nom, id], lim, cut)))| {
            Panel::new(
                format!(
                    "{name}: RMSE {:.3e} (description), {:.3e} (identified){}",
                    r.rmse_nominal[j],
                    r.rmse_identified[j],
                    if *cut {
                        format!("; clipped at +-{lim:.2e}")
                    } else {
                        String::new()
                    }
                ),
                "t [s]",
                "measured - predicted [N m or N]",
            )
            // The description's residual thin on top of the identified one, so that both show
            // where they agree.
            .with(Series::new("identified", id, 0).width(3))
            .with(Series::new("description", nom, 3).width(1))
        })
        .collect();
    Ok(Figure::column(panels).save(path)?)
}

/// One joint's residual traces in the figure: the description's and the fit's (t, residual).
type Traces = [Vec<(f64, f64)>; 2];

/// The residual figure's traces are clipped at this many times the joint's larger RMSE.
pub const RESIDUAL_CLIP: f64 = 5.0;

/// Joint `j`'s clip limit in the residual figure (none where both RMSEs are 0: exact data).
fn clip_limit(r: &Identified, j: usize) -> f64 {
    let lim = RESIDUAL_CLIP * r.rmse_nominal[j].max(r.rmse_identified[j]);
    if lim > 0.0 {
        lim
    } else {
        f64::INFINITY
    }
}

/// Per-joint RMSE of `W a` against `y` (rows interleaved by joint).
fn joint_rmse(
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

/// What `mm identify` is asked.
pub struct Request<'a> {
    /// The robot description.
    pub robot: &'a Path,
    /// The data file.
    pub data: &'a Path,
    /// The method.
    pub method: Method,
    /// The low-pass cut-off, Hz.
    pub cutoff: Option<f64>,
    /// Where to write the identified description.
    pub output: Option<&'a Path>,
    /// An identified description to check instead of fitting.
    pub validate: Option<&'a Path>,
    /// Friction and actuator terms to identify, replacing the description's (`None`: the
    /// description's, none unless it enables some).
    pub friction: Option<mm_codegen::actuation::Terms>,
}

/// Runs `mm identify`: the compiled-in model for rtr_2_0 (without friction terms), the
/// generator's evaluator otherwise.
pub fn run(req: &Request<'_>) -> crate::Result<Identified> {
    let mut desc = mm_codegen::load_description(req.robot).map_err(|e| e.to_string())?;
    let other = match req.validate {
        Some(v) => Some(mm_codegen::load_model(v).map_err(|e| e.to_string())?),
        None => None,
    };
    // The terms asked for; when validating, by default those of the identified description.
    let terms = req
        .friction
        .or_else(|| other.as_ref().map(|o| o.mechanism.actuation.terms));
    if let Some(terms) = terms {
        desc.options.actuation.terms = terms;
    }
    let mech = mm_codegen::mechanism::build(&desc).map_err(|e| e.to_string())?;
    let model = mm_codegen::Model::build(mech);
    let bytes =
        std::fs::read(req.robot).map_err(crate::Error::io(req.robot, "cannot read file"))?;
    let evaluated;
    let compiled =
        crate::compiled::is_rtr_2_0(&bytes) && model.mechanism.actuation.terms.is_empty();
    let m: &dyn RobotModel = if compiled {
        &crate::compiled::Rtr20
    } else {
        evaluated = model.evaluator();
        &evaluated
    };
    let data = read_csv(req.data, m)?;
    if let Some(other) = &other {
        let other = other.evaluator();
        return validate(m, &other, data, req.cutoff, req.data);
    }
    let mut r = identify(m, data, req.method, req.cutoff, req.data)?;
    if let Some(out) = req.output {
        // The fit stands even where its description cannot be written: the table is printed,
        // then the refusal.
        r.write_error = write_identified(req.robot, &model, m, &mut r, out)
            .and_then(|()| read_back(req, m, &mut r, out))
            .err();
    }
    Ok(r)
}

/// `-o`, after writing: the written description loads (a description the loader would refuse
/// is an error here, not later), and where a body needed a margin, its torque RMSE on the same
/// data ([`Identified::rmse_written`]: the margins' effect on the fit).
fn read_back(
    req: &Request<'_>,
    m: &dyn RobotModel,
    r: &mut Identified,
    out: &Path,
) -> Result<(), String> {
    let written = mm_codegen::load_model(out)
        .map_err(|e| format!("the written description does not load back: {e}"))?;
    if !r.margins.is_empty() {
        let data = read_csv(req.data, m)?;
        let v = validate(m, &written.evaluator(), data, req.cutoff, req.data)?;
        r.rmse_written = Some(v.rmse_identified);
    }
    Ok(())
}

/// `-o`: the identified description (its bodies moved strictly inside the physical set where
/// they sit at the boundary, [`Identified::margins`]) and the residual figure beside it.
fn write_identified(
    robot: &Path,
    model: &mm_codegen::Model,
    m: &dyn RobotModel,
    r: &mut Identified,
    out: &Path,
) -> Result<(), String> {
    let mut a = match &r.standard_identified {
        Some(a) => a.clone(),
        None => standard_estimate(m, &r.base_identified)?,
    };
    r.margins = strictly_physical_bodies(&model.mechanism, &mut a);
    let desc = identified_description(robot, &model.mechanism, &a)?;
    let text = serde_json::to_string_pretty(&desc).map_err(|e| e.to_string())?;
    std::fs::write(out, text + "\n").map_err(crate::Error::io(out, "cannot write file"))?;
    Ok(residual_figure(r, &out.with_extension("residuals.png"))?)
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
