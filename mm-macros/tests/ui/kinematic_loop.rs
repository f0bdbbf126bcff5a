// A link that is the child of two joints.
mm_macros::robot_model!("tests/fixtures/errors/kinematic_loop.urdf");

fn main() {}
