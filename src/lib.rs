//! The `mm` tool's library: scenarios for `mm simulate` and running them, the compiled-in
//! paper's robot and a run-time evaluated model for robots that are not compiled in, Monte Carlo sweeps for `mm sweep`, and animations for `mm animate`.
#![warn(missing_docs)]

pub mod animate;
pub mod compiled;
pub mod evaluated;
pub mod scenario;
pub mod simulate;
pub mod sweep;
