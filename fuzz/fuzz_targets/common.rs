//! The pipeline both fuzz targets drive: description text -> `Description` -> `Mechanism` ->
//! `Model` -> emitted code. Every stage may fail with an `Err`; none may panic, overflow the
//! stack, allocate without bound or hang.

use mm_codegen::{mechanism, Description, Model};

/// Largest input the targets look at, bytes (`tiago_dual.urdf`, the largest seed, is 211 kB).
pub const MAX_INPUT: usize = 512 * 1024;

/// Largest number of generalized coordinates for which the (symbolic, comparatively slow) model
/// derivation runs. The parsers and the mechanism builder see every input; the derivation sees
/// the ones that validate and are small enough to keep the fuzzer fast. `rtr_2_0` has 8.
pub const MAX_MODEL_COORDS: usize = 12;

/// Runs the stages after parsing.
pub fn build(desc: mm_codegen::Result<Description>) {
    let Ok(desc) = desc else { return };
    let Ok(mech) = mechanism::build(&desc) else {
        return;
    };
    // Invariants of a validated mechanism that later stages rely on.
    assert!(
        mech.coords.len() >= 5,
        "a mechanism has x, y, theta and two wheels"
    );
    assert!(mech.coords.len() <= mechanism::MAX_COORDINATES);
    assert_eq!(mech.bodies.len() + 2, mech.coords.len());
    assert!(mech.platform.radius.is_finite() && mech.platform.radius > 0.0);
    for b in &mech.bodies {
        assert!(b.params.iter().all(|x| x.is_finite()), "body '{}'", b.name);
    }
    if mech.coords.len() > MAX_MODEL_COORDS {
        return;
    }
    let model = Model::build(mech);
    let opts = mm_codegen::emit::EmitOptions {
        type_name: "Fuzzed".into(),
        runtime: "::mm_runtime".into(),
        source: "fuzz input".into(),
    };
    let code = mm_codegen::emit::emit(&model, &opts);
    assert!(!code.is_empty());
}
