// Compile-fail cases: platforms whose drive wheels cannot be found or used.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// A platform without drive wheels.
mm_macros::robot_model!("tests/fixtures/errors/no_wheels.urdf");

// A platform with one drive wheel.
mm_macros::robot_model!("tests/fixtures/errors/one_wheel.urdf");

// Three drive-wheel candidates.
mm_macros::robot_model!("tests/fixtures/errors/three_wheels.urdf");

// Drive wheels of different radii.
mm_macros::robot_model!("tests/fixtures/errors/unequal_radii.urdf");

// A wheel with a vertical axis.
mm_macros::robot_model!("tests/fixtures/errors/vertical_wheel_axis.urdf");

// A wheel without a radius (no collision cylinder).
mm_macros::robot_model!("tests/fixtures/errors/wheel_without_cylinder.urdf");

// Two wheels whose axes are not collinear.
mm_macros::robot_model!("tests/fixtures/errors/wheels_not_coaxial.urdf");

fn main() {}
