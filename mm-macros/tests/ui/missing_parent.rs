// A joint whose parent link does not exist.
mm_macros::robot_model!("tests/fixtures/errors/missing_parent.urdf");

fn main() {}
