//! A sweep's report: the success rate and the quantiles of the final errors, tallied as the runs
//! stream past (two numbers a run are kept, not the runs), as a table, `report.json` and
//! `histogram.png`.

use super::{Header, RunRecord};
use mm_runtime::plot::{log_histogram, Figure, Panel, Series};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Quantiles of a distribution.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Quantiles {
    /// Sample count.
    pub count: usize,
    /// Minimum.
    pub min: f64,
    /// 10 %.
    pub p10: f64,
    /// Median.
    pub p50: f64,
    /// 90 %.
    pub p90: f64,
    /// Maximum.
    pub max: f64,
}

/// The sweep's report (report.json).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Report {
    /// FNV-1a hash of the scenario and robot.
    pub scenario_hash: String,
    /// Runs.
    pub runs: usize,
    /// Base seed.
    pub seed: u64,
    /// Success threshold.
    pub tolerance: f64,
    /// Simulated time per run.
    pub t_end: f64,
    /// The controller.
    pub algorithm: String,
    /// Whether noise was applied.
    pub noise_applied: bool,
    /// Successful runs.
    pub successes: usize,
    /// Runs that stopped with an error.
    pub errors: usize,
    /// successes / runs.
    pub success_rate: f64,
    /// Final |platform error| over the completed runs.
    pub platform_error: Option<Quantiles>,
    /// Final |arm error| over the completed runs.
    pub arm_error: Option<Quantiles>,
    /// Index and message of each run that stopped with an error.
    pub failures: Vec<(usize, String)>,
}

/// What a report needs from a set of runs, gathered one run at a time: the counts, the failed
/// runs' messages and each completed run's two error norms (16 bytes a run).
#[derive(Debug, Clone, Default)]
pub struct Tally {
    runs: usize,
    successes: usize,
    failures: Vec<(usize, String)>,
    platform: Vec<f64>,
    arm: Vec<f64>,
}

impl Tally {
    /// Counts one run.
    pub fn add(&mut self, r: &RunRecord) {
        self.runs += 1;
        self.successes += usize::from(r.success);
        if let Some(e) = &r.error {
            self.failures.push((r.index, e.clone()));
        }
        self.platform.extend(r.platform_error_norm);
        self.arm.extend(r.arm_error_norm);
    }

    /// Runs counted.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// The report of the runs counted (a whole sweep, a merge, or one slice); failures in index
    /// order whatever order the runs came in.
    pub fn report(&self, h: &Header) -> Report {
        let mut failures = self.failures.clone();
        failures.sort_by_key(|f| f.0);
        Report {
            scenario_hash: h.scenario_hash.clone(),
            runs: self.runs,
            seed: h.seed,
            tolerance: h.tolerance,
            t_end: h.t_end,
            algorithm: h.algorithm.clone(),
            noise_applied: h.noise_applied,
            successes: self.successes,
            errors: failures.len(),
            success_rate: if self.runs == 0 {
                0.0
            } else {
                self.successes as f64 / self.runs as f64
            },
            platform_error: quantiles(self.platform.clone()),
            arm_error: quantiles(self.arm.clone()),
            failures,
        }
    }
}

/// Quantile by linear interpolation between order statistics.
fn quantiles(mut v: Vec<f64>) -> Option<Quantiles> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let x = p * (v.len() - 1) as f64;
        let (i, f) = (x.floor() as usize, x - x.floor());
        if i + 1 < v.len() {
            v[i] + f * (v[i + 1] - v[i])
        } else {
            v[i]
        }
    };
    Some(Quantiles {
        count: v.len(),
        min: v[0],
        p10: q(0.1),
        p50: q(0.5),
        p90: q(0.9),
        max: v[v.len() - 1],
    })
}

/// The report as a table.
pub fn to_text(r: &Report) -> String {
    let mut s = format!(
        "{} runs of {} (t_end {} s, seed {}, tolerance {:e}{}): {} succeeded ({:.1} %), {} stopped with an error\n",
        r.runs,
        r.algorithm,
        r.t_end,
        r.seed,
        r.tolerance,
        if r.noise_applied { ", with noise" } else { ", no noise" },
        r.successes,
        100.0 * r.success_rate,
        r.errors
    );
    s.push_str(&format!(
        "{:<18} {:>6} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
        "final error", "runs", "min", "10%", "50%", "90%", "max"
    ));
    for (name, q) in [
        ("|platform error|", &r.platform_error),
        ("|arm error|", &r.arm_error),
    ] {
        match q {
            Some(q) => s.push_str(&format!(
                "{:<18} {:>6} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e}\n",
                name, q.count, q.min, q.p10, q.p50, q.p90, q.max
            )),
            None => s.push_str(&format!("{name:<18} {:>6} (no completed runs)\n", 0)),
        }
    }
    for (i, e) in r.failures.iter().take(5) {
        s.push_str(&format!("run {i}: {e}\n"));
    }
    if r.failures.len() > 5 {
        s.push_str(&format!("... and {} more errors\n", r.failures.len() - 5));
    }
    s
}

/// Writes report.json and histogram.png into `dir`; returns the report.
pub fn write_report(dir: &Path, h: &Header, tally: &Tally) -> crate::Result<Report> {
    std::fs::create_dir_all(dir).map_err(crate::Error::io(dir, "cannot create directory"))?;
    let r = tally.report(h);
    let json = serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?;
    let path = dir.join("report.json");
    std::fs::write(&path, json + "\n").map_err(crate::Error::io(&path, "cannot write file"))?;
    let (pe, ae) = (&tally.platform, &tally.arm);
    let (hp, ha) = (log_histogram(pe, 20), log_histogram(ae, 20));
    let tol = h.tolerance.log10();
    let top = |pts: &[(f64, f64)]| pts.iter().map(|p| p.1).fold(1.0, f64::max);
    let (lp, la) = ([(tol, 0.0), (tol, top(&hp))], [(tol, 0.0), (tol, top(&ha))]);
    fn panel<'a>(what: &str, n: usize, h: &'a [(f64, f64)], l: &'a [(f64, f64)]) -> Panel<'a> {
        Panel::new(
            format!(
                "final |{what} error| (max over the last 10 % of each run), {n} completed runs"
            ),
            "log10 |e| [log10 m or rad]",
            "runs [1]",
        )
        .counts()
        .with(Series::new("runs", h, 0))
        .with(Series::new("tolerance", l, 3).dashed())
    }
    let panels = vec![
        panel("platform", pe.len(), &hp, &lp),
        panel("arm", ae.len(), &ha, &la),
    ];
    Figure::column(panels).save(&dir.join("histogram.png"))?;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let q = quantiles(vec![4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!((q.min, q.p50, q.max), (1.0, 3.0, 5.0));
        assert!((q.p10 - 1.4).abs() < 1e-12 && (q.p90 - 4.6).abs() < 1e-12);
    }
}
