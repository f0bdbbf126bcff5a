//! Controllers that a robot's control loop calls: no `std`, no allocation after construction.
//!
//! A [`Controller`] takes a [`Measurement`] (q and z sampled at time t) and returns a
//! [`Command`]: torques u, or for robots whose wheels and joints take velocity commands, a
//! velocity z_cmd. The simulator calls the same objects ([`crate::sim`]), so what runs in the
//! study is what runs on a robot.
//!
//! - [`Adaptive`]: the adaptive law of Theorem 1 (standard or base parameters, the robust
//!   options), and with adaptation off, Slotine-Li with known parameters;
//! - [`ComputedTorque`]: computed torque with the description's parameters (exact
//!   linearization, `de_z/dt = -K e_z`);
//! - [`KinematicOnly`]: Lee-Lee-Teng and `qdot_ref`, returned as a velocity command.
//!
//! Every controller keeps its dimension-dependent state and scratch in one `f64` buffer that the
//! caller provides (`S: AsRef<[f64]> + AsMut<[f64]>`: a `Vec<f64>` with `std`, an array or a
//! `&mut [f64]` on a microcontroller), sized by the controller's `workspace_len`.
//!
//! **Sample-period rule.** The adaptation laws dK_i/dt = e_z,i^2 and
//! d a_hat/dt = -Gamma^-1 Y_k^T e_z are integrated by the controller over each sample period
//! with the rates held from the previous sample (zero-order hold of the rates, like the
//! torques): with h the time since the last update, `K += h dK/dt` and, by default, the
//! normalized step `a_hat_j += h / n_j d a_hat_j/dt` ([`SampledStep`]), then the law is
//! evaluated at the new measurement. It is explicit (nothing is solved at run time) and a
//! first-order approximation of Theorem 1's continuous law, not the law itself: docs/controller.md
//! derives the discrete V, why forward Euler alone ([`SampledStep::Explicit`]) diverges once
//! `h y^2 / Gamma > K`, and what the normalization guarantees.

mod adaptive;
mod allocation;
mod computed_torque;
mod layer;
mod limits;
mod linalg;
pub mod natural;
mod velocity;
mod workspace;

#[cfg(feature = "std")]
pub mod registry;
#[cfg(feature = "std")]
mod snapshot;

pub use adaptive::{
    step_threshold, Adaptive, AdaptiveConfig, RobustOptions, SampledStep, STEP_BUDGET,
};
pub use allocation::Allocation;
pub use computed_torque::{ComputedTorque, ComputedTorqueConfig};
pub use layer::{KinematicLayer, MIN_ALPHA, NONHOLONOMIC_TOLERANCE};
pub use limits::{AntiWindup, Limits};
pub use linalg::MAX_B_STAR_CONDITION;
#[cfg(feature = "std")]
pub use registry::{Algorithm, ControllerSpec};
#[cfg(feature = "std")]
pub use snapshot::{Snapshot, SnapshotError, SNAPSHOT_FORMAT};
pub use velocity::{KinematicOnly, KinematicOnlyConfig};

use crate::fault::Fault;
use crate::ParamSet;

/// The largest command (one entry per actuated joint: the wheels and the manipulator joints) a
/// [`Command`] holds.
pub const MAX_Z: usize = 64;

/// What a controller measures at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// q: the platform pose (x, y, theta; none for a fixed base), the wheel angles, the joint
    /// positions (N entries).
    pub q: &'a [f64],
    /// z: the drive-wheel rates eta and the joint rates (NZ entries); a [`KinematicOnly`]
    /// controller ignores it.
    pub z: &'a [f64],
}

/// What a command drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandKind {
    /// Torques (N m) and forces (N) of the actuated joints (u, [`crate::Dims::nu`] entries).
    Torque,
    /// Velocities (rad/s, m/s) for wheels and joints that take velocity commands: z_cmd, or
    /// on an over-actuated platform the rate of every actuated joint, `B*^T z_cmd`.
    Velocity,
}

/// One command: one value per actuated joint ([`crate::Dims::nu`], which is NZ unless the
/// platform is over-actuated) of the kind the controller produces, with the entries the
/// saturation clipped.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    kind: CommandKind,
    len: usize,
    values: [f64; MAX_Z],
    saturated: u64,
    allocation: Allocation,
}

impl Command {
    /// A zero command of `len` entries (at most [`MAX_Z`]; a longer one is cut to it), for a
    /// controller of your own.
    pub fn new(kind: CommandKind, len: usize) -> Command {
        Command {
            kind,
            len: len.min(MAX_Z),
            values: [0.0; MAX_Z],
            saturated: 0,
            allocation: Allocation::Free,
        }
    }

    /// What the values drive.
    pub fn kind(&self) -> CommandKind {
        self.kind
    }

    /// The command: u (torques) or the joint rates (velocities), one per actuated joint in
    /// [`crate::RobotModel::u_names`] order.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// The values, to write (for a controller of your own).
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values[..self.len]
    }

    /// Whether entry `i` was clipped to its effort limit (an entry held at its limit while the
    /// others give tau, [`Allocation::Redistributed`], is not clipped).
    pub fn is_saturated(&self, i: usize) -> bool {
        i < self.len && self.saturated & (1u64 << i) != 0
    }

    /// Whether any entry was clipped.
    pub fn any_saturated(&self) -> bool {
        self.saturated != 0
    }

    /// Marks the clipped entries: bit i of `mask` for entry i.
    pub fn set_saturated(&mut self, mask: u64) {
        self.saturated = mask;
    }

    /// How a torque command met the effort limits: free, redistributed within them (on an
    /// over-actuated platform, `B* u = tau` still holds) or clipped (`B* u != tau`).
    pub fn allocation(&self) -> Allocation {
        self.allocation
    }

    /// Sets how the command met the limits (for a controller of your own).
    pub fn set_allocation(&mut self, how: Allocation) {
        self.allocation = how;
    }
}

/// The controller's view of one evaluation, for logs and diagnostics.
#[derive(Clone, Copy, Debug)]
pub struct Report<'a> {
    /// Unicycle pose (x, y, theta) of the measurement.
    pub pose: [f64; 3],
    /// Desired pose of the tracked point.
    pub desired: [f64; 3],
    /// Platform errors in the world frame: desired - pose.
    pub platform_error: [f64; 3],
    /// Arm errors e = q_r - q_rd.
    pub arm_error: &'a [f64],
    /// z_d = (eta_r, qdot_ref).
    pub z_d: &'a [f64],
    /// dz_d/dt.
    pub z_d_dot: &'a [f64],
    /// e_z = z - z_d (zero for a velocity command).
    pub e_z: &'a [f64],
    /// K (the constant K of a non-adaptive law).
    pub k: &'a [f64],
    /// a_hat in the controller's parameter set (empty for a kinematic controller).
    pub a_hat: &'a [f64],
    /// dK/dt.
    pub k_dot: &'a [f64],
    /// d a_hat/dt.
    pub a_hat_dot: &'a [f64],
    /// Gamma (diagonal; empty unless adaptive).
    pub gamma: &'a [f64],
    /// The parameter set of a_hat.
    pub params: ParamSet,
    /// The column norms s_j = sqrt(c_j) of the normalized sampled step
    /// ([`SampledStep::Normalized`]), one per parameter, from which the next period's steps
    /// `h / n_j` follow (empty, or zeros, for the explicit step and the other controllers,
    /// under continuous timing, and while the rates are frozen). With the natural law each
    /// body's value is in its first entry, the other nine zero.
    pub norm: &'a [f64],
    /// The natural law's gamma and its bodies (the first `10 bodies` parameters move on their
    /// pseudo-inertias, [`natural`]); `None` for Theorem 1's law and the other controllers.
    pub natural: Option<(f64, usize)>,
}

/// The adaptive state of a controller at one instant: what [`Controller::state`] returns and
/// [`Controller::restore`] takes (borrowed, no allocation; [`Snapshot`] is the owned,
/// serializable form).
#[derive(Clone, Copy, Debug)]
pub struct ControllerState<'a> {
    /// Time of the last update; `None` before the first.
    pub t: Option<f64>,
    /// K.
    pub k: &'a [f64],
    /// a_hat.
    pub a_hat: &'a [f64],
    /// dK/dt held from the last update.
    pub k_dot: &'a [f64],
    /// d a_hat/dt held from the last update.
    pub a_hat_dot: &'a [f64],
    /// The normalization held from the last update ([`Report::norm`]).
    pub norm: &'a [f64],
}

impl ControllerState<'static> {
    /// The state of a controller without adaptive state: the time alone.
    pub fn time_only(t: Option<f64>) -> Self {
        ControllerState {
            t,
            k: &[],
            a_hat: &[],
            k_dot: &[],
            a_hat_dot: &[],
            norm: &[],
        }
    }
}

/// A controller a control loop calls once per sample.
///
/// `update` is `advance` (integrate the adaptation over the period, see the module's
/// sample-period rule) followed by `evaluate` (the law at the measurement). The continuous-time
/// co-integration of the study calls `evaluate` alone, with the adaptive state set from its ODE
/// state.
pub trait Controller {
    /// The controller's name in logs and scenario files.
    fn name(&self) -> &'static str;

    /// What the commands drive.
    fn kind(&self) -> CommandKind;

    /// One sample: integrates the adaptation up to `t` and evaluates the law at `meas`.
    fn update(&mut self, t: f64, meas: &Measurement<'_>) -> Result<&Command, Fault> {
        self.advance(t)?;
        self.evaluate(t, meas)
    }

    /// Integrates the adaptive state from the last update to `t` with the held rates; `t` must
    /// be after the last update (equal is allowed and does nothing).
    fn advance(&mut self, t: f64) -> Result<(), Fault>;

    /// Evaluates the law at `(t, meas)` with the current adaptive state, and holds its rates for
    /// the next `advance`.
    fn evaluate(&mut self, t: f64, meas: &Measurement<'_>) -> Result<&Command, Fault>;

    /// The last evaluation, for logs.
    fn report(&self) -> Report<'_>;

    /// Number of continuous states (K and a_hat: NZ + P for the adaptive law, 0 otherwise).
    fn adaptive_len(&self) -> usize {
        0
    }

    /// Writes K then a_hat into `out` (length [`Controller::adaptive_len`]).
    fn read_adaptive(&self, _out: &mut [f64]) {}

    /// Sets K then a_hat from `x` (length [`Controller::adaptive_len`]).
    fn write_adaptive(&mut self, _x: &[f64]) {}

    /// Writes the held rates dK/dt then d a_hat/dt into `out`.
    fn adaptive_rates(&self, _out: &mut [f64]) {}

    /// The adaptive state (K, a_hat, their held rates, the last update's time).
    fn state(&self) -> ControllerState<'_>;

    /// Sets the adaptive state; lengths must match.
    fn restore(&mut self, state: &ControllerState<'_>) -> Result<(), Fault>;

    /// The parameter set of a_hat.
    fn params(&self) -> ParamSet {
        ParamSet::Standard
    }

    /// Forgets the time of the last update, so that the next `update` integrates nothing: call
    /// it after a restart (after [`Controller::restore`]) when the robot was stopped in between,
    /// so that the held rates are not integrated over the outage.
    fn reset_clock(&mut self);

    /// A hash of the settings the state depends on (gains, a_hat(0), robust options, limits),
    /// so that a snapshot is not restored into a controller set up differently; 0 when the
    /// controller has none.
    fn settings_hash(&self) -> u64 {
        0
    }

    /// What the adaptation is doing: `adapting`, `frozen` (anti-windup while the last command
    /// was clipped) or `fixed` (no adaptive state).
    fn mode(&self) -> &'static str {
        "fixed"
    }
}

/// FNV-1a over `f64` values, continuing from `h` (the settings hash of a controller: start from
/// [`HASH_START`]).
pub fn hash_floats(h: u64, v: &[f64]) -> u64 {
    let mut h = h;
    for x in v {
        h = hash_bytes(hash_bytes(h, &x.to_bits().to_le_bytes()), &[0xff]);
    }
    hash_bytes(h, &[0xfe])
}

/// FNV-1a over bytes, continuing from `h` (the one hash of controllers, snapshots and
/// checkpoints).
pub(crate) fn hash_bytes(h: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(h, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The FNV-1a offset basis (the start of [`hash_floats`]).
pub const HASH_START: u64 = 0xcbf2_9ce4_8422_2325;

/// What every controller's `new` checks: u within [`MAX_Z`] (z and u as the layout says), the
/// arm trajectory and Lambda one per joint, Lambda > 0, and the limits.
pub(crate) fn check_setup<A: crate::trajectory::ArmTrajectory>(
    d: crate::Dims,
    arm: &A,
    lambda: &[f64],
    limits: &Limits<'_>,
) -> Result<(), Fault> {
    arm.check().map_err(Fault::Trajectory)?;
    let arm_len = arm.len();
    if d.nu > MAX_Z {
        return Err(Fault::Dimension {
            what: "u (at most MAX_Z)",
            got: d.nu,
            need: MAX_Z,
        });
    }
    if d.layout.nz() != d.nz || d.layout.n() != d.n {
        return Err(Fault::Dimension {
            what: "z (the layout's wheels and arm joints)",
            got: d.nz,
            need: d.layout.nz(),
        });
    }
    if d.layout.nu() != d.nu || d.nu < d.nz {
        return Err(Fault::Dimension {
            what: "u (the layout's driven wheels and arm joints)",
            got: d.nu,
            need: d.layout.nu(),
        });
    }
    check_len("the arm trajectory", arm_len, d.layout.arm)?;
    check_len("Lambda", lambda.len(), d.layout.arm)?;
    adaptive::positive_gain("Lambda", lambda)?;
    limits.validate(d.n, d.nz, d.nu)
}

/// The caller's workspace holds at least `need` entries.
pub(crate) fn check_workspace(got: usize, need: usize) -> Result<(), Fault> {
    if got < need {
        return Err(Fault::Dimension {
            what: "the workspace",
            got,
            need,
        });
    }
    Ok(())
}

/// A measurement's lengths, finiteness and limits (z only where the controller reads it).
pub(crate) fn check_measurement(
    d: crate::Dims,
    t: f64,
    meas: &Measurement<'_>,
    limits: &Limits<'_>,
    uses_z: bool,
) -> Result<(), Fault> {
    check_len("q", meas.q.len(), d.n)?;
    check_finite(t, "q", meas.q)?;
    if uses_z {
        check_len("z", meas.z.len(), d.nz)?;
        check_finite(t, "z", meas.z)?;
    }
    limits.check(t, meas.q, uses_z.then_some(meas.z))
}

pub(crate) fn check_len(what: &'static str, got: usize, need: usize) -> Result<(), Fault> {
    if got == need {
        Ok(())
    } else {
        Err(Fault::Dimension { what, got, need })
    }
}

pub(crate) fn check_finite(t: f64, what: &'static str, v: &[f64]) -> Result<(), Fault> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Fault::NonFinite {
            t,
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}
