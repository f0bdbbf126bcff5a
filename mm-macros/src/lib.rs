//! # mm-macros
//!
//! `robot_model!` runs the generator of `mm-codegen` at compile time and expands to a model
//! type that implements `mm_runtime::RobotModel`:
//!
//! ```text
//! mm_macros::robot_model!("robots/rtr_2_0.urdf");                  // type Rtr20
//! mm_macros::robot_model!("robots/rtr_2_0.json", name = MyRobot);  // a JSON description
//! mm_macros::robot_model!(
//!     "robots/tiago_no_hand.urdf",
//!     name = Tiago,
//!     drive_wheels = ["wheel_right_joint", "wheel_left_joint"],
//!     params = base,
//!     strategy = recursive,
//!     friction = "viscous,coulomb", // friction terms (docs/friction.md); default: the description's
//! );
//! ```
//!
//! (A proc-macro crate cannot run its own doctests; `tests/ui-pass/` compiles and runs a call
//! with every argument, and the examples of `mm-runtime` use the macro.)
//!
//! `strategy` chooses how the quantities are computed: `auto` (the default) takes, per
//! quantity, the closed form or the recursive algorithms, whichever has fewer counted
//! operations; `closed` and `recursive` force one (`mm inspect` prints both counts).
//!
//! The path is relative to the calling crate's `CARGO_MANIFEST_DIR`, then to its ancestors (the
//! workspace root); failing those (with Rust 1.88 or newer), to the directory of the source file
//! that invokes the macro and its ancestors, which covers crates that cargo builds away from
//! their sources (trybuild's test crates under the target directory). Absolute paths and paths
//! with `..` are refused. The expansion includes the description with `include_bytes!`, so cargo
//! rebuilds the crate when the file changes.
//!
//! Every error is a compile error of one line, spanned on the macro argument at fault: the path
//! for the generator's errors (the same line as `mm inspect` prints, with the path as written in
//! the macro call, never an absolute one), a drive-wheel name for errors about that wheel, the
//! argument itself for malformed arguments. The generator never makes the macro panic: a panic
//! inside it is caught and reported as a compile error too.
#![warn(missing_docs)]

use proc_macro::TokenStream;
use proc_macro2::Span;
use std::path::{Path, PathBuf};
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

/// The macro's arguments.
struct Args {
    /// The description path, as written.
    path: LitStr,
    /// The options for the generator.
    options: mm_codegen::GenerateOptions,
    /// The `drive_wheels` argument: its span and its names, for errors about them.
    wheels: Option<(Span, Vec<LitStr>)>,
}

const USAGE: &str = "robot_model!(\"robots/rtr_2_0.urdf\", name = Type, drive_wheels = [\"right\", \"left\"], params = base|standard, strategy = auto|closed|recursive, friction = \"viscous,coulomb,offset,armature\")";

impl Parse for Args {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let path: LitStr = input.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                format!("expected the path of a robot description as a string literal: {USAGE}"),
            )
        })?;
        let mut options = mm_codegen::GenerateOptions::default();
        let mut wheels = None;
        let mut seen: Vec<String> = Vec::new();
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = input.parse().map_err(|e| {
                syn::Error::new(
                    e.span(),
                    "expected an argument `name = Type`, `drive_wheels = [\"right\", \"left\"]`, `params = base|standard`, `strategy = auto|closed|recursive` or `friction = \"viscous,coulomb,offset,armature\"`",
                )
            })?;
            let key_name = key.to_string();
            input.parse::<Token![=]>()?;
            match key_name.as_str() {
                "name" => {
                    let v: Ident = input.parse().map_err(|e| {
                        syn::Error::new(
                            e.span(),
                            "`name` takes the name of the model type, such as `name = MyRobot`",
                        )
                    })?;
                    options.type_name = Some(v.to_string());
                }
                "drive_wheels" => {
                    let take_two = "`drive_wheels` takes the platform's wheel joint names: the two drive wheels of a (2,0) platform, right wheel first, such as `drive_wheels = [\"wheel_right_joint\", \"wheel_left_joint\"]`, or the three or four wheels of a (3,0) one in q order (the three of eta first)";
                    if !input.peek(syn::token::Bracket) {
                        return Err(syn::Error::new(input.span(), take_two));
                    }
                    let content;
                    let bracket = syn::bracketed!(content in input);
                    let names = content
                        .parse_terminated(|p| p.parse::<LitStr>(), Token![,])
                        .map_err(|e| syn::Error::new(e.span(), take_two))?;
                    let names: Vec<LitStr> = names.into_iter().collect();
                    if names.len() < 2 {
                        return Err(syn::Error::new(
                            bracket.span.join(),
                            format!(
                                "{take_two}; got {}",
                                if names.is_empty() { "none" } else { "one" }
                            ),
                        ));
                    }
                    options.drive_wheels = Some(names.iter().map(LitStr::value).collect());
                    wheels = Some((bracket.span.join(), names));
                }
                "params" => {
                    let v: Ident = input.parse().map_err(|e| {
                        syn::Error::new(e.span(), "`params` takes `base` or `standard`")
                    })?;
                    options.param_set = match v.to_string().as_str() {
                        "standard" => mm_codegen::ParamSet::Standard,
                        "base" => mm_codegen::ParamSet::Base,
                        other => {
                            return Err(syn::Error::new(
                                v.span(),
                                format!(
                                    "unknown parameter set `{other}`: expected `standard` or `base`"
                                ),
                            ))
                        }
                    };
                }
                "strategy" => {
                    let v: Ident = input.parse().map_err(|e| {
                        syn::Error::new(
                            e.span(),
                            "`strategy` takes `auto`, `closed` or `recursive`",
                        )
                    })?;
                    options.strategy = v.to_string().parse().map_err(|e: String| {
                        syn::Error::new(v.span(), e.replace('\'', "`"))
                    })?;
                }
                "friction" => {
                    let v: LitStr = input.parse().map_err(|e| {
                        syn::Error::new(
                            e.span(),
                            "`friction` takes a string of terms, such as `friction = \"viscous,coulomb\"` (viscous, coulomb, offset, armature, or none)",
                        )
                    })?;
                    let terms = mm_codegen::actuation::Terms::parse_list(&v.value())
                        .map_err(|e| syn::Error::new(v.span(), e.replace('\'', "`")))?;
                    options.friction = Some(terms);
                }
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!(
                        "unknown argument `{other}`: expected `name`, `drive_wheels`, `params`, `strategy` or `friction`"
                    ),
                    ))
                }
            }
            if seen.contains(&key_name) {
                return Err(syn::Error::new(
                    key.span(),
                    format!("argument `{key_name}` is given twice"),
                ));
            }
            seen.push(key_name);
        }
        Ok(Args {
            path,
            options,
            wheels,
        })
    }
}

/// Generates a mobile-manipulator model type from a URDF or JSON description. See the crate
/// documentation for the arguments.
#[proc_macro]
pub fn robot_model(input: TokenStream) -> TokenStream {
    let args = syn::parse_macro_input!(input as Args);
    let source_file = invoking_file();
    let expanded =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| expand(&args, source_file)));
    match expanded {
        Ok(Ok(tokens)) => tokens.into(),
        Ok(Err(e)) => e.to_compile_error().into(),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            syn::Error::new(
                args.path.span(),
                format!(
                    "{}: internal error of the generator (please report it): {}",
                    mm_codegen::error::esc(args.path.value()),
                    mm_codegen::error::esc(&what)
                ),
            )
            .to_compile_error()
            .into()
        }
    }
}

/// The source file that invokes the macro, absolute, where the compiler knows it.
#[cfg(mm_span_local_file)]
fn invoking_file() -> Option<PathBuf> {
    let file = proc_macro::Span::call_site().local_file()?;
    if file.is_absolute() {
        Some(file)
    } else {
        Some(std::env::current_dir().ok()?.join(file))
    }
}

/// The source file that invokes the macro: unknown before Rust 1.88.
#[cfg(not(mm_span_local_file))]
fn invoking_file() -> Option<PathBuf> {
    None
}

/// Resolves the description, runs the generator and parses its code.
fn expand(args: &Args, source_file: Option<PathBuf>) -> syn::Result<proc_macro2::TokenStream> {
    let rel = args.path.value();
    let span = args.path.span();
    let (root, path) = resolve(&rel, source_file).map_err(|e| syn::Error::new(span, e))?;
    let code = mm_codegen::generate_model_code(&path, &args.options)
        .map_err(|e| generator_error(args, &e, &root))?;
    code.parse::<proc_macro2::TokenStream>().map_err(|e| {
        syn::Error::new(
            span,
            format!(
                "{}: internal error of the generator (please report it): the generated code does not parse: {}",
                mm_codegen::error::esc(&rel),
                mm_codegen::error::esc(&e)
            ),
        )
    })
}

/// The directories a description path is resolved against, in order: the calling crate's
/// manifest directory, then that of the invoking source file (both with their ancestors).
fn bases(source_file: Option<PathBuf>) -> Vec<PathBuf> {
    let manifest = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::current_dir().ok())
        .unwrap_or_else(|| PathBuf::from("."));
    let mut bases = vec![manifest];
    if let Some(dir) = source_file.as_deref().and_then(Path::parent) {
        bases.push(dir.to_path_buf());
    }
    bases
}

/// Finds the description: the directory it was found relative to, and its path there. Errors
/// are one line naming the path as written.
fn resolve(rel: &str, source_file: Option<PathBuf>) -> Result<(PathBuf, PathBuf), String> {
    let bases = bases(source_file);
    for base in &bases {
        match mm_codegen::resolve_description_path(base, rel) {
            Ok(path) => {
                let root = base
                    .ancestors()
                    .find(|dir| dir.join(rel) == path)
                    .unwrap_or(base)
                    .to_path_buf();
                return Ok((root, path));
            }
            // Not found under this base (its message names the absolute base: not ours).
            Err(mm_codegen::Error::Io { .. }) => continue,
            // Refused (absolute, `..`): the message names the path as written.
            Err(e) => return Err(e.to_string()),
        }
    }
    let where_ = if bases.len() > 1 {
        "the crate's directory (CARGO_MANIFEST_DIR), the invoking source file's directory or their parent directories"
    } else {
        "the crate's directory (CARGO_MANIFEST_DIR) or its parent directories"
    };
    Err(mm_codegen::Error::Io {
        path: PathBuf::from(rel),
        message: format!("not found in {where_}"),
    }
    .to_string())
}

/// A generator error as a compile error: its text with the paths relative to `root` (as written
/// in the macro call), spanned on the drive-wheel name it is about, if the macro named that
/// wheel, else on the description path.
fn generator_error(args: &Args, e: &mm_codegen::Error, root: &Path) -> syn::Error {
    let mut span = args.path.span();
    if let (mm_codegen::Error::Invalid { element, .. }, Some((all, names))) = (e, &args.wheels) {
        match element {
            mm_codegen::Element::DriveWheel(wheel) => {
                if let Some(name) = names.iter().find(|n| n.value() == *wheel) {
                    span = name.span();
                }
            }
            mm_codegen::Element::DriveWheelList | mm_codegen::Element::DriveWheels(_) => {
                span = *all
            }
            _ => {}
        }
    }
    syn::Error::new(span, relative_to(&e.to_string(), root))
}

/// `text` with every path under `root` written relative to it.
fn relative_to(text: &str, root: &Path) -> String {
    if root.parent().is_none() {
        // A filesystem root (or an empty path): nothing to strip.
        return text.to_string();
    }
    let mut prefix = root.display().to_string();
    if !prefix.ends_with(std::path::MAIN_SEPARATOR) {
        prefix.push(std::path::MAIN_SEPARATOR);
    }
    text.replace(&prefix, "")
}
