//! The mobile platform: its detection from the description, its rolling constraints and the
//! geometry the kinematic controller needs. One file per drive kind.

mod differential;

pub use differential::gbar;
pub(crate) use differential::{drive_wheels, geometry};

/// The platform pose at the start of q: the planar pose of the root link's frame.
pub(crate) const POSE: [&str; 3] = ["x", "y", "theta"];

/// The units of [`POSE`].
pub(crate) const POSE_UNITS: [&str; 3] = ["m", "m", "rad"];
