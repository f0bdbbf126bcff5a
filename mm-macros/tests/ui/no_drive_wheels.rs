// A platform without drive wheels.
mm_macros::robot_model!("tests/fixtures/errors/no_wheels.urdf");

fn main() {}
