//! What the universal gains buy: the adaptive law of Theorem 1 from small gains, K(0) a small
//! multiple of each entry's inertia (the wheels' too), with K fixed at K(0) and with K adapting
//! (`dK_i/dt = e_z,i^2`), sampled at 1 kHz. `cargo run --example ablation` writes the table and
//! `target/ablation/ablation.png`; a test checks the README's block.

use crate::controller::Algorithm;
use crate::error::{OutputError, SimError};
use crate::integrate::Integrator;
use crate::plot::{Figure, Panel, Series};
use crate::report::{settling_time, summarize};
use crate::sim::RunLog;
use crate::study::{initial_state, run_algorithm, CircleStudy};
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{ParamSet, RobotModel};
use std::path::Path;

/// K(0) = `KAPPA` Q*_ii at the initial posture (1/s): a time constant of 2 s on every entry.
pub const KAPPA: f64 = 0.5;

/// The ablation's two runs of one study.
pub struct Ablation {
    /// K fixed at K(0) (the gains bounded at their start).
    pub fixed: RunLog,
    /// K adapting from the same K(0).
    pub adapting: RunLog,
}

/// The paper's study sampled at 1 kHz for `t_end` s, with K(0) = KAPPA Q*_ii (the description's
/// parameters at the initial posture).
pub fn small_gain_study<M: RobotModel>(model: &M, t_end: f64) -> Result<CircleStudy, SimError> {
    let mut study = CircleStudy::paper();
    study.sim.t_end = t_end;
    study.sim.control_rate = Some(1000.0);
    study.sim.integrator = Integrator::Rk4 { dt: 1e-3 };
    study.sim.log_interval = 0.05;
    let d = model.dims();
    let (q0, _) = initial_state(model, &study)?;
    let mut q_star = vec![0.0; d.nz * d.nz];
    model.q_star(&q0, model.param_values(ParamSet::Standard), &mut q_star);
    study.k0 = Some((0..d.nz).map(|i| KAPPA * q_star[i * d.nz + i]).collect());
    Ok(study)
}

/// Runs the study twice: K fixed (bounded at K(0)) and K adapting.
pub fn run_ablation<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
) -> Result<Ablation, SimError> {
    let mut fixed = study.clone();
    fixed.robust.gain_bound = study.k0.clone();
    let mut fixed = run_algorithm(model, platform, arm, &fixed, Algorithm::Adaptive)?;
    fixed.name = "K fixed".into();
    let mut adapting = run_algorithm(model, platform, arm, study, Algorithm::Adaptive)?;
    adapting.name = "K adapting".into();
    Ok(Ablation { fixed, adapting })
}

/// The largest platform or arm error of a sample (m or rad).
fn error(s: &crate::control::Sample) -> f64 {
    s.platform_error
        .iter()
        .chain(&s.arm_error)
        .fold(0.0f64, |m, e| m.max(e.abs()))
}

/// The README's table: per run, the integral of |e_z|^2, the settling time below 1e-2, the
/// largest error over the last 10 %, the peak |u| and the largest growth of a gain.
pub fn ablation_table(a: &Ablation) -> String {
    let mut out = String::from(
        "| K | integral of \\|e_z\\|^2 | settled below 1e-2 at t [s] | max error, last 10 % | peak \\|u\\| | largest K_i(T) / K_i(0) |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for log in [&a.fixed, &a.adapting] {
        let summary = summarize(log, f64::INFINITY);
        let tail = summary.max_abs_error_last_10pct.max();
        let peak = summary.max_abs_torque.iter().copied().fold(0.0, f64::max);
        let settle = settling_time(log, 1e-2, error);
        let settle = if settle.is_finite() {
            format!("{settle:.1}")
        } else {
            "not within the run".into()
        };
        let growth = log.samples.last().map_or(1.0, |last| {
            last.k
                .iter()
                .zip(&log.samples[0].k)
                .map(|(k1, k0)| k1 / k0)
                .fold(0.0, f64::max)
        });
        out.push_str(&format!(
            "| {} | {:.3e} | {settle} | {tail:.1e} | {peak:.1} | {growth:.2} |\n",
            log.name, log.e_z_integral
        ));
    }
    out
}

/// The figure: the largest error of both runs on a log scale, and the largest K_i(t) / K_i(0).
pub fn plot_ablation(a: &Ablation, path: &Path) -> Result<(), OutputError> {
    let series = |l: &RunLog, f: &dyn Fn(&crate::control::Sample) -> f64| -> Vec<(f64, f64)> {
        l.samples.iter().map(|s| (s.t, f(s).max(1e-12))).collect()
    };
    let (ef, ea) = (series(&a.fixed, &error), series(&a.adapting, &error));
    let ksum = |l: &RunLog| -> Vec<(f64, f64)> {
        let k0 = &l.samples[0].k;
        l.samples
            .iter()
            .map(|s| {
                let r = s.k.iter().zip(k0).map(|(k, k0)| k / k0).fold(0.0, f64::max);
                (s.t, r)
            })
            .collect()
    };
    let (kf, ka) = (ksum(&a.fixed), ksum(&a.adapting));
    let errors = Panel::new(
        format!("largest platform or arm error, K(0) = {KAPPA} Q*_ii (sampled at 1 kHz)"),
        "t [s]",
        "max |e| [m or rad]",
    )
    .log()
    .with(Series::new("K fixed", &ef, 0))
    .with(Series::new("K adapting (universal gains)", &ea, 1));
    let gains = Panel::new("largest K_i(t) / K_i(0)", "t [s]", "ratio")
        .with(Series::new("K fixed", &kf, 0))
        .with(Series::new("K adapting (universal gains)", &ka, 1));
    Figure::column(vec![errors, gains]).save(path)
}
