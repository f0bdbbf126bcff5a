// A description file that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/no_such_file.urdf");

fn main() {}
