// A floating joint (unsupported).
mm_macros::robot_model!("tests/fixtures/errors/floating_joint.urdf");

fn main() {}
