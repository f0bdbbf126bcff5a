//! Bytes -> the JSON description parser -> mechanism -> model -> code.
//!
//! A JSON description may reference a URDF (`"urdf": "tiago_dual.urdf"`). Instead of the file
//! system the target serves the repository's robots and the valid URDF fixtures from memory, by
//! file name, so that runs are deterministic and touch no files; any other name reads as a
//! missing file, as it would on disk.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mm_codegen::{Error, Result};
use std::path::Path;

#[path = "common.rs"]
mod common;

const FILES: &[(&str, &str)] = &[
    ("rtr_2_0.urdf", include_str!("../../robots/rtr_2_0.urdf")),
    (
        "tiago_dual.urdf",
        include_str!("../../robots/tiago_dual.urdf"),
    ),
    (
        "tiago_no_hand.urdf",
        include_str!("../../robots/tiago_no_hand.urdf"),
    ),
    (
        "valid_base.urdf",
        include_str!("../../tests/fixtures/errors/valid_base.urdf"),
    ),
    (
        "valid_mimic_caster.urdf",
        include_str!("../../tests/fixtures/errors/valid_mimic_caster.urdf"),
    ),
    (
        "xml_syntax.urdf",
        include_str!("../../tests/fixtures/errors/xml_syntax.urdf"),
    ),
    (
        "floating_joint.urdf",
        include_str!("../../tests/fixtures/errors/floating_joint.urdf"),
    ),
];

fn read(path: &Path) -> Result<String> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| text.to_string())
        .ok_or_else(|| Error::Io {
            path: path.to_path_buf(),
            message: "No such file or directory (os error 2)".into(),
        })
}

fuzz_target!(|data: &[u8]| {
    if data.len() > common::MAX_INPUT {
        return;
    }
    let text = String::from_utf8_lossy(data);
    common::build(mm_codegen::json::parse_json(
        &text,
        Path::new("robots/input.json"),
        &read,
    ));
});
