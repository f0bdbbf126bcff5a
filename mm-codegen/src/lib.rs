//! # mm-codegen
//!
//! Turns a mobile-manipulator description (URDF, or the project's JSON format) into the
//! closed-form reduced Lagrangian dynamics of the paper's model (6)-(7):
//!
//! ```text
//! Q*(q) zdot + C*(q, z) z + D*(q) = B*(q) u,      qdot = Gbar(q) z,   z = (eta, qdot_r)
//! ```
//!
//! with the Property 2 correction C_k, the standard parameters a (10 inertial per body, then
//! the optional friction and actuator terms of [`actuation`], which add F*(z) to the left-hand
//! side), the regressor `Y_k(zd_dot, zd, e_z, z, q) a = Q* zd_dot + C* zd + D* + F*(zd) - C_k e_z`,
//! and the base parameters.
//!
//! ```
//! let model = mm_codegen::load_model("../robots/rtr_2_0.urdf").unwrap();
//! assert_eq!(model.mechanism.coords.len(), 8);
//! assert!(model.property2.c_k_is_zero);
//! // The emitted forms, evaluated at run time (also a `mm_runtime::RobotModel`).
//! let eval = model.evaluator();
//! let inputs = vec![0.1; model.layout().len()];
//! let out = eval.eval(mm_codegen::ParamSet::Standard, &inputs, &model.param_values);
//! assert_eq!(out.q_star.len(), 5 * 5);
//! ```
#![warn(missing_docs)]

// The public modules are what a user of the generator needs: the description and its formats'
// errors, the mechanism, the model (its quantities and parameters), its one evaluator, the
// friction terms, the emitter and the reports. The symbolic engine (expressions, parameter-linear
// forms, tapes), the dynamics derivation, the base-parameter reduction, the strategy's forms,
// the kinematic, recursive and spatial algebra and the URDF reader are internal; the few of
// their items a user (or the `mm` CLI) needs are re-exported below.
pub mod actuation;
pub(crate) mod base_params;
pub mod description;
pub(crate) mod dynamics;
pub mod emit;
pub mod error;
pub(crate) mod eval;
pub mod evaluator;
pub(crate) mod expr;
pub(crate) mod friction;
pub(crate) mod inputs;
pub mod json;
pub mod json_write;
pub(crate) mod kinematics;
pub(crate) mod linear;
pub mod mechanism;
pub mod mjcf;
pub mod model;
pub(crate) mod params;
pub mod quantity;
pub(crate) mod recursive;
pub mod report;
pub mod sampling;
pub(crate) mod spatial;
pub(crate) mod strategy;
pub(crate) mod urdf;

pub use base_params::{pivoted_qr, BaseParams};
pub use description::{Description, PlatformKind};
pub use dynamics::GRAVITY;
pub use error::{Element, Error, Result};
pub use eval::Tape;
pub use evaluator::Evaluator;
pub use expr::{coulomb_value, OpCount};
pub use inputs::Layout;
pub use mechanism::Mechanism;
pub use model::Form;
pub use model::{Model, ParamSet};
pub use params::{origin_inertia, standard_params, PARAM_SUFFIXES};
pub use quantity::Quantity;
pub use strategy::{Choice, Strategy};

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

/// Options of [`generate_model_code`] (the arguments of `robot_model!`).
#[derive(Clone, Debug, Default)]
pub struct GenerateOptions {
    /// Name of the model type; from the robot's name when `None` (`rtr_2_0` -> `Rtr20`).
    pub type_name: Option<String>,
    /// The drive-wheel joints, overriding the detection (right wheel first on a (2,0)
    /// platform; the three or four wheels in q order on a (3,0) one, eta's first).
    pub drive_wheels: Option<Vec<String>>,
    /// The parameter set the type names as its default (`PARAM_SET`).
    pub param_set: ParamSet,
    /// Closed form, recursion, or per quantity the cheaper (the default).
    pub strategy: Strategy,
    /// The friction and actuator terms, replacing the description's (`None`: the
    /// description's, none unless its `actuators` block lists some).
    pub friction: Option<actuation::Terms>,
}

/// Resolves a description path given to `robot_model!`: relative to `manifest_dir`, then to its
/// ancestors (the workspace root). Absolute paths and paths with `..` are refused.
pub fn resolve_description_path(manifest_dir: &Path, rel: &str) -> Result<std::path::PathBuf> {
    let p = Path::new(rel);
    let refuse = |message: &str| Error::Invalid {
        path: p.to_path_buf(),
        element: Element::Field("robot_model! path".into()),
        message: message.into(),
    };
    if p.is_absolute() || rel.starts_with('/') || rel.starts_with('\\') {
        return Err(refuse(
            "absolute paths are refused; give a path relative to the crate or the workspace",
        ));
    }
    if p.components().any(|c| {
        matches!(
            c,
            std::path::Component::ParentDir | std::path::Component::Prefix(_)
        )
    }) {
        return Err(refuse(
            "paths that leave the crate (`..`) are refused; give a path relative to the crate or the workspace",
        ));
    }
    for dir in manifest_dir.ancestors() {
        let candidate = dir.join(p);
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    Err(Error::Io {
        path: p.to_path_buf(),
        message: format!(
            "file not found in {} or its parent directories",
            manifest_dir.display()
        ),
    })
}

/// A short hex digest of a file's bytes (FNV-1a, 64 bits), for generated-code headers.
pub fn content_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The files a description reads: itself and, for a JSON description, the URDF it references.
pub fn description_files(path: &Path) -> Vec<std::path::PathBuf> {
    let mut files = vec![path.to_path_buf()];
    if path.extension().is_some_and(|e| e == "json") {
        if let Some(urdf) = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("urdf").and_then(|u| u.as_str()).map(str::to_string))
        {
            files.push(path.parent().unwrap_or(Path::new(".")).join(urdf));
        }
    }
    files
}

/// Loads a description with the macro's overrides (the drive wheels, the friction terms).
fn description_with_options(path: &Path, options: &GenerateOptions) -> Result<Description> {
    let mut desc = load_description(path)?;
    if let Some(w) = &options.drive_wheels {
        desc.options.drive_wheels = Some(w.clone());
    }
    if let Some(t) = options.friction {
        desc.options.actuation.terms = t;
    }
    Ok(desc)
}

/// Loads a description with the macro's overrides and derives its model.
pub fn model_with_options(path: &Path, options: &GenerateOptions) -> Result<Model> {
    let desc = description_with_options(path, options)?;
    let model = Model::build_with(mechanism::build(&desc)?, options.strategy);
    let p2 = &model.property2;
    if !p2.holds {
        return Err(Error::Invalid {
            path: path.to_path_buf(),
            element: Element::Field("generated model".into()),
            message: format!(
                "Property 2 fails for the emitted factorization: residual {:.3e} exceeds {:.0e}",
                p2.residual, p2.tolerance
            ),
        });
    }
    Ok(model)
}

/// Loads a description with the macro's overrides and writes its mechanism as a MuJoCo model
/// ([`mjcf`]).
pub fn mjcf_with_options(
    path: &Path,
    options: &GenerateOptions,
    mjcf_options: &mjcf::MjcfOptions,
) -> Result<mjcf::Mjcf> {
    let desc = description_with_options(path, options)?;
    let mech = mechanism::build(&desc)?;
    mjcf::write(&desc, &mech, mjcf_options)
}

/// The model's code, as both `robot_model!` and `mm generate` emit it: the model type, its
/// `RobotModel` implementation and its `PARAM_SET`; and the description's hash.
fn model_code(path: &Path, options: &GenerateOptions) -> Result<(String, String)> {
    let model = model_with_options(path, options)?;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    let hash = content_hash(&bytes);
    let type_name = options
        .type_name
        .clone()
        .unwrap_or_else(|| emit::type_name_for(&model.mechanism.name));
    let opts = emit::EmitOptions {
        type_name: type_name.clone(),
        runtime: "::mm_runtime".into(),
        source: format!("`{}` (FNV-1a {hash})", path.display()),
    };
    let mut code = emit::emit(&model, &opts);
    let set = match options.param_set {
        ParamSet::Standard => "Standard",
        ParamSet::Base => "Base",
    };
    code.push_str(&format!(
        "impl {type_name} {{\n    /// The parameter set this model was generated to use by default.\n    pub const PARAM_SET: ::mm_runtime::ParamSet = ::mm_runtime::ParamSet::{set};\n}}\n"
    ));
    Ok((code, hash))
}

/// The code `robot_model!` expands to: [`generate_file`]'s items (the model type, its
/// `RobotModel` implementation, `PARAM_SET`), preceded by `include_bytes!` of the description
/// files so that cargo rebuilds on change.
pub fn generate_model_code(path: &Path, options: &GenerateOptions) -> Result<String> {
    let (model, _) = model_code(path, options)?;
    let mut code = String::new();
    for f in description_files(path) {
        if let Ok(a) = std::fs::canonicalize(&f) {
            code.push_str(&format!(
                "const _: &[u8] = include_bytes!({:?});\n",
                a.display().to_string()
            ));
        }
    }
    code.push_str(&model);
    Ok(code)
}

/// A standalone, prettyplease-formatted Rust file of a model, for users who check generated
/// models into their repository (`mm generate`): the items `robot_model!` expands to (without
/// its `include_bytes!` of the description, which ties the expansion to the file's place). The
/// header names the source description and its hash; the file needs `mm-runtime` as a
/// dependency.
pub fn generate_file(path: &Path, options: &GenerateOptions) -> Result<String> {
    let (code, hash) = model_code(path, options)?;
    let file = syn::parse_file(&code).map_err(|e| Error::Invalid {
        path: path.to_path_buf(),
        element: Element::Field("generated code".into()),
        message: format!("does not parse: {e}"),
    })?;
    let body = prettyplease::unparse(&file);
    Ok(format!(
        "// Generated by mm-codegen {} from `{}` (FNV-1a {hash}). Do not edit: regenerate with\n// `mm generate {} -o <file>`.\n\n{body}",
        env!("CARGO_PKG_VERSION"),
        path.display(),
        path.display(),
    ))
}
