//! The pipelines of the input-format targets (`scenario_toml`, `identify_csv`, `excite_table`,
//! `snapshot_json`), shared with `tests/integration/fuzz_regressions.rs`, which replays the
//! committed corpora through them. Each takes the repository's root (scenarios' relative paths
//! and the snapshot target's controller are read from it) and the input's bytes. A stage may
//! return an error, of one line (what the command line prints); none may panic, and whatever
//! parses must give finite numbers.

// Each target uses one of these pipelines; the regression test uses them all.
#![allow(dead_code)]

use mm_runtime::{
    controller::{Limits, Measurement, Snapshot},
    study,
    trajectory::ArmTrajectory,
    RobotModel,
};
use mm_tool::{compiled::Rtr20, identify, scenario};
use std::path::Path;
use std::sync::OnceLock;

/// Largest input the targets look at, bytes.
pub const MAX_INPUT: usize = 512 * 1024;

/// Longest identification input (samples) that is also fitted; the reader sees every input.
const MAX_FITTED_SAMPLES: usize = 400;

/// A scenario file (TOML) -> its checks -> the study on the compiled-in rtr_2_0 -> every run's
/// set-up -> for a circle with a constant arm, each run's controller and three updates.
/// Relative paths are relative to `scenarios/`, so an input may reference committed files.
pub fn scenario_toml(root: &Path, data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let text = String::from_utf8_lossy(data);
    let dir = root.join("scenarios");
    let prep = match scenario::from_toml(&text, "fuzz.toml", &dir, "fuzz") {
        Ok(p) => p,
        Err(e) => return one_line(&e.to_string()),
    };
    let study = match prep.study_for(&Rtr20) {
        Ok(s) => s,
        Err(e) => return one_line(&e.to_string()),
    };
    let d = Rtr20.dims();
    for spec in &study.runs {
        let Ok(setup) = study::run_setup(&Rtr20, &study, spec) else {
            continue;
        };
        assert_eq!((setup.q0.len(), setup.z0.len()), (d.n, d.nz));
        assert!(setup.q0.iter().chain(&setup.z0).all(|x| x.is_finite()));
        let (scenario::AnyTrajectory::Circle(platform), scenario::AnyArm::Constant(arm)) =
            (&prep.trajectory, &prep.arm)
        else {
            continue;
        };
        let Ok(mut ctl) = setup.controller(&study, platform, arm, spec.algorithm, Limits::none())
        else {
            continue;
        };
        for k in 0..3 {
            let meas = Measurement {
                q: &setup.q0,
                z: &setup.z0,
            };
            match ctl.update(k as f64 * 1e-3, &meas) {
                Ok(cmd) => assert!(finite(cmd.values()), "{:?}", cmd.values()),
                Err(_) => break,
            }
        }
    }
}

/// An identification CSV (`mm identify --data`) read against the compiled-in rtr_2_0 -> for
/// short inputs, the least-squares fit (filtering, differentiation, regressor, solve) and its
/// table.
pub fn identify_csv(data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let text = String::from_utf8_lossy(data);
    let path = Path::new("fuzz.csv");
    let parsed = match identify::parse_csv(&text, path, &Rtr20) {
        Ok(p) => p,
        Err(e) => return one_line(&e.to_string()),
    };
    if parsed.t.len() > MAX_FITTED_SAMPLES {
        return;
    }
    match identify::identify(&Rtr20, parsed, identify::Method::Ols, None, path) {
        Ok(r) => {
            assert!(finite(&r.rmse_identified), "{:?}", r.rmse_identified);
            let _ = identify::to_text(&r);
        }
        Err(e) => one_line(&e.to_string()),
    }
}

/// A played-back arm table (what `mm excite` writes) for rtr_2_0's three arm joints, without
/// and with held positions -> the trajectory evaluated before, inside, at and beyond its times.
/// A table that parses gives finite positions everywhere.
pub fn excite_table(data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let text = String::from_utf8_lossy(data);
    let names: Vec<String> = Rtr20.q_names()[5..].iter().map(|s| s.to_string()).collect();
    for hold in [None, Some(vec![0.1, -0.2, 0.3])] {
        let table = match scenario::parse_table(&text, "fuzz.csv", &names, hold) {
            Ok(t) => t,
            Err(e) => {
                one_line(&e.to_string());
                continue;
            }
        };
        assert_eq!(table.len(), names.len());
        for t in [-1.0e3, -1.0, 0.0, 0.37, 1.0, 12.5, 1.0e6] {
            for j in 0..names.len() {
                let q: f64 = table.position(j, t);
                assert!(q.is_finite(), "joint {j} at t = {t}: {q}");
            }
        }
    }
}

/// A controller snapshot (`Snapshot::from_json`, the controller part of a checkpoint) -> written
/// and read again (the same) -> restored into the controller of `fuzz/snapshot_scenario.toml`
/// and updated once; as read (a mutated file fails its checksum) and with its checksum made to
/// match, so that the checks behind the checksum see mutated contents too.
pub fn snapshot_json(root: &Path, data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let text = String::from_utf8_lossy(data);
    let read = match Snapshot::from_json(&text) {
        Ok(r) => r,
        Err(e) => return one_line(&e.to_string()),
    };
    assert_eq!(
        Snapshot::from_json(&read.to_json()).ok().as_ref(),
        Some(&read)
    );
    let mut stamped = read.clone();
    stamped.checksum = stamped.compute_checksum();
    for snap in [read, stamped] {
        restore(root, &snap);
    }
}

/// Restores `snap` into the controller of `fuzz/snapshot_scenario.toml` (read once) and updates
/// once from the restored state.
fn restore(root: &Path, snap: &Snapshot) {
    static SCENARIO: OnceLock<(scenario::Prepared, study::CircleStudy)> = OnceLock::new();
    let (prep, study) = SCENARIO.get_or_init(|| {
        let file = root.join("fuzz/snapshot_scenario.toml");
        let prep = scenario::load(&file).expect("fuzz/snapshot_scenario.toml loads");
        let study = prep.study_for(&Rtr20).expect("its study");
        (prep, study)
    });
    let (scenario::AnyTrajectory::Circle(platform), scenario::AnyArm::Constant(arm)) =
        (&prep.trajectory, &prep.arm)
    else {
        panic!("fuzz/snapshot_scenario.toml: a circle and a constant arm");
    };
    for spec in &study.runs {
        let setup = study::run_setup(&Rtr20, study, spec).expect("its set-up");
        let mut ctl = setup
            .controller(study, platform, arm, spec.algorithm, Limits::none())
            .expect("its controller");
        if let Err(e) = snap.restore(&Rtr20, &mut *ctl) {
            one_line(&e.to_string());
            continue;
        }
        let t = snap.t.unwrap_or(0.0) + 1e-3;
        let meas = Measurement {
            q: &setup.q0,
            z: &setup.z0,
        };
        if let Ok(cmd) = ctl.update(t, &meas) {
            assert!(finite(cmd.values()), "{:?}", cmd.values());
        }
    }
}

/// An error as the command line prints it: one line, not empty.
fn one_line(e: &str) {
    assert!(
        !e.is_empty() && !e.contains('\n'),
        "a multi-line error: {e:?}"
    );
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
