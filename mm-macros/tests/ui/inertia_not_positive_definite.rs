// An inertia tensor with a negative principal moment.
mm_macros::robot_model!("tests/fixtures/errors/inertia_not_positive_definite.urdf");

fn main() {}
