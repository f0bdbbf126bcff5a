//! Compile-fail tests of `robot_model!`: every user error (a faulty description from the error
//! corpus in the workspace's tests/fixtures/errors/, a malformed or refused argument) is a
//! one-line compile error spanned on the argument at fault, with the path as written, recorded
//! in its file's `.stderr`; and a pass case that compiles and runs a model. The 43 cases are
//! grouped by kind (arguments, paths, syntax, structure, inertia, wheels), one file per kind:
//! each file is one compilation, so the suite builds six crates instead of 43.
//!
//! Regenerate the `.stderr` files with `TRYBUILD=overwrite cargo test -p mm-macros --test
//! compile_fail`, then read every one.

use std::path::PathBuf;

/// Cargo settings for trybuild's own project (`<target>/tests/trybuild/`, where it builds the
/// cases with their dependencies from scratch): nothing optimized and no debug information.
/// The cases expand `robot_model!` only for small descriptions, so an unoptimized generator is
/// quick, and unoptimized dependencies build in about half the time. Configuration files take
/// precedence over the manifest's profiles, which trybuild copies from the workspace.
const TRYBUILD_CONFIG: &str = "\
# Written by mm-macros/tests/compile_fail.rs.
[profile.dev]
opt-level = 0
debug = false
[profile.dev.build-override]
opt-level = 0
debug = false
[profile.dev.package.\"*\"]
opt-level = 0
debug = false
[profile.dev.package.mm-codegen]
opt-level = 0
debug = false
[profile.dev.package.mm-runtime]
opt-level = 0
debug = false
";

fn write_trybuild_config() {
    // The workspace's target directory: this test binary lies in <target>/debug/deps.
    let exe = std::env::current_exe().expect("the test binary's path");
    let target = exe
        .ancestors()
        .nth(3)
        .map(PathBuf::from)
        .expect("the test binary lies in <target>/<profile>/deps");
    let dir = target.join("tests").join("trybuild").join(".cargo");
    std::fs::create_dir_all(&dir).expect("create trybuild's .cargo directory");
    std::fs::write(dir.join("config.toml"), TRYBUILD_CONFIG).expect("write trybuild's config");
}

#[test]
fn robot_model_errors_and_a_model() {
    write_trybuild_config();
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/ui-pass/*.rs");
}
