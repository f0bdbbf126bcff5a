// A path that leaves the crate with .. (refused).
mm_macros::robot_model!("../../etc/passwd");

fn main() {}
