//! Actuator limits: torque saturation with anti-windup, and faults for position and velocity
//! limits.

use super::{Allocation, Command};
use crate::fault::Fault;
use crate::RobotModel;

/// What the adaptation does while a command is saturated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AntiWindup {
    /// dK/dt = 0 and d a_hat/dt = 0 while any entry is clipped (no allocation within the effort
    /// limits gives the law's tau, [`super::Allocation::Clipped`]). While saturated, the plant does
    /// not receive the law's torque, so e_z no longer measures the parameter error the law's
    /// rates assume: integrating them would wind K up without bound and drive a_hat by a torque
    /// the robot never applied. Freezing keeps both where they were when the clip began, and
    /// adaptation resumes with the law's own rates when the command is back inside its limits.
    #[default]
    Freeze,
    /// No anti-windup: the law's rates are integrated as if nothing were clipped.
    Off,
}

/// The limits a controller enforces. Empty slices mean no limit of that kind.
#[derive(Clone, Copy, Debug, Default)]
pub struct Limits<'a> {
    /// `|u_j| <= effort[j]` (N m or N), one per entry of u; infinite for none.
    pub effort: &'a [f64],
    /// `|z_i| <= velocity[i]`, one per entry of z: a larger measured rate is a fault.
    pub velocity: &'a [f64],
    /// lower <= q_i <= upper, one per entry of q: a measurement outside is a fault.
    pub position: &'a [[f64; 2]],
    /// The adaptation while saturated.
    pub anti_windup: AntiWindup,
}

impl<'a> Limits<'a> {
    /// No limits.
    pub fn none() -> Limits<'static> {
        Limits::default()
    }

    /// Every limit the model's description gives (`<limit effort velocity lower upper>` of the
    /// URDF, the JSON format's `effort`, `velocity` and `limits`), with frozen adaptation while
    /// saturated.
    pub fn of_model<M: RobotModel>(model: &'a M) -> Limits<'a> {
        Limits {
            effort: model.effort_limits(),
            velocity: model.velocity_limits(),
            position: model.position_limits(),
            anti_windup: AntiWindup::Freeze,
        }
    }

    /// The limits into a settings hash.
    pub(crate) fn hash(&self, h: u64) -> u64 {
        let mut h = super::hash_floats(h, self.effort);
        h = super::hash_floats(h, self.velocity);
        for p in self.position {
            h = super::hash_floats(h, p);
        }
        super::hash_floats(
            h,
            &[f64::from(u8::from(self.anti_windup == AntiWindup::Freeze))],
        )
    }

    /// Checks the slices' lengths and values.
    pub(crate) fn validate(&self, n: usize, nz: usize, nu: usize) -> Result<(), Fault> {
        for (what, v, len) in [
            ("effort limits", self.effort, nu),
            ("velocity limits", self.velocity, nz),
        ] {
            if !v.is_empty() {
                super::check_len(what, v.len(), len)?;
                if let Some(index) = v.iter().position(|x| x.is_nan() || *x <= 0.0) {
                    return Err(Fault::Gain {
                        name: what,
                        index: Some(index),
                        value: v[index],
                        bound: "must be > 0 (infinite for none)",
                        limit: None,
                    });
                }
            }
        }
        if !self.position.is_empty() {
            super::check_len("position limits", self.position.len(), n)?;
            if let Some(index) = self
                .position
                .iter()
                .position(|[lo, hi]| lo.is_nan() || hi.is_nan() || lo > hi)
            {
                return Err(Fault::Gain {
                    name: "position limits",
                    index: Some(index),
                    value: self.position[index][0],
                    bound: "lower must not exceed upper",
                    limit: Some(self.position[index][1]),
                });
            }
        }
        Ok(())
    }

    /// Faults for a measurement outside the position or velocity limits.
    pub(crate) fn check(&self, t: f64, q: &[f64], z: Option<&[f64]>) -> Result<(), Fault> {
        for (index, (&value, &[lower, upper])) in q.iter().zip(self.position).enumerate() {
            if value < lower || value > upper {
                return Err(Fault::PositionLimit {
                    t,
                    index,
                    value,
                    lower,
                    upper,
                });
            }
        }
        if let Some(z) = z {
            for (index, (&value, &limit)) in z.iter().zip(self.velocity).enumerate() {
                if libm::fabs(value) > limit {
                    return Err(Fault::VelocityLimit {
                        t,
                        index,
                        value,
                        limit,
                    });
                }
            }
        }
        Ok(())
    }

    /// The command u for the reduced torque tau (NZ; overwritten) within the effort limits
    /// ([`super::allocation`]: `B*^-1 tau`, the minimum-norm allocation, or the smallest u
    /// within the limits that still gives tau), into `cmd` with its [`Allocation`] and the
    /// clipped entries marked; returns whether any was clipped (no u within the limits gives
    /// tau).
    pub(crate) fn allocate(
        &self,
        t: f64,
        b_star: &[f64],
        dims: (usize, usize),
        tau: &mut [f64],
        scratch: &mut [f64],
        cmd: &mut Command,
    ) -> Result<bool, Fault> {
        let u = cmd.values_mut();
        let how = super::allocation::allocate(t, b_star, dims, tau, self.effort, u, scratch)?;
        let mut mask = 0u64;
        if how == Allocation::Clipped {
            for (i, (u, &lim)) in cmd.values().iter().zip(self.effort).enumerate() {
                if libm::fabs(*u) >= lim {
                    mask |= 1 << i;
                }
            }
        }
        cmd.set_saturated(mask);
        cmd.set_allocation(how);
        Ok(mask != 0)
    }
}
