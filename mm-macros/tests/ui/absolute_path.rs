// An absolute path (refused).
mm_macros::robot_model!("/etc/passwd");

fn main() {}
