//! Why a controller refused to compute a command: [`Fault`], without `std` or allocation.

use core::fmt;

/// A controller fault: the command is not computed (or is unsafe to apply) and the caller should
/// stop the robot or fall back. Every variant names what is wrong; `Display` gives one line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// A gain is outside its bounds (`index` is the entry of a per-joint or per-parameter gain).
    Gain {
        /// The gain's name (k0, k1, eps, gamma, delta, t0, Lambda, K(0), Gamma).
        name: &'static str,
        /// The entry, for a vector gain.
        index: Option<usize>,
        /// Its value.
        value: f64,
        /// The bound it breaks, in words.
        bound: &'static str,
        /// The bound's value, where it has one.
        limit: Option<f64>,
    },
    /// A vector or buffer has the wrong length.
    Dimension {
        /// What it is.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length needed.
        need: usize,
    },
    /// The platform geometry does not fit its kinematic law (the wheel rates do not span the
    /// unicycle's (v, w), or a (3,0) platform's twist).
    Platform(&'static str),
    /// A desired trajectory is invalid.
    Trajectory(&'static str),
    /// A measured, commanded or intermediate value is NaN or infinite.
    NonFinite {
        /// Time of the update.
        t: f64,
        /// What it is (q, z, u, eta_r, ...).
        what: &'static str,
        /// Its entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The update time is not after the previous one.
    Time {
        /// This update's time.
        t: f64,
        /// The previous update's time.
        previous: f64,
    },
    /// The desired platform trajectory breaks the nonholonomic constraint (20).
    Nonholonomic {
        /// Time.
        t: f64,
        /// The lateral velocity -xdot_d sin(theta_d) + ydot_d cos(theta_d).
        lateral: f64,
    },
    /// alpha of the kinematic law is near zero.
    Alpha {
        /// Time.
        t: f64,
        /// alpha.
        alpha: f64,
    },
    /// B* is singular or ill-conditioned (ratio of the largest to the smallest LU pivot).
    SingularInput {
        /// Time.
        t: f64,
        /// The pivot ratio.
        ratio: f64,
    },
    /// A measured joint position is outside its limits.
    PositionLimit {
        /// Time.
        t: f64,
        /// The entry of q.
        index: usize,
        /// The measured value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A measured velocity is above its limit.
    VelocityLimit {
        /// Time.
        t: f64,
        /// The entry of z.
        index: usize,
        /// The measured value.
        value: f64,
        /// The limit on |z_i|.
        limit: f64,
    },
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Fault::Gain {
                name,
                index,
                value,
                bound,
                limit,
            } => {
                match index {
                    Some(i) => write!(f, "{name}[{i}] = {value}: {bound}")?,
                    None => write!(f, "{name} = {value} is outside its bounds: {bound}")?,
                }
                if let Some(l) = limit {
                    write!(f, " = {l}")?;
                }
                Ok(())
            }
            Fault::Dimension { what, got, need } => {
                write!(f, "{what} has {got} entries, the model needs {need}")
            }
            Fault::Platform(m) | Fault::Trajectory(m) => f.write_str(m),
            Fault::NonFinite {
                t,
                what,
                index,
                value,
            } => write!(f, "t = {t:.6} s: {what}[{index}] = {value}"),
            Fault::Time { t, previous } => write!(
                f,
                "t = {t:.6} s: the update time is not after the previous update's {previous:.6} s"
            ),
            Fault::Nonholonomic { t, lateral } => write!(
                f,
                "t = {t:.6} s: the desired trajectory breaks the nonholonomic constraint (20): lateral velocity -xdot_d sin(theta_d) + ydot_d cos(theta_d) = {lateral}"
            ),
            Fault::Alpha { t, alpha } => write!(
                f,
                "t = {t:.6} s: alpha of the kinematic law is near zero: alpha = {alpha}"
            ),
            Fault::SingularInput { t, ratio } => write!(
                f,
                "t = {t:.6} s: B* is singular or ill-conditioned; pivot ratio = {ratio}"
            ),
            Fault::PositionLimit {
                t,
                index,
                value,
                lower,
                upper,
            } => write!(
                f,
                "t = {t:.6} s: position limit: q[{index}] = {value} is outside [{lower}, {upper}]"
            ),
            Fault::VelocityLimit {
                t,
                index,
                value,
                limit,
            } => write!(
                f,
                "t = {t:.6} s: velocity limit: |z[{index}]| = {} exceeds {limit}",
                libm::fabs(value)
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Fault {}
