//! The generated code of rtr_2_0 is kept under review in tests/golden/rtr_2_0.rs: this test
//! regenerates it and compares, and compiles the checked-in file and checks it against the
//! macro's expansion. After an intended change to the emitter, regenerate with
//! `MM_BLESS=1 cargo test --test integration golden_model` (or `mm generate robots/rtr_2_0.urdf -o
//! tests/golden/rtr_2_0.rs`) and review the diff.

use crate::support::Rtr20;
use mm_runtime::nalgebra::SVector;
use std::path::Path;

// Not every function of the checked-in file is called here.
#[allow(dead_code)]
mod golden {
    include!("../golden/rtr_2_0.rs");
}

#[test]
fn golden_file_is_up_to_date() {
    let fresh = mm_codegen::generate_file(Path::new("robots/rtr_2_0.urdf"), &Default::default())
        .expect("rtr_2_0 generates");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/rtr_2_0.rs");
    if std::env::var_os("MM_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let golden = std::fs::read_to_string(&path).unwrap();
    if golden != fresh {
        let line = golden
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(golden.lines().count().min(fresh.lines().count()));
        panic!(
            "tests/golden/rtr_2_0.rs differs from the generator's output from line {}; \
             rerun with MM_BLESS=1 and review the diff",
            line + 1
        );
    }
}

#[test]
fn golden_file_compiles_and_equals_the_macro() {
    let q = SVector::<f64, 8>::from_column_slice(&[0.3, -1.2, 0.7, 0.1, -0.4, 1.1, 0.6, -0.9]);
    let z = SVector::<f64, 5>::from_column_slice(&[0.5, -0.2, 0.3, 0.1, -0.7]);
    let a = SVector::<f64, 60>::from_column_slice(&Rtr20::PARAM_VALUES);
    assert_eq!(golden::Rtr20::q_star(&q, &a), Rtr20::q_star(&q, &a));
    assert_eq!(golden::Rtr20::c_star(&q, &z, &a), Rtr20::c_star(&q, &z, &a));
    assert_eq!(golden::Rtr20::d_star(&q, &a), Rtr20::d_star(&q, &a));
    assert_eq!(
        golden::Rtr20::y_k(&z, &z, &z, &z, &q),
        Rtr20::y_k(&z, &z, &z, &z, &q)
    );
    assert_eq!(golden::Rtr20::PARAM_NAMES, Rtr20::PARAM_NAMES);
}
