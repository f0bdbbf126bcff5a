// A body of negative mass.
mm_macros::robot_model!("tests/fixtures/errors/negative_mass.urdf");

fn main() {}
