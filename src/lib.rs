//! The `mm` tool's library: scenarios for `mm simulate` and a run-time evaluated model for
//! robots that are not compiled in.
#![warn(missing_docs)]

pub mod evaluated;
pub mod scenario;
