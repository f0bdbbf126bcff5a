// drive_wheels with one name instead of two.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint"]);

fn main() {}
