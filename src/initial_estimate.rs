//! Back to the paper's problem: the adaptive law of Theorem 1 started from three initial
//! estimates a_hat(0) on a robot whose true parameters differ from its description.
//!
//! The true robot is rtr_2_0 carrying loads: the prismatic link's parameters (all ten, so the
//! body stays physical) 1.3 times the description's and the elbow link's 1.5 times
//! ([`true_parameters`]). The controller's model is the description. The estimates:
//!
//! - `description`: the description's base parameters;
//! - `0.6 a`: 0.6 times the true base parameters (the paper's study);
//! - `identified`: `mm identify` (OLS) on a noisy excitation run of the true robot: the
//!   adaptive law tracking the circle with the arm on sines for 20 s, its measured data with
//!   torque noise of 0.5 N m (exact rates and accelerations); base parameters the run does not
//!   excite stay at the description's values.
//!
//! Each then runs the paper's circle study (its gains and initial state) sampled at 1 kHz for
//! 60 s. Reported: the relative error of a_hat(0), the time after which every platform and arm
//! error stays below 1e-2 (m or rad), and the largest |u| of the wheels and of the arm.

use crate::identify::{identify, parse_csv, Method};
use crate::scenario::MeasuredSpec;
use crate::simulate::measured_csv;
use mm_runtime::controller::Algorithm;
use mm_runtime::integrate::Integrator;
use mm_runtime::sim::{RunControl, RunLog, SimOptions};
use mm_runtime::study::{run_spec, CircleStudy, RunSpec};
use mm_runtime::trajectory::{paper_arm, Circle, SineArm};
use mm_runtime::{ParamSet, RobotModel};
use std::path::Path;

/// The settling threshold on every platform and arm error, m or rad.
pub const SETTLE: f64 = 1e-2;

/// One initial estimate's run.
#[derive(Clone, Debug)]
pub struct EstimateRun {
    /// The estimate's name.
    pub name: &'static str,
    /// |a_hat(0) - a| / |a| in the base parameters.
    pub relative_error: f64,
    /// The time after which every platform and arm error stays below [`SETTLE`], s.
    pub settle: Option<f64>,
    /// The largest |u| of the wheels, N m.
    pub peak_wheels: f64,
    /// The largest |u| of the arm joints, N m or N.
    pub peak_arm: f64,
}

/// The true robot's standard parameters: the description's with the bodies `link2` (the lift)
/// scaled by 1.3 and `link3` (the elbow link) by 1.5.
pub fn true_parameters<M: RobotModel + ?Sized>(model: &M) -> Vec<f64> {
    let names = model.param_names(ParamSet::Standard);
    model
        .param_values(ParamSet::Standard)
        .iter()
        .zip(names)
        .map(|(v, n)| {
            if n.starts_with("link2.") {
                v * 1.3
            } else if n.starts_with("link3.") {
                v * 1.5
            } else {
                *v
            }
        })
        .collect()
}

fn sampled(t_end: f64) -> SimOptions {
    SimOptions {
        t_end,
        integrator: Integrator::Rk4 { dt: 1e-3 },
        control_rate: Some(1000.0),
        log_interval: 0.01,
    }
}

fn base_of<M: RobotModel + ?Sized>(model: &M, a: &[f64]) -> Vec<f64> {
    let d = model.dims();
    let k = model.base_map();
    (0..d.p_base)
        .map(|r| (0..d.p).map(|c| k[r * d.p + c] * a[c]).sum())
        .collect()
}

/// The identified base parameters from the excitation run of the true robot.
pub fn identified_estimate<M: RobotModel>(model: &M, a_true: &[f64]) -> crate::Result<Vec<f64>> {
    let mut study = CircleStudy::paper();
    study.sim = sampled(20.0);
    study.a_true = Some(a_true.to_vec());
    study.a_hat0 = Some(model.param_values(ParamSet::Base).to_vec());
    let arm = SineArm {
        centre: vec![
            std::f64::consts::FRAC_PI_2,
            0.8,
            std::f64::consts::FRAC_PI_2,
        ],
        amplitude: vec![0.8, 0.3, 0.9],
        rate: vec![0.9, 1.3, 1.7],
    };
    let log = run_spec(
        model,
        &Circle::default(),
        &arm,
        &study,
        &RunSpec::of(Algorithm::Adaptive),
        &RunControl::default(),
        &mut |_| {},
    )?;
    let spec = MeasuredSpec {
        q_std: 0.0,
        qd_std: 0.0,
        qdd_std: 0.0,
        tau_std: 0.5,
        accelerations: true,
        seed: 2,
    };
    let csv = measured_csv(model, &log, &spec, a_true)?;
    let path = Path::new("excitation.measured.csv");
    let data = parse_csv(&csv, path, model)?;
    Ok(identify(model, data, Method::Ols, None, path)?.base_identified)
}

fn metrics(
    name: &'static str,
    layout: mm_runtime::Layout,
    log: &RunLog,
    a_hat0: &[f64],
    a_base: &[f64],
) -> EstimateRun {
    let err = a_hat0
        .iter()
        .zip(a_base)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
        / a_base.iter().map(|y| y * y).sum::<f64>().sqrt();
    let worst = |s: &mm_runtime::control::Sample| {
        s.platform_error
            .iter()
            .chain(&s.arm_error)
            .fold(0.0f64, |m, e| m.max(e.abs()))
    };
    let last_bad = log.samples.iter().rposition(|s| worst(s) >= SETTLE);
    let settle = match last_bad {
        None => Some(0.0),
        Some(i) if i + 1 < log.samples.len() => Some(log.samples[i + 1].t),
        Some(_) => None,
    };
    let peak = |r: std::ops::Range<usize>| {
        log.samples
            .iter()
            .flat_map(|s| s.u[r.clone()].iter().map(|u| u.abs()))
            .fold(0.0, f64::max)
    };
    EstimateRun {
        name,
        relative_error: err,
        settle,
        peak_wheels: peak(layout.wheels_u()),
        peak_arm: peak(layout.arm_u()),
    }
}

/// The three runs.
pub fn compare<M: RobotModel>(model: &M) -> crate::Result<Vec<EstimateRun>> {
    let a_true = true_parameters(model);
    let a_base = base_of(model, &a_true);
    let estimates: [(&'static str, Vec<f64>); 3] = [
        ("description", model.param_values(ParamSet::Base).to_vec()),
        ("0.6 a", a_base.iter().map(|a| 0.6 * a).collect()),
        ("identified", identified_estimate(model, &a_true)?),
    ];
    let mut out = Vec::new();
    for (name, a_hat0) in estimates {
        let mut study = CircleStudy::paper();
        study.sim = sampled(60.0);
        study.a_true = Some(a_true.clone());
        study.a_hat0 = Some(a_hat0.clone());
        let log = run_spec(
            model,
            &Circle::default(),
            &paper_arm(),
            &study,
            &RunSpec::of(Algorithm::Adaptive),
            &RunControl::default(),
            &mut |_| {},
        )?;
        out.push(metrics(name, model.dims().layout, &log, &a_hat0, &a_base));
    }
    Ok(out)
}

/// The runs as the README's table.
pub fn table(runs: &[EstimateRun]) -> String {
    let mut s = String::from(
        "| a_hat(0) | \\|a_hat(0) - a\\| / \\|a\\| | settled below 1e-2 after [s] | peak \\|u\\| wheels [N m] | peak \\|u\\| arm |\n| --- | ---: | ---: | ---: | ---: |\n",
    );
    for r in runs {
        s.push_str(&format!(
            "| {} | {:.2e} | {} | {:.1} | {:.2} |\n",
            r.name,
            r.relative_error,
            r.settle
                .map(|t| format!("{t:.2}"))
                .unwrap_or_else(|| "not within 60 s".into()),
            r.peak_wheels,
            r.peak_arm
        ));
    }
    s
}
