//! The simulator: the plant `Q* zdot = B* u - C* z - D*`, `qdot = Gbar z` with the true
//! parameters, driven by a [`Controller`], and its log.
//!
//! Two timings:
//!
//! - **sampled-data** (the default of scenarios, `control_rate` in Hz): the plant is integrated
//!   between samples with the command held (zero-order hold); at each sample the simulator
//!   measures q and z (with noise, if asked) and calls the controller's `update`, which
//!   integrates its adaptation over the period itself. This is the code path a robot runs.
//! - **continuous** (`control_rate = None`, the paper's study): controller and plant are one ODE,
//!   the adaptive state (K, a_hat) part of it; at every integrator stage the adaptive state is
//!   set from the ODE state and the controller's `evaluate` gives u and the rates.
//!
//! A velocity command (the kinematic controller) drives q directly: `qdot = Gbar(q) z_cmd`.

use crate::control::{Noise, Sample};
use crate::controller::{CommandKind, Controller, Measurement, Snapshot};
use crate::error::SimError;
use crate::fault::Fault;
use crate::integrate::{dormand_prince, rk4_step, Integrator, Ode, StepControl};
use crate::{ParamSet, RobotModel};

/// Largest state magnitude before a run counts as diverged.
pub const DIVERGENCE_LIMIT: f64 = 1e8;

/// How a run is integrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// End time, s.
    pub t_end: f64,
    /// The integrator.
    pub integrator: Integrator,
    /// Sampled-data control at this rate (Hz) with zero-order hold; continuous co-integration
    /// of controller and plant when `None`.
    pub control_rate: Option<f64>,
    /// Interval between logged samples, s (a multiple of the sample period when sampled).
    pub log_interval: f64,
}

impl SimOptions {
    /// Checks every option: times and steps finite and > 0, `rtol` in (0, 1); the message names
    /// the option.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::Setup(format!(
                    "{name} = {v}: must be a finite number > 0"
                )))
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
                    return Err(SimError::Setup(format!(
                        "rtol = {rtol}: must be a number in (0, 1)"
                    )));
                }
                positive("atol", atol)?;
                positive("max_step", max_step)
            }
        }
    }
}

/// The simulated robot: the model with its true parameters, and what the controller does not
/// know about.
pub struct Plant<'a, M: RobotModel> {
    /// The model.
    pub model: &'a M,
    /// The true standard parameters.
    pub a_true: Vec<f64>,
    /// The true parameters in the controller's parameter set (for V).
    pub a_true_set: Vec<f64>,
    /// An extra disturbance torque added to u at the plant (none by default).
    pub disturbance: Option<Box<dyn Fn(f64) -> Vec<f64> + 'a>>,
    /// Measurement noise on what the controller sees (sampled-data only).
    pub noise: Option<Noise>,
}

impl<'a, M: RobotModel> Plant<'a, M> {
    /// The model with the description's parameters, no disturbance and no noise;
    /// `set` is the controller's parameter set.
    pub fn nominal(model: &'a M, set: ParamSet) -> Self {
        let a = model.param_values(ParamSet::Standard).to_vec();
        Plant::from_standard(model, set, a)
    }

    /// The model with the standard parameters `a_true` (finite, one per standard parameter).
    pub fn with_params(model: &'a M, set: ParamSet, a_true: Vec<f64>) -> Result<Self, SimError> {
        let p = model.dims().p;
        if a_true.len() != p || a_true.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Setup(format!(
                "the plant's parameters: {} values (finite ones needed), the model has {p}",
                a_true.len()
            )));
        }
        Ok(Plant::from_standard(model, set, a_true))
    }

    fn from_standard(model: &'a M, set: ParamSet, a_true: Vec<f64>) -> Self {
        let d = model.dims();
        let a_true_set = match set {
            ParamSet::Standard => a_true.clone(),
            ParamSet::Base => {
                let k = model.base_map();
                (0..d.p_base)
                    .map(|r| (0..d.p).map(|c| k[r * d.p + c] * a_true[c]).sum())
                    .collect()
            }
        };
        Plant {
            model,
            a_true,
            a_true_set,
            disturbance: None,
            noise: None,
        }
    }
}

/// Where a sampled-data run stands between two samples: enough to continue it in another
/// process exactly as if it had not stopped.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Checkpoint {
    /// The control rate of the run, Hz.
    pub control_rate: f64,
    /// The index of the sample the run stopped at (its time is `sample / control_rate`).
    pub sample: usize,
    /// The plant state (q, z) at that sample.
    pub plant: Vec<f64>,
    /// The noise generator's state before that sample's draw.
    pub rng: u64,
    /// The adaptive integrator's next step size.
    pub step: f64,
    /// The controller's state after its update at that sample.
    pub controller: Snapshot,
    /// FNV-1a hash of the fields above but the controller's (which has its own checksum).
    pub checksum: String,
}

impl Checkpoint {
    /// The checksum of the plant part: the rate, the sample, the plant state, the generator
    /// state and the step size.
    pub fn compute_checksum(&self) -> String {
        use crate::controller::{hash_floats, HASH_START};
        let mut h = hash_floats(
            HASH_START,
            &[self.control_rate, self.sample as f64, self.step],
        );
        h = hash_floats(h, &self.plant);
        // The generator state is a u64: its bits, not a rounded value.
        h = hash_floats(h, &[f64::from_bits(self.rng)]);
        format!("{h:016x}")
    }
}

/// The result of a run.
#[derive(Clone, Debug)]
pub struct RunLog {
    /// The run's name in logs and summaries (the algorithm's name unless a study names it).
    pub name: String,
    /// The controller's name ([`Controller::name`]).
    pub controller: String,
    /// The registered algorithm of that name; `None` for a controller of the user's own.
    pub algorithm: Option<crate::controller::Algorithm>,
    /// Names of q (the `q:<name>` columns of the CSV log).
    pub q_names: Vec<String>,
    /// Names of z (the `z:<name>` columns, and those of e_z and K).
    pub z_names: Vec<String>,
    /// Names of u, the actuated joints (the `u:<name>` columns).
    pub u_names: Vec<String>,
    /// Names of the controller's parameters (the `a_hat:<name>` columns).
    pub param_names: Vec<String>,
    /// Logged samples at the log interval (and at the end).
    pub samples: Vec<Sample>,
    /// The final plant state (q, and z for a torque controller).
    pub final_state: Vec<f64>,
    /// Integrator steps taken.
    pub steps: usize,
    /// Where a run stopped early by [`RunControl::stop_at`] stands.
    pub checkpoint: Option<Checkpoint>,
    /// The integral of |e_z|^2 over the run: integrated with the loop under continuous
    /// timing, the sum of `h |e_z(t_k)|^2` over the samples under sampled timing (what
    /// `K += h dK/dt` adds up). Zero for a velocity command (e_z = 0); a run resumed from a
    /// checkpoint counts from the checkpoint.
    pub e_z_integral: f64,
}

impl RunLog {
    /// (t, f(sample)) at every logged sample: one curve of a figure.
    pub fn series(&self, f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
        self.samples.iter().map(|s| (s.t, f(s))).collect()
    }
}

/// A small deterministic Gaussian generator (SplitMix64 + Box-Muller): the measurement noise
/// of the simulator and of synthetic measured data.
pub struct Gaussian(u64);

impl Gaussian {
    /// The generator of a seed.
    pub fn new(seed: u64) -> Self {
        Gaussian(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// A uniform number in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A standard normal number.
    pub fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn check(t: f64, x: &[f64]) -> Result<(), SimError> {
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(fault(t, format!("state[{i}]"), v));
        }
        if v.abs() > DIVERGENCE_LIMIT {
            return Err(SimError::Diverged {
                t,
                quantity: format!("state[{i}]"),
                value: v.abs(),
                limit: DIVERGENCE_LIMIT,
            });
        }
    }
    Ok(())
}

/// A non-finite value of a quantity at t.
fn fault(t: f64, quantity: String, value: f64) -> SimError {
    SimError::Fault { t, quantity, value }
}

/// The closed loop as an ODE: the plant, with the command held (sampled-data) or the
/// controller evaluated at every stage (continuous).
struct Loop<'c, 'a, M: RobotModel> {
    ctl: &'c mut (dyn Controller + 'a),
    plant: &'c Plant<'a, M>,
    /// The held command (sampled-data); `None`: continuous.
    held: Option<Vec<f64>>,
    velocity: bool,
    n: usize,
    nz: usize,
    scratch: PlantScratch,
    force: Vec<f64>,
}

/// Buffers of the plant's right-hand side.
struct PlantScratch {
    gbar: Vec<f64>,
    b_star: Vec<f64>,
    zdot: Vec<f64>,
}

impl PlantScratch {
    fn new(d: crate::Dims) -> Self {
        PlantScratch {
            gbar: vec![0.0; d.n * d.nz],
            b_star: vec![0.0; d.nz * d.nu],
            zdot: vec![0.0; d.nz],
        }
    }
}

/// The torques u (NU) with `B* u = tau` for B* (NZ x NU, row-major): `B*^-1 tau`, or the
/// minimum-norm `B*^T (B* B*^T)^-1 tau` on an over-actuated platform; `None` when singular.
fn allocate(b_star: &[f64], nz: usize, tau: Vec<f64>) -> Option<Vec<f64>> {
    let nu = b_star.len() / nz.max(1);
    let b = nalgebra::DMatrix::from_row_slice(nz, nu, b_star);
    let tau = nalgebra::DVector::from_vec(tau);
    let u = if nu == nz {
        b.lu().solve(&tau)?
    } else {
        b.transpose() * (&b * b.transpose()).lu().solve(&tau)?
    };
    Some(u.iter().copied().collect())
}

/// The rates z of a velocity command: the command itself (one rate per entry of z), or, for a
/// command of one rate per actuated joint on an over-actuated platform, its entries of z.
fn command_z<'c>(d: &crate::Dims, cmd: &'c [f64]) -> std::borrow::Cow<'c, [f64]> {
    if d.nu == d.nz || cmd.len() != d.nu {
        std::borrow::Cow::Borrowed(cmd)
    } else {
        std::borrow::Cow::Owned((0..d.nz).map(|i| cmd[d.layout.u_of_z(i)]).collect())
    }
}

/// The plant's rates at (t, x) under the command `cmd`: `qdot = Gbar z` and, for torques,
/// `Q* zdot = B* (u + B*^+ d) - C* z - D*` (B*^+ = B*^-1, or the minimum-norm allocation on an
/// over-actuated platform); for a velocity command z is the command.
fn plant_rhs<M: RobotModel>(
    plant: &Plant<'_, M>,
    s: &mut PlantScratch,
    t: f64,
    x: &[f64],
    cmd: &[f64],
    velocity: bool,
    dx: &mut [f64],
) -> Result<(), SimError> {
    let model = plant.model;
    let d = model.dims();
    let (n, nz) = (d.n, d.nz);
    let q = &x[..n];
    model.gbar(q, &mut s.gbar);
    let zc = command_z(&d, cmd);
    let z: &[f64] = if velocity { &zc } else { &x[n..n + nz] };
    for (r, d) in dx.iter_mut().enumerate().take(n) {
        *d = (0..nz).map(|c| s.gbar[r * nz + c] * z[c]).sum();
    }
    if velocity {
        return Ok(());
    }
    let mut u = cmd.to_vec();
    if let Some(dist) = &plant.disturbance {
        // The disturbance enters as torques B*^+ d added to u.
        let mut dv = dist(t);
        dv.resize(nz, 0.0);
        model.b_star(q, &mut s.b_star);
        let sol = allocate(&s.b_star, nz, dv).ok_or(SimError::Singular { t, what: "B*" })?;
        for (ui, v) in u.iter_mut().zip(sol.iter()) {
            *ui += v;
        }
    }
    model.plant_terms(q, z, &plant.a_true, &u, &mut s.zdot);
    if let Some((i, &v)) = s.zdot.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(fault(
            t,
            format!("the plant's zdot[{i}] (Q* not positive definite?)"),
            v,
        ));
    }
    dx[n..n + nz].copy_from_slice(&s.zdot);
    Ok(())
}

/// The plant alone, stepped by its caller with a held torque command: a plant process or a
/// hardware-in-the-loop bench, where the controller runs elsewhere. Fixed-step RK4.
pub struct PlantStepper<'p, 'a, M: RobotModel> {
    plant: &'p Plant<'a, M>,
    scratch: PlantScratch,
    x: Vec<f64>,
    out: Vec<f64>,
    u: Vec<f64>,
    t: f64,
}

impl<'p, 'a, M: RobotModel> PlantStepper<'p, 'a, M> {
    /// The plant at q(0), z(0), t = 0.
    pub fn new(plant: &'p Plant<'a, M>, q0: &[f64], z0: &[f64]) -> Result<Self, SimError> {
        let d = plant.model.dims();
        if q0.len() != d.n || z0.len() != d.nz {
            return Err(SimError::Setup(format!(
                "initial state: q has {}, z has {} entries; the model needs {} and {}",
                q0.len(),
                z0.len(),
                d.n,
                d.nz
            )));
        }
        let mut x = q0.to_vec();
        x.extend_from_slice(z0);
        check(0.0, &x)?;
        Ok(PlantStepper {
            plant,
            scratch: PlantScratch::new(d),
            out: vec![0.0; x.len()],
            x,
            u: vec![0.0; d.nu],
            t: 0.0,
        })
    }

    /// Integrates the plant over `period` s with the torques `u` held, in RK4 steps of at most
    /// `dt` s.
    pub fn step(&mut self, u: &[f64], period: f64, dt: f64) -> Result<(), SimError> {
        if u.len() != self.u.len() {
            return Err(SimError::Setup(format!(
                "u has {} entries, the model's actuators {}",
                u.len(),
                self.u.len()
            )));
        }
        if !(period.is_finite() && period > 0.0 && dt.is_finite() && dt > 0.0) {
            return Err(SimError::Setup(format!(
                "period = {period}, dt = {dt}: must be finite and > 0"
            )));
        }
        self.u.copy_from_slice(u);
        let k = (period / dt).ceil().max(1.0) as usize;
        let h = period / k as f64;
        for _ in 0..k {
            let mut x = std::mem::take(&mut self.x);
            let mut out = std::mem::take(&mut self.out);
            let r = rk4_step(self, self.t, &x, h, &mut out);
            std::mem::swap(&mut x, &mut out);
            self.x = x;
            self.out = out;
            r?;
            self.t += h;
            check(self.t, &self.x)?;
        }
        Ok(())
    }

    /// The time, s.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// q.
    pub fn q(&self) -> &[f64] {
        &self.x[..self.plant.model.dims().n]
    }
    /// z.
    pub fn z(&self) -> &[f64] {
        &self.x[self.plant.model.dims().n..]
    }
}

impl<M: RobotModel> Ode for PlantStepper<'_, '_, M> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        let u = std::mem::take(&mut self.u);
        let r = plant_rhs(self.plant, &mut self.scratch, t, x, &u, false, dx);
        self.u = u;
        r
    }
}

impl<M: RobotModel> Loop<'_, '_, M> {
    /// Length of the plant part of the state.
    fn plant_len(&self) -> usize {
        if self.velocity {
            self.n
        } else {
            self.n + self.nz
        }
    }
}

impl<M: RobotModel> Ode for Loop<'_, '_, M> {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        let (n, nz) = (self.n, self.nz);
        let pl = self.plant_len();
        let q = &x[..n];
        let cmd: &[f64] = match &self.held {
            Some(u) => u,
            None => {
                // x = (plant, K and a_hat, the integral of |e_z|^2).
                let last = x.len() - 1;
                self.ctl.write_adaptive(&x[pl..last]);
                let z = if self.velocity {
                    &[][..]
                } else {
                    &x[n..n + nz]
                };
                let model = self.plant.model;
                let c = self
                    .ctl
                    .evaluate(t, &Measurement { q, z })
                    .map_err(|e| SimError::Controller(fault_text(model, &e)))?;
                self.force.copy_from_slice(c.values());
                self.ctl.adaptive_rates(&mut dx[pl..last]);
                let e = self.ctl.report().e_z;
                dx[last] = dot(e, e);
                &self.force
            }
        };
        plant_rhs(self.plant, &mut self.scratch, t, x, cmd, self.velocity, dx)
    }
}

/// A controller fault's message with the names of the coordinates it points at: `q[6]`
/// becomes `q[6] (theta2)`, `z[3]` becomes `z[3] (theta1)`.
pub fn fault_text<M: RobotModel + ?Sized>(model: &M, f: &Fault) -> String {
    let text = f.to_string();
    let (vector, index, names) = match *f {
        Fault::PositionLimit { index, .. } => ("q", index, model.q_names()),
        Fault::VelocityLimit { index, .. } => ("z", index, model.z_names()),
        Fault::NonFinite {
            what: "q", index, ..
        } => ("q", index, model.q_names()),
        Fault::NonFinite {
            what: "z", index, ..
        } => ("z", index, model.z_names()),
        _ => return text,
    };
    match names.get(index) {
        Some(name) => {
            let at = format!("{vector}[{index}]");
            text.replacen(&at, &format!("{at} ({name})"), 1)
        }
        None => text,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// V's parameter term: `1/2 a_tilde' Gamma a_tilde`, with the natural law's bodies
/// `gamma d(J || J_hat)` instead (the log-det divergence, infinite where an estimate is not
/// physical).
fn parameter_energy(r: &crate::controller::Report<'_>, a_true: &[f64]) -> f64 {
    use crate::controller::natural::{bregman, pseudo_inertia};
    let (gamma, bodies) = r.natural.unwrap_or((0.0, 0));
    let first = 10 * bodies;
    let bodies_term: f64 = (0..bodies)
        .map(|b| {
            let k = 10 * b..10 * b + 10;
            let (j, j_hat) = (
                pseudo_inertia(&a_true[k.clone()]),
                pseudo_inertia(&r.a_hat[k]),
            );
            gamma * bregman(&j, &j_hat).unwrap_or(f64::INFINITY)
        })
        .sum();
    let euclid: f64 = r
        .gamma
        .iter()
        .zip(r.a_hat.iter().zip(a_true))
        .skip(first)
        .map(|(g, (a, at))| g * (a - at).powi(2))
        .sum();
    bodies_term + 0.5 * euclid
}

fn quad(m: &[f64], v: &[f64]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| v[i] * (0..n).map(|j| m[i * n + j] * v[j]).sum::<f64>())
        .sum()
}

/// The logged sample of the controller's last evaluation at the plant state (q, z).
fn log_sample<M: RobotModel>(
    ctl: &dyn Controller,
    plant: &Plant<'_, M>,
    t: f64,
    q: &[f64],
    z: &[f64],
    u_cmd: &[f64],
) -> Result<Sample, SimError> {
    let truth = TrueParams {
        standard: &plant.a_true,
        in_set: &plant.a_true_set,
    };
    sample_of(plant.model, truth, ctl, t, q, z, u_cmd)
}

/// The parameters of a plant, against which a log measures V and the powers.
#[derive(Clone, Copy, Debug)]
pub struct TrueParams<'a> {
    /// The standard parameters.
    pub standard: &'a [f64],
    /// The same in the controller's parameter set (a_tilde = a_hat - this).
    pub in_set: &'a [f64],
}

/// The sample a log records for a controller's last evaluation (command `u_cmd`) at the
/// measured state (q, z), on a plant of parameters `truth`: what `mm simulate` logs, for a loop
/// that runs elsewhere (a physics engine, a robot). Non-finite values are a fault.
pub fn sample_of<M: RobotModel + ?Sized>(
    model: &M,
    truth: TrueParams<'_>,
    ctl: &dyn Controller,
    t: f64,
    q: &[f64],
    z: &[f64],
    u_cmd: &[f64],
) -> Result<Sample, SimError> {
    let (a_true, a_true_set) = (truth.standard, truth.in_set);
    let nz = z.len();
    let nu = model.dims().nu;
    let r = ctl.report();
    let mut q_star = vec![0.0; nz * nz];
    model.q_star(q, a_true, &mut q_star);
    let mut u = u_cmd.to_vec();
    if ctl.kind() == CommandKind::Velocity {
        // The torque the dynamics would need to follow z_d exactly (for the summary).
        let (mut tau, mut yte, mut b) =
            (vec![0.0; nz], vec![0.0; a_true.len()], vec![0.0; nz * nu]);
        let zeros = vec![0.0; nz];
        model.control_terms(
            ParamSet::Standard,
            q,
            z,
            z,
            r.z_d_dot,
            &zeros,
            a_true,
            &mut tau,
            &mut yte,
            &mut b,
        );
        u = allocate(&b, nz, tau).ok_or(SimError::Singular { t, what: "B*" })?;
    }
    let mut b = vec![0.0; nz * nu];
    model.b_star(q, &mut b);
    let bu: Vec<f64> = (0..nz)
        .map(|i| (0..nu).map(|j| b[i * nu + j] * u[j]).sum())
        .collect();
    let mut d_star = vec![0.0; nz];
    model.d_star(q, a_true, &mut d_star);
    let mut f_star = vec![0.0; nz];
    model.f_star(q, z, a_true, &mut f_star);
    let v_param = parameter_energy(&r, a_true_set);
    let s = Sample {
        t,
        platform_error: r.platform_error,
        pose: r.pose,
        desired: r.desired,
        arm_error: r.arm_error.to_vec(),
        e_z: r.e_z.to_vec(),
        u,
        k: r.k.to_vec(),
        a_hat: r.a_hat.to_vec(),
        v: 0.5 * quad(&q_star, r.e_z) + v_param,
        input_power: dot(z, &bu),
        gravity_power: dot(z, &d_star),
        friction_power: dot(z, &f_star),
        kinetic_energy: 0.5 * quad(&q_star, z),
        q: q.to_vec(),
        z: z.to_vec(),
        k_dot: r.k_dot.to_vec(),
        a_hat_dot: r.a_hat_dot.to_vec(),
    };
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
        if let Some((i, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(fault(t, format!("{name}[{i}]"), x));
        }
    }
    if !s.v.is_finite() {
        return Err(fault(t, "V".into(), s.v));
    }
    Ok(s)
}

/// Where a run starts and when it stops early.
#[derive(Clone, Debug, Default)]
pub struct RunControl {
    /// Continue a sampled-data run from a checkpoint (its controller state is restored here).
    pub resume: Option<Checkpoint>,
    /// Stop a sampled-data run at the first sample at or after this time, with a
    /// [`Checkpoint`] in the log.
    pub stop_at: Option<f64>,
    /// A flag that, once set (by another thread, or by the progress callback on a signal),
    /// stops the run at its next logged sample with [`SimError::Cancelled`].
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl RunControl {
    /// [`SimError::Cancelled`] at `t` once [`RunControl::cancel`] is set.
    fn check_cancel(&self, t: f64) -> Result<(), SimError> {
        match &self.cancel {
            Some(c) if c.load(std::sync::atomic::Ordering::Relaxed) => {
                Err(SimError::Cancelled { t })
            }
            _ => Ok(()),
        }
    }
}

/// Runs `ctl` on `plant` from q(0), z(0) and logs it.
pub fn simulate<M: RobotModel>(
    ctl: &mut dyn Controller,
    plant: &Plant<'_, M>,
    q0: &[f64],
    z0: &[f64],
    opts: &SimOptions,
) -> Result<RunLog, SimError> {
    simulate_with(
        ctl,
        plant,
        q0,
        z0,
        opts,
        &RunControl::default(),
        &mut |_| {},
    )
}

/// [`simulate`] with a start and stop ([`RunControl`]), calling `progress` with the simulated
/// time after every logged sample.
pub fn simulate_with<M: RobotModel>(
    ctl: &mut dyn Controller,
    plant: &Plant<'_, M>,
    q0: &[f64],
    z0: &[f64],
    opts: &SimOptions,
    run: &RunControl,
    progress: &mut dyn FnMut(f64),
) -> Result<RunLog, SimError> {
    opts.validate()?;
    let model = plant.model;
    let d = model.dims();
    if q0.len() != d.n || z0.len() != d.nz {
        return Err(SimError::Setup(format!(
            "initial state: q has {}, z has {} entries; the model needs {} and {}",
            q0.len(),
            z0.len(),
            d.n,
            d.nz
        )));
    }
    let velocity = ctl.kind() == CommandKind::Velocity;
    let mut lp = Loop {
        ctl,
        plant,
        held: None,
        velocity,
        n: d.n,
        nz: d.nz,
        scratch: PlantScratch::new(d),
        // A torque or a velocity command per actuator.
        force: vec![0.0; d.nu],
    };
    let mut x = q0.to_vec();
    if !velocity {
        x.extend_from_slice(z0);
    }
    let mut ctl_step = match opts.integrator {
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
    let mut log = RunLog {
        name: lp.ctl.name().to_string(),
        controller: lp.ctl.name().to_string(),
        algorithm: crate::controller::Algorithm::from_name(lp.ctl.name()).ok(),
        q_names: model.q_names().iter().map(|s| s.to_string()).collect(),
        z_names: model.z_names().iter().map(|s| s.to_string()).collect(),
        u_names: model.u_names().iter().map(|s| s.to_string()).collect(),
        param_names: model
            .param_names(lp.ctl.params())
            .iter()
            .map(|s| s.to_string())
            .collect(),
        samples: Vec::new(),
        final_state: Vec::new(),
        steps: 0,
        checkpoint: None,
        e_z_integral: 0.0,
    };
    match opts.control_rate {
        Some(rate) => sampled(
            &mut lp,
            &mut x,
            rate,
            opts,
            &mut ctl_step,
            run,
            &mut log,
            progress,
        )?,
        None => {
            if plant.noise.is_some() {
                return Err(
                    "measurement noise needs sampled-data control (set a control rate)".into(),
                );
            }
            if run.resume.is_some() || run.stop_at.is_some() {
                return Err("stopping and resuming need sampled-data control".into());
            }
            continuous(
                &mut lp,
                x.clone(),
                opts,
                &mut ctl_step,
                run,
                &mut log,
                progress,
            )?;
            return Ok(log);
        }
    }
    log.final_state = x;
    Ok(log)
}

/// Integrates `x` over [t0, t1] with the loop's current command or law.
fn integrate<M: RobotModel>(
    lp: &mut Loop<'_, '_, M>,
    x: &mut Vec<f64>,
    t0: f64,
    t1: f64,
    integrator: Integrator,
    step: &mut StepControl,
) -> Result<usize, SimError> {
    match integrator {
        Integrator::Rk4 { dt } => {
            let n = ((t1 - t0) / dt).ceil().max(1.0) as usize;
            let h = (t1 - t0) / n as f64;
            let mut out = vec![0.0; x.len()];
            for i in 0..n {
                let t = t0 + i as f64 * h;
                rk4_step(lp, t, x, h, &mut out)?;
                std::mem::swap(x, &mut out);
                check(t + h, x)?;
            }
            Ok(n)
        }
        Integrator::DormandPrince { .. } => {
            dormand_prince(lp, t0, t1, x, step, &mut |t, x| check(t, x))
        }
    }
}

/// The sampled-data run: an `update` per sample, the plant integrated with the command held.
#[allow(clippy::too_many_arguments)]
fn sampled<M: RobotModel>(
    lp: &mut Loop<'_, '_, M>,
    x: &mut Vec<f64>,
    rate: f64,
    opts: &SimOptions,
    step: &mut StepControl,
    run: &RunControl,
    log: &mut RunLog,
    progress: &mut dyn FnMut(f64),
) -> Result<(), SimError> {
    let (n, nz) = (lp.n, lp.nz);
    let period = 1.0 / rate;
    let nseg = (opts.t_end / period - 1e-9).ceil() as usize;
    let every = ((opts.log_interval / period).round() as usize).max(1);
    let plant = lp.plant;
    let mut rng = Gaussian::new(plant.noise.as_ref().map(|n| n.seed).unwrap_or(0));
    let mut first = 0;
    if let Some(c) = &run.resume {
        let sum = c.compute_checksum();
        if c.checksum != sum {
            return Err(SimError::Setup(format!(
                "corrupt checkpoint: checksum {} does not match its contents ({sum}): the file was changed or damaged",
                c.checksum
            )));
        }
        if c.control_rate != rate {
            return Err(SimError::Setup(format!(
                "checkpoint: taken at a control rate of {} Hz, this run's is {rate} Hz",
                c.control_rate
            )));
        }
        if c.sample > nseg {
            return Err(SimError::Setup(format!(
                "checkpoint: at t = {} s, after this run's end t_end = {} s",
                c.sample as f64 * period,
                opts.t_end
            )));
        }
        if c.plant.len() != x.len() {
            return Err(SimError::Setup(format!(
                "checkpoint: the plant state has {} entries, this run {}",
                c.plant.len(),
                x.len()
            )));
        }
        c.controller
            .restore(plant.model, lp.ctl)
            .map_err(|e| e.to_string())?;
        x.copy_from_slice(&c.plant);
        rng.0 = c.rng;
        step.h = c.step;
        first = c.sample;
    }
    check(first as f64 * period, x)?;
    let mut measured = vec![0.0; n + nz];
    for k in first..=nseg {
        let t = (k as f64 * period).min(opts.t_end);
        let rng_before = rng.0;
        let (q, z) = x.split_at(n);
        lp.ctl
            .advance(t)
            .map_err(|e| SimError::Controller(fault_text(plant.model, &e)))?;
        let logged = k % every == 0 || k == nseg;
        if logged && (plant.noise.is_some() || k == nseg) {
            // The log shows the law at the true state.
            let c = lp
                .ctl
                .evaluate(t, &Measurement { q, z })
                .map_err(|e| SimError::Controller(fault_text(plant.model, &e)))?;
            let u = c.values().to_vec();
            let zc = command_z(&plant.model.dims(), &u);
            let zl = if lp.velocity { &zc[..] } else { z };
            log.samples.push(log_sample(&*lp.ctl, plant, t, q, zl, &u)?);
            progress(t);
            run.check_cancel(t)?;
        }
        if k == nseg {
            break;
        }
        measured[..n].copy_from_slice(q);
        measured[n..n + z.len()].copy_from_slice(z);
        if let Some(noise) = &plant.noise {
            for (i, v) in measured.iter_mut().enumerate().take(n + z.len()) {
                *v += if i < n { noise.q_std } else { noise.z_std } * rng.gaussian();
            }
        }
        let (mq, mz) = measured.split_at(n);
        let cmd = lp
            .ctl
            .evaluate(
                t,
                &Measurement {
                    q: mq,
                    z: &mz[..z.len()],
                },
            )
            .map_err(|e| SimError::Controller(fault_text(plant.model, &e)))?;
        let u = cmd.values().to_vec();
        if logged && plant.noise.is_none() {
            let zc = command_z(&plant.model.dims(), &u);
            let zl = if lp.velocity { &zc[..] } else { z };
            log.samples.push(log_sample(&*lp.ctl, plant, t, q, zl, &u)?);
            progress(t);
            run.check_cancel(t)?;
        }
        if run.stop_at.is_some_and(|s| t >= s) {
            let mut c = Checkpoint {
                control_rate: rate,
                sample: k,
                plant: x.clone(),
                rng: rng_before,
                step: step.h,
                controller: Snapshot::of(plant.model, &*lp.ctl),
                checksum: String::new(),
            };
            c.checksum = c.compute_checksum();
            log.checkpoint = Some(c);
            return Ok(());
        }
        lp.held = Some(u);
        let t1 = ((k + 1) as f64 * period).min(opts.t_end);
        let e = lp.ctl.report().e_z;
        log.e_z_integral += (t1 - t) * dot(e, e);
        log.steps += integrate(lp, x, t, t1, opts.integrator, step)?;
        lp.held = None;
    }
    Ok(())
}

/// The continuous run: controller and plant one ODE, logged at the log interval.
fn continuous<M: RobotModel>(
    lp: &mut Loop<'_, '_, M>,
    mut x: Vec<f64>,
    opts: &SimOptions,
    step: &mut StepControl,
    run: &RunControl,
    log: &mut RunLog,
    progress: &mut dyn FnMut(f64),
) -> Result<(), SimError> {
    let pl = lp.plant_len();
    let mut a = vec![0.0; lp.ctl.adaptive_len()];
    lp.ctl.read_adaptive(&mut a);
    x.extend_from_slice(&a);
    // The integral of |e_z|^2, integrated with the loop.
    x.push(0.0);
    check(0.0, &x)?;
    let seg = opts.log_interval;
    let nseg = (opts.t_end / seg - 1e-9).ceil() as usize;
    let sample_at = |lp: &mut Loop<'_, '_, M>, t: f64, x: &[f64]| -> Result<Sample, SimError> {
        lp.ctl.write_adaptive(&x[pl..x.len() - 1]);
        let (q, z) = (&x[..lp.n], &x[lp.n..pl]);
        let model = lp.plant.model;
        let c = lp
            .ctl
            .evaluate(t, &Measurement { q, z })
            .map_err(|e| SimError::Controller(fault_text(model, &e)))?;
        let u = c.values().to_vec();
        let zc = command_z(&model.dims(), &u);
        let zl = if lp.velocity { &zc[..] } else { z };
        log_sample(&*lp.ctl, lp.plant, t, q, zl, &u)
    };
    let s0 = sample_at(lp, 0.0, &x)?;
    log.samples.push(s0);
    for k in 0..nseg {
        let t0 = k as f64 * seg;
        let t1 = ((k + 1) as f64 * seg).min(opts.t_end);
        log.steps += integrate(lp, &mut x, t0, t1, opts.integrator, step)?;
        let s = sample_at(lp, t1, &x)?;
        log.samples.push(s);
        progress(t1);
        run.check_cancel(t1)?;
    }
    lp.ctl.write_adaptive(&x[pl..x.len() - 1]);
    log.e_z_integral = x[x.len() - 1];
    x.truncate(pl);
    log.final_state = x;
    Ok(())
}
