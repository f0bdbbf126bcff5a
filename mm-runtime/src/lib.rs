//! # mm-runtime
//!
//! The runtime side of the toolkit: the [`RobotModel`] trait that generated code implements,
//! the scalar math the emitted code uses, and (with the default `std` feature) trajectories,
//! the paper's controllers and the simulator.
//!
//! Without the `std` feature the crate is `#![no_std]`: the trait, the math shims and every
//! emitted model build for an embedded target.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub mod math;
pub mod model;

pub use model::{fixed, Dims, ParamSet, PlatformGeometry, RobotModel};
pub use nalgebra;
