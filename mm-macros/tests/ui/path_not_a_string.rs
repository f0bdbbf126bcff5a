// A first argument that is not a string literal.
mm_macros::robot_model!(42);

fn main() {}
