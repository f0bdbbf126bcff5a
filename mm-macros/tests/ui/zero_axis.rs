// A joint axis of zero length.
mm_macros::robot_model!("tests/fixtures/errors/zero_axis.urdf");

fn main() {}
