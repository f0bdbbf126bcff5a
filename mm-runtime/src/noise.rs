//! The noise study: the adaptive law of Theorem 1 in sampled-data mode under measurement noise
//! and an unmodelled disturbance, with and without its opt-in robust modifications
//! ([`Robust`]).

use crate::control::{physical_bounds, Robust};
use crate::controller::Algorithm;
use crate::error::{OutputError, SimError};
use crate::integrate::Integrator;
use crate::plot::{Figure, Panel, Series};
use crate::sim::{RunLog, SimOptions};
use crate::study::{run_algorithm, CircleStudy};
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{ParamSet, RobotModel};
use serde::Serialize;
use std::path::Path;

/// One variant of the noise study: a name and the robust options it enables.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Name in tables and plots.
    pub name: String,
    /// The robust options.
    pub robust: Robust,
    /// The adaptive law: Theorem 1's ([`Algorithm::Adaptive`]) or the natural one
    /// ([`Algorithm::AdaptiveNatural`]).
    pub algorithm: Algorithm,
}

/// The noise study's figures of one variant.
#[derive(Clone, Debug, Serialize)]
pub struct NoiseResult {
    /// Variant name.
    pub name: String,
    /// Largest K_i at the end.
    pub k_final_max: f64,
    /// Largest growth of K_i over the last quarter of the run.
    pub k_growth_last_quarter: f64,
    /// Largest |a_hat_i - a_i| over the run (the initial guess error included).
    pub max_param_error: f64,
    /// Largest drift |a_hat_i(T) - a_hat_i(T/2)| over the second half of the run.
    pub param_drift_last_half: f64,
    /// RMS platform error (norm of e_x, e_y) over the last tenth of the run.
    pub platform_rms_last_tenth: f64,
    /// RMS arm error (norm) over the last tenth of the run.
    pub arm_rms_last_tenth: f64,
    /// The smallest eigenvalue of a body's pseudo-inertia estimate over the bodies and the
    /// logged samples (< 0: some estimate was not a physical body).
    pub min_pseudo_inertia: f64,
}

/// The variants of the noise study for a model with `nz` velocities: the natural law on the
/// bodies' pseudo-inertias, the paper's law and each robust option. Projection bounds a_hat to [`physical_bounds`]
/// and each gain to 0.05 above the paper's K_i(0).
pub fn noise_variants<M: RobotModel + ?Sized>(model: &M) -> Vec<Variant> {
    let a_true = model.param_values(ParamSet::Standard);
    let bounds = physical_bounds(a_true, model.actuator_params(), 1e-3, 1.0);
    // The gains may rise by at most 0.05 above the paper's K(0).
    let paper = CircleStudy::paper();
    let gain_bound: Vec<f64> = model
        .dims()
        .layout
        .per_z(paper.k0_wheels, paper.k0_arm)
        .map(|k| 0.05 + k)
        .collect();
    vec![
        Variant {
            name: "natural law".into(),
            robust: Robust::default(),
            algorithm: Algorithm::AdaptiveNatural,
        },
        Variant {
            name: "pure law".into(),
            robust: Robust::default(),
            algorithm: Algorithm::Adaptive,
        },
        Variant {
            name: "sigma-modification".into(),
            robust: Robust {
                sigma_k: 0.05,
                sigma_a: 0.05,
                ..Default::default()
            },
            algorithm: Algorithm::Adaptive,
        },
        Variant {
            name: "dead zone".into(),
            robust: Robust {
                dead_zone: 0.25,
                ..Default::default()
            },
            algorithm: Algorithm::Adaptive,
        },
        Variant {
            name: "projection".into(),
            robust: Robust {
                projection: Some(bounds.clone()),
                gain_bound: Some(gain_bound.clone()),
                ..Default::default()
            },
            algorithm: Algorithm::Adaptive,
        },
        Variant {
            name: "projection + dead zone".into(),
            robust: Robust {
                dead_zone: 0.25,
                projection: Some(bounds),
                gain_bound: Some(gain_bound),
                ..Default::default()
            },
            algorithm: Algorithm::Adaptive,
        },
    ]
}

/// The noisy circle study: the paper's settings in sampled-data mode (`rate` Hz), with
/// measurement noise, an unmodelled disturbance and the standard parameter set.
pub fn noisy_study(t_end: f64, rate: f64) -> CircleStudy {
    let mut s = CircleStudy::paper();
    s.params = ParamSet::Standard;
    // Slower adaptation than the noise-free study's Gamma = 1: under noise the estimates
    // wander less.
    s.gamma = 0.2;
    s.sim = SimOptions {
        t_end,
        integrator: Integrator::Rk4 {
            dt: (1.0 / rate).min(1e-3),
        },
        control_rate: Some(rate),
        log_interval: 0.05,
    };
    s.noise = Some(crate::control::Noise {
        q_std: 2e-3,
        z_std: 5e-2,
        seed: 7,
    });
    s.disturbance = vec![5.0, 5.0, 1.0, 2.0, 0.5];
    s.natural_gamma = NOISE_NATURAL_GAMMA;
    s
}

/// The natural law's gain in the noise study. Its rate is `J_hat S J_hat / gamma`, quadratic in
/// the bodies' inertias, so its gamma is not Theorem 1's Gamma; under this study's noise and
/// disturbance the estimates drift (as the pure law's do), and with gamma <= 2 the run
/// diverges within 60 s. On the natural metric a drifting estimate can grow without bound in
/// finite time (`d J_hat^-1/dt = S / gamma` moves J_hat^-1 linearly, towards singular): under
/// persistent noise, use the robust options with the natural law too.
pub const NOISE_NATURAL_GAMMA: f64 = 5.0;

/// Runs the adaptive law in every variant on `study` and summarizes each run.
pub fn run_noise_study<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    variants: &[Variant],
) -> Result<Vec<(NoiseResult, RunLog)>, SimError> {
    let a_true_std = model.param_values(ParamSet::Standard).to_vec();
    let a_true: Vec<f64> = match study.params {
        ParamSet::Standard => a_true_std,
        ParamSet::Base => model.param_values(ParamSet::Base).to_vec(),
    };
    variants
        .iter()
        .map(|v| {
            let mut s = study.clone();
            s.robust = v.robust.clone();
            let log = run_algorithm(model, platform, arm, &s, v.algorithm)
                .map_err(|e| e.in_run(&v.name))?;
            let samples = &log.samples;
            let end = samples.last().expect("samples");
            let at = |frac: f64| {
                samples
                    .iter()
                    .find(|x| x.t >= frac * end.t)
                    .expect("samples")
            };
            let q3 = at(0.75);
            let half = at(0.5);
            let tail: Vec<_> = samples.iter().filter(|x| x.t >= 0.9 * end.t).collect();
            let rms = |f: &dyn Fn(&crate::control::Sample) -> f64| {
                (tail.iter().map(|x| f(x).powi(2)).sum::<f64>() / tail.len() as f64).sqrt()
            };
            let res = NoiseResult {
                name: v.name.clone(),
                k_final_max: end.k.iter().cloned().fold(0.0, f64::max),
                k_growth_last_quarter: end
                    .k
                    .iter()
                    .zip(&q3.k)
                    .map(|(a, b)| a - b)
                    .fold(f64::MIN, f64::max),
                max_param_error: samples
                    .iter()
                    .flat_map(|x| x.a_hat.iter().zip(&a_true).map(|(h, a)| (h - a).abs()))
                    .fold(0.0, f64::max),
                param_drift_last_half: end
                    .a_hat
                    .iter()
                    .zip(&half.a_hat)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max),
                platform_rms_last_tenth: rms(&|x| x.platform_error[0].hypot(x.platform_error[1])),
                arm_rms_last_tenth: rms(&|x| x.arm_error.iter().map(|e| e * e).sum::<f64>().sqrt()),
                min_pseudo_inertia: min_pseudo_inertia(model, study.params, &log),
            };
            Ok((res, log))
        })
        .collect()
}

/// The smallest eigenvalue of a body's pseudo-inertia in a_hat over the bodies and the samples
/// of `log` (standard parameters; infinite for the base set, which has no bodies).
pub fn min_pseudo_inertia<M: RobotModel + ?Sized>(model: &M, set: ParamSet, log: &RunLog) -> f64 {
    if set != ParamSet::Standard {
        return f64::INFINITY;
    }
    let bodies = (model.dims().p - model.actuator_params().len()) / 10;
    log.samples
        .iter()
        .flat_map(|s| {
            (0..bodies)
                .map(|b| crate::controller::natural::min_eigenvalue(&s.a_hat[10 * b..10 * b + 10]))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Plots K_1(t), K_3(t) and the platform error of every variant of the noise study.
pub fn plot_noise_study(results: &[(NoiseResult, RunLog)], out: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(out).map_err(|e| OutputError::file(out, e))?;
    let k1: Vec<Vec<(f64, f64)>> = results.iter().map(|(_, l)| l.series(|s| s.k[0])).collect();
    let k3: Vec<Vec<(f64, f64)>> = results.iter().map(|(_, l)| l.series(|s| s.k[2])).collect();
    let ey: Vec<Vec<(f64, f64)>> = results
        .iter()
        .map(|(_, l)| l.series(|s| s.platform_error[0].hypot(s.platform_error[1])))
        .collect();
    fn panel<'a>(
        results: &[(NoiseResult, RunLog)],
        title: &str,
        y: &str,
        d: &'a [Vec<(f64, f64)>],
    ) -> Panel<'a> {
        let mut p = Panel::new(title, "t [s]", y);
        for (i, ((r, _), pts)) in results.iter().zip(d).enumerate() {
            p = p.with(Series::new(r.name.clone(), pts, i));
        }
        p
    }
    Figure::column(vec![
        panel(
            results,
            "K_1(t) (right wheel) under noise and disturbance",
            "K_1 [N m s/rad]",
            &k1,
        ),
        panel(
            results,
            "K_3(t) (first arm joint) under noise and disturbance",
            "K_3 [N m s/rad]",
            &k3,
        ),
        panel(
            results,
            "platform position error |(e_x, e_y)|",
            "|(e_x, e_y)| [m]",
            &ey,
        )
        .log(),
    ])
    .save(&out.join("noise_gains.png"))
}

/// `v` with three significant digits in plain notation (`0` for zero).
fn sig3(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let d = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.d$}")
}

/// The noise study's table in Markdown, as the README quotes it (a test keeps the two equal).
pub fn noise_table(results: &[(NoiseResult, RunLog)]) -> String {
    let sci = |v: f64| {
        if v == 0.0 {
            "0".to_string()
        } else {
            format!("{v:.1e}")
        }
    };
    let mut s = String::from(
        "| variant | max K_final | K growth, last quarter | max \\|a_hat - a\\| | a_hat drift, last half | platform rms | arm rms | min eig J_hat |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (r, _) in results {
        s.push_str(&format!(
            "| {} | {:.3} | {} | {} | {} | {} | {} | {} |\n",
            r.name,
            r.k_final_max,
            sci(r.k_growth_last_quarter),
            sig3(r.max_param_error),
            sig3(r.param_drift_last_half),
            sci(r.platform_rms_last_tenth),
            sci(r.arm_rms_last_tenth),
            sci(r.min_pseudo_inertia)
        ));
    }
    s
}
