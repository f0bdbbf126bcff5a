//! The generated code of rtr_2_0 and of the toy robot (robots/toy_2_0.urdf, two wheels and an
//! arm of two bodies) is kept under review in tests/golden/: this test regenerates both and
//! compares, and compiles the checked-in files (rtr_2_0's against the macro's expansion). After
//! an intended change to the emitter, regenerate with
//! `MM_BLESS=1 cargo test --test integration golden_model` (or `mm generate robots/<robot>.urdf -o
//! tests/golden/<robot>.rs`) and review the diff.

use crate::support::Rtr20;
use mm_runtime::nalgebra::SVector;
use std::path::Path;

// Not every function of the checked-in files is called here.
#[allow(dead_code)]
mod golden {
    include!("../golden/rtr_2_0.rs");
}

#[allow(dead_code)]
mod toy {
    include!("../golden/toy_2_0.rs");
}

/// The toy model compiles and is a model of its description.
#[test]
fn toy_golden_file_compiles_and_is_the_description() {
    use mm_runtime::RobotModel;
    let m = toy::Toy20;
    assert_eq!((m.dims().n, m.dims().nz, m.dims().p), (7, 4, 50));
    let reference = mm_codegen::load_model("robots/toy_2_0.urdf").unwrap();
    assert_eq!(
        toy::Toy20::PARAM_VALUES.as_slice(),
        reference.param_values.as_slice()
    );
}

#[test]
fn golden_file_is_up_to_date() {
    check_golden("rtr_2_0");
}

/// The smallest robot of the kind (robots/toy_2_0.urdf: two drive wheels and an arm of two
/// bodies), whose generated code a reviewer can follow beside rtr_2_0's.
#[test]
fn toy_golden_file_is_up_to_date() {
    check_golden("toy_2_0");
}

/// Regenerates `robots/<robot>.urdf` and compares it with `tests/golden/<robot>.rs`.
fn check_golden(robot: &str) {
    let fresh = mm_codegen::generate_file(
        Path::new(&format!("robots/{robot}.urdf")),
        &Default::default(),
    )
    .expect("the robot generates");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{robot}.rs"));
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
            "tests/golden/{robot}.rs differs from the generator's output from line {}; \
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
