//! The `mm` tool's library: scenarios for `mm simulate` and a run-time evaluated model for
//! robots that are not compiled in, and Monte Carlo sweeps for `mm sweep`.
#![warn(missing_docs)]

pub mod evaluated;
pub mod scenario;
pub mod sweep;
