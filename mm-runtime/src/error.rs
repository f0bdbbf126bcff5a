//! The simulator's typed errors: a run stops at the first fault, which says when and in which
//! quantity it happened, so that a caller can tell a diverging state from a singular input
//! matrix or a bad setting without reading the message.

/// Why a simulation (or an integration) stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A quantity took a value that is not finite: `t = 1.250000 s: zdot[3] = NaN`.
    #[error("t = {t:.6} s: {quantity} = {value}")]
    Fault {
        /// When, s.
        t: f64,
        /// Which quantity and entry, such as `state[4]`, `u[2]` or `V`.
        quantity: String,
        /// Its value.
        value: f64,
    },
    /// The state grew beyond [`crate::sim::DIVERGENCE_LIMIT`].
    #[error("t = {t:.6} s: diverged, |{quantity}| = {value:.3e} exceeds {limit:e}")]
    Diverged {
        /// When, s.
        t: f64,
        /// Which entry.
        quantity: String,
        /// Its value.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// A matrix that must be inverted is singular: `t = 0.100000 s: B* is singular`.
    #[error("t = {t:.6} s: {what} is singular")]
    Singular {
        /// When, s.
        t: f64,
        /// Which matrix.
        what: &'static str,
    },
    /// The adaptive integrator's step became too small to make progress.
    #[error("step size underflow at t = {t}")]
    StepUnderflow {
        /// When, s.
        t: f64,
    },
    /// A controller's fault, with the simulator's names for the coordinates.
    #[error("{0}")]
    Controller(String),
    /// A setting, a checkpoint or another input that does not fit.
    #[error("{0}")]
    Setup(String),
}

impl From<String> for SimError {
    fn from(s: String) -> SimError {
        SimError::Setup(s)
    }
}

impl From<&str> for SimError {
    fn from(s: &str) -> SimError {
        SimError::Setup(s.to_string())
    }
}

impl From<SimError> for String {
    fn from(e: SimError) -> String {
        e.to_string()
    }
}
