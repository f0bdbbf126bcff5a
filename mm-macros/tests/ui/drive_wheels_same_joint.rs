// drive_wheels naming one joint twice.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint", "wheel_right_joint"]);

fn main() {}
