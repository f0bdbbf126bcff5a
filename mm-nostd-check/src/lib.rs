//! # mm-nostd-check
//!
//! The emitted models and the [`RobotModel`] trait in a `#![no_std]` crate: what an embedded
//! motor controller would run. The crate depends on `mm-runtime` without its default `std`
//! feature and expands `robot_model!` for the paper's robot (`rtr_2_0`) and for a public
//! 15-coordinate robot with a 7-DoF arm (`tiago_no_hand`). Its functions compute one
//! computed-torque (adaptive control) step,
//!
//! ```text
//! tau = Y_k(zd_dot, zd, e_z, z, q) a - K_d e_z,      B*(q) u = tau,      e_z = z - zd,
//! ```
//!
//! with fixed-size arrays on the stack: no std, no allocator, no heap.
//!
//! It also runs the adaptive law of Theorem 1 as a robot's controller would: an
//! [`mm_runtime::controller::Adaptive`] over the emitted rtr_2_0 model, with its workspace a
//! fixed-size array on the stack ([`rtr_2_0_adaptive`]), exported to C as
//! `mm_rtr_2_0_adaptive` in the bare-metal build. `tests/no_std.rs` links that staticlib into a
//! C program and runs it.
//!
//! `tests/no_std.rs` proves that nothing in this crate's dependency graph links `std` (or
//! `alloc`): it checks the resolved features with `cargo tree` and builds the crate as a
//! `panic = "abort"` staticlib with its own `#[panic_handler]` (`--cfg mm_bare_metal`), which
//! compiles only when `std` is absent from the whole graph.
#![no_std]
#![warn(missing_docs)]

pub use mm_runtime::{Dims, ParamSet, RobotModel};

use mm_runtime::controller::{
    Adaptive, AdaptiveConfig, Controller, KinematicLayer, Limits, Measurement, RobustOptions,
    SampledStep,
};
use mm_runtime::fault::Fault;
use mm_runtime::kinematic::LltGains;
use mm_runtime::nalgebra::SMatrix;
use mm_runtime::trajectory::{Circle, ConstantArm};

mm_macros::robot_model!("robots/rtr_2_0.urdf", name = Rtr20);
// TIAGo is left out of the bare-metal build: that build proves the dependency graph free of std,
// which does not depend on the model, and the robot's emitted code would only make it slower.
#[cfg(not(mm_bare_metal))]
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);

/// Why a control step gave no torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepError {
    /// B*(q) is singular at this configuration.
    SingularInput,
    /// A scratch or output buffer is shorter than the model needs.
    BufferTooShort,
}

/// One computed-torque step for a model type emitted by `robot_model!`, over its fixed-size
/// `*_into` functions: `tau = Y_k_base a_base - kd e_z`, then `u` solves `B*(q) u = tau` (LU with
/// partial pivoting on a statically sized matrix).
macro_rules! control_step {
    ($(#[$doc:meta])* $fn_name:ident, $ty:ident) => {
        $(#[$doc])*
        #[allow(clippy::too_many_arguments)]
        pub fn $fn_name(
            q: &[f64; $ty::N],
            z: &[f64; $ty::NZ],
            zd: &[f64; $ty::NZ],
            zd_dot: &[f64; $ty::NZ],
            a_base: &[f64; $ty::P_BASE],
            kd: f64,
            u: &mut [f64; $ty::NZ],
        ) -> Result<(), StepError> {
            const NZ: usize = $ty::NZ;
            let mut e_z = [0.0_f64; NZ];
            for i in 0..NZ {
                e_z[i] = z[i] - zd[i];
            }
            let mut y = [0.0_f64; $ty::NZ * $ty::P_BASE];
            $ty::y_k_base_into(zd_dot, zd, &e_z, z, q, &mut y);
            let mut tau = [0.0_f64; NZ];
            for (i, row) in y.chunks_exact($ty::P_BASE).enumerate() {
                let ya: f64 = row.iter().zip(a_base).map(|(yi, ai)| yi * ai).sum();
                tau[i] = ya - kd * e_z[i];
            }
            let mut b = [0.0_f64; NZ * NZ];
            $ty::b_star_into(q, &mut b);
            let b = SMatrix::<f64, NZ, NZ>::from_row_slice(&b);
            let tau = SMatrix::<f64, NZ, 1>::from_column_slice(&tau);
            let sol = b.lu().solve(&tau).ok_or(StepError::SingularInput)?;
            u.copy_from_slice(sol.as_slice());
            Ok(())
        }
    };
}

control_step!(
    /// One computed-torque step of `rtr_2_0` (the paper's robot): wheel and joint torques `u`
    /// from the state (`q`, `z`), the desired `zd`, `zd_dot`, the base-parameter estimate and the
    /// damping gain `kd`.
    ///
    /// # Errors
    /// [`StepError::SingularInput`] when B*(q) is singular.
    rtr_2_0_step,
    Rtr20
);

#[cfg(not(mm_bare_metal))]
control_step!(
    /// One computed-torque step of TIAGo without its hand (15 coordinates, 7-DoF arm): wheel and
    /// joint torques `u` from the state (`q`, `z`), the desired `zd`, `zd_dot`, the
    /// base-parameter estimate and the damping gain `kd`.
    ///
    /// # Errors
    /// [`StepError::SingularInput`] when B*(q) is singular.
    tiago_step,
    Tiago
);

/// The same step through the [`RobotModel`] trait (`&dyn`-compatible, slices in and out), for a
/// controller that holds its model behind the trait: the caller lends the scratch memory (a
/// `static` buffer on a microcontroller), so nothing is allocated.
///
/// `scratch` needs `nz * p_base` entries; `u` needs `nz`. Returns `tau = Y_k_base a_base - kd
/// e_z` in `u` (the generalized forces; map them through B*(q) as [`rtr_2_0_step`] does).
///
/// # Errors
/// [`StepError::BufferTooShort`] when a slice is shorter than the model's dimensions.
#[allow(clippy::too_many_arguments)]
pub fn regressor_force(
    model: &dyn RobotModel,
    q: &[f64],
    z: &[f64],
    zd: &[f64],
    zd_dot: &[f64],
    a_base: &[f64],
    kd: f64,
    e_z: &mut [f64],
    scratch: &mut [f64],
    u: &mut [f64],
) -> Result<(), StepError> {
    let d = model.dims();
    let (nz, pb) = (d.nz, d.p_base);
    if q.len() < d.n
        || z.len() < nz
        || zd.len() < nz
        || zd_dot.len() < nz
        || a_base.len() < pb
        || e_z.len() < nz
        || scratch.len() < nz * pb
        || u.len() < nz
    {
        return Err(StepError::BufferTooShort);
    }
    for i in 0..nz {
        e_z[i] = z[i] - zd[i];
    }
    model.y_k(
        ParamSet::Base,
        zd_dot,
        zd,
        e_z,
        z,
        q,
        &mut scratch[..nz * pb],
    );
    for i in 0..nz {
        let row = &scratch[i * pb..(i + 1) * pb];
        let ya: f64 = row.iter().zip(a_base).map(|(yi, ai)| yi * ai).sum();
        u[i] = ya - kd * e_z[i];
    }
    Ok(())
}

/// The adaptive controller of [`rtr_2_0_adaptive`]: the emitted model, the paper's circle and
/// arm posture, the workspace an array.
type Rtr20Adaptive<'a> =
    Adaptive<'a, Rtr20, Circle, ConstantArm<[f64; 3]>, [f64; RTR_2_0_WORKSPACE]>;

/// Length of the rtr_2_0 adaptive controller's workspace (base parameters), known at compile
/// time.
pub const RTR_2_0_WORKSPACE: usize =
    Adaptive::<Rtr20, Circle, ConstantArm<[f64; 3]>, [f64; 0]>::workspace_len(
        Dims {
            n: Rtr20::N,
            nz: Rtr20::NZ,
            nu: Rtr20::NU,
            p: Rtr20::P,
            p_base: Rtr20::P_BASE,
            layout: mm_runtime::Layout::differential(Rtr20::NZ - 2),
        },
        ParamSet::Base,
    );

/// The adaptive law of Theorem 1 on rtr_2_0 with the paper's study settings (the circle of
/// radius 10 m at 1 rad/s, the arm at (pi/2, 1, pi/2), Lambda = 2, K(0) = (300, 300, 20, 20,
/// 20), Gamma = 1, a_hat(0) = 0.6 a in the base parameters, the description's actuator
/// limits), run over the samples `t[i]`, `q[i]`, `z[i]`: `u[i]` is the command of sample i.
/// The controller and its workspace live on the stack: no heap.
///
/// # Errors
/// The first sample's [`Fault`] (the earlier samples' commands are written).
pub fn rtr_2_0_adaptive(
    t: &[f64],
    q: &[[f64; Rtr20::N]],
    z: &[[f64; Rtr20::NZ]],
    u: &mut [[f64; Rtr20::NZ]],
) -> Result<(), Fault> {
    let n = t.len().min(q.len()).min(z.len()).min(u.len());
    let circle = Circle {
        radius: 10.0,
        rate: 1.0,
    };
    let half_pi = core::f64::consts::FRAC_PI_2;
    let arm = ConstantArm([half_pi, 1.0, half_pi]);
    let mut a_hat0 = Rtr20::BASE_PARAM_VALUES;
    for a in &mut a_hat0 {
        *a *= 0.6;
    }
    let cfg = AdaptiveConfig {
        layer: KinematicLayer::new(LltGains::default(), &Rtr20.platform())?,
        lambda: &[2.0; 3],
        k0: &[300.0, 300.0, 20.0, 20.0, 20.0],
        gamma: &[1.0; Rtr20::P_BASE],
        a_hat0: &a_hat0,
        params: ParamSet::Base,
        robust: RobustOptions::default(),
        limits: Limits::of_model(&Rtr20),
        adapt: true,
        step: SampledStep::Normalized,
        natural: None,
    };
    let mut ctl: Rtr20Adaptive<'_> =
        Adaptive::new(&Rtr20, &circle, &arm, cfg, [0.0; RTR_2_0_WORKSPACE])?;
    for i in 0..n {
        let cmd = ctl.update(t[i], &Measurement { q: &q[i], z: &z[i] })?;
        u[i].copy_from_slice(cmd.values());
    }
    Ok(())
}

/// A [`core::fmt::Write`] into a byte buffer that truncates (a fault's message for C).
pub struct ByteWriter<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl<'a> ByteWriter<'a> {
    /// A writer into `buf`, empty.
    pub fn new(buf: &'a mut [u8]) -> Self {
        ByteWriter { buf, len: 0 }
    }
    /// The bytes written.
    pub fn written(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

impl core::fmt::Write for ByteWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len() - self.len;
        let k = s.len().min(room);
        self.buf[self.len..self.len + k].copy_from_slice(&s.as_bytes()[..k]);
        self.len += k;
        Ok(())
    }
}

/// The bare-metal build of `tests/no_std.rs`: a `#[panic_handler]`, which is a duplicate lang
/// item (a compile error) as soon as any crate in the graph links `std`.
#[cfg(mm_bare_metal)]
mod bare_metal {
    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
        loop {}
    }

    /// An exported entry point, so the staticlib keeps the step's code: what a motor
    /// controller's C firmware would call every control period.
    ///
    /// # Safety
    /// The pointers must be valid for the model's dimensions (`u` for writing).
    #[no_mangle]
    pub unsafe extern "C" fn mm_rtr_2_0_step(
        q: *const f64,
        z: *const f64,
        zd: *const f64,
        zd_dot: *const f64,
        a_base: *const f64,
        kd: f64,
        u: *mut f64,
    ) -> i32 {
        use crate::Rtr20 as M;
        let r = super::rtr_2_0_step(
            &*(q as *const [f64; M::N]),
            &*(z as *const [f64; M::NZ]),
            &*(zd as *const [f64; M::NZ]),
            &*(zd_dot as *const [f64; M::NZ]),
            &*(a_base as *const [f64; M::P_BASE]),
            kd,
            &mut *(u as *mut [f64; M::NZ]),
        );
        match r {
            Ok(()) => 0,
            Err(_) => -1,
        }
    }

    /// [`super::rtr_2_0_adaptive`] for C: `n` samples, `t` (n), `q` (n x N, row-major), `z`
    /// (n x NZ), the commands into `u` (n x NZ). Returns 0, or -1 with the fault's one-line
    /// message in `msg` (NUL-terminated, truncated to `msg_len`).
    ///
    /// # Safety
    /// The pointers must be valid for the sizes above (`u` and `msg` for writing).
    #[no_mangle]
    pub unsafe extern "C" fn mm_rtr_2_0_adaptive(
        n: usize,
        t: *const f64,
        q: *const f64,
        z: *const f64,
        u: *mut f64,
        msg: *mut u8,
        msg_len: usize,
    ) -> i32 {
        use crate::Rtr20 as M;
        use core::slice::{from_raw_parts, from_raw_parts_mut};
        let t = from_raw_parts(t, n);
        let q = from_raw_parts(q as *const [f64; M::N], n);
        let z = from_raw_parts(z as *const [f64; M::NZ], n);
        let u = from_raw_parts_mut(u as *mut [f64; M::NZ], n);
        match super::rtr_2_0_adaptive(t, q, z, u) {
            Ok(()) => 0,
            Err(fault) => {
                if msg_len > 0 {
                    let buf = from_raw_parts_mut(msg, msg_len);
                    let end = {
                        let mut w = super::ByteWriter::new(&mut buf[..msg_len - 1]);
                        let _ = core::fmt::write(&mut w, format_args!("{fault}"));
                        w.written().len()
                    };
                    buf[end] = 0;
                }
                -1
            }
        }
    }
}
