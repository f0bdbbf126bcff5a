// A joint whose child link does not exist.
mm_macros::robot_model!("tests/fixtures/errors/missing_child.urdf");

fn main() {}
