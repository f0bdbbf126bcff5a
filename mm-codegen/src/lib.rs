//! # mm-codegen
//!
//! Turns a mobile-manipulator description (URDF, or the project's JSON format) into the
//! closed-form reduced Lagrangian dynamics of the paper's model (6)-(7):
//!
//! ```text
//! Q*(q) zdot + C*(q, z) z + D*(q) = B*(q) u,      qdot = Gbar(q) z,   z = (eta, qdot_r)
//! ```
//!
//! with the Property 2 correction C_k, the standard inertial parameters a (10 per body), the
//! regressor `Y_k(zd_dot, zd, e_z, z, q) a = Q* zd_dot + C* zd + D* - C_k e_z`, and the base
//! parameters.
//!
//! ```
//! let model = mm_codegen::load_model("../robots/rtr_2_0.urdf").unwrap();
//! assert_eq!(model.mechanism.coords.len(), 8);
//! assert!(model.property2.c_k_is_zero);
//! let eval = model.evaluator(mm_codegen::ParamSet::Standard);
//! let inputs = vec![0.1; model.layout().len()];
//! let out = eval.eval(&inputs, &model.param_values);
//! assert_eq!(out.q_star.len(), 5 * 5);
//! ```
#![warn(missing_docs)]

pub mod base_params;
pub mod description;
pub mod dynamics;
pub mod error;
pub mod eval;
pub mod expr;
pub mod json;
pub mod kinematics;
pub mod linear;
pub mod mechanism;
pub mod model;
pub mod report;
pub mod urdf;

pub use description::Description;
pub use error::{Error, Result};
pub use mechanism::Mechanism;
pub use model::{Model, ParamSet};

use std::path::Path;

/// Largest description file the loader accepts, bytes.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;

fn read(path: &Path) -> Result<String> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, &e))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(Error::Io {
            path: path.to_path_buf(),
            message: format!(
                "file is {} bytes, larger than the limit of {MAX_FILE_BYTES}",
                meta.len()
            ),
        });
    }
    std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))
}

/// Parses description text; the format follows the extension of `path` (`.json` for the JSON
/// format, anything else is URDF). Referenced files are read relative to `path`.
pub fn parse_description(text: &str, path: &Path) -> Result<Description> {
    if path.extension().is_some_and(|e| e == "json") {
        json::parse_json(text, path, &read)
    } else {
        urdf::parse_urdf(text, path)
    }
}

/// Reads a description file (`.urdf` or `.json`).
pub fn load_description(path: impl AsRef<Path>) -> Result<Description> {
    let path = path.as_ref();
    let text = read(path)?;
    parse_description(&text, path)
}

/// Reads a description and builds its validated mechanism.
pub fn load_mechanism(path: impl AsRef<Path>) -> Result<Mechanism> {
    mechanism::build(&load_description(path)?)
}

/// Reads a description and derives its model.
pub fn load_model(path: impl AsRef<Path>) -> Result<Model> {
    Ok(Model::build(load_mechanism(path)?))
}
