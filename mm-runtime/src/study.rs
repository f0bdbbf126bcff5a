//! The paper's simulation study (section 6) as one reusable run: the three algorithms on one
//! model, trajectory and initial offset, with CSV logs, PNG figures and a summary.
//!
//! The paper gives no masses, gains or initial state; [`CircleStudy::paper`] fixes them here,
//! in one place.

use crate::control::{Algorithm, ClosedLoop, DynamicGains, Noise, Robust};
use crate::integrate::Integrator;
use crate::kinematic::LltGains;
use crate::report::{plot_panels, summarize, write_csv, AlgorithmSummary, Curve, Panel};
use crate::sim::{simulate_with_progress, RunLog, SimOptions};
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{ParamSet, RobotModel};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Everything a study run needs besides the model and the trajectories.
#[derive(Clone, Debug)]
pub struct CircleStudy {
    /// Initial root pose (x, y, theta) of the platform.
    pub root_pose0: [f64; 3],
    /// Initial manipulator joint positions.
    pub arm0: Vec<f64>,
    /// Kinematic gains.
    pub llt: LltGains,
    /// Lambda (one value for every joint).
    pub lambda: f64,
    /// K(0) of the two wheel entries of z.
    pub k0_wheels: f64,
    /// K(0) of the manipulator entries of z.
    pub k0_arm: f64,
    /// Initial wheel rates eta(0) (the manipulator starts at rest).
    pub eta0: [f64; 2],
    /// Gamma (one value for every parameter).
    pub gamma: f64,
    /// The parameter set of the adaptive law.
    pub params: ParamSet,
    /// The controller's initial estimate is `guess_factor` times the true parameter vector.
    pub guess_factor: f64,
    /// Run options.
    pub sim: SimOptions,
    /// Opt-in robust modifications of the adaptive law (off in the paper's study).
    pub robust: Robust,
    /// Measurement noise seen by the controller (sampled-data runs only; none in the study).
    pub noise: Option<Noise>,
    /// Amplitudes of an unmodelled disturbance torque d_i(t) = A_i sin(1.3 t + i) on each entry
    /// of z (empty: none).
    pub disturbance: Vec<f64>,
}

impl CircleStudy {
    /// The settings of this project's reproduction of the paper's study.
    pub fn paper() -> CircleStudy {
        CircleStudy {
            // The desired unicycle point starts at (0, -10) heading 0; the robot starts 0.5 m
            // behind, 0.4 m outside the circle and turned by -0.3 rad.
            root_pose0: [-0.8, -10.4, -0.3],
            // Desired (pi/2, 1, pi/2); start at (pi/2 - 0.5, 0.7, pi/2 + 0.5).
            arm0: vec![
                std::f64::consts::FRAC_PI_2 - 0.5,
                0.7,
                std::f64::consts::FRAC_PI_2 + 0.5,
            ],
            llt: LltGains {
                k0: 2.0,
                k1: 2.0,
                eps: 0.2,
                gamma: 0.0,
                t0: 0.0,
                delta: 1e-6,
            },
            lambda: 2.0,
            k0_wheels: 300.0,
            k0_arm: 20.0,
            // Rolling at the desired speed, v = 10 m/s and w = 1 rad/s: with r = 2 and b = 1,
            // eta = ((v + w) / 2, (v - w) / 2).
            eta0: [5.5, 4.5],
            gamma: 0.2,
            params: ParamSet::Base,
            guess_factor: 0.6,
            sim: SimOptions {
                t_end: 60.0,
                integrator: Integrator::DormandPrince {
                    rtol: 1e-7,
                    atol: 1e-10,
                    max_step: 0.05,
                },
                control_rate: None,
                log_interval: 0.02,
            },
            robust: Robust::default(),
            noise: None,
            disturbance: Vec::new(),
        }
    }
}

/// The summary the study writes as JSON.
#[derive(Clone, Debug, Serialize)]
pub struct StudySummary {
    /// Per algorithm.
    pub algorithms: BTreeMap<String, AlgorithmSummary>,
    /// Simulated time per algorithm, s.
    pub sim_seconds: f64,
    /// Wall-clock time of the three runs, s.
    pub wall_seconds: f64,
}

/// Runs one algorithm of the study.
pub fn run_algorithm<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    algorithm: Algorithm,
) -> Result<RunLog, String> {
    run_algorithm_with_progress(model, platform, arm, study, algorithm, &mut |_| {})
}

/// [`run_algorithm`], reporting the simulated time to `progress`.
pub fn run_algorithm_with_progress<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    algorithm: Algorithm,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, String> {
    let d = model.dims();
    let a_true = model.param_values(ParamSet::Standard).to_vec();
    let p = d.params(study.params);
    let gains = DynamicGains {
        lambda: vec![study.lambda; d.nz - 2],
        k0: (0..d.nz)
            .map(|i| if i < 2 { study.k0_wheels } else { study.k0_arm })
            .collect(),
        gamma: vec![study.gamma; p],
        params: study.params,
    };
    let mut cl = ClosedLoop::new(model, platform, arm, study.llt, gains, algorithm, a_true)?;
    cl.robust = study.robust.clone();
    cl.noise = study.noise.clone();
    if !study.disturbance.is_empty() {
        if study.disturbance.len() != d.nz {
            return Err(format!(
                "the disturbance has {} amplitudes, z has {} entries",
                study.disturbance.len(),
                d.nz
            ));
        }
        let amp = study.disturbance.clone();
        cl.disturbance = Some(Box::new(move |t: f64| {
            amp.iter()
                .enumerate()
                .map(|(i, a)| a * (1.3 * t + i as f64).sin())
                .collect()
        }));
    }
    let a_hat0: Vec<f64> = cl
        .a_true_set()
        .iter()
        .map(|a| a * study.guess_factor)
        .collect();
    let mut q0 = vec![0.0; d.n];
    q0[..3].copy_from_slice(&study.root_pose0);
    if study.arm0.len() != d.nz - 2 {
        return Err(format!(
            "the initial arm posture has {} joints, the model {}",
            study.arm0.len(),
            d.nz - 2
        ));
    }
    q0[5..].copy_from_slice(&study.arm0);
    let mut z0 = vec![0.0; d.nz];
    z0[..2].copy_from_slice(&study.eta0);
    let x0 = cl.initial_state(&q0, &z0, &a_hat0)?;
    simulate_with_progress(&mut cl, x0, &study.sim, progress)
        .map_err(|e| format!("{}: {e}", algorithm.name()))
}

fn series(log: &RunLog, f: impl Fn(&crate::control::Sample) -> f64) -> Vec<(f64, f64)> {
    log.samples.iter().map(|s| (s.t, f(s))).collect()
}

/// Writes the study's CSV logs and figures into `out`.
pub fn write_outputs(logs: &[RunLog], out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    for log in logs {
        let p = out.join(format!("{}.csv", log.algorithm.name()));
        write_csv(log, &p).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let label = |a: Algorithm| match a {
        Algorithm::Adaptive => "a) new adaptive control",
        Algorithm::ExactLinearization => "b) exact linearization",
        Algorithm::Kinematic => "c) Lee, Lee & Teng without the dynamics",
    };
    for (fig, idx, name, sym) in [
        (2, 0, "fig2_e_x.png", "e_x [m]"),
        (3, 1, "fig3_e_y.png", "e_y [m]"),
        (4, 2, "fig4_e_theta.png", "e_theta [rad]"),
    ] {
        let data: Vec<Vec<(f64, f64)>> = logs
            .iter()
            .map(|l| series(l, |s| s.platform_error[idx]))
            .collect();
        let panels: Vec<Panel> = logs
            .iter()
            .zip(&data)
            .map(|(l, d)| Panel {
                title: format!(
                    "Figure {fig}: {}, {}",
                    sym.split(' ').next().unwrap_or(sym),
                    label(l.algorithm)
                ),
                x_label: "t [s]",
                y_label: sym.to_string(),
                curves: vec![Curve {
                    label: l.algorithm.name().into(),
                    points: d,
                }],
            })
            .collect();
        plot_panels(&out.join(name), &panels, false)?;
    }
    if let Some(ad) = logs.iter().find(|l| l.algorithm == Algorithm::Adaptive) {
        let np = ad.samples[0].arm_error.len();
        let arm: Vec<Vec<(f64, f64)>> = (0..np).map(|i| series(ad, |s| s.arm_error[i])).collect();
        let panels: Vec<Panel> = arm
            .iter()
            .enumerate()
            .map(|(i, d)| Panel {
                title: format!(
                    "Figure 5{}: arm joint error e_{} (adaptive)",
                    (b'a' + i as u8) as char,
                    i + 1
                ),
                x_label: "t [s]",
                y_label: format!("e_{}", i + 1),
                curves: vec![Curve {
                    label: format!("e_{}", i + 1),
                    points: d,
                }],
            })
            .collect();
        plot_panels(&out.join("fig5_arm_errors.png"), &panels, false)?;

        let v = series(ad, |s| s.v);
        plot_panels(
            &out.join("lyapunov.png"),
            &[Panel {
                title: "V = 1/2 e_z' Q* e_z + 1/2 a~' Gamma a~ (adaptive)".into(),
                x_label: "t [s]",
                y_label: "V".into(),
                curves: vec![Curve {
                    label: "V".into(),
                    points: &v,
                }],
            }],
            false,
        )?;
        let nk = ad.samples[0].k.len();
        let ks: Vec<Vec<(f64, f64)>> = (0..nk).map(|i| series(ad, |s| s.k[i])).collect();
        plot_panels(
            &out.join("gains.png"),
            &[Panel {
                title: "universal gains K_i(t) (adaptive)".into(),
                x_label: "t [s]",
                y_label: "K_i".into(),
                curves: ks
                    .iter()
                    .enumerate()
                    .map(|(i, d)| Curve {
                        label: format!("K_{}", i + 1),
                        points: d,
                    })
                    .collect(),
            }],
            false,
        )?;
        let na = ad.samples[0].a_hat.len();
        let a0: Vec<f64> = ad.samples[0].a_hat.clone();
        // Estimates relative to their start, for a readable common scale.
        let ah: Vec<Vec<(f64, f64)>> = (0..na)
            .map(|i| series(ad, |s| s.a_hat[i] - a0[i]))
            .collect();
        plot_panels(
            &out.join("parameters.png"),
            &[Panel {
                title: "parameter estimates a_hat_i(t) - a_hat_i(0) (adaptive)".into(),
                x_label: "t [s]",
                y_label: "a_hat - a_hat(0)".into(),
                curves: ah
                    .iter()
                    .enumerate()
                    .take(6)
                    .map(|(i, d)| Curve {
                        label: format!("a_hat_{}", i + 1),
                        points: d,
                    })
                    .chain(ah.iter().skip(6).map(|d| Curve {
                        label: String::new(),
                        points: d,
                    }))
                    .collect(),
            }],
            false,
        )?;
    }
    let desired: Vec<(f64, f64)> = logs[0]
        .samples
        .iter()
        .map(|s| (s.desired[0], s.desired[1]))
        .collect();
    let paths: Vec<Vec<(f64, f64)>> = logs
        .iter()
        .map(|l| l.samples.iter().map(|s| (s.pose[0], s.pose[1])).collect())
        .collect();
    // The desired circle last, so that it is drawn on top.
    let mut curves: Vec<Curve> = logs
        .iter()
        .zip(&paths)
        .map(|(l, p)| Curve {
            label: l.algorithm.name().into(),
            points: p,
        })
        .collect();
    curves.push(Curve {
        label: "desired".into(),
        points: &desired,
    });
    plot_panels(
        &out.join("path.png"),
        &[Panel {
            title: "x-y path of the unicycle point against the desired circle".into(),
            x_label: "x [m]",
            y_label: "y [m]".into(),
            curves,
        }],
        true,
    )?;
    Ok(())
}

/// Runs the three algorithms, writes logs, figures and `summary.json` into `out`, and returns
/// the summary.
pub fn run_study<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    out: &Path,
) -> Result<(StudySummary, Vec<RunLog>), String> {
    let all = [
        Algorithm::Adaptive,
        Algorithm::ExactLinearization,
        Algorithm::Kinematic,
    ];
    run_study_with(model, platform, arm, study, &all, out, &mut |_, _| {})
}

/// [`run_study`] for a choice of algorithms, reporting (algorithm, simulated time) to
/// `progress`.
pub fn run_study_with<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    algorithms: &[Algorithm],
    out: &Path,
    progress: &mut dyn FnMut(Algorithm, f64),
) -> Result<(StudySummary, Vec<RunLog>), String> {
    if algorithms.is_empty() {
        return Err("no algorithm to run".into());
    }
    let start = std::time::Instant::now();
    let mut logs = Vec::new();
    for &alg in algorithms {
        logs.push(run_algorithm_with_progress(
            model,
            platform,
            arm,
            study,
            alg,
            &mut |t| progress(alg, t),
        )?);
    }
    let wall = start.elapsed().as_secs_f64();
    let tol = match study.sim.integrator {
        Integrator::DormandPrince { rtol, .. } => 100.0 * rtol,
        Integrator::Rk4 { .. } => 1e-6,
    };
    let summary = StudySummary {
        algorithms: logs
            .iter()
            .map(|l| (l.algorithm.name().to_string(), summarize(l, tol)))
            .collect(),
        sim_seconds: study.sim.t_end,
        wall_seconds: wall,
    };
    write_outputs(&logs, out)?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(out.join("summary.json"), json)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    Ok((summary, logs))
}

/// One variant of the noise study: a name and the robust options it enables.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Name in tables and plots.
    pub name: String,
    /// The robust options.
    pub robust: Robust,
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
}

/// The variants of the noise study for a model with `nz` velocities: the paper's law and each
/// robust option. Projection bounds a_hat to [`physical_bounds`](crate::control::physical_bounds)
/// and each gain to 0.05 above the paper's K_i(0).
pub fn noise_variants(a_true: &[f64], nz: usize) -> Vec<Variant> {
    let bounds = crate::control::physical_bounds(a_true, 1e-3, 1.0);
    // The gains may rise by at most 0.05 above the paper's K(0).
    let paper = CircleStudy::paper();
    let gain_bound: Vec<f64> = (0..nz)
        .map(|i| 0.05 + if i < 2 { paper.k0_wheels } else { paper.k0_arm })
        .collect();
    vec![
        Variant {
            name: "pure law".into(),
            robust: Robust::default(),
        },
        Variant {
            name: "sigma-modification".into(),
            robust: Robust {
                sigma_k: 0.05,
                sigma_a: 0.05,
                ..Default::default()
            },
        },
        Variant {
            name: "dead zone".into(),
            robust: Robust {
                dead_zone: 0.25,
                ..Default::default()
            },
        },
        Variant {
            name: "projection".into(),
            robust: Robust {
                projection: Some(bounds.clone()),
                gain_bound: Some(gain_bound.clone()),
                ..Default::default()
            },
        },
        Variant {
            name: "projection + dead zone".into(),
            robust: Robust {
                dead_zone: 0.25,
                projection: Some(bounds),
                gain_bound: Some(gain_bound),
                ..Default::default()
            },
        },
    ]
}

/// The noisy circle study: the paper's settings in sampled-data mode (`rate` Hz), with
/// measurement noise, an unmodelled disturbance and the standard parameter set.
pub fn noisy_study(t_end: f64, rate: f64) -> CircleStudy {
    let mut s = CircleStudy::paper();
    s.params = ParamSet::Standard;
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
    s
}

/// Runs the adaptive law in every variant on `study` and summarizes each run.
pub fn run_noise_study<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    model: &M,
    platform: &T,
    arm: &A,
    study: &CircleStudy,
    variants: &[Variant],
) -> Result<Vec<(NoiseResult, RunLog)>, String> {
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
            let log = run_algorithm(model, platform, arm, &s, Algorithm::Adaptive)
                .map_err(|e| format!("{}: {e}", v.name))?;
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
            };
            Ok((res, log))
        })
        .collect()
}

/// Plots K_1(t), K_3(t) and the platform error of every variant of the noise study.
pub fn plot_noise_study(results: &[(NoiseResult, RunLog)], out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let k1: Vec<Vec<(f64, f64)>> = results.iter().map(|(_, l)| series(l, |s| s.k[0])).collect();
    let k3: Vec<Vec<(f64, f64)>> = results.iter().map(|(_, l)| series(l, |s| s.k[2])).collect();
    let ey: Vec<Vec<(f64, f64)>> = results
        .iter()
        .map(|(_, l)| series(l, |s| s.platform_error[0].hypot(s.platform_error[1])))
        .collect();
    fn curves<'a>(results: &[(NoiseResult, RunLog)], d: &'a [Vec<(f64, f64)>]) -> Vec<Curve<'a>> {
        results
            .iter()
            .zip(d)
            .map(|((r, _), p)| Curve {
                label: r.name.clone(),
                points: p,
            })
            .collect()
    }
    plot_panels(
        &out.join("noise_gains.png"),
        &[
            Panel {
                title: "K_1(t) (right wheel) under noise and disturbance".into(),
                x_label: "t [s]",
                y_label: "K_1".into(),
                curves: curves(results, &k1),
            },
            Panel {
                title: "K_3(t) (theta1) under noise and disturbance".into(),
                x_label: "t [s]",
                y_label: "K_3".into(),
                curves: curves(results, &k3),
            },
            Panel {
                title: "platform position error |(e_x, e_y)|".into(),
                x_label: "t [s]",
                y_label: "error [m]".into(),
                curves: curves(results, &ey),
            },
        ],
        false,
    )
}
