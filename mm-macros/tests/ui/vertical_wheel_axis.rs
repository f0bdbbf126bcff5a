// A wheel with a vertical axis.
mm_macros::robot_model!("tests/fixtures/errors/vertical_wheel_axis.urdf");

fn main() {}
