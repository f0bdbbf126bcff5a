// An infinite inertia.
mm_macros::robot_model!("tests/fixtures/errors/infinite_inertia.urdf");

fn main() {}
