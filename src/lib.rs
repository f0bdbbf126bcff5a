//! The `mm` tool's library: scenarios for `mm simulate` and running them, scenarios written
//! from a description for `mm scenario init`, the compiled-in
//! paper's robot (other robots run on `mm_codegen::Evaluator`), Monte Carlo
//! sweeps for `mm sweep`, animations for `mm animate`, and parameter identification from
//! measured data for `mm identify`.
#![warn(missing_docs)]

pub mod animate;
pub mod compiled;
pub mod consistent;
pub mod error;
pub mod excite;
pub mod identify;
pub mod initial_estimate;
pub mod scenario;
pub mod scenario_init;
pub mod simulate;
pub mod sweep;

pub use error::{Error, Result};
