// Compile-fail cases: malformed or refused macro arguments.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// No path at all.
mm_macros::robot_model!();

// A first argument that is not a string literal.
mm_macros::robot_model!(42);

// An argument the macro does not know.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", foo = 1);

// An argument given twice.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", params = base, params = standard);

// A parameter set that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", params = minimal);

// An unknown strategy is refused on its value.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", strategy = fastest);

// drive_wheels with one name instead of two.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint"]);

// drive_wheels naming one joint twice.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint", "wheel_right_joint"]);

// A drive_wheels override naming a joint that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint", "no_such_joint"]);

// An unknown friction term is refused on its value.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", friction = "viscous,stiction");

fn main() {}
