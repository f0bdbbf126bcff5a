//! Computed torque with the description's parameters (the paper's exact-linearization
//! baseline): `u = B*^-1 (Q* (zd_dot - K e_z) + C* z + D* + F*(z))` (the minimum-norm
//! allocation on an over-actuated platform), so that `de_z/dt = -K e_z`.

use super::adaptive::positive_gain;
use super::allocation::scratch_len as allocation_scratch;
use super::layer::{KinematicLayer, PlatformRef, RefParts};
use super::limits::Limits;
use super::workspace::Carver;
use super::{
    check_finite, check_len, check_measurement, check_setup, check_workspace, Command, CommandKind,
    Controller, ControllerState, Measurement, Report,
};
use crate::fault::Fault;
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{Dims, ParamSet, RobotModel};

/// Settings of a [`ComputedTorque`] controller.
#[derive(Clone, Copy, Debug)]
pub struct ComputedTorqueConfig<'a> {
    /// The kinematic layer.
    pub layer: KinematicLayer,
    /// Lambda (diagonal), one per manipulator joint.
    pub lambda: &'a [f64],
    /// K (diagonal), one per entry of z: the rate of de_z/dt = -K e_z.
    pub k: &'a [f64],
    /// The standard parameters the law uses (the description's, or identified ones).
    pub a: &'a [f64],
    /// Actuator limits.
    pub limits: Limits<'a>,
}

/// Computed torque (see the module docs of [`crate::controller`]).
pub struct ComputedTorque<'a, M, T, A, S> {
    model: &'a M,
    platform: &'a T,
    arm: &'a A,
    cfg: ComputedTorqueConfig<'a>,
    dims: Dims,
    ws: S,
    t_last: Option<f64>,
    cmd: Command,
    plat: PlatformRef,
}

struct Parts<'w> {
    r: RefParts<'w>,
    accel: &'w mut [f64],
    zeros: &'w mut [f64],
    y_t_e: &'w mut [f64],
    b_star: &'w mut [f64],
    tau: &'w mut [f64],
    /// The allocation's scratch (B* B*^T's or B*'s LU, the active-set method's buffers).
    alloc: &'w mut [f64],
}

fn parts(ws: &mut [f64], d: Dims) -> Parts<'_> {
    let nz = d.nz;
    let mut c = Carver::new(ws);
    Parts {
        r: RefParts::carve(&mut c, d),
        accel: c.take(nz),
        zeros: c.take(nz),
        y_t_e: c.take(d.p),
        b_star: c.take(nz * d.nu),
        tau: c.take(nz),
        alloc: c.take(allocation_scratch(nz, d.nu)),
    }
}

impl<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> ComputedTorque<'a, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    /// Length of the workspace for a model's dimensions.
    pub const fn workspace_len(d: Dims) -> usize {
        RefParts::len(d) + 2 * d.nz + d.p + d.nz * d.nu + d.nz + allocation_scratch(d.nz, d.nu)
    }

    /// A controller on `model` following `platform` and `arm`, its scratch in `workspace` (at
    /// least [`ComputedTorque::workspace_len`] entries).
    pub fn new(
        model: &'a M,
        platform: &'a T,
        arm: &'a A,
        cfg: ComputedTorqueConfig<'a>,
        workspace: S,
    ) -> Result<Self, Fault> {
        let d = model.dims();
        check_setup(d, arm, cfg.lambda, &cfg.limits)?;
        check_len("K", cfg.k.len(), d.nz)?;
        check_len("the parameters", cfg.a.len(), d.p)?;
        positive_gain("K", cfg.k)?;
        check_finite(0.0, "the parameters", cfg.a)?;
        check_workspace(workspace.as_ref().len(), Self::workspace_len(d))?;
        Ok(ComputedTorque {
            model,
            platform,
            arm,
            cfg,
            dims: d,
            ws: workspace,
            t_last: None,
            cmd: Command::new(CommandKind::Torque, d.nu),
            plat: PlatformRef::default(),
        })
    }
}

/// The time bookkeeping of a controller without adaptive state.
pub(crate) fn advance_time(t_last: &mut Option<f64>, t: f64) -> Result<(), Fault> {
    if !t.is_finite() {
        return Err(Fault::NonFinite {
            t,
            what: "t",
            index: 0,
            value: t,
        });
    }
    if let Some(t0) = *t_last {
        if t < t0 {
            return Err(Fault::Time { t, previous: t0 });
        }
    }
    *t_last = Some(t);
    Ok(())
}

/// Restores the time of a controller without adaptive state (K and a_hat must be empty).
pub(crate) fn restore_time(t_last: &mut Option<f64>, s: &ControllerState<'_>) -> Result<(), Fault> {
    check_len("the restored K", s.k.len(), 0)?;
    check_len("the restored a_hat", s.a_hat.len(), 0)?;
    check_len("the restored dK/dt", s.k_dot.len(), 0)?;
    check_len("the restored d a_hat/dt", s.a_hat_dot.len(), 0)?;
    if let Some(t) = s.t {
        check_finite(t, "the restored time", &[t])?;
    }
    *t_last = s.t;
    Ok(())
}

impl<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> Controller
    for ComputedTorque<'_, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    fn name(&self) -> &'static str {
        "exact_linearization"
    }

    fn kind(&self) -> CommandKind {
        CommandKind::Torque
    }

    fn advance(&mut self, t: f64) -> Result<(), Fault> {
        advance_time(&mut self.t_last, t)
    }

    fn evaluate(&mut self, t: f64, meas: &Measurement<'_>) -> Result<&Command, Fault> {
        let d = self.dims;
        check_measurement(d, t, meas, &self.cfg.limits, true)?;
        let w = &mut parts(self.ws.as_mut(), d);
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
        // Q* (zd_dot - K e_z) + C* z + D* + F*(z) is Y_k(zd_dot - K e_z, z, 0, z, q) a: the product
        // form with z_d = z and e_z = 0.
        for i in 0..d.nz {
            w.accel[i] = w.r.zd_dot[i] - self.cfg.k[i] * w.r.e_z[i];
        }
        w.zeros.fill(0.0);
        self.model.control_terms(
            ParamSet::Standard,
            meas.q,
            meas.z,
            meas.z,
            w.accel,
            w.zeros,
            self.cfg.a,
            w.tau,
            w.y_t_e,
            w.b_star,
        );
        let dims = (d.nz, d.nu);
        let limits = &self.cfg.limits;
        limits.allocate(t, w.b_star, dims, w.tau, w.alloc, &mut self.cmd)?;
        Ok(&self.cmd)
    }

    fn report(&self) -> Report<'_> {
        let (z_d, z_d_dot, e_z, arm_error) = RefParts::view(self.ws.as_ref(), self.dims);
        Report {
            pose: self.plat.pose,
            desired: self.plat.desired,
            platform_error: self.plat.error,
            arm_error,
            z_d,
            z_d_dot,
            e_z,
            k: self.cfg.k,
            a_hat: self.cfg.a,
            k_dot: &[],
            a_hat_dot: &[],
            gamma: &[],
            params: ParamSet::Standard,
            norm: &[],
            natural: None,
        }
    }

    fn state(&self) -> ControllerState<'_> {
        ControllerState::time_only(self.t_last)
    }

    fn restore(&mut self, s: &ControllerState<'_>) -> Result<(), Fault> {
        restore_time(&mut self.t_last, s)
    }

    fn reset_clock(&mut self) {
        self.t_last = None;
    }

    fn settings_hash(&self) -> u64 {
        let c = &self.cfg;
        let h = super::hash_floats(super::HASH_START, c.lambda);
        let h = super::hash_floats(super::hash_floats(h, c.k), c.a);
        c.limits.hash(c.layer.hash(h))
    }
}
