// A body of infinite mass.
mm_macros::robot_model!("tests/fixtures/errors/infinite_mass.urdf");

fn main() {}
