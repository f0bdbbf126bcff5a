//! Logs and summaries of simulation runs: CSV files and the summary JSON of a study (figures
//! are in [`crate::plot`]).

use crate::control::Sample;
use crate::controller::Algorithm;
use crate::sim::RunLog;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The column names of a run's log: time, the tracked point's pose and its desired value, the
/// errors, e_z, u, K, V, a_hat, then the generalized coordinates as `q:<name>` and the
/// velocities as `z:<name>` (the description's coordinate names).
pub fn log_header(log: &RunLog) -> Vec<String> {
    let s0 = &log.samples[0];
    let mut head: Vec<String> = [
        "t", "x", "y", "theta", "x_d", "y_d", "theta_d", "e_x", "e_y", "e_theta",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // Each column after the entry it holds: e:<arm joint>, e_z:<z>, u:<actuated joint>,
    // K:<z>, a_hat:<parameter> (by position where a log has no names).
    let named = |prefix: &str, names: &[String], i: usize| match names.get(i) {
        Some(n) => format!("{prefix}:{n}"),
        None => format!("{prefix}:{}", i + 1),
    };
    let arm = s0.arm_error.len();
    let arm_names = &log.q_names[log.q_names.len().saturating_sub(arm)..];
    head.extend((0..arm).map(|i| named("e", arm_names, i)));
    head.extend((0..s0.e_z.len()).map(|i| named("e_z", &log.z_names, i)));
    head.extend((0..s0.u.len()).map(|i| named("u", &log.u_names, i)));
    head.extend((0..s0.k.len()).map(|i| named("K", &log.z_names, i)));
    head.push("V".into());
    head.extend((0..s0.a_hat.len()).map(|i| named("a_hat", &log.param_names, i)));
    head.extend(log.q_names.iter().map(|n| format!("q:{n}")));
    head.extend(log.z_names.iter().map(|n| format!("z:{n}")));
    head
}

/// One logged sample as a row of [`log_header`]'s columns.
pub fn log_row(s: &Sample) -> Vec<f64> {
    let mut row = vec![s.t];
    row.extend(s.pose);
    row.extend(s.desired);
    row.extend(s.platform_error);
    row.extend(&s.arm_error);
    row.extend(&s.e_z);
    row.extend(&s.u);
    row.extend(&s.k);
    row.push(s.v);
    row.extend(&s.a_hat);
    row.extend(&s.q);
    row.extend(&s.z);
    row
}

/// Writes a run's samples as CSV (one row per logged instant, the columns of [`log_header`]).
pub fn write_csv(log: &RunLog, path: &Path) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{}", log_header(log).join(","))?;
    for s in &log.samples {
        let line: Vec<String> = log_row(s).iter().map(|v| format!("{v:.10e}")).collect();
        writeln!(f, "{}", line.join(","))?;
    }
    Ok(())
}

/// Per-run figures of a study (`summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct AlgorithmSummary {
    /// The algorithm the run used (`adaptive`, `exact_linearization`, ...).
    pub algorithm: String,
    /// Simulated time, s.
    pub t_end: f64,
    /// Largest |error| over the last 10 % of the run (t >= 0.9 t_end): the "final error".
    pub max_abs_error_last_10pct: ErrorSet,
    /// |error| at t = 0: the tracked point's initial offset and the arm's.
    pub initial_abs_error: ErrorSet,
    /// e_z(0) = z(0) - z_d(0) (zero for the kinematic algorithm, whose platform follows
    /// eta_r exactly).
    pub e_z_initial: Vec<f64>,
    /// RMS error over the run.
    pub rms_error: ErrorSet,
    /// Largest |u_i| over the run.
    pub max_abs_torque: Vec<f64>,
    /// K(0) (the constant K of the non-adaptive dynamic algorithms; empty for the kinematic
    /// one).
    #[serde(rename = "K_initial")]
    pub k_initial: Vec<f64>,
    /// K at the end.
    #[serde(rename = "K_final")]
    pub k_final: Vec<f64>,
    /// Whether V never increased by more than the tolerance between logged samples.
    #[serde(rename = "V_nonincreasing")]
    pub v_nonincreasing: bool,
    /// The largest increase of V between consecutive logged samples.
    #[serde(rename = "V_max_increase")]
    pub v_max_increase: f64,
    /// Theorem 1's certificates of an adaptive run (none for the other algorithms).
    pub certificate: Option<Certificate>,
    /// The actuators whose peak |u| exceeded the description's effort limit
    /// ([`AlgorithmSummary::flag_efforts`]; empty when none did, or none are known).
    pub effort_exceeded: Vec<EffortExcess>,
}

/// An actuator whose command exceeded its effort limit over a run.
#[derive(Clone, Debug, Serialize)]
pub struct EffortExcess {
    /// The actuator (its entry of u).
    pub actuator: String,
    /// Its largest |u| over the run (N m or N).
    pub peak: f64,
    /// The description's effort limit.
    pub limit: f64,
}

impl AlgorithmSummary {
    /// Records the actuators whose peak |u| exceeded `effort` (one per entry of u, infinite or
    /// absent for none), named by `names`.
    pub fn flag_efforts(&mut self, effort: &[f64], names: &[&str]) {
        self.effort_exceeded = self
            .max_abs_torque
            .iter()
            .zip(effort)
            .enumerate()
            .filter(|(_, (u, e))| e.is_finite() && **u > **e)
            .map(|(j, (u, e))| EffortExcess {
                actuator: names
                    .get(j)
                    .map_or_else(|| format!("u[{j}]"), |n| n.to_string()),
                peak: *u,
                limit: *e,
            })
            .collect();
    }
}

/// Theorem 1's bound (19) along a run of the adaptive law: with dK_i/dt = e_z,i^2 the gains
/// grow by exactly the integral of |e_z|^2 (less where a bound, a dead zone or anti-windup
/// holds them), and since dV/dt = -e_z' K e_z with K non-decreasing that integral is at most
/// V(0) / lambda_min(K(0)). Sampled with the normalized step, the discrete V gives 1.82 times
/// that bound up to O(h) (docs/controller.md).
#[derive(Clone, Debug, Serialize)]
pub struct Certificate {
    /// sum_i (K_i(T) - K_i(0)).
    pub gain_growth: f64,
    /// The integral of |e_z|^2 over the run ([`RunLog::e_z_integral`]).
    pub e_z_integral: f64,
    /// V(0) / lambda_min(K(0)).
    pub bound: f64,
    /// `e_z_integral / bound`: at most 1 under continuous timing with the paper's law (no
    /// disturbance, no sigma-modification of K, no bound below K's values); none when V(0) = 0.
    pub ratio: Option<f64>,
}

/// Errors of the platform (its tracked point, world frame) and the arm joints.
#[derive(Clone, Debug, Serialize)]
pub struct ErrorSet {
    /// x_d - x, m.
    pub x: f64,
    /// y_d - y, m.
    pub y: f64,
    /// theta_d - theta, rad.
    pub theta: f64,
    /// e_i = q_ri - q_rdi (rad or m).
    pub arm: Vec<f64>,
}

impl ErrorSet {
    /// The largest entry.
    pub fn max(&self) -> f64 {
        self.arm
            .iter()
            .fold(self.x.max(self.y).max(self.theta), |m, v| m.max(*v))
    }

    fn abs_of(s: &crate::control::Sample) -> ErrorSet {
        ErrorSet {
            x: s.platform_error[0].abs(),
            y: s.platform_error[1].abs(),
            theta: s.platform_error[2].abs(),
            arm: s.arm_error.iter().map(|e| e.abs()).collect(),
        }
    }

    fn max_of(samples: &[&crate::control::Sample]) -> ErrorSet {
        let mut m = ErrorSet::abs_of(samples[0]);
        for s in &samples[1..] {
            let e = ErrorSet::abs_of(s);
            m.x = m.x.max(e.x);
            m.y = m.y.max(e.y);
            m.theta = m.theta.max(e.theta);
            for (a, b) in m.arm.iter_mut().zip(&e.arm) {
                *a = a.max(*b);
            }
        }
        m
    }
}

/// The first time from which `f` of the samples stays below `threshold` to the end of the run
/// (0 when it always does, infinite when the last sample is above it).
pub fn settling_time(log: &RunLog, threshold: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    match log.samples.iter().rposition(|s| f(s) >= threshold) {
        None => 0.0,
        Some(i) => log.samples.get(i + 1).map_or(f64::INFINITY, |s| s.t),
    }
}

/// Summarizes a run; V counts as non-increasing when no increase exceeds `v_tol` times its
/// initial value.
pub fn summarize(log: &RunLog, v_tol: f64) -> AlgorithmSummary {
    let s = &log.samples;
    let last = s.last().expect("a run has samples");
    let n = s.len() as f64;
    let rms = |f: &dyn Fn(&crate::control::Sample) -> f64| {
        (s.iter().map(|x| f(x).powi(2)).sum::<f64>() / n).sqrt()
    };
    let arm_len = last.arm_error.len();
    let mut max_u = vec![0.0f64; last.u.len()];
    for x in s {
        for (m, u) in max_u.iter_mut().zip(&x.u) {
            *m = m.max(u.abs());
        }
    }
    let mut inc: f64 = 0.0;
    for w in s.windows(2) {
        inc = inc.max(w[1].v - w[0].v);
    }
    let tail: Vec<&crate::control::Sample> = s.iter().filter(|x| x.t >= 0.9 * last.t).collect();
    AlgorithmSummary {
        algorithm: log.controller.clone(),
        t_end: last.t,
        max_abs_error_last_10pct: ErrorSet::max_of(&tail),
        initial_abs_error: ErrorSet::abs_of(&s[0]),
        e_z_initial: s[0].e_z.clone(),
        rms_error: ErrorSet {
            x: rms(&|x| x.platform_error[0]),
            y: rms(&|x| x.platform_error[1]),
            theta: rms(&|x| x.platform_error[2]),
            arm: (0..arm_len).map(|i| rms(&|x| x.arm_error[i])).collect(),
        },
        max_abs_torque: max_u,
        k_initial: s[0].k.clone(),
        k_final: last.k.clone(),
        v_nonincreasing: inc <= v_tol * s[0].v.abs().max(1e-300),
        v_max_increase: inc,
        certificate: certificate(log),
        effort_exceeded: Vec::new(),
    }
}

/// The bound (19) of an adaptive run ([`Certificate`]); none for the other algorithms.
fn certificate(log: &RunLog) -> Option<Certificate> {
    if !log.controller.starts_with("adaptive") {
        return None;
    }
    let (first, last) = (log.samples.first()?, log.samples.last()?);
    let gain_growth = last.k.iter().zip(&first.k).map(|(a, b)| a - b).sum();
    let k_min = first.k.iter().copied().fold(f64::INFINITY, f64::min);
    let bound = first.v / k_min;
    Some(Certificate {
        gain_growth,
        e_z_integral: log.e_z_integral,
        bound,
        ratio: (bound > 0.0).then(|| log.e_z_integral / bound),
    })
}

/// The paper's label of a run name in tables (the study's four runs; other names as they are).
pub fn run_label(name: &str) -> String {
    match (name, Algorithm::from_name(name)) {
        (_, Ok(a)) => a.table_label().into(),
        ("adaptive_small_gains", _) => "a) from small gains".into(),
        (other, _) => other.into(),
    }
}

/// The order of runs in tables: the paper's a), b), c), its small-gains variant, then the
/// others by name.
fn table_order(name: &str) -> (usize, &str) {
    let rank = match (name, Algorithm::from_name(name)) {
        (_, Ok(a)) if a != Algorithm::SlotineLiKnown => {
            Algorithm::ALL.iter().position(|&b| b == a).unwrap_or(4)
        }
        ("adaptive_small_gains", _) => 3,
        _ => 4,
    };
    (rank, name)
}

/// A number as the results table prints it: two significant digits, scientific notation.
pub fn sig2(v: f64) -> String {
    format!("{v:.1e}")
}

/// The results table of a study in Markdown: per run, its length and the largest |error| over
/// the last 10 % of the run (m for x, y and prismatic joints, rad otherwise), two significant
/// digits. The README's table is this function's output, and a test keeps it so.
pub fn results_table(runs: &std::collections::BTreeMap<String, AlgorithmSummary>) -> String {
    let mut names: Vec<&String> = runs.keys().collect();
    names.sort_by_key(|n| table_order(n));
    let arm = runs
        .values()
        .map(|a| a.max_abs_error_last_10pct.arm.len())
        .max()
        .unwrap_or(0);
    let mut s = String::from("| run | t_end [s] | \\|e_x\\| | \\|e_y\\| | \\|e_theta\\| |");
    for i in 0..arm {
        s.push_str(&format!(" \\|e_{}\\| |", i + 1));
    }
    s.push_str(" K(0) | K_final |\n| --- | ---: | ---: | ---: | ---: |");
    for _ in 0..arm {
        s.push_str(" ---: |");
    }
    s.push_str(" --- | --- |\n");
    for n in names {
        let a = &runs[n];
        let e = &a.max_abs_error_last_10pct;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |",
            run_label(n),
            a.t_end,
            sig2(e.x),
            sig2(e.y),
            sig2(e.theta)
        ));
        for v in &e.arm {
            s.push_str(&format!(" {} |", sig2(*v)));
        }
        let ks = |k: &[f64]| -> String {
            if a.algorithm == "adaptive" {
                k.iter()
                    .map(|v| format!("{v:.2}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            } else {
                "-".into()
            }
        };
        s.push_str(&format!(" {} | {} |\n", ks(&a.k_initial), ks(&a.k_final)));
    }
    s
}

/// The README's block of study results: the initial offset, then [`results_table`].
pub fn results_block(runs: &std::collections::BTreeMap<String, AlgorithmSummary>) -> String {
    let mut s = String::new();
    if let Some(a) = runs.get("adaptive") {
        let e = &a.initial_abs_error;
        let ez: Vec<String> = a.e_z_initial.iter().map(|v| format!("{v:.2}")).collect();
        s.push_str(&format!(
            "Initial error of the tracked point: |e_x| = {:.3} m, |e_y| = {:.3} m, \
             |e_theta| = {:.3} rad; e_z(0) = ({}) for the dynamic algorithms, 0 for c).\n\n",
            e.x,
            e.y,
            e.theta,
            ez.join(", ")
        ));
    }
    s.push_str(&results_table(runs));
    s
}
