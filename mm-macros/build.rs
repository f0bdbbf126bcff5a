//! Detects whether the compiler has `proc_macro::Span::local_file` (stable since Rust 1.88),
//! which `robot_model!` uses to also resolve description paths next to the invoking source file.
//! The workspace's minimum Rust version is older, so the use is behind the `mm_span_local_file`
//! cfg.

use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-check-cfg=cfg(mm_span_local_file)");
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let minor = Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|v| {
            // "rustc 1.95.0 (59807616e 2026-04-14)"
            let version = v.split_whitespace().nth(1)?;
            let mut parts = version.split('.');
            let major: u32 = parts.next()?.parse().ok()?;
            let minor: u32 = parts.next()?.parse().ok()?;
            (major == 1).then_some(minor)
        });
    if minor.is_some_and(|m| m >= 88) {
        println!("cargo:rustc-cfg=mm_span_local_file");
    }
}
