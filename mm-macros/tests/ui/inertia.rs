// Compile-fail cases: invalid masses and inertias.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// An inertial without a mass.
mm_macros::robot_model!("tests/fixtures/errors/missing_mass.urdf");

// A body whose mass is NaN.
mm_macros::robot_model!("tests/fixtures/errors/nan_mass.urdf");

// A body of negative mass.
mm_macros::robot_model!("tests/fixtures/errors/negative_mass.urdf");

// A body of zero mass.
mm_macros::robot_model!("tests/fixtures/errors/zero_mass.urdf");

// A body of infinite mass.
mm_macros::robot_model!("tests/fixtures/errors/infinite_mass.urdf");

// An infinite inertia.
mm_macros::robot_model!("tests/fixtures/errors/infinite_inertia.urdf");

// An inertia tensor with a negative principal moment.
mm_macros::robot_model!("tests/fixtures/errors/inertia_not_positive_definite.urdf");

// An inertia tensor that breaks the triangle inequality.
mm_macros::robot_model!("tests/fixtures/errors/inertia_triangle.urdf");

// A moving body without an inertial.
mm_macros::robot_model!("tests/fixtures/errors/massless_moving_body.urdf");

// A negative mass in a JSON description.
mm_macros::robot_model!("tests/fixtures/errors/json_negative_mass.json");

fn main() {}
