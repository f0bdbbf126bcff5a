// Drive wheels of different radii.
mm_macros::robot_model!("tests/fixtures/errors/unequal_radii.urdf");

fn main() {}
