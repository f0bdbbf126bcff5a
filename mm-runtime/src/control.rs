//! The settings and logs shared by the paper's controllers, as the simulator and the study use
//! them: the dynamic gains, the robust options, measurement noise and the logged [`Sample`].
//! The controllers themselves are in [`crate::controller`] (their forms in its module docs,
//! the corrections to the printed paper in docs/paper-corrections.md), and are built by name in
//! [`crate::controller::registry`].

use crate::controller::RobustOptions;
use crate::{ActuatorParam, ParamSet};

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
    /// The scalar gain gamma of the natural adaptation law (`adaptive_natural`: each body's
    /// pseudo-inertia moves by `dJ_hat/dt = -(1/gamma) J_hat S J_hat`; Gamma still weighs the
    /// parameters that are not a body's).
    pub natural_gamma: f64,
}

/// Everything the closed loop reports at one instant (for logs).
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// Platform errors of the tracked point in the world frame: (x_d - x, y_d - y, theta_d -
    /// theta) (the axle midpoint of a (2,0) platform, the wheel-centre centroid of a (3,0) one;
    /// zero for a fixed base).
    pub platform_error: [f64; 3],
    /// Unicycle pose.
    pub pose: [f64; 3],
    /// Desired pose of the tracked point.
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
    /// V = 1/2 e_z^T Q* e_z + 1/2 a_tilde^T Gamma a_tilde (with the natural law, each body's
    /// term is gamma d(J || J_hat), the log-det divergence of its pseudo-inertia).
    pub v: f64,
    /// z^T B* u, the power of the inputs.
    pub input_power: f64,
    /// z^T D*, the power of gravity.
    pub gravity_power: f64,
    /// z^T F*(z), the power the friction and offset terms take (zero without them):
    /// d/dt (1/2 z^T Q* z) = input_power - gravity_power - friction_power.
    pub friction_power: f64,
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

impl Robust {
    /// The options as the controllers take them (borrowing the bounds).
    pub fn options(&self) -> RobustOptions<'_> {
        RobustOptions {
            sigma_k: self.sigma_k,
            sigma_a: self.sigma_a,
            dead_zone: self.dead_zone,
            projection: self
                .projection
                .as_ref()
                .map(|(lo, hi)| (lo.as_slice(), hi.as_slice())),
            gain_bound: self.gain_bound.as_deref(),
        }
    }
}

/// Physical bounds of the standard parameters for [`Robust::projection`]: masses at least
/// `min_mass`, diagonal inertias non-negative, every inertial parameter within `spread` times
/// the larger of |a_i| and the body's mass scale of its description value `a`. The last
/// `actuators.len()` entries of `a` are friction and actuator parameters
/// ([`crate::RobotModel::actuator_params`]): viscous, Coulomb and armature values are
/// non-negative, and each lies within `spread |a_i|` of its value (unbounded above, or for an
/// offset on both sides, when the value is 0: no scale is known).
pub fn physical_bounds(
    a: &[f64],
    actuators: &[ActuatorParam],
    min_mass: f64,
    spread: f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut lo = Vec::with_capacity(a.len());
    let mut hi = Vec::with_capacity(a.len());
    let inertial = a.len().saturating_sub(actuators.len());
    for chunk in a[..inertial].chunks(10) {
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
    for (&v, p) in a[inertial..].iter().zip(actuators) {
        let r = spread * v.abs();
        let (mut l, h) = if r > 0.0 {
            (v - r, v + r)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        if p.term.non_negative() {
            l = l.max(0.0);
        }
        lo.push(l);
        hi.push(h.max(l));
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
