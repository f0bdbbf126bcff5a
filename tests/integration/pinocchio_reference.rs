//! The generated model against independent Pinocchio computations.
//!
//! The fixtures under tests/fixtures/pinocchio/ are written by scripts/pinocchio_reference.py
//! (Pinocchio: M by CRBA, Christoffel C, RNEA-checked regressor, G from the wheel geometry (the
//! no-slip directions of each wheel's contact point, along the roller axis for the (3,0)
//! platforms), and for tiago_friction the friction forces and the armature in M). This
//! test needs no Python: it loads each fixture, evaluates our model at the same states and
//! compares every quantity, matching coordinates and parameters by name.

use crate::support::root;
use mm_codegen::{load_model, ParamSet};
use serde_json::Value;
use std::collections::HashMap;

const REL_TOL: f64 = 1e-8;

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}

/// Index of each of `ours` in `theirs`.
fn permutation(ours: &[String], theirs: &[String], what: &str) -> Vec<usize> {
    let pos: HashMap<&str, usize> = theirs
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i))
        .collect();
    assert_eq!(ours.len(), theirs.len(), "{what}: different sizes");
    ours.iter()
        .map(|s| {
            *pos.get(s.as_str())
                .unwrap_or_else(|| panic!("{what}: '{s}' missing in the reference"))
        })
        .collect()
}

struct Worst {
    rel: f64,
    at: String,
}

fn compare(
    worst: &mut Worst,
    what: &str,
    ours: &[f64],
    reference: &[f64],
    scale: f64,
    state: usize,
) {
    assert_eq!(ours.len(), reference.len(), "{what}: size");
    for (k, (a, b)) in ours.iter().zip(reference).enumerate() {
        let rel = (a - b).abs() / scale;
        if rel > worst.rel {
            worst.rel = rel;
            worst.at = format!("{what}[{k}] state {state}: ours {a}, reference {b}");
        }
    }
}

/// The fixture's coordinates, rates and parameters matched to ours by name (the index of each
/// of ours in the reference's), with the parameter values, wheel radius, platform kind and
/// roller angles checked.
/// The permutations of the fixture's q, z, parameters and u into ours.
type Perms = (Vec<usize>, Vec<usize>, Vec<usize>, Vec<usize>);

fn matched(model: &mm_codegen::Model, fx: &Value) -> Perms {
    let m = &model.mechanism;
    let qp = permutation(&m.coords, &strings(&fx["q_names"]), "q");
    let zp = permutation(&m.z_names(), &strings(&fx["z_names"]), "z");
    let up = permutation(&m.u_names(), &strings(&fx["u_names"]), "u");
    let pp = permutation(&model.param_names, &strings(&fx["param_names"]), "params");
    let ref_values = floats(&fx["param_values"]);
    let ours_values: Vec<f64> = pp.iter().map(|&i| ref_values[i]).collect();
    for (i, (a, b)) in model.param_values.iter().zip(&ours_values).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{}: ours {a}, reference {b}",
            model.param_names[i]
        );
    }
    assert!((m.platform.radius - fx["wheel_radius"].as_f64().unwrap()).abs() < 1e-12);
    assert_eq!(fx["platform"].as_str(), Some(m.platform.kind.name()));
    assert_eq!(floats(&fx["roller_angles"]), m.platform.roller_angles);
    (qp, zp, pp, up)
}

/// A fixture state as our inputs `[q, z, zd, zd_dot, e_z]` (permuted into our order), with z and
/// zd.
fn state_inputs(st: &Value, qp: &[usize], zp: &[usize]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = floats(&st["q"]);
    let mut inputs: Vec<f64> = qp.iter().map(|&i| q[i]).collect();
    let perm_z = |k: &str| -> Vec<f64> {
        let v = floats(&st[k]);
        zp.iter().map(|&i| v[i]).collect()
    };
    let (z, zd, zdd) = (perm_z("z"), perm_z("zd"), perm_z("zd_dot"));
    inputs.extend(&z);
    inputs.extend(&zd);
    inputs.extend(&zdd);
    inputs.extend(z.iter().zip(&zd).map(|(a, b)| a - b));
    (inputs, z, zd)
}

/// `Y_k a` and `Y_k^T e_z` of a row-major regressor of `nz` rows.
fn products(yk: &[f64], nz: usize, a: &[f64], ez: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let p = a.len();
    let ya = (0..nz)
        .map(|r| (0..p).map(|j| yk[r * p + j] * a[j]).sum())
        .collect();
    let yte = (0..p)
        .map(|j| (0..nz).map(|r| yk[r * p + j] * ez[r]).sum())
        .collect();
    (ya, yte)
}

fn check(fixture: &str, description: &str) {
    let text =
        std::fs::read_to_string(root().join("tests/fixtures/pinocchio").join(fixture)).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let model = load_model(root().join(description)).unwrap();
    let (n, nz) = (model.mechanism.n(), model.mechanism.nz());
    let (qp, zp, pp, up) = matched(&model, &fx);

    let eval = model.closed_evaluator();
    // The recursive forms (what the emitted code computes for larger robots), checked against
    // the same references.
    let rec = mm_codegen::Evaluator::new(&model, mm_codegen::Form::Recursive)
        .expect("the recursion applies (C_k = 0)");
    let l = model.layout();
    let mut worst = Worst {
        rel: 0.0,
        at: String::new(),
    };
    let states = fx["states"].as_array().unwrap();
    let evals = fx["evaluations"].as_array().unwrap();
    assert!(states.len() >= 8);
    for (s, (st, ev)) in states.iter().zip(evals).enumerate() {
        let (inputs, z, zd) = state_inputs(st, &qp, &zp);
        let out = eval.eval(ParamSet::Standard, &inputs, &model.param_values);

        // Reference matrices permuted into our order, row-major.
        let pm = |v: &Value, rows: &[usize], cols: &[usize]| -> Vec<f64> {
            let mtx = matrix(v);
            rows.iter()
                .flat_map(|&r| cols.iter().map(move |&c| (r, c)))
                .map(|(r, c)| mtx[r][c])
                .collect()
        };
        let pv = |v: &Value, idx: &[usize]| -> Vec<f64> {
            let x = floats(v);
            idx.iter().map(|&i| x[i]).collect()
        };
        let amax = |v: &[f64]| v.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let g = pm(&ev["G"], &qp, &zp);
        compare(&mut worst, "G", &out.gbar, &g, amax(&g), s);
        let qs = pm(&ev["Q_star"], &zp, &zp);
        compare(&mut worst, "Q*", &out.q_star, &qs, amax(&qs), s);
        let cs = pm(&ev["C_star"], &zp, &zp);
        compare(&mut worst, "C*", &out.c_star, &cs, amax(&cs), s);
        let ds = pv(&ev["D_star"], &zp);
        compare(&mut worst, "D*", &out.d_star, &ds, amax(&ds), s);
        let fs = pv(&ev["F_star"], &zp);
        compare(&mut worst, "F*", &out.f_star, &fs, amax(&fs), s);
        let bs = pm(&ev["B_star"], &zp, &up);
        compare(&mut worst, "B*", &out.b_star, &bs, amax(&bs), s);
        let ck = pm(&ev["C_k"], &zp, &zp);
        // C_k is zero analytically; the reference computes it by finite differences.
        compare(
            &mut worst,
            "C_k",
            &out.c_k,
            &ck,
            1e-8_f64.recip().min(amax(&cs) * 1e3),
            s,
        );
        let yk = pm(&ev["Y_k"], &zp, &pp);
        compare(&mut worst, "Y_k", &out.y_k, &yk, amax(&yk), s);

        let mut full = inputs.clone();
        full.extend(&model.param_values);
        full.resize(l.len_all(), 0.0);
        use mm_codegen::Quantity;
        let run = |q: Quantity| -> Vec<f64> { rec.eval_quantity(q, &full) };
        compare(
            &mut worst,
            "Q* (recursive)",
            &run(Quantity::QStar),
            &qs,
            amax(&qs),
            s,
        );
        compare(
            &mut worst,
            "C* (recursive)",
            &run(Quantity::CStar),
            &cs,
            amax(&cs),
            s,
        );
        compare(
            &mut worst,
            "D* (recursive)",
            &run(Quantity::DStar),
            &ds,
            amax(&ds),
            s,
        );
        compare(
            &mut worst,
            "F* (recursive)",
            &run(Quantity::FStar),
            &fs,
            amax(&fs),
            s,
        );
        compare(
            &mut worst,
            "Y_k (recursive)",
            &run(Quantity::Yk),
            &yk,
            amax(&yk),
            s,
        );
        // The product forms against the reference regressor: Y_k a and Y_k^T e_z.
        let ez: Vec<f64> = z.iter().zip(&zd).map(|(a, b)| a - b).collect();
        let (ya, yte) = products(&yk, nz, &model.param_values, &ez);
        compare(
            &mut worst,
            "Y_k a (rec.)",
            &run(Quantity::Ya),
            &ya,
            amax(&ya),
            s,
        );
        compare(
            &mut worst,
            "Y_k^T e_z (rec.)",
            &run(Quantity::Yte),
            &yte,
            amax(&yte),
            s,
        );
        assert_eq!(n * nz, out.gbar.len());
    }
    eprintln!(
        "{fixture}: {} states, worst relative difference {:.2e} at {}",
        states.len(),
        worst.rel,
        worst.at
    );
    assert!(
        worst.rel < REL_TOL,
        "{fixture}: {:.3e} at {}",
        worst.rel,
        worst.at
    );
}

#[test]
fn rtr_2_0_matches_pinocchio() {
    check("rtr_2_0.json", "robots/rtr_2_0.urdf");
}

#[test]
fn tiago_no_hand_matches_pinocchio() {
    check("tiago_no_hand.json", "robots/tiago_no_hand.urdf");
}

#[test]
fn tiago_dual_matches_pinocchio() {
    // The JSON description adds the radius and the locks to the public URDF.
    check("tiago_dual.json", "robots/tiago_dual.json");
}

#[test]
fn tiago_with_friction_and_armature_matches_pinocchio() {
    // Damping and friction from the URDF's <dynamics> (Pinocchio's parser), offsets and
    // armatures from the JSON's actuators block (Pinocchio's CRBA and RNEA add the armature).
    check("tiago_friction.json", "robots/tiago_friction.json");
}

#[test]
fn omni_3_0_matches_pinocchio() {
    // (3,0): three omni wheels (roller angle 0), the kind and angles from the JSON.
    check("omni_3_0.json", "robots/omni_3_0.json");
}

#[test]
fn omni_3_0_with_swedish_wheels_matches_pinocchio() {
    // (3,0) with roller angles pi/4, -0.3 and 0.5: G changes, the bodies do not.
    check("omni_3_0_swedish.json", "robots/omni_3_0_swedish.json");
}

#[test]
fn a_mecanum_base_matches_pinocchio() {
    // (3,0) over-actuated: four mecanum wheels; z holds the first three wheels' rates, the
    // fourth follows, and B* is 6 x 7.
    check("mecanum_4_0.json", "robots/mecanum_4_0.json");
    // Friction, offset and armature on every actuated joint, the fourth wheel's included.
    check("mecanum_friction.json", "robots/mecanum_friction.json");
}

#[test]
fn a_parked_base_matches_pinocchio() {
    // A fixed base: rtr_2_0 with "platform.kind": "fixed"; q and z are the arm joints, the
    // wheels and caster are locked, and the chassis's parameters have zero regressor columns.
    check("rtr_parked.json", "robots/rtr_parked.json");
}
