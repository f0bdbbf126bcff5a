// A planar joint (unsupported).
mm_macros::robot_model!("tests/fixtures/errors/planar_joint.urdf");

fn main() {}
