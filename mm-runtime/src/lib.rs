//! # mm-runtime
//!
//! The runtime side of the toolkit: the model trait that generated code implements, desired
//! trajectories, the kinematic and adaptive controllers and the simulator. This crate is being
//! built up; see the project's open issues.
#![warn(missing_docs)]
