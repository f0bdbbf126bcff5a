//! Table arms: a desired arm motion read from a CSV table (`[arm] kind = "table"`).

use std::path::Path;

/// A played-back arm motion from a CSV file with `t`, `q:<joint>` and `qd:<joint>` columns for
/// some of the arm joints `names` (what `mm excite` writes).
pub(super) fn read_table(
    path: &Path,
    names: &[String],
    hold: Option<Vec<f64>>,
) -> Result<mm_runtime::trajectory::TableArm, String> {
    let text = std::fs::read_to_string(path).map_err(crate::Error::io(path, "cannot read file"))?;
    Ok(parse_table(
        &text,
        &path.display().to_string(),
        names,
        hold,
    )?)
}

/// A played-back arm table (`t`, `q:<joint>`, `qd:<joint>` columns, what `mm excite` writes)
/// from text already read: `origin` begins every error, `hold` is the scenario's
/// `arm.position` (the positions of the joints the table does not move).
pub fn parse_table(
    text: &str,
    origin: &str,
    names: &[String],
    hold: Option<Vec<f64>>,
) -> crate::Result<mm_runtime::trajectory::TableArm> {
    let p = origin;
    if let Some(h) = &hold {
        if h.len() != names.len() {
            return Err(format!(
                "arm.position has {} entries, the robot has {} arm joints: {}",
                h.len(),
                names.len(),
                names.join(", ")
            )
            .into());
        }
    }
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{p}: the file is empty"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let t_col = col("t").ok_or_else(|| format!("{p}: line 1: no column `t`"))?;
    let cols: Vec<Option<(usize, usize)>> = names
        .iter()
        .map(
            |n| match (col(&format!("q:{n}")), col(&format!("qd:{n}"))) {
                (Some(a), Some(b)) => Ok(Some((a, b))),
                (None, None) => Ok(None),
                _ => Err(format!(
                    "{p}: line 1: joint {n} needs both q:{n} and qd:{n}"
                )),
            },
        )
        .collect::<Result<_, _>>()?;
    // Without arm.position every arm joint must have its columns.
    let hold = match hold {
        Some(h) => h,
        None => {
            let missing: Vec<&str> = names
                .iter()
                .zip(&cols)
                .filter(|(_, c)| c.is_none())
                .map(|(n, _)| n.as_str())
                .collect();
            if !missing.is_empty() {
                return Err(format!(
                    "arm.position: missing, and {p} has no columns for {}: give the positions of the joints the table does not move, one per arm joint",
                    missing.join(", ")
                ).into());
            }
            vec![0.0; names.len()]
        }
    };
    let mut t = Vec::new();
    let mut data: Vec<Option<(Vec<f64>, Vec<f64>)>> = cols
        .iter()
        .map(|c| c.map(|_| (Vec::new(), Vec::new())))
        .collect();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |c: usize| -> Result<f64, String> {
            f.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!("{p}: line {}, column {}: not a finite number", k + 2, c + 1)
                })
        };
        t.push(num(t_col)?);
        for (c, d) in cols.iter().zip(data.iter_mut()) {
            if let (Some((a, b)), Some((q, qd))) = (c, d) {
                q.push(num(*a)?);
                qd.push(num(*b)?);
            }
        }
    }
    Ok(mm_runtime::trajectory::TableArm::new(t, data, hold).map_err(|e| format!("{p}: {e}"))?)
}
