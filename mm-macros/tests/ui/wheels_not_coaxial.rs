// Two wheels whose axes are not collinear.
mm_macros::robot_model!("tests/fixtures/errors/wheels_not_coaxial.urdf");

fn main() {}
