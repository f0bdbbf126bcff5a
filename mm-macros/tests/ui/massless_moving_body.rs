// A moving body without an inertial.
mm_macros::robot_model!("tests/fixtures/errors/massless_moving_body.urdf");

fn main() {}
