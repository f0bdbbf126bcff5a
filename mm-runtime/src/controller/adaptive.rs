//! The adaptive law of Theorem 1:
//! `u = B*^-1 (Y_k(zd_dot, z_d, e_z, z, q) a_hat - K e_z)`, `dK_i/dt = e_z,i^2`,
//! `d a_hat/dt = -Gamma^-1 Y_k^T e_z`, with the opt-in robust modifications, torque saturation
//! and anti-windup. With adaptation off it is Slotine-Li with known parameters (constant K,
//! a_hat fixed at the value given).
//!
//! Sampled at a period h, the estimate takes the normalized gradient step
//! `a_hat_j += h / n_j d a_hat_j/dt` ([`SampledStep::Normalized`], the default), with n_j >= 1
//! from the regressor's columns weighted by K and Gamma, 1 wherever forward Euler is safe; it
//! becomes Theorem 1's law as h -> 0;
//! [`SampledStep::Explicit`] is forward Euler of the held rates, which diverges once
//! `h y^2 / Gamma > K`. docs/controller.md derives both.

use super::allocation::scratch_len as allocation_scratch;
use super::layer::{KinematicLayer, PlatformRef, RefParts};
use super::limits::{AntiWindup, Limits};
use super::workspace::Carver;
use super::{
    check_finite, check_len, check_measurement, check_setup, check_workspace, Command, CommandKind,
    Controller, ControllerState, Measurement, Report,
};
use crate::fault::Fault;
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{Dims, ParamSet, RobotModel};

/// Opt-in robust modifications of the adaptive law; all off by default.
#[derive(Clone, Copy, Debug, Default)]
pub struct RobustOptions<'a> {
    /// sigma-modification of the gains: dK_i/dt = e_z,i^2 - sigma_k (K_i - K_i(0)); 0 is off.
    pub sigma_k: f64,
    /// sigma-modification of the estimates: d a_hat/dt = -Gamma^-1 (Y_k^T e_z + sigma_a
    /// (a_hat - a_hat(0))); 0 is off.
    pub sigma_a: f64,
    /// Dead zone: dK_i/dt = 0 while |e_z,i| <= dead_zone, and d a_hat/dt = 0 while every
    /// |e_z,i| <= dead_zone; 0 is off.
    pub dead_zone: f64,
    /// Projection of a_hat onto the box [lower, upper].
    pub projection: Option<(&'a [f64], &'a [f64])>,
    /// Projection of the gains onto `K_i <= gain_bound[i]`.
    pub gain_bound: Option<&'a [f64]>,
}

/// How a sampled controller integrates the estimate over the period h since its last update.
/// K takes the forward Euler step `K += h dK/dt` in both; under continuous timing the simulator
/// integrates the rates themselves and both are Theorem 1's law.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SampledStep {
    /// The normalized gradient step `a_hat_j += h / n_j d a_hat_j/dt`, with
    /// `c_j = sum_i Y_ij^2 / (K_i Gamma_j)` (column j of `K^-1/2 Y_k Gamma^-1/2`, squared) at the
    /// last update, `n_j = max(1, sqrt(c_j) / mu)` and mu the largest threshold with
    /// `h sum_j c_j / n_j <= STEP_BUDGET = 0.9`. Where `h sum_j c_j` is within the budget
    /// already, every n_j = 1: the explicit step. Else the largest columns are slowed just
    /// enough: it is the explicit step with the effective gains `Gamma_j n_j`, for which
    /// `h ||K^-1/2 Y_k Gamma_eff^-1/2||_F^2 <= 0.9`, the one-coordinate condition
    /// `h y^2 / Gamma < K`, for every Gamma and h (docs/controller.md). The controller's name is
    /// `adaptive`.
    #[default]
    Normalized,
    /// Forward Euler of the held rates, `a_hat += h d a_hat/dt`: on one coordinate with
    /// regressor entry y it is unstable once `h y^2 / Gamma > K` (docs/controller.md). The
    /// controller's name is `adaptive_explicit`.
    Explicit,
}

/// Settings of an [`Adaptive`] controller.
#[derive(Clone, Copy, Debug)]
pub struct AdaptiveConfig<'a> {
    /// The kinematic layer.
    pub layer: KinematicLayer,
    /// Lambda (diagonal), one per manipulator joint.
    pub lambda: &'a [f64],
    /// K(0) (diagonal), one per entry of z.
    pub k0: &'a [f64],
    /// Gamma (diagonal), one per parameter of the set.
    pub gamma: &'a [f64],
    /// a_hat(0), in the parameter set.
    pub a_hat0: &'a [f64],
    /// The parameter set of the regressor.
    pub params: ParamSet,
    /// Robust modifications.
    pub robust: RobustOptions<'a>,
    /// Actuator limits.
    pub limits: Limits<'a>,
    /// Whether K and a_hat adapt; `false` is Slotine-Li with known parameters.
    pub adapt: bool,
    /// The sampled step of the estimate.
    pub step: SampledStep,
    /// The natural adaptation law with this scalar gain gamma instead of Theorem 1's Euclidean
    /// one on every body's ten standard parameters ([`super::natural`]: each pseudo-inertia
    /// estimate stays positive definite; the standard parameter set only, every body's a_hat(0)
    /// physical). Gamma still weighs the parameters that are not a body's (friction, actuators),
    /// and the projection box applies to those alone. `None`: Theorem 1's law.
    pub natural: Option<f64>,
}

/// The adaptive controller of Theorem 1 (see the module docs of [`crate::controller`]).
pub struct Adaptive<'a, M, T, A, S> {
    model: &'a M,
    platform: &'a T,
    arm: &'a A,
    cfg: AdaptiveConfig<'a>,
    dims: Dims,
    p: usize,
    /// The bodies of the natural law: its first `10 bodies` parameters (0 without it).
    bodies: usize,
    ws: S,
    t_last: Option<f64>,
    cmd: Command,
    plat: PlatformRef,
}

/// The named slices of the workspace.
struct Parts<'w> {
    k: &'w mut [f64],
    a_hat: &'w mut [f64],
    k_dot: &'w mut [f64],
    a_hat_dot: &'w mut [f64],
    r: RefParts<'w>,
    y_t_e: &'w mut [f64],
    b_star: &'w mut [f64],
    tau: &'w mut [f64],
    /// The allocation's scratch (B* B*^T's or B*'s LU, the active-set method's buffers).
    alloc: &'w mut [f64],
    /// Y_k of the last evaluation (NZ x P, row-major; the normalized step only).
    y: &'w mut [f64],
    /// The normalization s of the last evaluation (P; zeros for the explicit step).
    norm: &'w mut [f64],
}

fn parts(ws: &mut [f64], d: Dims, p: usize) -> Parts<'_> {
    let nz = d.nz;
    let mut c = Carver::new(ws);
    Parts {
        k: c.take(nz),
        a_hat: c.take(p),
        k_dot: c.take(nz),
        a_hat_dot: c.take(p),
        r: RefParts::carve(&mut c, d),
        y_t_e: c.take(p),
        b_star: c.take(nz * d.nu),
        tau: c.take(nz),
        alloc: c.take(allocation_scratch(nz, d.nu)),
        y: c.take(nz * p),
        norm: c.take(p),
    }
}

/// `y_a = Y a` (NZ) and `y_t_e = Y^T e` (P) for Y (NZ x P, row-major).
fn regressor_products(y: &[f64], a: &[f64], e: &[f64], y_a: &mut [f64], y_t_e: &mut [f64]) {
    let p = a.len();
    y_t_e.fill(0.0);
    for (i, (ya, ei)) in y_a.iter_mut().zip(e).enumerate() {
        let row = &y[i * p..(i + 1) * p];
        *ya = row.iter().zip(a).map(|(yij, aj)| yij * aj).sum();
        for (g, yij) in y_t_e.iter_mut().zip(row) {
            *g += yij * ei;
        }
    }
}

/// The column norms `s_j = sqrt(c_j)`, `c_j = sum_i Y_ij^2 / (K_i Gamma_j)` (column j of
/// `K^-1/2 Y Gamma^-1/2`), into `norm` (P) for Y (NZ x P, row-major).
fn column_norms(y: &[f64], k: &[f64], gamma: &[f64], norm: &mut [f64]) {
    let p = gamma.len();
    norm.fill(0.0);
    // Row by row (Y_k is row-major), each row weighted by 1 / K_i.
    for (i, ki) in k.iter().enumerate() {
        let inv = 1.0 / ki;
        for (s, y) in norm.iter_mut().zip(&y[i * p..(i + 1) * p]) {
            *s += y * y * inv;
        }
    }
    for (s, g) in norm.iter_mut().zip(gamma) {
        *s = libm::sqrt(*s / g);
    }
}

/// The natural law's share of the normalization: per body b, `s_b = sqrt(c_b)` with
/// `c_b = sum_i tr(S_i J_hat S_i J_hat) / (K_i gamma)` (`S_i` the dual of row i of Y_k on the
/// body's columns) in the body's first entry of `norm`, 0 in its other nine.
fn natural_norms(y: &[f64], k: &[f64], a_hat: &[f64], gamma: f64, bodies: usize, norm: &mut [f64]) {
    let p = a_hat.len();
    for b in 0..bodies {
        let r = 10 * b..10 * b + 10;
        // The body's pseudo-inertia once, for all NZ rows.
        let j = super::natural::pseudo_inertia(&a_hat[r.clone()]);
        let c: f64 = k
            .iter()
            .enumerate()
            .map(|(i, ki)| {
                let row = &y[i * p + 10 * b..i * p + 10 * b + 10];
                super::natural::row_energy(&j, row, gamma) / ki
            })
            .sum();
        norm[r.clone()].fill(0.0);
        norm[10 * b] = libm::sqrt(c);
    }
}

/// `h sum_j c_j / n_j` of the normalized step may not exceed this: the one-coordinate
/// condition `h y^2 / Gamma < K` with a margin, and the step's own energy at most `b/2 h e'K e`.
pub const STEP_BUDGET: f64 = 0.9;

/// The normalized step's threshold mu over a period h for the column norms s (what
/// [`crate::controller::Report::norm`] holds): the steps are `h / n_j` with
/// `n_j = max(1, s_j / mu)`, and mu the largest value with
/// `load(mu) = h sum_j min(s_j^2, mu s_j) <= STEP_BUDGET`; infinite (every n_j = 1, the
/// explicit step) when `h sum_j s_j^2` is within the budget already.
///
/// load is concave, non-decreasing and piecewise linear in mu, with load(0) = 0, so Newton's
/// method from mu = 0 with the slope to the right, `h sum_{s_j > mu} s_j`, stays within the
/// budget at every iterate and reaches the root's piece after at most as many steps as there
/// are pieces (P + 1; usually two or three steps, each two passes over s). Where rounding
/// carries a step's root past the budget, the largest value within it between the last iterate
/// and that root is found by bisection.
pub fn step_threshold(s: &[f64], h: f64) -> f64 {
    let load = |mu: f64| h * s.iter().map(|sj| (sj * sj).min(mu * sj)).sum::<f64>();
    if h * s.iter().map(|sj| sj * sj).sum::<f64>() <= STEP_BUDGET {
        return f64::INFINITY;
    }
    let mut mu = 0.0;
    for _ in 0..s.len() + 2 {
        // On mu's piece load = h (mu S + R), S the sum of the s_j above mu, R the sum of the
        // squares of the others: the piece's root is the Newton step.
        let (mut above, mut rest) = (0.0, 0.0);
        for &sj in s {
            if sj > mu {
                above += sj;
            } else {
                rest += sj * sj;
            }
        }
        let next = (STEP_BUDGET / h - rest) / above;
        // NaN (no column above mu) or no progress: mu is the root.
        if next.is_nan() || next <= mu {
            break;
        }
        if load(next) > STEP_BUDGET {
            // Rounding: the root is a few ulps below `next`, above `mu`.
            let (mut lo, mut hi) = (mu, next);
            for _ in 0..64 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if load(mid) > STEP_BUDGET {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return lo;
        }
        mu = next;
    }
    mu
}

/// Checks that every entry of a gain is positive and finite.
pub(crate) fn positive_gain(name: &'static str, v: &[f64]) -> Result<(), Fault> {
    match v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        Some(index) => Err(Fault::Gain {
            name,
            index: Some(index),
            value: v[index],
            bound: "must be positive and finite",
            limit: None,
        }),
        None => Ok(()),
    }
}

/// The robust options' values: sigmas and the dead zone finite and >= 0, the projection box
/// (lower <= upper, not NaN) and the gain bounds (not NaN) one per entry.
fn check_robust(rb: &RobustOptions<'_>, p: usize, k0: &[f64]) -> Result<(), Fault> {
    let nz = k0.len();
    for (name, v) in [
        ("sigma_k", rb.sigma_k),
        ("sigma_a", rb.sigma_a),
        ("dead_zone", rb.dead_zone),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Fault::Gain {
                name,
                index: None,
                value: v,
                bound: "must be finite and >= 0",
                limit: None,
            });
        }
    }
    if let Some((lo, hi)) = rb.projection {
        check_len("the projection's lower bounds", lo.len(), p)?;
        check_len("the projection's upper bounds", hi.len(), p)?;
        if let Some(j) = (0..p).find(|&j| lo[j].is_nan() || hi[j].is_nan() || lo[j] > hi[j]) {
            return Err(Fault::Gain {
                name: "the projection box",
                index: Some(j),
                value: lo[j],
                bound: "lower must not exceed upper",
                limit: Some(hi[j]),
            });
        }
    }
    if let Some(b) = rb.gain_bound {
        check_len("the gain bounds", b.len(), nz)?;
        if let Some(i) = b.iter().position(|x| x.is_nan()) {
            return Err(Fault::Gain {
                name: "the gain bounds",
                index: Some(i),
                value: b[i],
                bound: "must be a number",
                limit: None,
            });
        }
        if let Some(i) = (0..nz).find(|&i| b[i] < k0[i]) {
            return Err(Fault::Gain {
                name: "the gain bounds",
                index: Some(i),
                value: b[i],
                bound: "must not be below K(0)",
                limit: Some(k0[i]),
            });
        }
    }
    Ok(())
}

impl<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> Adaptive<'a, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    /// Length of the workspace for a model's dimensions and a parameter set.
    pub const fn workspace_len(d: Dims, set: ParamSet) -> usize {
        let p = match set {
            ParamSet::Standard => d.p,
            ParamSet::Base => d.p_base,
        };
        2 * d.nz
            + 3 * p
            + RefParts::len(d)
            + d.nz * d.nu
            + d.nz
            + allocation_scratch(d.nz, d.nu)
            + d.nz * p
            + p
    }

    /// A controller on `model` following `platform` and `arm`, its state in `workspace` (at
    /// least [`Adaptive::workspace_len`] entries).
    pub fn new(
        model: &'a M,
        platform: &'a T,
        arm: &'a A,
        cfg: AdaptiveConfig<'a>,
        mut workspace: S,
    ) -> Result<Self, Fault> {
        let d = model.dims();
        let p = d.params(cfg.params);
        check_setup(d, arm, cfg.lambda, &cfg.limits)?;
        check_len("K(0)", cfg.k0.len(), d.nz)?;
        check_len("Gamma", cfg.gamma.len(), p)?;
        check_len("a_hat(0)", cfg.a_hat0.len(), p)?;
        positive_gain("K(0)", cfg.k0)?;
        positive_gain("Gamma", cfg.gamma)?;
        check_finite(0.0, "a_hat(0)", cfg.a_hat0)?;
        check_robust(&cfg.robust, p, cfg.k0)?;
        let bodies = match cfg.natural {
            Some(gamma) => natural_bodies(model, &cfg, gamma)?,
            None => 0,
        };
        check_workspace(workspace.as_ref().len(), Self::workspace_len(d, cfg.params))?;
        let w = parts(workspace.as_mut(), d, p);
        w.k.copy_from_slice(cfg.k0);
        w.a_hat.copy_from_slice(cfg.a_hat0);
        w.k_dot.fill(0.0);
        w.a_hat_dot.fill(0.0);
        w.norm.fill(0.0);
        Ok(Adaptive {
            model,
            platform,
            arm,
            cfg,
            dims: d,
            p,
            bodies,
            ws: workspace,
            t_last: None,
            cmd: Command::new(CommandKind::Torque, d.nu),
            plat: PlatformRef::default(),
        })
    }

    /// The laws (11)-(13) with the robust modifications and anti-windup into `k_dot` and
    /// `a_hat_dot`.
    fn rates(cfg: &AdaptiveConfig<'_>, w: &mut Parts<'_>, saturated: bool, bodies: usize) {
        let rb = &cfg.robust;
        let frozen = !cfg.adapt || (saturated && cfg.limits.anti_windup == AntiWindup::Freeze);
        if frozen {
            w.k_dot.fill(0.0);
            w.a_hat_dot.fill(0.0);
            return;
        }
        for i in 0..w.k.len() {
            let e = w.r.e_z[i];
            let mut r = if libm::fabs(e) > rb.dead_zone {
                e * e
            } else {
                0.0
            };
            if rb.sigma_k > 0.0 {
                r -= rb.sigma_k * (w.k[i] - cfg.k0[i]);
            }
            if let Some(kmax) = rb.gain_bound {
                if w.k[i] >= kmax[i] && r > 0.0 {
                    r = 0.0;
                }
            }
            w.k_dot[i] = r;
        }
        let in_dead_zone =
            rb.dead_zone > 0.0 && w.r.e_z.iter().all(|e| libm::fabs(*e) <= rb.dead_zone);
        for j in 0..w.a_hat.len() {
            let mut acc = w.y_t_e[j];
            if rb.sigma_a > 0.0 {
                acc += rb.sigma_a * (w.a_hat[j] - cfg.a_hat0[j]);
            }
            let mut rate = if in_dead_zone {
                0.0
            } else {
                -acc / cfg.gamma[j]
            };
            if let Some((lo, hi)) = rb.projection {
                if (w.a_hat[j] <= lo[j] && rate < 0.0) || (w.a_hat[j] >= hi[j] && rate > 0.0) {
                    rate = 0.0;
                }
            }
            w.a_hat_dot[j] = rate;
        }
        // The natural law on the bodies: the same products, through each pseudo-inertia.
        if let (Some(gamma), false) = (cfg.natural, in_dead_zone) {
            for b in 0..bodies {
                let r = 10 * b..10 * b + 10;
                let mut g = [0.0; 10];
                for (k, j) in r.clone().enumerate() {
                    g[k] = w.y_t_e[j];
                    if rb.sigma_a > 0.0 {
                        g[k] += rb.sigma_a * (w.a_hat[j] - cfg.a_hat0[j]);
                    }
                }
                super::natural::rate(&w.a_hat[r.clone()], &g, gamma, &mut w.a_hat_dot[r]);
            }
        }
    }
}

/// The bodies of the natural law on `model` (the standard parameters before the actuator
/// terms, ten per body), with the gain and every body's a_hat(0) checked.
fn natural_bodies<M: RobotModel>(
    model: &M,
    cfg: &AdaptiveConfig<'_>,
    gamma: f64,
) -> Result<usize, Fault> {
    let gain = |value: f64, index: Option<usize>, bound: &'static str| Fault::Gain {
        name: "the natural law's gamma",
        index,
        value,
        bound,
        limit: None,
    };
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(gain(gamma, None, "must be finite and > 0"));
    }
    if cfg.params != ParamSet::Standard {
        return Err(gain(
            gamma,
            None,
            "the natural law needs the standard parameters (params = standard)",
        ));
    }
    let d = model.dims();
    let inertial = d.p.saturating_sub(model.actuator_params().len());
    if !inertial.is_multiple_of(10) {
        return Err(Fault::Dimension {
            what: "the bodies' standard parameters (ten per body)",
            got: inertial,
            need: 10 * (inertial / 10 + 1),
        });
    }
    for b in 0..inertial / 10 {
        let low = super::natural::min_eigenvalue(&cfg.a_hat0[10 * b..10 * b + 10]);
        if low.is_nan() || low <= 0.0 {
            return Err(Fault::Gain {
                name: "a_hat(0): the pseudo-inertia's smallest eigenvalue of body",
                index: Some(b),
                value: low,
                bound: "must be > 0 (a physical body) for the natural law",
                limit: None,
            });
        }
    }
    Ok(inertial / 10)
}

impl<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> Controller
    for Adaptive<'_, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    fn name(&self) -> &'static str {
        match (self.cfg.adapt, self.cfg.step) {
            (false, _) => "slotine_li_known",
            (true, _) if self.cfg.natural.is_some() => "adaptive_natural",
            (true, SampledStep::Normalized) => "adaptive",
            (true, SampledStep::Explicit) => "adaptive_explicit",
        }
    }

    fn kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn params(&self) -> ParamSet {
        self.cfg.params
    }

    fn advance(&mut self, t: f64) -> Result<(), Fault> {
        if !t.is_finite() {
            return Err(Fault::NonFinite {
                t,
                what: "t",
                index: 0,
                value: t,
            });
        }
        let Some(t0) = self.t_last else {
            self.t_last = Some(t);
            return Ok(());
        };
        if t < t0 {
            return Err(Fault::Time { t, previous: t0 });
        }
        let h = t - t0;
        let w = parts(self.ws.as_mut(), self.dims, self.p);
        for (k, r) in w.k.iter_mut().zip(w.k_dot.iter()) {
            *k += h * r;
        }
        // The normalized step h / max(1, s_j / mu); s is 0 for the explicit step.
        let mu = step_threshold(w.norm, h);
        let slow = |s: f64| if s > mu { s / mu } else { 1.0 };
        // The natural law's bodies: the geodesic step of each pseudo-inertia.
        let first = 10 * self.bodies;
        for b in 0..self.bodies {
            let r = 10 * b..10 * b + 10;
            let step = h / slow(w.norm[10 * b]);
            if !super::natural::step(&mut w.a_hat[r.clone()], &w.a_hat_dot[r], step) {
                return Err(Fault::NonFinite {
                    t,
                    what: "a body's pseudo-inertia estimate (not positive definite)",
                    index: b,
                    value: super::natural::min_eigenvalue(&w.a_hat[10 * b..10 * b + 10]),
                });
            }
        }
        for j in first..w.a_hat.len() {
            w.a_hat[j] += h / slow(w.norm[j]) * w.a_hat_dot[j];
        }
        if let Some((lo, hi)) = self.cfg.robust.projection {
            for j in first..w.a_hat.len() {
                w.a_hat[j] = w.a_hat[j].clamp(lo[j], hi[j]);
            }
        }
        if let Some(kmax) = self.cfg.robust.gain_bound {
            for (k, m) in w.k.iter_mut().zip(kmax) {
                *k = k.min(*m);
            }
        }
        self.t_last = Some(t);
        Ok(())
    }

    fn evaluate(&mut self, t: f64, meas: &Measurement<'_>) -> Result<&Command, Fault> {
        let d = self.dims;
        check_measurement(d, t, meas, &self.cfg.limits, true)?;
        let mut w = parts(self.ws.as_mut(), d, self.p);
        self.plat = self.cfg.layer.reference(
            self.model,
            self.platform,
            self.arm,
            self.cfg.lambda,
            t,
            meas.q,
            Some(meas.z),
            &mut w.r,
        )?;
        // Only sampled (an `advance` has run): continuous timing integrates the rates.
        let sampled = self.t_last.is_some();
        let normalized = sampled && self.cfg.adapt && self.cfg.step == SampledStep::Normalized;
        let (zd, zd_dot, e_z) = (&*w.r.zd, &*w.r.zd_dot, &*w.r.e_z);
        if normalized {
            // The normalized step needs Y_k itself (its columns' norms in K and Gamma): formed
            // once, it gives Y_k a_hat and Y_k^T e_z as two products.
            self.model
                .y_k(self.cfg.params, zd_dot, zd, e_z, meas.z, meas.q, w.y);
            self.model.b_star(meas.q, w.b_star);
            regressor_products(w.y, w.a_hat, e_z, w.tau, w.y_t_e);
        } else {
            // Y_k a_hat and Y_k^T e_z without forming Y_k.
            self.model.control_terms(
                self.cfg.params,
                meas.q,
                meas.z,
                zd,
                zd_dot,
                e_z,
                w.a_hat,
                w.tau,
                w.y_t_e,
                w.b_star,
            );
        }
        for ((tau, k), e) in w.tau.iter_mut().zip(w.k.iter()).zip(e_z) {
            *tau -= k * e;
        }
        let dims = (d.nz, d.nu);
        let limits = &self.cfg.limits;
        let saturated = limits.allocate(t, w.b_star, dims, w.tau, w.alloc, &mut self.cmd)?;
        Self::rates(&self.cfg, &mut w, saturated, self.bodies);
        w.norm.fill(0.0);
        if normalized && w.a_hat_dot.iter().any(|r| *r != 0.0) {
            column_norms(w.y, w.k, self.cfg.gamma, w.norm);
            if let Some(gamma) = self.cfg.natural {
                natural_norms(w.y, w.k, w.a_hat, gamma, self.bodies, w.norm);
            }
        }
        Ok(&self.cmd)
    }

    fn report(&self) -> Report<'_> {
        let (d, p) = (self.dims, self.p);
        let ws = self.ws.as_ref();
        // The layout of `parts`, read-only: K, a_hat, their rates, then the layer's slices.
        let nz = d.nz;
        let (k, a_hat) = (&ws[..nz], &ws[nz..nz + p]);
        let (k_dot, a_hat_dot) = (&ws[nz + p..2 * nz + p], &ws[2 * nz + p..2 * nz + 2 * p]);
        let (z_d, z_d_dot, e_z, arm_error) = RefParts::view(&ws[2 * nz + 2 * p..], d);
        Report {
            pose: self.plat.pose,
            desired: self.plat.desired,
            platform_error: self.plat.error,
            arm_error,
            z_d,
            z_d_dot,
            e_z,
            k,
            a_hat,
            k_dot,
            a_hat_dot,
            gamma: if self.cfg.adapt { self.cfg.gamma } else { &[] },
            params: self.cfg.params,
            norm: {
                let len = Self::workspace_len(d, self.cfg.params);
                &ws[len - p..len]
            },
            natural: self.cfg.natural.map(|g| (g, self.bodies)),
        }
    }

    fn adaptive_len(&self) -> usize {
        if self.cfg.adapt {
            self.dims.nz + self.p
        } else {
            0
        }
    }

    fn read_adaptive(&self, out: &mut [f64]) {
        let len = self.adaptive_len();
        if len > 0 && out.len() >= len {
            out[..len].copy_from_slice(&self.ws.as_ref()[..len]);
        }
    }

    fn write_adaptive(&mut self, x: &[f64]) {
        if !self.cfg.adapt || x.len() < self.adaptive_len() {
            return;
        }
        let nz = self.dims.nz;
        let w = parts(self.ws.as_mut(), self.dims, self.p);
        w.k.copy_from_slice(&x[..nz]);
        w.a_hat.copy_from_slice(&x[nz..nz + self.p]);
        // The estimate the law uses is the state projected onto the box (an integrator can
        // step slightly past a bound).
        // (The natural law's bodies keep their own estimate: the box is for the others.)
        if let Some((lo, hi)) = self.cfg.robust.projection {
            for j in 10 * self.bodies..w.a_hat.len() {
                w.a_hat[j] = w.a_hat[j].clamp(lo[j], hi[j]);
            }
        }
    }

    fn adaptive_rates(&self, out: &mut [f64]) {
        if self.cfg.adapt && out.len() >= self.adaptive_len() {
            let nz = self.dims.nz;
            let ws = self.ws.as_ref();
            out[..nz].copy_from_slice(&ws[nz + self.p..2 * nz + self.p]);
            out[nz..nz + self.p].copy_from_slice(&ws[2 * nz + self.p..2 * nz + 2 * self.p]);
        }
    }

    fn state(&self) -> ControllerState<'_> {
        let r = self.report();
        ControllerState {
            t: self.t_last,
            k: r.k,
            a_hat: r.a_hat,
            k_dot: r.k_dot,
            a_hat_dot: r.a_hat_dot,
            norm: r.norm,
        }
    }

    fn restore(&mut self, s: &ControllerState<'_>) -> Result<(), Fault> {
        let (nz, p) = (self.dims.nz, self.p);
        check_len("the restored K", s.k.len(), nz)?;
        check_len("the restored a_hat", s.a_hat.len(), p)?;
        check_len("the restored dK/dt", s.k_dot.len(), nz)?;
        check_len("the restored d a_hat/dt", s.a_hat_dot.len(), p)?;
        let t = s.t.unwrap_or(0.0);
        check_finite(t, "the restored time", &[t])?;
        check_len("the restored normalization", s.norm.len(), p)?;
        if let Some(j) = s.norm.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Fault::NonFinite {
                t,
                what: "the restored normalization (finite and >= 0)",
                index: j,
                value: s.norm[j],
            });
        }
        for (what, v) in [
            ("the restored K", s.k),
            ("the restored a_hat", s.a_hat),
            ("the restored dK/dt", s.k_dot),
            ("the restored d a_hat/dt", s.a_hat_dot),
        ] {
            check_finite(t, what, v)?;
        }
        let w = parts(self.ws.as_mut(), self.dims, p);
        w.k.copy_from_slice(s.k);
        w.a_hat.copy_from_slice(s.a_hat);
        w.k_dot.copy_from_slice(s.k_dot);
        w.a_hat_dot.copy_from_slice(s.a_hat_dot);
        w.norm.copy_from_slice(s.norm);
        self.t_last = s.t;
        Ok(())
    }

    fn reset_clock(&mut self) {
        self.t_last = None;
    }

    fn settings_hash(&self) -> u64 {
        let c = &self.cfg;
        let rb = &c.robust;
        let mut h = super::HASH_START;
        for v in [c.lambda, c.k0, c.gamma, c.a_hat0] {
            h = super::hash_floats(h, v);
        }
        h = c.layer.hash(h);
        h = super::hash_floats(
            h,
            &[
                rb.sigma_k,
                rb.sigma_a,
                rb.dead_zone,
                f64::from(u8::from(c.adapt)),
            ],
        );
        if let Some((lo, hi)) = rb.projection {
            h = super::hash_floats(super::hash_floats(h, lo), hi);
        }
        if let Some(b) = rb.gain_bound {
            h = super::hash_floats(h, b);
        }
        if let Some(g) = c.natural {
            h = super::hash_floats(h, &[g]);
        }
        c.limits.hash(h)
    }

    fn mode(&self) -> &'static str {
        if !self.cfg.adapt {
            "fixed"
        } else if self.cmd.any_saturated() && self.cfg.limits.anti_windup == AntiWindup::Freeze {
            "frozen"
        } else {
            "adapting"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{step_threshold, STEP_BUDGET};

    fn load(s: &[f64], h: f64, mu: f64) -> f64 {
        h * s.iter().map(|sj| (sj * sj).min(mu * sj)).sum::<f64>()
    }

    /// The threshold is within the budget and the largest such value (to round-off): 1e-12
    /// more, relatively, exceeds the budget. Checked on column norms spread over twelve orders of
    /// magnitude, with ties, zeros and one dominant column, against the load itself.
    #[test]
    fn the_threshold_is_the_largest_mu_within_the_budget() {
        let mut rng = crate::sim::Gaussian::new(7);
        let mut next = || rng.uniform();
        for case in 0..2000 {
            let n = 1 + case % 90;
            let mut s: Vec<f64> = (0..n).map(|_| 10f64.powf(12.0 * next() - 6.0)).collect();
            if case % 3 == 0 {
                s[0] = 0.0;
            }
            if case % 5 == 0 && n > 2 {
                s[1] = s[2];
            }
            let h = 10f64.powf(-4.0 + 2.0 * next());
            let mu = step_threshold(&s, h);
            if load(&s, h, f64::INFINITY) <= STEP_BUDGET {
                assert!(mu.is_infinite());
                continue;
            }
            assert!(mu > 0.0 && mu.is_finite(), "case {case}: {mu}");
            assert!(
                load(&s, h, mu) <= STEP_BUDGET,
                "case {case}: over the budget"
            );
            assert!(
                load(&s, h, mu * (1.0 + 1e-12)) > STEP_BUDGET,
                "case {case}: mu {mu} is not the largest: load {} n {} h {h}",
                load(&s, h, mu),
                s.len()
            );
        }
    }
}
