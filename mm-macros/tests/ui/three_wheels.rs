// Three drive-wheel candidates.
mm_macros::robot_model!("tests/fixtures/errors/three_wheels.urdf");

fn main() {}
