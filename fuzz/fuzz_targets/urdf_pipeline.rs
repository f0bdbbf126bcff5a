//! Bytes -> `parse_description` as a `.urdf` file -> mechanism -> model -> code.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    if data.len() > common::MAX_INPUT {
        return;
    }
    // The loader refuses files that are not UTF-8; the lossy text lets mutations of valid files
    // reach the parser anyway.
    let text = String::from_utf8_lossy(data);
    common::build(mm_codegen::parse_description(
        &text,
        Path::new("fuzz/input.urdf"),
    ));
});
