//! The paper's control algorithms on a [`RobotModel`] plant, as one closed-loop ODE each (their
//! forms below; the corrections to the printed paper in docs/paper-corrections.md).
//!
//! - [`Algorithm::Adaptive`]: Theorem 1. `e = q_r - q_rd`, `qdot_ref = qdot_rd - Lambda e`,
//!   `z_d = (eta_r, qdot_ref)`, `e_z = z - z_d`, `zd_dot = (d eta_r/dt, qddot_rd - Lambda edot)`,
//!   `u = B*^-1 (Y_k(zd_dot, z_d, e_z, z, q) a_hat - K e_z)`, `dK_i/dt = e_z,i^2`,
//!   `d a_hat/dt = -Gamma^-1 Y_k^T e_z`; the state is (q, z, K, a_hat).
//! - [`Algorithm::ExactLinearization`]: computed torque with the true parameters,
//!   `u = B*^-1 (Q* (zd_dot - K e_z) + C* z + D*)`, so that `de_z/dt = -K e_z` exactly (the
//!   paper's baseline b); the state is (q, z).
//! - [`Algorithm::SlotineLiKnown`]: Theorem 1's law with the true parameters, constant K and no
//!   adaptation, `u = B*^-1 (Y_k a - K e_z)`; its closed loop is
//!   `Q* de_z/dt + (C* + K) e_z = 0` (K acts as a damping force, not as a rate); the state is
//!   (q, z).
//! - [`Algorithm::Kinematic`]: Lee-Lee-Teng alone, the platform following eta_r exactly and the
//!   arm qdot_ref; the state is q.
//!
//! The plant is the same model with the true parameters: `Q* zdot = B* u - C* z - D*`,
//! `qdot = Gbar z`. d(eta_r)/dt is taken by forward-mode AD along the measured motion.

// Small dense linear algebra over several parallel slices reads best with index loops.
#![allow(clippy::needless_range_loop)]

use crate::kinematic::{lee_lee_teng, LltGains, Unicycle};
use crate::trajectory::{
    arm_state, constraint_violation, desired_platform, ArmTrajectory, PlatformTrajectory,
};
use crate::{ParamSet, RobotModel};
use nalgebra::{DMatrix, DVector};

use num_dual::Dual64;

/// Which controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// The adaptive law of Theorem 1.
    Adaptive,
    /// Exact linearization: computed torque with the true parameters,
    /// `u = B*^-1 (Q* (zd_dot - K e_z) + C* z + D*)`, so that `de_z/dt = -K e_z`.
    ExactLinearization,
    /// Theorem 1's law with the true parameters and constant K, without adaptation:
    /// `u = B*^-1 (Y_k a - K e_z)` (Slotine-Li with known parameters).
    SlotineLiKnown,
    /// Lee-Lee-Teng alone; the platform follows eta_r exactly.
    Kinematic,
}

impl Algorithm {
    /// Every algorithm, in the order of the paper's figures (then the extra Slotine-Li variant).
    pub const ALL: [Algorithm; 4] = [
        Algorithm::Adaptive,
        Algorithm::ExactLinearization,
        Algorithm::Kinematic,
        Algorithm::SlotineLiKnown,
    ];

    /// The algorithm's name in logs, summaries and scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Adaptive => "adaptive",
            Algorithm::ExactLinearization => "exact_linearization",
            Algorithm::SlotineLiKnown => "slotine_li_known",
            Algorithm::Kinematic => "kinematic",
        }
    }

    /// The algorithm of a name (see [`Algorithm::name`]); the error lists the known names.
    pub fn from_name(name: &str) -> Result<Algorithm, String> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| {
                let known: Vec<&str> = Algorithm::ALL.iter().map(|a| a.name()).collect();
                format!("unknown algorithm '{name}' ({})", known.join(", "))
            })
    }

    /// Whether the closed-loop state carries the measured velocity z (every algorithm but the
    /// kinematic one, whose platform follows eta_r exactly).
    pub fn has_dynamics(self) -> bool {
        self != Algorithm::Kinematic
    }
}

/// Gains and initial estimates of the dynamic layer.
#[derive(Clone, Debug)]
pub struct DynamicGains {
    /// Lambda (diagonal), one per manipulator joint.
    pub lambda: Vec<f64>,
    /// K(0) (diagonal), one per entry of z; also the constant K of exact linearization.
    pub k0: Vec<f64>,
    /// Gamma (diagonal), one per parameter of the chosen set.
    pub gamma: Vec<f64>,
    /// The parameter set of the regressor.
    pub params: ParamSet,
}

/// Everything the closed loop reports at one instant (for logs).
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// Platform errors of the unicycle point in the world frame: (x_d - x, y_d - y, theta_d - theta).
    pub platform_error: [f64; 3],
    /// Unicycle pose.
    pub pose: [f64; 3],
    /// Desired unicycle pose.
    pub desired: [f64; 3],
    /// Arm errors e = q_r - q_rd.
    pub arm_error: Vec<f64>,
    /// e_z.
    pub e_z: Vec<f64>,
    /// Input torques u.
    pub u: Vec<f64>,
    /// K(t).
    pub k: Vec<f64>,
    /// a_hat(t).
    pub a_hat: Vec<f64>,
    /// V = 1/2 e_z^T Q* e_z + 1/2 a_tilde^T Gamma a_tilde.
    pub v: f64,
    /// z^T B* u, the power of the inputs.
    pub input_power: f64,
    /// z^T D*, the power of gravity.
    pub gravity_power: f64,
    /// 1/2 z^T Q* z, the kinetic energy.
    pub kinetic_energy: f64,
    /// q.
    pub q: Vec<f64>,
    /// z.
    pub z: Vec<f64>,
    /// dK/dt.
    pub k_dot: Vec<f64>,
    /// d a_hat/dt.
    pub a_hat_dot: Vec<f64>,
}

/// Relative tolerance on the lateral velocity of a desired trajectory (constraint (20)).
pub const NONHOLONOMIC_TOLERANCE: f64 = 1e-6;

/// Smallest |alpha| of the kinematic law accepted (the gain bounds keep it near 1).
pub const MIN_ALPHA: f64 = 1e-3;

/// Opt-in robust modifications of the adaptive law; all off by default, so that the paper's law
/// stays the baseline.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Robust {
    /// sigma-modification of the gains: dK_i/dt = e_z,i^2 - sigma_k (K_i - K_i(0)); 0 is off.
    pub sigma_k: f64,
    /// sigma-modification of the estimates: d a_hat/dt = -Gamma^-1 (Y_k^T e_z + sigma_a
    /// (a_hat - a_hat(0))); 0 is off.
    pub sigma_a: f64,
    /// Dead zone: dK_i/dt = 0 while |e_z,i| <= dead_zone, and d a_hat/dt = 0 while every
    /// |e_z,i| <= dead_zone (adaptation stops while the error is within the noise); 0 is off.
    pub dead_zone: f64,
    /// Projection of a_hat onto the box [lower, upper] (a rate that would leave it is zeroed).
    pub projection: Option<(Vec<f64>, Vec<f64>)>,
    /// Projection of the gains onto `K_i <= gain_bound[i]` (dK_i/dt zeroed at the bound).
    pub gain_bound: Option<Vec<f64>>,
}

/// Physical bounds of the standard parameters for [`Robust::projection`]: masses at least
/// `min_mass`, diagonal inertias non-negative, every parameter within `spread` times the larger
/// of |a_i| and the body's mass scale of its description value `a`.
pub fn physical_bounds(a: &[f64], min_mass: f64, spread: f64) -> (Vec<f64>, Vec<f64>) {
    let mut lo = Vec::with_capacity(a.len());
    let mut hi = Vec::with_capacity(a.len());
    for chunk in a.chunks(10) {
        let scale = chunk.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (k, &v) in chunk.iter().enumerate() {
            let r = spread * v.abs().max(scale);
            let (mut l, h) = (v - r, v + r);
            if k == 0 {
                l = l.max(min_mass);
            }
            if k == 4 || k == 6 || k == 9 {
                l = l.max(0.0);
            }
            lo.push(l);
            hi.push(h.max(l));
        }
    }
    (lo, hi)
}

/// Measurement noise on q and z seen by the controller (sampled-data mode only): independent
/// zero-mean Gaussian samples drawn at every control instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Standard deviation on q.
    pub q_std: f64,
    /// Standard deviation on z.
    pub z_std: f64,
    /// Seed of the generator.
    pub seed: u64,
}

/// Controller outputs held between samples (zero-order hold).
#[derive(Clone, Debug)]
pub struct Held {
    /// u.
    pub u: Vec<f64>,
    /// dK/dt.
    pub k_dot: Vec<f64>,
    /// d a_hat/dt.
    pub a_hat_dot: Vec<f64>,
}

/// A closed loop: model, trajectories, gains, true parameters.
pub struct ClosedLoop<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory> {
    /// The plant and controller model.
    pub model: &'a M,
    /// Desired platform motion.
    pub platform: &'a T,
    /// Desired arm motion.
    pub arm: &'a A,
    /// Kinematic gains.
    pub llt: LltGains,
    /// Dynamic gains.
    pub gains: DynamicGains,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// The plant's true standard parameters.
    pub a_true: Vec<f64>,
    /// An extra disturbance torque added to u at the plant (none by default).
    pub disturbance: Option<Box<dyn Fn(f64) -> Vec<f64> + 'a>>,
    /// Sampled-data mode: the controller's outputs held since the last sample (u, dK/dt,
    /// d a_hat/dt); `None` for continuous control.
    pub hold: Option<Held>,
    /// Opt-in robust modifications of the adaptive law.
    pub robust: Robust,
    /// Measurement noise (sampled-data mode only).
    pub noise: Option<Noise>,
    a_hat0: Vec<f64>,
    unicycle: Unicycle,
    a_true_set: Vec<f64>,
    dims: crate::Dims,
    work: Work,
}

fn bad(t: f64, what: &str, value: f64) -> String {
    format!("t = {t:.6} s: {what} = {value}")
}

impl<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory> ClosedLoop<'a, M, T, A> {
    /// Sets up a closed loop, checking gains and dimensions.
    pub fn new(
        model: &'a M,
        platform: &'a T,
        arm: &'a A,
        llt: LltGains,
        gains: DynamicGains,
        algorithm: Algorithm,
        a_true: Vec<f64>,
    ) -> Result<Self, String> {
        llt.validate()?;
        let d = model.dims();
        let p = d.params(gains.params);
        if arm.len() != d.nz - 2 {
            return Err(format!(
                "the arm trajectory has {} joints, the model {}",
                arm.len(),
                d.nz - 2
            ));
        }
        if gains.lambda.len() != d.nz - 2 || gains.k0.len() != d.nz || gains.gamma.len() != p {
            return Err(format!(
                "gain sizes: lambda {} (need {}), K(0) {} (need {}), Gamma {} (need {})",
                gains.lambda.len(),
                d.nz - 2,
                gains.k0.len(),
                d.nz,
                gains.gamma.len(),
                p
            ));
        }
        for (name, v, strict) in [
            ("Lambda", &gains.lambda, true),
            ("K(0)", &gains.k0, true),
            ("Gamma", &gains.gamma, true),
        ] {
            if let Some(x) = v
                .iter()
                .find(|x| !(x.is_finite() && (**x > 0.0 || !strict)))
            {
                return Err(format!(
                    "gain {name} has entry {x}: must be positive and finite"
                ));
            }
        }
        if a_true.len() != d.p {
            return Err(format!(
                "true parameters: {} values, the model has {}",
                a_true.len(),
                d.p
            ));
        }
        let a_true_set = match gains.params {
            ParamSet::Standard => a_true.clone(),
            ParamSet::Base => {
                let k = DMatrix::from_row_slice(d.p_base, d.p, model.base_map());
                (k * DVector::from_column_slice(&a_true))
                    .iter()
                    .copied()
                    .collect()
            }
        };
        Ok(ClosedLoop {
            model,
            platform,
            arm,
            llt,
            gains,
            algorithm,
            a_true,
            disturbance: None,
            hold: None,
            robust: Robust::default(),
            noise: None,
            a_hat0: Vec::new(),
            unicycle: Unicycle::new(&model.platform())?,
            a_true_set,
            dims: d,
            work: Work::default(),
        })
    }

    /// The true parameters in the controller's parameter set.
    pub fn a_true_set(&self) -> &[f64] {
        &self.a_true_set
    }

    /// Size of the closed-loop state.
    pub fn state_len(&self) -> usize {
        let d = self.dims;
        match self.algorithm {
            Algorithm::Adaptive => d.n + 2 * d.nz + d.params(self.gains.params),
            Algorithm::ExactLinearization | Algorithm::SlotineLiKnown => d.n + d.nz,
            Algorithm::Kinematic => d.n,
        }
    }

    /// The initial closed-loop state from q(0), z(0) and a_hat(0).
    pub fn initial_state(
        &mut self,
        q0: &[f64],
        z0: &[f64],
        a_hat0: &[f64],
    ) -> Result<Vec<f64>, String> {
        let d = self.dims;
        if q0.len() != d.n || z0.len() != d.nz {
            return Err(format!(
                "initial state: q has {}, z has {} entries; the model needs {} and {}",
                q0.len(),
                z0.len(),
                d.n,
                d.nz
            ));
        }
        let mut x = q0.to_vec();
        match self.algorithm {
            Algorithm::Adaptive => {
                if a_hat0.len() != d.params(self.gains.params) {
                    return Err(format!(
                        "a_hat(0) has {} entries, the parameter set {}",
                        a_hat0.len(),
                        d.params(self.gains.params)
                    ));
                }
                x.extend_from_slice(z0);
                x.extend_from_slice(&self.gains.k0);
                x.extend_from_slice(a_hat0);
                self.a_hat0 = a_hat0.to_vec();
            }
            Algorithm::ExactLinearization | Algorithm::SlotineLiKnown => x.extend_from_slice(z0),
            Algorithm::Kinematic => {}
        }
        Ok(x)
    }

    /// The kinematic layer: eta_r and d(eta_r)/dt along the motion qdot, with the errors. Stops
    /// on a desired trajectory that breaks the nonholonomic constraint (20) and on alpha near
    /// zero.
    fn eta_r(&self, t: f64, q: &[f64], qdot: &[f64]) -> Result<KinematicReference, String> {
        let td = Dual64::new(t, 1.0);
        let root = [
            Dual64::new(q[0], qdot[0]),
            Dual64::new(q[1], qdot[1]),
            Dual64::new(q[2], qdot[2]),
        ];
        let pose = self.unicycle.pose(root);
        let des = desired_platform(self.platform, td);
        let lateral = constraint_violation(self.platform, t);
        if lateral.abs() > NONHOLONOMIC_TOLERANCE * des.v.re.abs().max(1.0) || !lateral.is_finite()
        {
            return Err(bad(
                t,
                "the desired trajectory breaks the nonholonomic constraint (20): lateral velocity -xdot_d sin(theta_d) + ydot_d cos(theta_d)",
                lateral,
            ));
        }
        let out = lee_lee_teng(&self.llt, td, pose, &des);
        if out.alpha.re.is_nan() || out.alpha.re.abs() <= MIN_ALPHA {
            return Err(bad(
                t,
                "alpha of the kinematic law is near zero: alpha",
                out.alpha.re,
            ));
        }
        let eta = self.unicycle.eta(out.v_r, out.w_r);
        for v in [eta[0].re, eta[1].re, eta[0].eps, eta[1].eps] {
            if !v.is_finite() {
                return Err(bad(t, "eta_r (kinematic layer)", v));
            }
        }
        Ok(KinematicReference {
            eta: [eta[0].re, eta[1].re],
            eta_dot: [eta[0].eps, eta[1].eps],
            error: [
                des.x.re - pose[0].re,
                des.y.re - pose[1].re,
                des.theta.re - pose[2].re,
            ],
            pose: [pose[0].re, pose[1].re, pose[2].re],
            desired: [des.x.re, des.y.re, des.theta.re],
        })
    }

    /// The paper's laws dK_i/dt = e_z,i^2 (11)-(12) and d a_hat/dt = -Gamma^-1 Y_k^T e_z (13),
    /// with the opt-in robust modifications (all off by default), into `w.k_dot` and
    /// `w.a_hat_dot`; `w.y_t_e` holds Y_k^T e_z and `w.e_z` the velocity error.
    fn adaptation_rates(&self, w: &mut Work, k: &[f64], a_hat: &[f64]) {
        let nz = w.e_z.len();
        let p = w.a_hat_dot.len();
        let rb = &self.robust;
        for i in 0..nz {
            let e = w.e_z[i];
            w.k_dot[i] = if e.abs() > rb.dead_zone { e * e } else { 0.0 };
            if rb.sigma_k > 0.0 {
                w.k_dot[i] -= rb.sigma_k * (k[i] - self.gains.k0[i]);
            }
        }
        let in_dead_zone = rb.dead_zone > 0.0 && w.e_z.iter().all(|e| e.abs() <= rb.dead_zone);
        let gam = &self.gains.gamma;
        for j in 0..p {
            let mut acc = w.y_t_e[j];
            if rb.sigma_a > 0.0 && !self.a_hat0.is_empty() {
                acc += rb.sigma_a * (a_hat[j] - self.a_hat0[j]);
            }
            let mut rate = if in_dead_zone { 0.0 } else { -acc / gam[j] };
            if let Some((lo, hi)) = &rb.projection {
                if (a_hat[j] <= lo[j] && rate < 0.0) || (a_hat[j] >= hi[j] && rate > 0.0) {
                    rate = 0.0;
                }
            }
            w.a_hat_dot[j] = rate;
        }
    }

    /// Evaluates the closed loop at (t, x): writes xdot when `dx` is given and returns the
    /// logged quantities when `want_sample` is set.
    pub fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        dx: Option<&mut [f64]>,
        want_sample: bool,
    ) -> Result<Option<Sample>, String> {
        let d = self.dims;
        let (n, nz, p) = (d.n, d.nz, d.params(self.gains.params));
        let np = nz - 2;
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(bad(t, &format!("state[{i}]"), *v));
        }
        let mut w = std::mem::take(&mut self.work);
        w.resize(n, nz, p, d.p);
        let q = &x[..n];
        self.model.gbar(q, &mut w.gbar);
        let (qa, qad, qadd) = arm_state(self.arm, t);
        let lam = &self.gains.lambda;
        for i in 0..np {
            w.e[i] = q[5 + i] - qa[i];
            w.zd[2 + i] = qad[i] - lam[i] * w.e[i];
        }

        // The velocity z: measured (dynamic algorithms) or the reference itself (kinematic).
        if self.algorithm == Algorithm::Kinematic {
            // eta_r depends on q only; first with the arm's part of the motion, then along the
            // whole motion it generates.
            w.z.fill(0.0);
            w.z[2..].copy_from_slice(&w.zd[2..]);
            mat_vec(&w.gbar, n, nz, &w.z, &mut w.qdot);
            let k = match self.eta_r(t, q, &w.qdot) {
                Ok(k) => k,
                Err(e) => {
                    self.work = w;
                    return Err(e);
                }
            };
            w.z[..2].copy_from_slice(&k.eta);
        } else {
            w.z.copy_from_slice(&x[n..n + nz]);
        }
        mat_vec(&w.gbar, n, nz, &w.z, &mut w.qdot);
        let kref = match self.eta_r(t, q, &w.qdot) {
            Ok(k) => k,
            Err(e) => {
                self.work = w;
                return Err(e);
            }
        };
        w.zd[..2].copy_from_slice(&kref.eta);
        for i in 0..nz {
            w.e_z[i] = w.z[i] - w.zd[i];
        }
        w.zd_dot[..2].copy_from_slice(&kref.eta_dot);
        for i in 0..np {
            let edot = w.z[2 + i] - qad[i];
            w.zd_dot[2 + i] = qadd[i] - lam[i] * edot;
        }
        let mut ez_q_ez = 0.0;
        if want_sample {
            self.model.q_star(q, &self.a_true, &mut w.q_star);
            ez_q_ez = quad(&w.q_star, nz, &w.e_z);
        }

        let mut sample = want_sample.then(|| Sample {
            t,
            platform_error: kref.error,
            pose: kref.pose,
            desired: kref.desired,
            arm_error: w.e.clone(),
            e_z: w.e_z.clone(),
            kinetic_energy: 0.5 * quad(&w.q_star, nz, &w.z),
            q: q.to_vec(),
            z: w.z.clone(),
            v: 0.5 * ez_q_ez,
            ..Default::default()
        });

        if self.algorithm == Algorithm::Kinematic {
            if let Some(dx) = dx {
                dx.copy_from_slice(&w.qdot);
            }
            if let Some(s) = sample.as_mut() {
                // The torque the dynamics would need to follow z_d exactly (for the summary).
                w.zeros.fill(0.0);
                self.model.control_terms(
                    ParamSet::Standard,
                    q,
                    &w.z,
                    &w.zd,
                    &w.zd_dot,
                    &w.zeros,
                    &self.a_true,
                    &mut w.tau,
                    &mut w.y_t_e_std,
                    &mut w.b_star,
                );
                w.lu.copy_from_slice(&w.b_star);
                let cond = lu_solve(&mut w.lu, nz, &mut w.tau);
                if cond > MAX_B_STAR_CONDITION {
                    return Err(bad(
                        t,
                        "B* is singular or ill-conditioned; pivot ratio",
                        cond,
                    ));
                }
                s.u = w.tau.clone();
            }
            self.work = w;
            return Ok(sample);
        }

        // Controller: u = B*^-1 (Y_k a_hat - K e_z), dK/dt = e_z^2, d a_hat/dt = -Gamma^-1 Y_k^T e_z.
        let (k, a_state): (&[f64], &[f64]) = match self.algorithm {
            Algorithm::Adaptive => (&x[n + nz..n + 2 * nz], &x[n + 2 * nz..]),
            _ => (&self.gains.k0, &self.a_true_set),
        };
        // With projection, the estimate the controller uses is the state projected onto the
        // box (the integrator can step slightly past a bound within one step).
        let projected: Option<Vec<f64>> = match (&self.robust.projection, self.algorithm) {
            (Some((lo, hi)), Algorithm::Adaptive) => Some(
                a_state
                    .iter()
                    .zip(lo.iter().zip(hi))
                    .map(|(a, (l, h))| a.clamp(*l, *h))
                    .collect(),
            ),
            _ => None,
        };
        let a_hat: &[f64] = projected.as_deref().unwrap_or(a_state);
        if self.algorithm == Algorithm::ExactLinearization {
            // Computed torque: Q* (zd_dot - K e_z) + C* z + D* is Y_k(zd_dot - K e_z, z, 0, z, q) a,
            // the product form with zd = z and e_z = 0.
            for i in 0..nz {
                w.accel[i] = w.zd_dot[i] - k[i] * w.e_z[i];
            }
            w.zeros.fill(0.0);
            self.model.control_terms(
                ParamSet::Standard,
                q,
                &w.z,
                &w.z,
                &w.accel,
                &w.zeros,
                &self.a_true,
                &mut w.tau,
                &mut w.y_t_e_std,
                &mut w.b_star,
            );
        } else {
            // Theorem 1: Y_k a_hat - K e_z, and Y_k^T e_z for the adaptation, without forming
            // Y_k.
            self.model.control_terms(
                self.gains.params,
                q,
                &w.z,
                &w.zd,
                &w.zd_dot,
                &w.e_z,
                a_hat,
                &mut w.tau,
                &mut w.y_t_e,
                &mut w.b_star,
            );
            for i in 0..nz {
                w.tau[i] -= k[i] * w.e_z[i];
            }
        }
        w.u.copy_from_slice(&w.tau);
        w.lu.copy_from_slice(&w.b_star);
        let cond = lu_solve(&mut w.lu, nz, &mut w.u);
        if cond > MAX_B_STAR_CONDITION {
            return Err(bad(
                t,
                "B* is singular or ill-conditioned; pivot ratio",
                cond,
            ));
        }
        if self.algorithm != Algorithm::Adaptive {
            w.k_dot.fill(0.0);
            w.a_hat_dot.fill(0.0);
        } else {
            self.adaptation_rates(&mut w, k, a_hat);
        }
        if let Some(h) = &self.hold {
            w.u.copy_from_slice(&h.u);
            w.k_dot.copy_from_slice(&h.k_dot);
            w.a_hat_dot.copy_from_slice(&h.a_hat_dot);
            // A held rate must not push the estimate out of its box.
            if let Some((lo, hi)) = &self.robust.projection {
                for j in 0..p {
                    let r = w.a_hat_dot[j];
                    if (a_state[j] <= lo[j] && r < 0.0) || (a_state[j] >= hi[j] && r > 0.0) {
                        w.a_hat_dot[j] = 0.0;
                    }
                }
            }
        }
        // Gain projection, on the computed or the held rates: no gain rises past its bound.
        if let Some(kmax) = &self.robust.gain_bound {
            for i in 0..nz {
                if k[i] >= kmax[i] && w.k_dot[i] > 0.0 {
                    w.k_dot[i] = 0.0;
                }
            }
        }
        if let Some((i, v)) = w.u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(bad(t, &format!("u[{i}]"), *v));
        }

        // Plant: Q* zdot = B* u + disturbance - C* z - D*, the disturbance as torques
        // B*^-1 d added to u.
        w.force.copy_from_slice(&w.u);
        if let Some(dist) = &self.disturbance {
            let mut dv = dist(t);
            dv.resize(nz, 0.0);
            w.lu.copy_from_slice(&w.b_star);
            lu_solve(&mut w.lu, nz, &mut dv);
            for (f, v) in w.force.iter_mut().zip(dv) {
                *f += v;
            }
        }
        w.tau.copy_from_slice(&w.force);
        self.model
            .plant_terms(q, &w.z, &self.a_true, &w.tau, &mut w.force);
        if let Some((i, v)) = w.force.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(bad(
                t,
                &format!("the plant's zdot[{i}] (Q* not positive definite?)"),
                *v,
            ));
        }

        if let Some(s) = sample.as_mut() {
            let v_param: f64 = if self.algorithm == Algorithm::Adaptive {
                0.5 * (0..p)
                    .map(|i| self.gains.gamma[i] * (a_hat[i] - self.a_true_set[i]).powi(2))
                    .sum::<f64>()
            } else {
                0.0
            };
            s.v = 0.5 * ez_q_ez + v_param;
            s.u = w.u.clone();
            s.k = k.to_vec();
            s.a_hat = a_hat.to_vec();
            mat_vec(&w.b_star, nz, nz, &w.u, &mut w.tau);
            s.input_power = dot(&w.z, &w.tau);
            self.model.d_star(q, &self.a_true, &mut w.d_star);
            s.gravity_power = dot(&w.z, &w.d_star);
            s.k_dot = w.k_dot.clone();
            s.a_hat_dot = w.a_hat_dot.clone();
        }
        if let Some(dx) = dx {
            dx[..n].copy_from_slice(&w.qdot);
            dx[n..n + nz].copy_from_slice(&w.force);
            if self.algorithm == Algorithm::Adaptive {
                dx[n + nz..n + 2 * nz].copy_from_slice(&w.k_dot);
                dx[n + 2 * nz..].copy_from_slice(&w.a_hat_dot);
            }
        }
        self.work = w;
        Ok(sample)
    }
}

/// The kinematic layer's outputs at one instant.
struct KinematicReference {
    eta: [f64; 2],
    eta_dot: [f64; 2],
    error: [f64; 3],
    pose: [f64; 3],
    desired: [f64; 3],
}

/// Scratch buffers of one closed-loop evaluation (no allocation per step).
#[derive(Default)]
struct Work {
    gbar: Vec<f64>,
    q_star: Vec<f64>,
    b_star: Vec<f64>,
    d_star: Vec<f64>,
    lu: Vec<f64>,
    y_t_e: Vec<f64>,
    y_t_e_std: Vec<f64>,
    z: Vec<f64>,
    zd: Vec<f64>,
    zd_dot: Vec<f64>,
    e_z: Vec<f64>,
    e: Vec<f64>,
    qdot: Vec<f64>,
    accel: Vec<f64>,
    tau: Vec<f64>,
    u: Vec<f64>,
    force: Vec<f64>,
    k_dot: Vec<f64>,
    a_hat_dot: Vec<f64>,
    zeros: Vec<f64>,
}

impl Work {
    fn resize(&mut self, n: usize, nz: usize, p: usize, p_std: usize) {
        let sizes: [(&mut Vec<f64>, usize); 20] = [
            (&mut self.gbar, n * nz),
            (&mut self.q_star, nz * nz),
            (&mut self.b_star, nz * nz),
            (&mut self.d_star, nz),
            (&mut self.lu, nz * nz),
            (&mut self.y_t_e, p),
            (&mut self.y_t_e_std, p_std),
            (&mut self.z, nz),
            (&mut self.zd, nz),
            (&mut self.zd_dot, nz),
            (&mut self.e_z, nz),
            (&mut self.e, nz - 2),
            (&mut self.qdot, n),
            (&mut self.accel, nz),
            (&mut self.tau, nz),
            (&mut self.u, nz),
            (&mut self.force, nz),
            (&mut self.k_dot, nz),
            (&mut self.a_hat_dot, p),
            (&mut self.zeros, nz),
        ];
        for (v, len) in sizes {
            if v.len() != len {
                v.resize(len, 0.0);
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `v^T M v` for a row-major square matrix.
fn quad(m: &[f64], n: usize, v: &[f64]) -> f64 {
    (0..n)
        .map(|i| v[i] * (0..n).map(|j| m[i * n + j] * v[j]).sum::<f64>())
        .sum()
}

/// Largest pivot ratio of B* accepted before it counts as ill-conditioned.
pub const MAX_B_STAR_CONDITION: f64 = 1e12;

/// Solves `A x = b` in place by LU with partial pivoting. Returns the ratio of the largest to
/// the smallest pivot (a cheap condition estimate; infinite when A is singular).
fn lu_solve(a: &mut [f64], n: usize, b: &mut [f64]) -> f64 {
    let (mut pmax, mut pmin) = (0.0f64, f64::INFINITY);
    for k in 0..n {
        let piv = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .unwrap_or(k);
        let pv = a[piv * n + k].abs();
        if pv < 1e-300 || !pv.is_finite() {
            return f64::INFINITY;
        }
        pmax = pmax.max(pv);
        pmin = pmin.min(pv);
        if piv != k {
            for c in 0..n {
                a.swap(k * n + c, piv * n + c);
            }
            b.swap(k, piv);
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for c in k..n {
                a[i * n + c] -= f * a[k * n + c];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[k * n + c] * b[c];
        }
        b[k] = s / a[k * n + k];
    }
    pmax / pmin
}

fn mat_vec(m: &[f64], rows: usize, cols: usize, v: &[f64], out: &mut [f64]) {
    for (r, o) in out.iter_mut().enumerate().take(rows) {
        *o = (0..cols).map(|c| m[r * cols + c] * v[c]).sum();
    }
}

impl<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory> crate::integrate::Ode
    for ClosedLoop<'_, M, T, A>
{
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        self.evaluate(t, x, Some(dx), false).map(|_| ())
    }
}
