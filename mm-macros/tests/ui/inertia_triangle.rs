// An inertia tensor that breaks the triangle inequality.
mm_macros::robot_model!("tests/fixtures/errors/inertia_triangle.urdf");

fn main() {}
