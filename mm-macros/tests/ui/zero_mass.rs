// A body of zero mass.
mm_macros::robot_model!("tests/fixtures/errors/zero_mass.urdf");

fn main() {}
