//! The kinematic controller alone: Lee-Lee-Teng's eta_r for the drive wheels and
//! `qdot_ref = qdot_rd - Lambda e` for the joints, returned as a velocity command z_cmd for
//! robots whose wheels and joints take velocity commands (the paper's baseline c, where the
//! platform follows eta_r exactly). On an over-actuated platform the command holds the rate of
//! every actuated joint, `B*^T z_cmd` (the fourth wheel of a mecanum base included).

use super::computed_torque::{advance_time, restore_time};
use super::layer::{KinematicLayer, PlatformRef, RefParts};
use super::limits::Limits;
use super::workspace::Carver;
use super::{
    check_measurement, check_setup, check_workspace, Command, CommandKind, Controller,
    ControllerState, Measurement, Report,
};
use crate::fault::Fault;
use crate::trajectory::{ArmTrajectory, PlatformTrajectory};
use crate::{Dims, ParamSet, RobotModel};

/// Settings of a [`KinematicOnly`] controller.
#[derive(Clone, Copy, Debug)]
pub struct KinematicOnlyConfig<'a> {
    /// The kinematic layer.
    pub layer: KinematicLayer,
    /// Lambda (diagonal), one per manipulator joint.
    pub lambda: &'a [f64],
    /// Limits: a command above `velocity` is clipped to it (the `effort` limits do not apply to
    /// a velocity command); positions outside `position` are a fault.
    pub limits: Limits<'a>,
}

/// The kinematic controller (see the module docs of [`crate::controller`]).
pub struct KinematicOnly<'a, M, T, A, S> {
    model: &'a M,
    platform: &'a T,
    arm: &'a A,
    cfg: KinematicOnlyConfig<'a>,
    dims: Dims,
    ws: S,
    t_last: Option<f64>,
    cmd: Command,
    plat: PlatformRef,
}

/// Clips each entry to its velocity limit; returns the mask of the clipped entries.
fn clip(values: &mut [f64], limits: &[f64]) -> u64 {
    let mut mask = 0u64;
    for (i, (v, &lim)) in values.iter_mut().zip(limits).enumerate() {
        if libm::fabs(*v) > lim {
            *v = v.clamp(-lim, lim);
            mask |= 1 << i;
        }
    }
    mask
}

fn parts(ws: &mut [f64], d: Dims) -> RefParts<'_> {
    RefParts::carve(&mut Carver::new(ws), d)
}

impl<'a, M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> KinematicOnly<'a, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    /// Length of the workspace for a model's dimensions.
    pub const fn workspace_len(d: Dims) -> usize {
        RefParts::len(d) + if d.nu > d.nz { d.nz * d.nu + d.nz } else { 0 }
    }

    /// A controller on `model` following `platform` and `arm`, its scratch in `workspace` (at
    /// least [`KinematicOnly::workspace_len`] entries).
    pub fn new(
        model: &'a M,
        platform: &'a T,
        arm: &'a A,
        cfg: KinematicOnlyConfig<'a>,
        workspace: S,
    ) -> Result<Self, Fault> {
        let d = model.dims();
        check_setup(d, arm, cfg.lambda, &cfg.limits)?;
        check_workspace(workspace.as_ref().len(), Self::workspace_len(d))?;
        Ok(KinematicOnly {
            model,
            platform,
            arm,
            cfg,
            dims: d,
            ws: workspace,
            t_last: None,
            cmd: Command::new(CommandKind::Velocity, d.nu),
            plat: PlatformRef::default(),
        })
    }
}

impl<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory, S> Controller
    for KinematicOnly<'_, M, T, A, S>
where
    S: AsRef<[f64]> + AsMut<[f64]>,
{
    fn name(&self) -> &'static str {
        "kinematic"
    }

    fn kind(&self) -> CommandKind {
        CommandKind::Velocity
    }

    fn advance(&mut self, t: f64) -> Result<(), Fault> {
        advance_time(&mut self.t_last, t)
    }

    fn evaluate(&mut self, t: f64, meas: &Measurement<'_>) -> Result<&Command, Fault> {
        let d = self.dims;
        check_measurement(d, t, meas, &self.cfg.limits, false)?;
        let (refs, rest) = self.ws.as_mut().split_at_mut(RefParts::len(d));
        let mut w = parts(refs, d);
        self.plat = self.cfg.layer.reference(
            self.model,
            self.platform,
            self.arm,
            self.cfg.lambda,
            t,
            meas.q,
            None,
            &mut w,
        )?;
        let mut mask;
        if d.nu > d.nz {
            let (b_star, z_cmd) = rest.split_at_mut(d.nz * d.nu);
            let z_cmd = &mut z_cmd[..d.nz];
            z_cmd.copy_from_slice(w.zd);
            let clipped = clip(z_cmd, self.cfg.limits.velocity);
            // The rate of every actuated joint: (B*^T z_cmd)_j; the clipped entries of z move
            // to their joints' entries of u.
            self.model.b_star(meas.q, b_star);
            for (j, c) in self.cmd.values_mut().iter_mut().enumerate() {
                *c = (0..d.nz).map(|r| b_star[r * d.nu + j] * z_cmd[r]).sum();
            }
            mask = 0;
            for i in (0..d.nz).filter(|i| clipped & (1 << i) != 0) {
                mask |= 1 << d.layout.u_of_z(i);
            }
        } else {
            self.cmd.values_mut().copy_from_slice(w.zd);
            mask = clip(self.cmd.values_mut(), self.cfg.limits.velocity);
        }
        self.cmd.set_saturated(mask);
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
            k: &[],
            a_hat: &[],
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
        c.limits.hash(
            c.layer
                .hash(super::hash_floats(super::HASH_START, c.lambda)),
        )
    }
}
