//! # mm-macros
//!
//! `robot_model!` runs the generator of `mm-codegen` at compile time and expands to a model
//! type that implements `mm_runtime::RobotModel`:
//!
//! ```ignore
//! mm_macros::robot_model!("robots/rtr_2_0.urdf");                  // type Rtr20
//! mm_macros::robot_model!("robots/rtr_2_0.json", name = MyRobot);  // a JSON description
//! mm_macros::robot_model!(
//!     "robots/tiago_no_hand.urdf",
//!     name = Tiago,
//!     drive_wheels = ["wheel_right_joint", "wheel_left_joint"],
//!     params = base,
//! );
//! ```
//!
//! The path is relative to the calling crate's `CARGO_MANIFEST_DIR`, then to its ancestors (the
//! workspace root); absolute paths and paths with `..` are refused. The expansion includes the
//! description with `include_bytes!`, so cargo rebuilds the crate when the file changes. Every
//! error of the generator is a compile error on the macro argument.
#![warn(missing_docs)]

use proc_macro::TokenStream;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

struct Args {
    path: LitStr,
    options: mm_codegen::GenerateOptions,
}

impl Parse for Args {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let path: LitStr = input.parse()?;
        let mut options = mm_codegen::GenerateOptions::default();
        while !input.is_empty() {
            input.parse::<Token![,]>()?;
            if input.is_empty() {
                break;
            }
            let key: Ident = input.parse()?;
            input.parse::<Token![=]>()?;
            match key.to_string().as_str() {
                "name" => {
                    let v: Ident = input.parse()?;
                    options.type_name = Some(v.to_string());
                }
                "drive_wheels" => {
                    let content;
                    syn::bracketed!(content in input);
                    let names = content.parse_terminated(|p| p.parse::<LitStr>(), Token![,])?;
                    let names: Vec<String> = names.iter().map(|l| l.value()).collect();
                    let [r, l] = names.as_slice() else {
                        return Err(syn::Error::new(
                            key.span(),
                            "drive_wheels takes two joint names, right wheel first",
                        ));
                    };
                    options.drive_wheels = Some([r.clone(), l.clone()]);
                }
                "params" => {
                    let v: Ident = input.parse()?;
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
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!(
                        "unknown argument `{other}`: expected `name`, `drive_wheels` or `params`"
                    ),
                    ))
                }
            }
        }
        Ok(Args { path, options })
    }
}

/// Generates a mobile-manipulator model type from a URDF or JSON description. See the crate
/// documentation for the arguments.
#[proc_macro]
pub fn robot_model(input: TokenStream) -> TokenStream {
    let args = syn::parse_macro_input!(input as Args);
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let result =
        mm_codegen::resolve_description_path(std::path::Path::new(&manifest), &args.path.value())
            .and_then(|path| mm_codegen::generate_model_code(&path, &args.options));
    match result {
        Ok(code) => match code.parse::<proc_macro2::TokenStream>() {
            Ok(ts) => ts.into(),
            Err(e) => syn::Error::new(
                args.path.span(),
                format!("generated code does not parse: {e}"),
            )
            .to_compile_error()
            .into(),
        },
        Err(e) => syn::Error::new(args.path.span(), e.to_string())
            .to_compile_error()
            .into(),
    }
}
