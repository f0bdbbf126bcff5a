// An argument given twice.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", params = base, params = standard);

fn main() {}
