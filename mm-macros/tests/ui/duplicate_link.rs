// Two links of one name.
mm_macros::robot_model!("tests/fixtures/errors/duplicate_link.urdf");

fn main() {}
