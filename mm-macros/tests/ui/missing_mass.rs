// An inertial without a mass.
mm_macros::robot_model!("tests/fixtures/errors/missing_mass.urdf");

fn main() {}
