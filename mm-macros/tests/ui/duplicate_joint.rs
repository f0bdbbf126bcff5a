// Two joints of one name.
mm_macros::robot_model!("tests/fixtures/errors/duplicate_joint.urdf");

fn main() {}
