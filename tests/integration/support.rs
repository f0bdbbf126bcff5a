//! What the integration tests share: the compiled-in models (expanded once for the whole test
//! binary), the repository root, the `mm` binary and scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mm_macros::robot_model!("robots/rtr_2_0.urdf");
mm_macros::robot_model!("robots/tiago_no_hand.urdf", name = Tiago);

/// The repository root (the root package's directory).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `mm` binary as a command, run in the repository root.
pub fn mm_command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mm"));
    c.current_dir(root());
    c
}

/// Runs `mm` with `args` in the repository root.
pub fn mm(args: &[&str]) -> Output {
    mm_command()
        .args(args)
        .output()
        .expect("the mm binary runs")
}

/// An empty scratch directory for one test, under cargo's temporary directory for tests.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a scratch directory");
    d
}
