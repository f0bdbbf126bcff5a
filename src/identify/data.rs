//! The data of `mm identify`: the CSV file read and checked against the model, resampled where
//! the sampling is not uniform, and the rates and accelerations the file lacks derived from
//! filtered positions.

use super::filter::{derivative, filtfilt, interpolate};
use super::DEFAULT_CUTOFF;
use mm_runtime::RobotModel;
use std::path::Path;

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
    pub(super) q: Vec<Vec<f64>>,
    /// Which entries of q, z, zdot and tau the file gave.
    pub(super) given: [Vec<bool>; 4],
    /// z and zdot per sample (NZ entries each), tau (NU entries, one per actuated joint).
    pub(super) z: Vec<Vec<f64>>,
    pub(super) zdot: Vec<Vec<f64>>,
    pub(super) tau: Vec<Vec<f64>>,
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

/// Fills the rates and accelerations the file did not give; returns the cut-off used (Hz) and
/// the samples to drop at either end (`None` and 0 when nothing was derived).
pub(super) fn derive(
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
