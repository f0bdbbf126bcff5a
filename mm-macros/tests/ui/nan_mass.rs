// A body whose mass is NaN.
mm_macros::robot_model!("tests/fixtures/errors/nan_mass.urdf");

fn main() {}
