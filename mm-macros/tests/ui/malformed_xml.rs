// A URDF that is not well-formed XML.
mm_macros::robot_model!("tests/fixtures/errors/xml_syntax.urdf");

fn main() {}
