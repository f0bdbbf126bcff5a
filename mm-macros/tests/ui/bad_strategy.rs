// An unknown strategy is refused on its value.
mm_macros::robot_model!("tests/fixtures/errors/valid_base.urdf", strategy = fastest);

fn main() {}
