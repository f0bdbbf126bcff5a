//! Compile-fail tests of `robot_model!`: every user error (a faulty description from the error
//! corpus in the workspace's tests/fixtures/errors/, a malformed or refused argument) is a
//! one-line compile error spanned on the argument at fault, with the path as written, recorded
//! in its file's `.stderr`; and a pass case that compiles and runs a model. The 43 cases are
//! grouped by kind (arguments, paths, syntax, structure, inertia, wheels), one file per kind:
//! each file is one compilation, so the suite builds six crates instead of 43.
//!
//! Regenerate the `.stderr` files with `TRYBUILD=overwrite cargo test -p mm-macros --test
//! compile_fail`, then read every one.

#[test]
fn robot_model_errors_and_a_model() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
    t.pass("tests/ui-pass/*.rs");
}
