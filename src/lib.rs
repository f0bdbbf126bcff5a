//! The `mm` tool's library: scenarios for `mm simulate`, a run-time evaluated model for robots
//! that are not compiled in, Monte Carlo sweeps for `mm sweep`, and animations for `mm animate`.
#![warn(missing_docs)]

pub mod animate;
pub mod evaluated;
pub mod scenario;
pub mod sweep;
