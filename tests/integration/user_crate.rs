//! The generated code as a user's crate has it: a crate of its own, outside this workspace,
//! with `mm-runtime` and `mm-macros` as path dependencies, holds `mm generate`'s files
//! (`include!`d) and `robot_model!` of the same descriptions (rtr_2_0, omni_3_0, mecanum_4_0,
//! the parked arm, and a description `mm identify -o` wrote), compiles, and its `main`
//! evaluates each pair at the same states: every quantity equal to the last bit (the
//! parameter values of both sets, and Y_k and the control products in both). (That the file's items are the expansion's, text for text:
//! `mm-codegen/tests/generated_file.rs`.)
//!
//! The crate builds in `target/user-crate` with its own target directory (the first build
//! compiles the dependencies, about a minute on two cores; later ones are incremental), with
//! this workspace's `Cargo.lock` so that it resolves the same versions without the network.

use crate::round_trips::{excited_scenario, ok};
use crate::support::root;
use std::path::Path;

/// (type name in the crate, description file name in the crate, its source in the repository).
const MODELS: &[(&str, &str, &str)] = &[
    ("Rtr20", "rtr_2_0.urdf", "robots/rtr_2_0.urdf"),
    ("Omni30", "omni_3_0.json", "robots/omni_3_0.json"),
    ("Mecanum40", "mecanum_4_0.json", "robots/mecanum_4_0.json"),
    ("RtrParked", "rtr_parked.json", "robots/rtr_parked.json"),
];

/// The crate's `main`: compares each generated model with the macro's at deterministic states.
const MAIN_TAIL: &str = r#"
use mm_runtime::{ParamSet, RobotModel};

/// Panics unless every output of `a` and `b` is the same bits at a few states.
fn same<A: RobotModel, B: RobotModel>(what: &str, a: &A, b: &B) {
    let (d, e) = (a.dims(), b.dims());
    assert_eq!((d.n, d.nz, d.nu, d.p, d.p_base), (e.n, e.nz, e.nu, e.p, e.p_base), "{what}");
    assert_eq!(a.q_names(), b.q_names(), "{what}");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for set in [ParamSet::Standard, ParamSet::Base] {
        assert_eq!(bits(a.param_values(set)), bits(b.param_values(set)), "{what}");
    }
    let (n, nz, nu, p) = (d.n, d.nz, d.nu, d.p);
    for k in 0..5 {
        let s = |i: usize, f: f64| ((i as f64 + 1.0) * f + k as f64).sin();
        let q: Vec<f64> = (0..n).map(|i| s(i, 1.3)).collect();
        let z: Vec<f64> = (0..nz).map(|i| s(i, 0.7)).collect();
        let u: Vec<f64> = (0..nu).map(|i| s(i, 2.1)).collect();
        let pa = a.param_values(ParamSet::Standard).to_vec();
        let mut outs = Vec::new();
        for m in [a as &dyn Eval, b as &dyn Eval] {
            outs.push(m.all(&q, &z, &u, &pa, (n, nz, nu, p)));
        }
        assert_eq!(bits(&outs[0]), bits(&outs[1]), "{what}, state {k}");
    }
    println!("{what}: equal");
}

/// Every quantity of a model, concatenated.
trait Eval {
    fn all(&self, q: &[f64], z: &[f64], u: &[f64], a: &[f64], d: (usize, usize, usize, usize)) -> Vec<f64>;
}

impl<M: RobotModel> Eval for M {
    fn all(&self, q: &[f64], z: &[f64], u: &[f64], a: &[f64], (n, nz, nu, p): (usize, usize, usize, usize)) -> Vec<f64> {
        let mut out = Vec::new();
        let mut buf = |len: usize, f: &mut dyn FnMut(&mut [f64])| {
            let mut v = vec![0.0; len];
            f(&mut v);
            out.extend(v);
        };
        buf(n * nz, &mut |o| self.gbar(q, o));
        buf(nz * nz, &mut |o| self.q_star(q, a, o));
        buf(nz * nz, &mut |o| self.c_star(q, z, a, o));
        buf(nz, &mut |o| self.d_star(q, a, o));
        buf(nz, &mut |o| self.f_star(q, z, a, o));
        buf(nz * nu, &mut |o| self.b_star(q, o));
        buf(nz * nz, &mut |o| self.c_k(q, z, a, o));
        buf(nz * p, &mut |o| self.y_k(ParamSet::Standard, z, z, z, z, q, o));
        let pb = self.dims().p_base;
        buf(nz * pb, &mut |o| self.y_k(ParamSet::Base, z, z, z, z, q, o));
        buf(nz, &mut |o| self.plant_terms(q, z, a, u, o));
        for (set, np) in [(ParamSet::Standard, p), (ParamSet::Base, pb)] {
            let a = self.param_values(set).to_vec();
            let (mut ya, mut yte, mut b) = (vec![0.0; nz], vec![0.0; np], vec![0.0; nz * nu]);
            self.control_terms(set, q, z, z, z, z, &a, &mut ya, &mut yte, &mut b);
            out.extend(ya.into_iter().chain(yte).chain(b));
        }
        out
    }
}
"#;

fn write(path: &Path, text: &str) {
    // Unchanged files keep their times, so that a rebuild is incremental.
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text).unwrap();
    }
}

#[test]
fn generated_files_and_the_macro_agree_in_a_user_crate() {
    let root = root();
    let krate = root.join("target/user-crate");
    std::fs::create_dir_all(krate.join("src")).unwrap();
    std::fs::create_dir_all(krate.join("generated")).unwrap();
    // An identified description of rtr_2_0, written by mm identify -o.
    let dir = crate::support::scratch("user_crate_identify");
    let scenario = excited_scenario(
        &dir,
        "user_crate_data",
        "robots/rtr_2_0.urdf",
        "theta1,theta2,theta3",
        "3",
    );
    ok(&["simulate", scenario.to_str().unwrap(), "--quiet"]);
    let data = root.join("target/user_crate_data/adaptive.measured.csv");
    let identified = krate.join("identified.json");
    ok(&[
        "identify",
        "robots/rtr_2_0.urdf",
        "--data",
        data.to_str().unwrap(),
        "-o",
        identified.to_str().unwrap(),
    ]);
    let mut models: Vec<(String, String)> = Vec::new();
    for &(ty, file, source) in MODELS {
        let text = std::fs::read_to_string(root.join(source)).unwrap();
        write(&krate.join(file), &text);
        models.push((ty.to_string(), file.to_string()));
    }
    // The JSON descriptions reference URDFs beside them.
    for urdf in ["omni_3_0.urdf", "mecanum_4_0.urdf"] {
        write(
            &krate.join(urdf),
            &std::fs::read_to_string(root.join("robots").join(urdf)).unwrap(),
        );
    }
    models.push(("Identified".into(), "identified.json".into()));
    let mut main = String::new();
    let mut calls = String::new();
    for (ty, file) in &models {
        let generated = krate.join("generated").join(format!("{ty}.rs"));
        ok(&[
            "generate",
            krate.join(file).to_str().unwrap(),
            "-o",
            generated.to_str().unwrap(),
            "--name",
            ty,
        ]);
        let m = ty.to_lowercase();
        main.push_str(&format!(
            "mod {m} {{\n    include!(\"../generated/{ty}.rs\");\n}}\nmod {m}_macro {{\n    mm_macros::robot_model!(\"{file}\", name = {ty});\n}}\n"
        ));
        calls.push_str(&format!(
            "    same(\"{ty}\", &{m}::{ty}, &{m}_macro::{ty});\n"
        ));
    }
    main.push_str(MAIN_TAIL);
    main.push_str(&format!("\nfn main() {{\n{calls}}}\n"));
    write(&krate.join("src/main.rs"), &main);
    let path = |c: &str| root.join(c).display().to_string();
    write(
        &krate.join("Cargo.toml"),
        &format!(
            "[package]\nname = \"user-crate\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n[dependencies]\nmm-runtime = {{ path = {:?} }}\nmm-macros = {{ path = {:?} }}\n\n[workspace]\n",
            path("mm-runtime"),
            path("mm-macros")
        ),
    );
    write(
        &krate.join("Cargo.lock"),
        &std::fs::read_to_string(root.join("Cargo.lock")).unwrap(),
    );
    let out = std::process::Command::new(env!("CARGO"))
        .args(["run", "--quiet", "--offline"])
        .current_dir(&krate)
        .env("CARGO_TARGET_DIR", krate.join("target"))
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the user crate: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (ty, _) in &models {
        assert!(stdout.contains(&format!("{ty}: equal\n")), "{stdout}");
    }
}
