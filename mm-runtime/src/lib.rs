//! # mm-runtime
//!
//! The runtime side of the toolkit: the [`RobotModel`] trait that generated code implements,
//! the scalar math the emitted code uses, and (with the default `std` feature) desired
//! trajectories, the Lee-Lee-Teng kinematic controller, the adaptive controller of Theorem 1 with
//! the paper's two baselines, the integrators and the simulator, and its logs and plots.
//!
//! Without the `std` feature the crate is `#![no_std]`: the trait, the math shims and every
//! emitted model build for an embedded target.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

pub mod math;
pub mod model;

#[cfg(feature = "std")]
pub mod animate;
#[cfg(feature = "std")]
pub mod control;
#[cfg(feature = "std")]
pub mod figures;
#[cfg(feature = "std")]
pub mod integrate;
#[cfg(feature = "std")]
pub mod kinematic;
#[cfg(feature = "std")]
pub mod noise;
#[cfg(feature = "std")]
pub mod plot;
#[cfg(feature = "std")]
pub mod report;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod study;
#[cfg(feature = "std")]
pub mod trajectory;

pub use model::{fixed, ControlTerms, Dims, ParamSet, PlatformGeometry, RobotModel, StepTerms};
pub use nalgebra;

/// The scalars the controllers are generic over: `f64` and forward-mode dual numbers.
#[cfg(feature = "std")]
pub trait Scalar: num_dual::DualNum<Primitive = f64> + Copy {}
#[cfg(feature = "std")]
impl<T: num_dual::DualNum<Primitive = f64> + Copy> Scalar for T {}
