// No path at all.
mm_macros::robot_model!();

fn main() {}
