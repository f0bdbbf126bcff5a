// Compile-fail cases: descriptions that are not well-formed XML or JSON.
// Each invocation is one case; every error is one line,
// spanned on the argument at fault (the .stderr file records them in order).

// A URDF that is not well-formed XML.
mm_macros::robot_model!("tests/fixtures/errors/xml_syntax.urdf");

// A truncated URDF file.
mm_macros::robot_model!("tests/fixtures/errors/xml_truncated.urdf");

// A JSON description that is not well-formed JSON.
mm_macros::robot_model!("tests/fixtures/errors/json_syntax.json");

// A JSON syntax error.
mm_macros::robot_model!("tests/fixtures/errors/json_syntax.json");

// A JSON description with a misspelt field.
mm_macros::robot_model!("tests/fixtures/errors/json_unknown_field.json");

fn main() {}
