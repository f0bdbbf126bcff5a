//! The kinematic layer every controller shares: the desired trajectories, the platform's eta_r
//! with its time derivative along the measured motion (by dual numbers), the arm's reference
//! `qdot_ref = qdot_rd - Lambda e`, and e_z. eta_r comes from Lee-Lee-Teng's law on a (2,0)
//! platform and from the holonomic pose-tracking law on a (3,0) one; a fixed base has none.

use super::linalg::mat_vec;
use crate::fault::Fault;
use crate::kinematic::{lee_lee_teng, Holonomic, LltGains, Unicycle};
use crate::real::Dual64;
use crate::trajectory::{
    arm_state_into, constraint_violation, desired_platform, ArmTrajectory, PlatformTrajectory,
};
use crate::{PlatformGeometry, PlatformKind, RobotModel, MAX_WHEELS};

/// Relative tolerance on the lateral velocity of a desired trajectory (constraint (20)).
pub const NONHOLONOMIC_TOLERANCE: f64 = 1e-6;

/// Smallest |alpha| of the kinematic law accepted (the gain bounds keep it near 1).
pub const MIN_ALPHA: f64 = 1e-3;

/// The platform's kinematic law, by drive kind.
#[derive(Clone, Copy, Debug)]
pub enum PlatformLaw {
    /// (2,0): Lee-Lee-Teng's law on the unicycle point.
    Unicycle(Unicycle),
    /// (3,0): the holonomic pose-tracking law ([`Holonomic`]), gains k0 (position) and k1
    /// (heading).
    Holonomic(Holonomic),
    /// A fixed base: no platform reference.
    Fixed,
}

/// The kinematic gains and the platform's law.
#[derive(Clone, Copy, Debug)]
pub struct KinematicLayer {
    /// The kinematic gains (all of them on a (2,0) platform; k0 and k1 on a (3,0) one).
    pub llt: LltGains,
    /// The platform's law and geometry.
    pub law: PlatformLaw,
}

impl KinematicLayer {
    /// The gains and geometry into a settings hash.
    pub(crate) fn hash(&self, h: u64) -> u64 {
        let g = &self.llt;
        let h = super::hash_floats(h, &[g.k0, g.k1, g.eps, g.gamma, g.t0, g.delta]);
        match &self.law {
            PlatformLaw::Unicycle(u) => {
                let h = super::hash_floats(h, &u.midpoint);
                let h = super::hash_floats(h, &[u.heading_offset]);
                super::hash_floats(super::hash_floats(h, &u.vw_of_eta), &u.eta_of_vw)
            }
            PlatformLaw::Holonomic(o) => {
                super::hash_floats(super::hash_floats(h, &o.point), &o.eta_of_twist)
            }
            PlatformLaw::Fixed => super::hash_floats(h, &[f64::NAN]),
        }
    }

    /// Checks the gains and derives the law from the platform geometry.
    pub fn new(llt: LltGains, platform: &PlatformGeometry) -> Result<Self, Fault> {
        llt.validate()?;
        let law = match platform.kind {
            PlatformKind::Differential => PlatformLaw::Unicycle(Unicycle::new(platform)?),
            PlatformKind::Omnidirectional => PlatformLaw::Holonomic(Holonomic::new(platform)?),
            PlatformKind::Fixed => PlatformLaw::Fixed,
        };
        Ok(KinematicLayer { llt, law })
    }
}

/// The slices the layer reads and writes (lengths: n, nz or np, the layout's arm joints).
pub(crate) struct RefParts<'a> {
    pub gbar: &'a mut [f64],
    pub qdot: &'a mut [f64],
    pub zd: &'a mut [f64],
    pub zd_dot: &'a mut [f64],
    pub e_z: &'a mut [f64],
    pub e: &'a mut [f64],
    pub qa: &'a mut [f64],
    pub qad: &'a mut [f64],
    pub qadd: &'a mut [f64],
}

impl<'a> RefParts<'a> {
    /// The layer's slices, carved next from `c`.
    pub(crate) fn carve(c: &mut super::workspace::Carver<'a>, d: crate::Dims) -> Self {
        let (n, nz, np) = (d.n, d.nz, d.layout.arm);
        RefParts {
            gbar: c.take(n * nz),
            qdot: c.take(n),
            zd: c.take(nz),
            zd_dot: c.take(nz),
            e_z: c.take(nz),
            e: c.take(np),
            qa: c.take(np),
            qad: c.take(np),
            qadd: c.take(np),
        }
    }

    /// Read-only (z_d, dz_d/dt, e_z, e) of slices carved as [`RefParts::carve`] from the start of
    /// `ws`.
    pub(crate) fn view(ws: &[f64], d: crate::Dims) -> (&[f64], &[f64], &[f64], &[f64]) {
        let (n, nz) = (d.n, d.nz);
        let o = n * nz + n;
        (
            &ws[o..o + nz],
            &ws[o + nz..o + 2 * nz],
            &ws[o + 2 * nz..o + 3 * nz],
            &ws[o + 3 * nz..o + 3 * nz + d.layout.arm],
        )
    }

    /// Their total length.
    pub(crate) const fn len(d: crate::Dims) -> usize {
        d.n * d.nz + d.n + 3 * d.nz + 4 * d.layout.arm
    }
}

/// The platform part of the layer's output.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PlatformRef {
    pub pose: [f64; 3],
    pub desired: [f64; 3],
    pub error: [f64; 3],
}

impl KinematicLayer {
    /// eta_r and d(eta_r)/dt along the motion `qdot` (the first m entries), with the platform
    /// errors.
    fn eta_r<T: PlatformTrajectory>(
        &self,
        platform: &T,
        t: f64,
        q: &[f64],
        qdot: &[f64],
    ) -> Result<([f64; MAX_WHEELS], [f64; MAX_WHEELS], PlatformRef), Fault> {
        let td = Dual64::new(t, 1.0);
        let zero = Dual64::new(0.0, 0.0);
        // The measured root pose with its rate, and the desired pose with v_d and w_d (a fixed
        // base has neither).
        let root = || core::array::from_fn(|k| Dual64::new(q[k], qdot[k]));
        let desired = || desired_platform(platform, td);
        let (pose, eta, des) = match &self.law {
            PlatformLaw::Fixed => return Ok(Default::default()),
            PlatformLaw::Unicycle(u) => {
                let pose = u.pose(root());
                let des = desired();
                let lateral = constraint_violation(platform, t);
                if libm::fabs(lateral) > NONHOLONOMIC_TOLERANCE * libm::fabs(des.v.re).max(1.0)
                    || !lateral.is_finite()
                {
                    return Err(Fault::Nonholonomic { t, lateral });
                }
                let out = lee_lee_teng(&self.llt, td, pose, &des);
                if out.alpha.re.is_nan() || libm::fabs(out.alpha.re) <= MIN_ALPHA {
                    return Err(Fault::Alpha {
                        t,
                        alpha: out.alpha.re,
                    });
                }
                let [e0, e1] = u.eta(out.v_r, out.w_r);
                (pose, [e0, e1, zero], des)
            }
            PlatformLaw::Holonomic(h) => {
                let (root, des) = (root(), desired());
                let eta = h.eta(self.llt.k0, self.llt.k1, root, &des);
                (h.pose(root), eta, des)
            }
        };
        for (index, value) in eta
            .iter()
            .map(|e| e.re)
            .chain(eta.iter().map(|e| e.eps))
            .enumerate()
        {
            if !value.is_finite() {
                return Err(Fault::NonFinite {
                    t,
                    what: "eta_r (kinematic layer)",
                    index,
                    value,
                });
            }
        }
        let r = PlatformRef {
            pose: [pose[0].re, pose[1].re, pose[2].re],
            desired: [des.x.re, des.y.re, des.theta.re],
            error: [
                des.x.re - pose[0].re,
                des.y.re - pose[1].re,
                des.theta.re - pose[2].re,
            ],
        };
        Ok((eta.map(|e| e.re), eta.map(|e| e.eps), r))
    }

    /// The reference at `(t, q, z)`: z_d, dz_d/dt, e_z and e into `w`, with Gbar(q) and
    /// qdot = Gbar z. With `z = None` (a velocity command), z is the reference itself: eta_r is
    /// evaluated along the arm's part of the motion, then along the whole motion it generates,
    /// and e_z is zero.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn reference<M: RobotModel, T: PlatformTrajectory, A: ArmTrajectory>(
        &self,
        model: &M,
        platform: &T,
        arm: &A,
        lambda: &[f64],
        t: f64,
        q: &[f64],
        z: Option<&[f64]>,
        w: &mut RefParts<'_>,
    ) -> Result<PlatformRef, Fault> {
        let (n, nz) = (w.qdot.len(), w.zd.len());
        let lay = model.dims().layout;
        let (wheels, arm_z) = (lay.wheels_z(), lay.arm_z());
        model.gbar(q, w.gbar);
        arm_state_into(arm, t, w.qa, w.qad, w.qadd);
        for (i, &qi) in lay.arm(q).iter().enumerate() {
            w.e[i] = qi - w.qa[i];
            w.zd[arm_z.start + i] = w.qad[i] - lambda[i] * w.e[i];
        }
        if z.is_none() {
            // e_z holds the trial velocity while it is built.
            w.e_z[wheels.clone()].fill(0.0);
            w.e_z[arm_z.clone()].copy_from_slice(&w.zd[arm_z.clone()]);
            mat_vec(w.gbar, n, nz, w.e_z, w.qdot);
            let (eta, _, _) = self.eta_r(platform, t, q, w.qdot)?;
            w.e_z[wheels.clone()].copy_from_slice(&eta[..lay.wheels]);
        }
        let zv: &[f64] = z.unwrap_or(w.e_z);
        mat_vec(w.gbar, n, nz, zv, w.qdot);
        let (eta, eta_dot, r) = self.eta_r(platform, t, q, w.qdot)?;
        w.zd[wheels.clone()].copy_from_slice(&eta[..lay.wheels]);
        w.zd_dot[wheels].copy_from_slice(&eta_dot[..lay.wheels]);
        for (i, &rate) in lay.arm_rates(zv).iter().enumerate() {
            let edot = rate - w.qad[i];
            w.zd_dot[arm_z.start + i] = w.qadd[i] - lambda[i] * edot;
        }
        match z {
            Some(z) => {
                for ((e, z), zd) in w.e_z.iter_mut().zip(&z[..nz]).zip(w.zd.iter()) {
                    *e = z - zd;
                }
            }
            None => w.e_z.fill(0.0),
        }
        Ok(r)
    }
}
