// A parameter set that does not exist.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", params = minimal);

fn main() {}
