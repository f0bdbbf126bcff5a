//! # mm-runtime
//!
//! The runtime side of the toolkit: the [`RobotModel`] trait that generated code implements,
//! the scalar math the emitted code uses, and (with the default `std` feature) desired
//! trajectories, the Lee-Lee-Teng kinematic controller, the adaptive controller of Theorem 1 with
//! the paper's two baselines, the integrators and the simulator, and its logs and plots.
//!
//! Without the `std` feature the crate is `#![no_std]` and needs no allocator: the trait, the
//! math shims, every emitted model, the trajectories, the kinematic law and the
//! [`controller`]s build for an embedded target.
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
pub mod ablation;
pub mod controller;
pub mod fault;
pub mod kinematic;
pub mod math;
pub mod model;
pub mod real;
pub mod trajectory;

#[cfg(feature = "std")]
pub mod animate;
#[cfg(feature = "std")]
pub mod control;
#[cfg(feature = "std")]
pub mod error;
#[cfg(feature = "std")]
pub mod figures;
#[cfg(feature = "std")]
pub mod gains;
#[cfg(feature = "std")]
pub mod integrate;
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

pub use model::{
    fixed, ActuatorParam, ActuatorTerm, ControlTerms, Dims, Layout, ParamSet, PlatformGeometry,
    PlatformKind, RobotModel, StepTerms, MAX_WHEELS,
};
pub use nalgebra;
pub use real::Real;
