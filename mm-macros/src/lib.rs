//! # mm-macros
//!
//! The `robot_model!` proc macro, a thin wrapper over `mm-codegen`. This crate is being built
//! up; see the project's open issues.
#![warn(missing_docs)]
