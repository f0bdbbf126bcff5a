//! Proof that `mm-nostd-check` (the emitted models and the `RobotModel` trait) builds without
//! `std` and without `alloc`.
//!
//! Only the host target is installed here, so the proof cannot be a build for an embedded
//! target. `#![no_std]` on a crate alone proves little: a dependency may still link `std`.
//! Three checks instead:
//!
//! 1. `bare_metal_staticlib_builds_without_std`: the crate is built as a `panic = "abort"`
//!    staticlib with its own `#[panic_handler]` (`--cfg mm_bare_metal`). `std` defines the
//!    `panic_impl` lang item, so if any crate in the graph links `std`, even transitively, this
//!    is error E0152 (`panic_handler_detects_a_transitive_std` shows that on a two-crate
//!    example). The archive is then read: its object files come from `core`,
//!    `compiler_builtins`, libm, nalgebra and its no_std dependencies, mm-runtime and this crate,
//!    and from no `std` or `alloc`. A C program is then linked against the archive and run: it
//!    calls the exported adaptive controller (`mm_rtr_2_0_adaptive`: the `Controller` of
//!    mm-runtime, its workspace on the stack) over 20 samples and one faulty sample, and its
//!    torques and fault message equal those of the same controller called from Rust.
//! 2. `dependency_graph_enables_no_std_feature`: `cargo tree` on this package alone (as
//!    `cargo build -p mm-nostd-check` resolves it, resolver 2, proc-macro and build-script
//!    dependencies left out because they run on the host and do not link into the artifact)
//!    shows no `std` or `alloc` feature anywhere and no default features of mm-runtime: nothing
//!    leaks in through feature unification.
//! 3. `cargo_tree_check_sees_std`: the same query with `--features mm-runtime/std` does report
//!    `std` features, so the check in 2 is not vacuous.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the crate lies in the workspace")
        .to_path_buf()
}

/// The cargo that runs this test (cargo sets `CARGO`), in the workspace root, with the same
/// environment (so the same target directory).
fn cargo() -> Command {
    let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    c.current_dir(workspace_root());
    c
}

fn run(mut c: Command) -> (bool, String, String) {
    let out = c.output().expect("cannot run cargo");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The packages and the `(package, feature)` pairs of `cargo tree -e
/// normal,features,no-proc-macro` for `-p package` (what `cargo build -p package` resolves,
/// for every target platform), plus mm-runtime's own features from the inverted tree (a feature
/// given on the command line shows only there).
fn enabled_features(package: &str, extra: &[&str]) -> (Vec<String>, Vec<(String, String)>) {
    let mut packages = Vec::new();
    let mut features = Vec::new();
    for invert in [None, Some("mm-runtime")] {
        let mut c = cargo();
        c.args(["tree", "-p", package, "-e", "normal,features,no-proc-macro"])
            .args(["--prefix", "none", "--target", "all"])
            .args(extra);
        if let Some(i) = invert {
            c.args(["-i", i]);
        }
        let (ok, stdout, stderr) = run(c);
        assert!(ok, "cargo tree failed:\n{stderr}");
        for line in stdout.lines() {
            let line = line
                .trim_end_matches(" (*)")
                .trim_end_matches(" (command-line)")
                .trim();
            if let Some((pkg, rest)) = line.split_once(" feature \"") {
                let feat = rest.trim_end_matches('"');
                features.push((pkg.to_string(), feat.to_string()));
            } else if let Some((pkg, _version)) = line.split_once(' ') {
                packages.push(pkg.to_string());
            }
        }
    }
    packages.sort();
    packages.dedup();
    features.sort();
    features.dedup();
    (packages, features)
}

#[test]
fn dependency_graph_enables_no_std_feature() {
    let (packages, features) = enabled_features("mm-nostd-check", &[]);
    assert!(
        packages.iter().any(|p| p == "mm-runtime") && packages.iter().any(|p| p == "nalgebra"),
        "unexpected cargo tree output: {packages:?}"
    );
    let bad: Vec<_> = features
        .iter()
        .filter(|(p, f)| f == "std" || f == "alloc" || (p == "mm-runtime" && f == "default"))
        .collect();
    assert!(
        bad.is_empty(),
        "std or alloc reaches mm-nostd-check's dependency graph: {bad:?}\nall: {features:?}"
    );
    // The std-only optional dependencies of mm-runtime stay out.
    for p in ["num-dual", "plotters", "serde", "serde_json", "thiserror"] {
        assert!(
            !packages.iter().any(|q| q == p),
            "{p} is in mm-nostd-check's dependency graph: {packages:?}"
        );
    }
}

#[test]
fn cargo_tree_check_sees_std() {
    // The leak the check guards against: mm-runtime's `std` turned on for this package.
    let (_, features) = enabled_features("mm-nostd-check", &["--features", "mm-runtime/std"]);
    for (p, f) in [
        ("mm-runtime", "std"),
        ("num-traits", "std"),
        ("serde", "std"),
    ] {
        assert!(
            features.iter().any(|(q, g)| q == p && g == f),
            "cargo tree does not report {p}/{f} with mm-runtime/std on: {features:?}"
        );
    }
}

/// The names of the members of an ar archive (System V / GNU format, as rustc writes
/// staticlibs on Linux).
fn ar_members(bytes: &[u8]) -> Vec<String> {
    assert!(bytes.starts_with(b"!<arch>\n"), "not an ar archive");
    let mut names = Vec::new();
    let mut long_names: &[u8] = &[];
    let mut pos = 8;
    while pos + 60 <= bytes.len() {
        let header = &bytes[pos..pos + 60];
        let name = String::from_utf8_lossy(&header[..16])
            .trim_end()
            .to_string();
        let size: usize = String::from_utf8_lossy(&header[48..58])
            .trim()
            .parse()
            .expect("ar member size");
        let data = &bytes[pos + 60..pos + 60 + size];
        if name == "//" {
            long_names = data;
        } else if name == "/" || name == "/SYM64/" {
            // Symbol tables.
        } else if let Some(offset) = name.strip_prefix('/') {
            let offset: usize = offset.parse().expect("long-name offset");
            let rest = &long_names[offset..];
            let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            names.push(
                String::from_utf8_lossy(&rest[..end])
                    .trim_end_matches('/')
                    .to_string(),
            );
        } else {
            names.push(name.trim_end_matches('/').to_string());
        }
        pos += 60 + size + (size & 1);
    }
    names
}

/// The Rust crate of a staticlib member, `core-0123456789abcdef.core.xyz-cgu.0.rcgu.o` ->
/// `core`; `None` for C objects (compiler-rt's, in compiler_builtins).
fn crate_of(member: &str) -> Option<&str> {
    let (krate, rest) = member.split_once('-')?;
    let hash = rest.split('.').next()?;
    (hash.len() == 16 && hash.bytes().all(|b| b.is_ascii_hexdigit()) && !krate.is_empty())
        .then_some(krate)
}

#[test]
fn bare_metal_staticlib_builds_without_std() {
    let mut c = cargo();
    c.args([
        "rustc",
        "-p",
        "mm-nostd-check",
        "--lib",
        "--crate-type",
        "staticlib",
    ])
    .args(["--message-format", "json-render-diagnostics"])
    .args(["--", "--cfg", "mm_bare_metal", "-C", "panic=abort"]);
    let (ok, stdout, stderr) = run(c);
    assert!(
        ok,
        "mm-nostd-check does not build as a bare-metal staticlib (a duplicate `panic_impl` lang \
         item means some dependency links std):\n{stderr}"
    );
    // The archive, from the compiler-artifact message of this crate.
    let archive = stdout
        .lines()
        .filter(|l| l.contains("\"reason\":\"compiler-artifact\"") && l.contains("mm_nostd_check"))
        .flat_map(|l| l.split('"'))
        .find(|s| s.ends_with("libmm_nostd_check.a"))
        .map(PathBuf::from)
        .unwrap_or_else(|| panic!("no staticlib among the artifacts:\n{stdout}"));
    let bytes = std::fs::read(&archive).expect("read the staticlib");
    let mut crates: Vec<&str> = Vec::new();
    let members = ar_members(&bytes);
    for m in &members {
        if let Some(k) = crate_of(m) {
            if !crates.contains(&k) {
                crates.push(k);
            }
        }
    }
    crates.sort_unstable();
    for k in [
        "core",
        "compiler_builtins",
        "mm_nostd_check",
        "mm_runtime",
        "libm",
    ] {
        assert!(
            crates.contains(&k),
            "{k} missing from the staticlib's crates {crates:?}"
        );
    }
    for k in [
        "std",
        "alloc",
        "panic_unwind",
        "panic_abort",
        "std_detect",
        "hashbrown",
    ] {
        assert!(
            !crates.contains(&k),
            "the staticlib contains {k}: {crates:?}"
        );
    }
    // The exported control step and adaptive controller are in it.
    for sym in ["mm_rtr_2_0_step", "mm_rtr_2_0_adaptive"] {
        assert!(
            bytes.windows(sym.len()).any(|w| w == sym.as_bytes()),
            "the exported function {sym} is missing"
        );
    }
    run_adaptive_from_c(&archive);
}

/// The measurements both the C program and the Rust reference feed the controller: sample k at
/// t = k ms near the circle's start, then one sample back in time (a fault).
fn measurement(k: usize) -> (f64, [f64; 8], [f64; 5]) {
    let t = k as f64 * 1e-3;
    (
        t,
        [0.01 * t, -10.1, 0.0, 0.0, 0.0, 1.5 + 0.1 * t, 1.0, 1.5],
        [5.0 + t, 5.0 - t, 0.01, 0.0, 0.0],
    )
}

/// Links the bare-metal staticlib into a C program (with the system's C compiler, the linker
/// rustc uses), runs the adaptive controller there over 20 samples and a faulty one, and
/// compares its torques and fault message with the same controller called from Rust.
fn run_adaptive_from_c(archive: &Path) {
    const SAMPLES: usize = 20;
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("adaptive_from_c");
    std::fs::create_dir_all(&dir).unwrap();
    let main_c = r#"#include <stdio.h>
#include <stddef.h>
int mm_rtr_2_0_adaptive(size_t n, const double *t, const double *q, const double *z,
                        double *u, unsigned char *msg, size_t msg_len);
/* The host's precompiled core is built for unwinding and refers to the personality routine,
   which a panic=abort build never calls; a firmware's panic=abort core has no such reference. */
void rust_eh_personality(void) {}
#define S 21
int main(void) {
    double t[S], q[S * 8], z[S * 5], u[S * 5];
    unsigned char msg[256];
    for (int k = 0; k < S; k++) {
        int j = k < S - 1 ? k : 5; /* the last sample goes back in time */
        double tk = j * 1e-3;
        double qk[8] = {0.01 * tk, -10.1, 0.0, 0.0, 0.0, 1.5 + 0.1 * tk, 1.0, 1.5};
        double zk[5] = {5.0 + tk, 5.0 - tk, 0.01, 0.0, 0.0};
        t[k] = tk;
        for (int i = 0; i < 8; i++) q[k * 8 + i] = qk[i];
        for (int i = 0; i < 5; i++) z[k * 5 + i] = zk[i];
    }
    int ok = mm_rtr_2_0_adaptive(S - 1, t, q, z, u, msg, sizeof msg);
    for (int k = 0; k < S - 1; k++)
        for (int i = 0; i < 5; i++) printf("%.17g\n", u[k * 5 + i]);
    int bad = mm_rtr_2_0_adaptive(S, t, q, z, u, msg, sizeof msg);
    printf("%d %d %s\n", ok, bad, msg);
    return 0;
}
"#;
    std::fs::write(dir.join("main.c"), main_c).unwrap();
    let exe = dir.join("adaptive");
    let cc = std::env::var_os("CC").unwrap_or_else(|| "cc".into());
    let out = Command::new(cc)
        .arg(dir.join("main.c"))
        .arg(archive)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("cannot run the C compiler");
    assert!(
        out.status.success(),
        "the C program does not link against the staticlib:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(&exe)
        .output()
        .expect("cannot run the C program");
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), SAMPLES * 5 + 1, "{stdout}");
    // The same samples through the Rust API.
    let mut t = [0.0; SAMPLES];
    let mut q = [[0.0; 8]; SAMPLES];
    let mut z = [[0.0; 5]; SAMPLES];
    for k in 0..SAMPLES {
        (t[k], q[k], z[k]) = measurement(k);
    }
    let mut u = [[0.0; 5]; SAMPLES];
    mm_nostd_check::rtr_2_0_adaptive(&t, &q, &z, &mut u).unwrap();
    for k in 0..SAMPLES {
        for i in 0..5 {
            let c: f64 = lines[k * 5 + i].parse().unwrap();
            let r = u[k][i];
            assert!(r.is_finite(), "u[{k}][{i}] = {r}");
            assert!(
                (c - r).abs() <= 1e-12 * r.abs().max(1.0),
                "sample {k}, u[{i}]: C {c}, Rust {r}"
            );
        }
    }
    // The torques respond to the state: the wheels are driven (the platform is behind its
    // reference) and the arm's torques change as the prismatic joint moves.
    assert!(
        u.iter().all(|s| s[0].abs() > 1.0 && s[1].abs() > 1.0),
        "{u:?}"
    );
    assert_ne!(u[0][3], u[SAMPLES - 1][3]);
    // The faulty sample: the message comes through the C buffer, formatted without alloc.
    let (t5, ..) = measurement(5);
    let (t19, ..) = measurement(SAMPLES - 1);
    let expected = format!(
        "0 -1 t = {t5:.6} s: the update time is not after the previous update's {t19:.6} s"
    );
    assert_eq!(lines[SAMPLES * 5], expected);
}

/// The mechanism of the check above, on two tiny crates: a `#[panic_handler]` in a `no_std`
/// crate is rejected when a dependency (here a `no_std` one that still says `extern crate
/// std`) links std, and accepted when it does not.
#[test]
fn panic_handler_detects_a_transitive_std() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("panic_handler_check");
    std::fs::create_dir_all(&dir).unwrap();
    let top = "#![no_std]\npub fn g() -> u32 { dep::f() }\n#[panic_handler]\n\
               fn p(_: &core::panic::PanicInfo<'_>) -> ! { loop {} }\n";
    std::fs::write(dir.join("top.rs"), top).unwrap();
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let build = |dep_src: &str| -> (bool, String) {
        std::fs::write(dir.join("dep.rs"), dep_src).unwrap();
        let dep = Command::new(&rustc)
            .current_dir(&dir)
            .args([
                "--edition",
                "2021",
                "--crate-type",
                "rlib",
                "--crate-name",
                "dep",
            ])
            .args(["dep.rs", "-o", "libdep.rlib"])
            .output()
            .expect("run rustc");
        assert!(
            dep.status.success(),
            "{}",
            String::from_utf8_lossy(&dep.stderr)
        );
        let out = Command::new(&rustc)
            .current_dir(&dir)
            .args([
                "--edition",
                "2021",
                "--crate-type",
                "staticlib",
                "-C",
                "panic=abort",
            ])
            .args(["--extern", "dep=libdep.rlib", "top.rs", "-o", "libtop.a"])
            .output()
            .expect("run rustc");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, stderr) = build("#![no_std]\npub fn f() -> u32 { 1 }\n");
    assert!(
        ok,
        "a no_std graph with a panic handler must build:\n{stderr}"
    );
    let (ok, stderr) = build("#![no_std]\nextern crate std;\npub fn f() -> u32 { 1 }\n");
    assert!(
        !ok && stderr.contains("E0152") && stderr.contains("panic_impl"),
        "a transitive std must give a duplicate panic_impl lang item:\n{stderr}"
    );
}
