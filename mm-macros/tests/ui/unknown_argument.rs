// An argument the macro does not know.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", foo = 1);

fn main() {}
