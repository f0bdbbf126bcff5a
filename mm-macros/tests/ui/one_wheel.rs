// A platform with one drive wheel.
mm_macros::robot_model!("tests/fixtures/errors/one_wheel.urdf");

fn main() {}
