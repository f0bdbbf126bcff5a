// Compile-fail cases: description paths that are refused or not found.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// An absolute path (refused).
mm_macros::robot_model!("/etc/passwd");

// A path that leaves the crate with .. (refused).
mm_macros::robot_model!("../../etc/passwd");

// A description file that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/no_such_file.urdf");

// A JSON description that references a URDF that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/json_missing_urdf.json");

fn main() {}
