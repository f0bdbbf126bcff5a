//! Models compiled into the tool with `robot_model!`: the paper's robot. A description whose
//! bytes equal the compiled one runs the emitted code; any other runs the generator's evaluator
//! ([`mm_codegen::Evaluator`]).

mm_macros::robot_model!("robots/rtr_2_0.urdf");

/// The bytes of `robots/rtr_2_0.urdf` as compiled in.
pub const RTR_2_0_URDF: &[u8] = include_bytes!("../robots/rtr_2_0.urdf");

/// True when `bytes` are the compiled-in rtr_2_0 description.
pub fn is_rtr_2_0(bytes: &[u8]) -> bool {
    bytes == RTR_2_0_URDF
}
