//! The study's figures: the paper's Figures 2-5 (tracking errors of a), b), c) and the arm
//! errors), V(t), the universal gains K_i(t) / K_i(0), the estimates a_hat_i / a_i and the x-y
//! path.
//!
//! Each error figure shows the first seconds on linear axes, one panel per algorithm as in the
//! paper, and the whole run as |error| on a log scale, where convergence to 1e-4 and below can
//! be seen.

use crate::control::Sample;
use crate::controller::Algorithm;
use crate::error::OutputError;
use crate::plot::{Figure, Panel, Series};
use crate::sim::RunLog;
use crate::{ParamSet, PlatformKind, RobotModel};
use std::path::Path;

/// Length of the linear transient panels, s.
pub const TRANSIENT_SECONDS: f64 = 20.0;

/// Length of the gain figure, s: the gains grow while e_z is large and settle within it (the
/// final values are in `summary.json`).
pub const GAIN_SECONDS: f64 = 40.0;

/// The paper's label of a run in Figures 2-4, for a platform kind.
pub fn paper_label(log: &RunLog, kind: PlatformKind) -> String {
    match log.algorithm {
        Some(a) if log.name == a.name() => a.label_for(kind).into(),
        _ => log.name.clone(),
    }
}

/// The runs of Figures 2-4: every run named after its algorithm (the paper's a), b), c), and
/// any other algorithm a scenario asks for), not the study's variants such as small gains.
fn paper_runs(logs: &[RunLog]) -> Vec<&RunLog> {
    logs.iter().filter(|l| l.name == l.controller).collect()
}

/// Writes every figure of the study into `out` (a fixed base has no platform errors and no path:
/// only the arm's, the parameters', V's and the gains' figures).
pub fn write_figures<M: RobotModel>(
    model: &M,
    params: ParamSet,
    logs: &[RunLog],
    out: &Path,
) -> Result<(), OutputError> {
    let runs = paper_runs(logs);
    let kind = model.platform().kind;
    let mobile = kind != PlatformKind::Fixed;
    if mobile && !runs.is_empty() {
        for (fig, idx, file, sym, unit) in [
            (2, 0, "fig2_e_x.png", "e_x", "m"),
            (3, 1, "fig3_e_y.png", "e_y", "m"),
            (4, 2, "fig4_e_theta.png", "e_theta", "rad"),
        ] {
            let data: Vec<Vec<(f64, f64)>> = runs
                .iter()
                .map(|l| l.series(|s| s.platform_error[idx]))
                .collect();
            let labels: Vec<String> = runs.iter().map(|l| paper_label(l, kind)).collect();
            error_figure(
                &out.join(file),
                &format!("Figure {fig}: {sym}"),
                sym,
                unit,
                &labels,
                &data,
            )?;
        }
    }
    let adaptive: Vec<&RunLog> = logs
        .iter()
        .filter(|l| l.algorithm == Some(Algorithm::Adaptive))
        .collect();
    if let Some(ad) = adaptive.first() {
        arm_figure(model, ad, &out.join("fig5_arm_errors.png"))?;
        parameter_figure(model, params, ad, &out.join("parameters.png"))?;
        lyapunov_figure(&adaptive, &out.join("lyapunov.png"))?;
        gain_figure(model, &adaptive, &out.join("gains.png"))?;
    }
    if mobile {
        path_figure(&runs, kind, &out.join("path.png"))?;
    }
    Ok(())
}

/// Panels of one error: each run on linear axes over the transient, then |error| of all runs
/// on a log scale over the whole run.
fn error_figure(
    path: &Path,
    title: &str,
    sym: &str,
    unit: &str,
    labels: &[String],
    data: &[Vec<(f64, f64)>],
) -> Result<(), OutputError> {
    let y = format!("{sym} [{unit}]");
    let mut panels: Vec<Panel> = labels
        .iter()
        .zip(data)
        .enumerate()
        .map(|(i, (label, d))| {
            let end = d.last().map_or(TRANSIENT_SECONDS, |p| p.0);
            Panel::new(format!("{title}, {label}"), "t [s]", &y)
                .with(Series::new("", d, i))
                .x_range(0.0, TRANSIENT_SECONDS.min(end))
        })
        .collect();
    let env: Vec<Vec<(f64, f64)>> = data.iter().map(|d| envelope(d, ENVELOPE_SECONDS)).collect();
    let mut log = Panel::new(
        format!("max |{sym}| over the preceding {ENVELOPE_SECONDS} s, whole run (log scale)"),
        "t [s]",
        &format!("|{sym}| [{unit}]"),
    )
    .log();
    for (i, (label, d)) in labels.iter().zip(&env).enumerate() {
        log = log.with(Series::new(label.clone(), d, i));
    }
    panels.push(log);
    Figure::grid(panels, 2, (640, 330)).save(path)
}

/// Window of the running maximum in the log-scale panels, s: the errors are world-frame
/// components that swing through zero once per lap, so |e| itself would dip to 0 at every
/// crossing; the running maximum shows the envelope the text quotes.
pub const ENVELOPE_SECONDS: f64 = 2.0;

/// The running maximum of |y| over the trailing window `w` (O(n) with a monotone deque).
pub fn envelope(points: &[(f64, f64)], w: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len());
    let mut q: std::collections::VecDeque<usize> = Default::default();
    for (i, &(t, y)) in points.iter().enumerate() {
        while q.back().is_some_and(|&j| points[j].1.abs() <= y.abs()) {
            q.pop_back();
        }
        q.push_back(i);
        while q.front().is_some_and(|&j| points[j].0 < t - w) {
            q.pop_front();
        }
        out.push((t, points[q[0]].1.abs()));
    }
    out
}

fn arm_figure<M: RobotModel>(model: &M, ad: &RunLog, path: &Path) -> Result<(), OutputError> {
    let d = model.dims();
    let units = model.q_units();
    let names = model.q_names();
    let np = d.layout.arm;
    let first = d.layout.arm_q().start;
    let data: Vec<Vec<(f64, f64)>> = (0..np).map(|i| ad.series(|s| s.arm_error[i])).collect();
    let mut panels: Vec<Panel> = (0..np)
        .map(|i| {
            let end = data[i].last().map_or(TRANSIENT_SECONDS, |p| p.0);
            Panel::new(
                format!(
                    "Figure 5{}: e_{} of {} (adaptive)",
                    (b'a' + (i % 26) as u8) as char,
                    i + 1,
                    names[first + i]
                ),
                "t [s]",
                &format!("e_{} [{}]", i + 1, units[first + i]),
            )
            .with(Series::new("", &data[i], i))
            .x_range(0.0, TRANSIENT_SECONDS.min(end))
        })
        .collect();
    let env: Vec<Vec<(f64, f64)>> = data.iter().map(|d| envelope(d, ENVELOPE_SECONDS)).collect();
    let mut log = Panel::new(
        format!("max |e_i| over the preceding {ENVELOPE_SECONDS} s, whole run (log scale)"),
        "t [s]",
        "|e_i| [rad or m]",
    )
    .log();
    for (i, pts) in env.iter().enumerate() {
        log = log.with(Series::new(
            format!("e_{} [{}]", i + 1, units[first + i]),
            pts,
            i,
        ));
    }
    panels.push(log);
    Figure::grid(panels, 2, (640, 330)).save(path)
}

fn gain_figure<M: RobotModel>(
    model: &M,
    adaptive: &[&RunLog],
    path: &Path,
) -> Result<(), OutputError> {
    let z_names = model.z_names();
    let data: Vec<Vec<Vec<(f64, f64)>>> = adaptive
        .iter()
        .map(|l| {
            let k0 = &l.samples[0].k;
            (0..k0.len())
                .map(|i| l.series(|s| s.k[i] / k0[i]))
                .collect()
        })
        .collect();
    let mut panels = Vec::new();
    for (l, data) in adaptive.iter().zip(&data) {
        let k0 = &l.samples[0].k;
        let k0s: Vec<String> = k0.iter().map(|k| format!("{k}")).collect();
        let end = l.samples.last().map_or(GAIN_SECONDS, |s| s.t);
        let mut p = Panel::new(
            format!(
                "{}: K_i(t) / K_i(0), K(0) = ({}), first {} s",
                l.name,
                k0s.join(", "),
                GAIN_SECONDS.min(end)
            ),
            "t [s]",
            "K_i / K_i(0) [1]",
        )
        .x_range(0.0, GAIN_SECONDS.min(end));
        for (i, d) in data.iter().enumerate() {
            p = p.with(Series::new(
                format!("K_{} ({})", i + 1, z_names.get(i).copied().unwrap_or("?")),
                d,
                i,
            ));
        }
        panels.push(p);
    }
    Figure::column(panels).save(path)
}

/// Small multiples of a_hat_i(t) / a_i, one panel per parameter, named; parameters whose true
/// value is zero show a_hat_i - a_i instead.
fn parameter_figure<M: RobotModel>(
    model: &M,
    set: ParamSet,
    ad: &RunLog,
    path: &Path,
) -> Result<(), OutputError> {
    let names = model.param_names(set);
    let a = model.param_values(set);
    let na = ad.samples[0].a_hat.len();
    if na != a.len() {
        return Err(OutputError::Input(format!(
            "the run estimates {na} parameters, the model's set has {}",
            a.len()
        )));
    }
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let ratio: Vec<bool> = a.iter().map(|x| x.abs() > 1e-9 * scale).collect();
    let data: Vec<Vec<(f64, f64)>> = (0..na)
        .map(|i| {
            ad.series(|s: &Sample| {
                if ratio[i] {
                    s.a_hat[i] / a[i]
                } else {
                    s.a_hat[i] - a[i]
                }
            })
        })
        .collect();
    let panels: Vec<Panel> = (0..na)
        .map(|i| {
            let (title, y) = if ratio[i] {
                (format!("{} / true", names[i]), "a_hat / a [1]")
            } else {
                (format!("{} - true (= 0)", names[i]), "a_hat - a")
            };
            Panel::new(title, "t [s]", y).with(Series::new("", &data[i], i % 10))
        })
        .collect();
    Figure::grid(panels, 5, (360, 230)).save(path)
}

/// Length of the linear V(t) panel, s: the transient.
pub const LYAPUNOV_SECONDS: f64 = 40.0;

/// V(t) of the adaptive runs: V(t) - V(t_end) on a log scale over the whole run (a curve that
/// never rises, down to the floor where V has settled) with the largest rise between logged
/// samples in the title, and V(t) itself on linear axes over the transient. V is in J when
/// each Gamma_j is in J per squared unit of its parameter.
fn lyapunov_figure(runs: &[&RunLog], path: &Path) -> Result<(), OutputError> {
    let v: Vec<Vec<(f64, f64)>> = runs.iter().map(|l| l.series(|s| s.v)).collect();
    let rise = v
        .iter()
        .flat_map(|d| d.windows(2).map(|w| w[1].1 - w[0].1))
        .fold(0.0f64, f64::max);
    let settled: Vec<Vec<(f64, f64)>> = v
        .iter()
        .map(|d| {
            let end = d.last().map_or(0.0, |p| p.1);
            d.iter().map(|&(t, x)| (t, x - end)).collect()
        })
        .collect();
    let mut whole = Panel::new(
        format!(
            "V(t) - V(t_end), whole run (log scale): largest rise between logged samples {rise:.1e} J"
        ),
        "t [s]",
        "V - V(t_end) [J]",
    )
    .log();
    let t_end = v.iter().flatten().map(|p| p.0).fold(0.0f64, f64::max);
    let mut early = Panel::new(
        "V = 1/2 e_z' Q* e_z + 1/2 sum_j Gamma_j a~_j^2 (Theorem 1: never increases), the transient",
        "t [s]",
        "V [J]",
    );
    early.x_range = Some((0.0, LYAPUNOV_SECONDS.min(t_end.max(1e-9))));
    for (i, l) in runs.iter().enumerate() {
        whole = whole.with(Series::new(l.name.clone(), &settled[i], i));
        early = early.with(Series::new(l.name.clone(), &v[i], i));
    }
    Figure::column(vec![early, whole]).save(path)
}

/// Length of the x-y path figure, s: long enough to show the convergence onto the path.
pub const PATH_SECONDS: f64 = 12.0;

fn path_figure(runs: &[&RunLog], kind: PlatformKind, path: &Path) -> Result<(), OutputError> {
    let early = |s: &&Sample| s.t <= PATH_SECONDS;
    let desired: Vec<(f64, f64)> = runs
        .first()
        .map(|l| {
            l.samples
                .iter()
                .filter(early)
                .map(|s| (s.desired[0], s.desired[1]))
                .collect()
        })
        .unwrap_or_default();
    let mut data: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|l| {
            l.samples
                .iter()
                .filter(early)
                .map(|s| (s.pose[0], s.pose[1]))
                .collect()
        })
        .collect();
    data.push(desired);
    let mut p = Panel::new(
        format!(
            "x-y path of the {}, first {PATH_SECONDS} s",
            match kind {
                PlatformKind::Omnidirectional => "tracked point (centroid of the wheel centres)",
                _ => "unicycle point (axle midpoint)",
            }
        ),
        "x [m]",
        "y [m]",
    );
    p.equal_aspect = true;
    for (i, l) in runs.iter().enumerate() {
        // Paths that coincide (b and c) both show: the second wide, the third dashed over it.
        let s = Series::new(paper_label(l, kind), &data[i], i);
        p = p.with(match i {
            0 => s,
            1 => s.width(5),
            _ => s.dashed(),
        });
    }
    // The desired path on top of the runs, thin and black.
    p = p.with(
        Series::new("desired", &data[runs.len()], 7)
            .width(1)
            .black(),
    );
    Figure {
        panels: vec![p],
        cols: 1,
        panel_size: (900, 900),
        title_size: 20,
    }
    .save(path)
}
