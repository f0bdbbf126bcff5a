// A wheel without a radius (no collision cylinder).
mm_macros::robot_model!("tests/fixtures/errors/wheel_without_cylinder.urdf");

fn main() {}
