// A truncated URDF file.
mm_macros::robot_model!("tests/fixtures/errors/xml_truncated.urdf");

fn main() {}
