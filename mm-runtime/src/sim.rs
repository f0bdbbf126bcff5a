//! The simulator: integrates a closed loop and logs it.

use crate::control::{Algorithm, ClosedLoop, Held, Sample};
use crate::integrate::{dormand_prince, rk4_step, Integrator, StepControl};
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::RobotModel;

/// Largest state magnitude before a run counts as diverged.
pub const DIVERGENCE_LIMIT: f64 = 1e8;

/// How a run is integrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// End time, s.
    pub t_end: f64,
    /// The integrator.
    pub integrator: Integrator,
    /// Sampled-data control at this rate (Hz) with zero-order hold; continuous when `None`.
    pub control_rate: Option<f64>,
    /// Interval between logged samples, s.
    pub log_interval: f64,
}

impl SimOptions {
    /// Checks every option: times and steps finite and > 0, `rtol` in (0, 1); the message names
    /// the option.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v}: must be a finite number > 0"))
            }
        };
        positive("t_end", self.t_end)?;
        positive("log_interval", self.log_interval)?;
        if let Some(r) = self.control_rate {
            positive("control_rate", r)?;
        }
        match self.integrator {
            Integrator::Rk4 { dt } => positive("dt", dt),
            Integrator::DormandPrince {
                rtol,
                atol,
                max_step,
            } => {
                if !(rtol > 0.0 && rtol < 1.0) {
                    return Err(format!("rtol = {rtol}: must be a number in (0, 1)"));
                }
                positive("atol", atol)?;
                positive("max_step", max_step)
            }
        }
    }
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunLog {
    /// The run's name in logs and summaries (the algorithm's name unless a study names it).
    pub name: String,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Names of q (the `q:<name>` columns of the CSV log).
    pub q_names: Vec<String>,
    /// Names of z (the `z:<name>` columns).
    pub z_names: Vec<String>,
    /// Logged samples at the log interval (and at the end).
    pub samples: Vec<Sample>,
    /// The final closed-loop state.
    pub final_state: Vec<f64>,
    /// Integrator steps taken.
    pub steps: usize,
}

/// A small deterministic Gaussian generator (SplitMix64 + Box-Muller).
struct Gaussian(u64);

impl Gaussian {
    fn new(seed: u64) -> Self {
        Gaussian(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn check(t: f64, x: &[f64]) -> Result<(), String> {
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(format!("t = {t:.6} s: state[{i}] = {v}"));
        }
        if v.abs() > DIVERGENCE_LIMIT {
            return Err(format!(
                "t = {t:.6} s: diverged, |state[{i}]| = {:.3e} exceeds {DIVERGENCE_LIMIT:e}",
                v.abs()
            ));
        }
    }
    Ok(())
}

fn sample<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    cl: &mut ClosedLoop<'_, M, T, A>,
    t: f64,
    x: &[f64],
) -> Result<Sample, String> {
    let s = cl
        .evaluate(t, x, None, true)?
        .expect("a requested sample is returned");
    // Nothing non-finite goes into a log.
    let fields: [(&str, &[f64]); 6] = [
        ("u", &s.u),
        ("e_z", &s.e_z),
        ("K", &s.k),
        ("a_hat", &s.a_hat),
        ("q", &s.q),
        ("z", &s.z),
    ];
    for (name, v) in fields {
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!("t = {t:.6} s: {name}[{i}] = {x}"));
        }
    }
    if !s.v.is_finite() {
        return Err(format!("t = {t:.6} s: V = {}", s.v));
    }
    Ok(s)
}

/// Integrates a closed loop from `x0` and logs it.
pub fn simulate<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    cl: &mut ClosedLoop<'_, M, T, A>,
    x0: Vec<f64>,
    opts: &SimOptions,
) -> Result<RunLog, String> {
    simulate_with_progress(cl, x0, opts, &mut |_| {})
}

/// [`simulate`], calling `progress` with the simulated time after every logged sample.
pub fn simulate_with_progress<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
    cl: &mut ClosedLoop<'_, M, T, A>,
    x0: Vec<f64>,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, String> {
    opts.validate()?;
    let mut x = x0;
    check(0.0, &x)?;
    let mut samples = vec![sample(cl, 0.0, &x)?];
    let mut steps = 0;
    // Segments: between control samples (sampled-data) or between log instants.
    let seg = match opts.control_rate {
        Some(rate) if rate > 0.0 && rate.is_finite() => 1.0 / rate,
        Some(rate) => return Err(format!("invalid control rate {rate} Hz")),
        None => opts.log_interval,
    };
    let nseg = (opts.t_end / seg - 1e-9).ceil() as usize;
    let every = ((opts.log_interval / seg).round() as usize).max(1);
    let mut ctl = match opts.integrator {
        Integrator::DormandPrince {
            rtol,
            atol,
            max_step,
        } => StepControl {
            rtol,
            atol,
            max_step,
            h: max_step.min(1e-3),
        },
        Integrator::Rk4 { dt } => StepControl {
            rtol: 0.0,
            atol: 0.0,
            max_step: dt,
            h: dt,
        },
    };
    if cl.noise.is_some() && opts.control_rate.is_none() {
        return Err("measurement noise needs sampled-data control (set a control rate)".into());
    }
    let mut rng = Gaussian::new(cl.noise.as_ref().map(|n| n.seed).unwrap_or(0));
    for k in 0..nseg {
        let t0 = k as f64 * seg;
        let t1 = ((k + 1) as f64 * seg).min(opts.t_end);
        if opts.control_rate.is_some() {
            cl.hold = None;
            // The controller sees the measured state: the true one plus noise, if any.
            let measured = match &cl.noise {
                Some(nz) => {
                    let n = cl.model.dims().n;
                    let nzs = cl.model.dims().nz;
                    let mut m = x.clone();
                    for (i, v) in m.iter_mut().enumerate().take(n + nzs) {
                        let std = if i < n { nz.q_std } else { nz.z_std };
                        *v += std * rng.gaussian();
                    }
                    if cl.algorithm == Algorithm::Kinematic {
                        m.truncate(x.len());
                    }
                    m
                }
                None => x.clone(),
            };
            let s = sample(cl, t0, &measured)?;
            cl.hold = Some(Held {
                u: s.u,
                k_dot: s.k_dot,
                a_hat_dot: s.a_hat_dot,
            });
        }
        match opts.integrator {
            Integrator::Rk4 { dt } => {
                if dt.is_nan() || dt <= 0.0 {
                    return Err(format!("invalid RK4 step {dt}"));
                }
                let n = ((t1 - t0) / dt).ceil().max(1.0) as usize;
                let h = (t1 - t0) / n as f64;
                let mut out = vec![0.0; x.len()];
                for i in 0..n {
                    let t = t0 + i as f64 * h;
                    rk4_step(cl, t, &x, h, &mut out)?;
                    std::mem::swap(&mut x, &mut out);
                    check(t + h, &x)?;
                    steps += 1;
                }
            }
            Integrator::DormandPrince { .. } => {
                steps += dormand_prince(cl, t0, t1, &mut x, &mut ctl, &mut |t, x| check(t, x))?;
            }
        }
        // Logged samples sit on segment ends, every `every` segments.
        if (k + 1) % every == 0 || k + 1 == nseg {
            let held = cl.hold.take();
            samples.push(sample(cl, t1, &x)?);
            progress(t1);
            cl.hold = held;
        }
    }
    cl.hold = None;
    Ok(RunLog {
        name: cl.algorithm.name().to_string(),
        algorithm: cl.algorithm,
        q_names: cl.model.q_names().iter().map(|s| s.to_string()).collect(),
        z_names: cl.model.z_names().iter().map(|s| s.to_string()).collect(),
        samples,
        final_state: x,
        steps,
    })
}
