// A drive_wheels override naming a joint that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", drive_wheels = ["wheel_right_joint", "no_such_joint"]);

fn main() {}
