//! `mm generate`'s file ([`mm_codegen::generate_file`]) holds exactly the items `robot_model!`
//! expands to ([`mm_codegen::generate_model_code`]), but for the expansion's `include_bytes!` of
//! the description (which ties it to the file's place): both parsed and printed the same way,
//! on every kind of platform and on TIAGo. (`tests/integration/user_crate.rs` in the workspace
//! root compiles both in a user's crate and compares their values.)

use mm_codegen::{generate_file, generate_model_code, GenerateOptions};
use std::path::Path;

/// The items of `code`, without `const _: &[u8] = include_bytes!(...)`, printed.
fn items(code: &str) -> String {
    let mut file = syn::parse_file(code).expect("the code parses");
    file.items.retain(|item| match item {
        syn::Item::Const(c) => !quote_of(&c.expr).starts_with("include_bytes"),
        _ => true,
    });
    prettyplease::unparse(&file)
}

fn quote_of(e: &syn::Expr) -> String {
    match e {
        syn::Expr::Macro(m) => m
            .mac
            .path
            .segments
            .last()
            .map(|s| s.ident.to_string())
            .unwrap_or_default(),
        _ => String::new(),
    }
}

#[test]
fn the_generated_file_is_the_macro_expansion() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for robot in [
        "robots/rtr_2_0.urdf",
        "robots/omni_3_0.json",
        "robots/mecanum_4_0.json",
        "robots/rtr_parked.json",
        "robots/rtr_2_0_friction.json",
        "robots/tiago_no_hand.urdf",
    ] {
        let path = root.join(robot);
        let opts = GenerateOptions::default();
        let file = generate_file(&path, &opts).unwrap();
        let expansion = generate_model_code(&path, &opts).unwrap();
        assert!(expansion.contains("include_bytes!"), "{robot}");
        assert_eq!(items(&file), items(&expansion), "{robot}");
        assert!(file.contains("pub const PARAM_SET"), "{robot}");
    }
}
