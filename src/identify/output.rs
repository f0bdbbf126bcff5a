//! What `mm identify` writes: the results table, the identified description (`-o`), the
//! validation on new data and the residual figure.

use super::data::Data;
use super::fit::{equations, joint_rmse, residual_series, Equations, Identified, Method};
use super::RANK_TOLERANCE;
use mm_runtime::{ParamSet, RobotModel};
use nalgebra::{DMatrix, DVector};
use std::path::Path;

/// The identification as the text `mm identify` prints.
pub fn to_text(r: &Identified) -> String {
    let mut s = format!(
        "{} samples, {} equations ({} joints with torques), method {:?}{}{}\n",
        r.samples,
        r.rows,
        r.joints.len(),
        r.method,
        r.cutoff_hz
            .map(|c| format!(", derivatives low-pass filtered at {c:.3} Hz"))
            .unwrap_or_default(),
        if r.resampled { ", resampled" } else { "" }
    );
    if r.method != Method::Validate {
        s.push_str(&format!(
            "rank {} of {} base parameters (relative tolerance {:e}), condition number {:.3e}\n\n",
            r.rank,
            r.base_names.len(),
            r.rank_tolerance,
            r.condition
        ));
    }
    s.push_str(&format!(
        "{:<28} {:>14} {:>14} {:>12} {:>8}\n",
        "base parameter", "description", "identified", "std", "std %"
    ));
    for i in 0..r.base_names.len() {
        if r.identifiable[i] {
            let rel = match r.base_std_percent[i] {
                Some(p) => format!("{p:.2}"),
                None => "-".into(),
            };
            s.push_str(&format!(
                "{:<28} {:>14.6e} {:>14.6e} {:>12.3e} {:>8}\n",
                r.base_names[i], r.base_nominal[i], r.base_identified[i], r.base_std[i], rel
            ));
        } else {
            s.push_str(&format!(
                "{:<28} {:>14.6e} {:>14} {:>12} {:>8}\n",
                r.base_names[i], r.base_nominal[i], "unidentifiable", "-", "-"
            ));
        }
    }
    for b in &r.margins {
        s.push_str(&format!(
            "\nbody '{}' is at the boundary of physical consistency: the written description raises its second moment about the mass centre by {:.3e} kg m^2 ({} of its largest), so that every principal moment is positive\n",
            b.body,
            b.delta,
            crate::consistent::MARGIN
        ));
    }
    s.push_str(&format!(
        "\n{:<24} {:>14} {:>14}\n",
        "torque RMSE", "description", "identified"
    ));
    for (j, name) in r.joints.iter().enumerate() {
        s.push_str(&format!(
            "{:<24} {:>14.4e} {:>14.4e}\n",
            name, r.rmse_nominal[j], r.rmse_identified[j]
        ));
    }
    if let Some(w) = &r.rmse_written {
        let each: Vec<String> = w.iter().map(|e| format!("{e:.4e}")).collect();
        s.push_str(&format!(
            "torque RMSE of the written description, with its margins: {}\n",
            each.join(", ")
        ));
    }
    s
}

/// A standard parameter vector with the identified base parameters: the description's values
/// moved by the least change that gives them, `a = a_nom + K^+ (a_base - K a_nom)` (K the
/// standard-to-base map). The base parameters fix only combinations of the standard ones; this
/// picks the combination nearest the description.
pub fn standard_estimate<M: RobotModel + ?Sized>(
    model: &M,
    base: &[f64],
) -> crate::Result<Vec<f64>> {
    let d = model.dims();
    let k = DMatrix::from_row_slice(d.p_base, d.p, model.base_map());
    let a_nom = DVector::from_column_slice(model.param_values(ParamSet::Standard));
    let delta = DVector::from_column_slice(base) - &k * &a_nom;
    let k_pinv = k.pseudo_inverse(1e-12).map_err(|e| e.to_string())?;
    let a = a_nom + k_pinv * delta;
    Ok(a.iter().copied().collect())
}

/// One body's standard parameters `[m, m c, I about the body origin]` as a JSON inertial (mass,
/// mass centre, inertia about it); an error names the body if they are not physical.
fn inertial_json(body: &str, p: &[f64]) -> Result<serde_json::Value, String> {
    let m = p[0];
    let low = crate::consistent::min_eigenvalue(p);
    let scale = crate::consistent::pseudo_inertia(p).amax();
    if low < -1e-9 * scale {
        return Err(format!(
            "body '{body}': the identified parameters are not those of a physical body (its pseudo-inertia has the eigenvalue {low:.3e} < 0); use --method consistent"
        ));
    }
    if !(m > 0.0 && m.is_finite()) {
        return Err(format!(
            "body '{body}': the identified mass is {m}, not positive: the least-squares estimate is not physical (more exciting data, or a physically consistent method, is needed)"
        ));
    }
    let c = [p[1] / m, p[2] / m, p[3] / m];
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    // I_c = I_o - m (|c|^2 E - c c^T), in the order ixx, ixy, iyy, ixz, iyz, izz of p[4..].
    let ixx = p[4] - m * (cc - c[0] * c[0]);
    let ixy = p[5] + m * c[0] * c[1];
    let iyy = p[6] - m * (cc - c[1] * c[1]);
    let ixz = p[7] + m * c[0] * c[2];
    let iyz = p[8] + m * c[1] * c[2];
    let izz = p[9] - m * (cc - c[2] * c[2]);
    Ok(serde_json::json!({
        "mass": m,
        "origin": { "xyz": c },
        "inertia": { "ixx": ixx, "ixy": ixy, "ixz": ixz, "iyy": iyy, "iyz": iyz, "izz": izz },
    }))
}

/// The identified description in the project's JSON format: the description `robot` (a URDF,
/// referenced by its absolute path, or a JSON description, copied) with `inertials` overrides
/// that give every body the standard parameters `a` (the body's own link carries the body's
/// mass properties, the other links merged into it none), and, when the model has friction and
/// actuator terms, an `actuators` block with those terms and every joint's identified values.
pub fn identified_description(
    robot: &Path,
    mechanism: &mm_codegen::Mechanism,
    a: &[f64],
) -> crate::Result<serde_json::Value> {
    let abs =
        std::fs::canonicalize(robot).map_err(crate::Error::io(robot, "cannot resolve the path"))?;
    let mut out = if robot.extension().is_some_and(|e| e == "json") {
        let text =
            std::fs::read_to_string(robot).map_err(crate::Error::io(robot, "cannot read file"))?;
        let mut v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", robot.display()))?;
        if let Some(u) = v.get("urdf").and_then(|u| u.as_str()) {
            let dir = abs.parent().unwrap_or(Path::new("/"));
            v["urdf"] = serde_json::Value::String(dir.join(u).display().to_string());
        }
        v
    } else {
        serde_json::json!({ "urdf": abs.display().to_string() })
    };
    let mut inertials = serde_json::Map::new();
    for (b, body) in mechanism.bodies.iter().enumerate() {
        let p = &a[10 * b..10 * b + 10];
        inertials.insert(body.name.clone(), inertial_json(&body.name, p)?);
        for link in &body.links[1..] {
            inertials.insert(
                link.clone(),
                serde_json::json!({ "mass": 0.0, "inertia": {} }),
            );
        }
    }
    if let Some(old) = out.get("inertials").and_then(|v| v.as_object()) {
        for (k, v) in old {
            inertials.entry(k.clone()).or_insert_with(|| v.clone());
        }
    }
    out["inertials"] = serde_json::Value::Object(inertials);
    let actuators = mechanism.actuator_params();
    match out.as_object_mut() {
        // The identified values replace the description's block; a model without terms
        // (identified with `--friction none`) drops it, so that no term comes back unfitted.
        Some(o) if actuators.is_empty() => {
            o.remove("actuators");
        }
        _ => out["actuators"] = actuators_json(mechanism, &a[a.len() - actuators.len()..])?,
    }
    Ok(out)
}

/// The `actuators` block of an identified description: the enabled terms, the Coulomb
/// smoothing, and each joint's values `values` (in [`mm_codegen::Mechanism::actuator_params`]
/// order); an error names a negative friction or armature.
fn actuators_json(
    mechanism: &mm_codegen::Mechanism,
    values: &[f64],
) -> Result<serde_json::Value, String> {
    let u_names = mechanism.u_names();
    let mut joints = serde_json::Map::new();
    for (ap, &v) in mechanism.actuator_params().iter().zip(values) {
        let name = &u_names[ap.u];
        if ap.term.non_negative() && v < 0.0 {
            return Err(format!(
                "joint '{name}': the identified {} = {v:.6e} (the {} term) is negative, not physical; use --method consistent",
                ap.term.field(),
                ap.term.name(),
            ));
        }
        let entry = joints
            .entry(name.clone())
            .or_insert_with(|| serde_json::json!({}));
        entry[ap.term.field()] = serde_json::json!(v);
    }
    Ok(serde_json::json!({
        "terms": mechanism.actuation.terms.names(),
        "coulomb_velocity": mechanism.actuation.coulomb_velocity,
        "joints": joints,
    }))
}

/// The same table for new data without fitting: the description's base parameters (`model`)
/// against those of an identified model (`identified`, the same robot), on `data`.
pub fn validate<M: RobotModel + ?Sized, N: RobotModel + ?Sized>(
    model: &M,
    identified: &N,
    mut data: Data,
    cutoff: Option<f64>,
    origin: &Path,
) -> crate::Result<Identified> {
    let d = model.dims();
    if identified.dims() != d
        || identified.param_names(ParamSet::Base) != model.param_names(ParamSet::Base)
    {
        return Err(format!(
            "the identified description is not of this robot: its base parameters ({}, {} friction and actuator parameters) differ from the robot's ({}, {}; --friction sets the robot's terms)",
            identified.param_names(ParamSet::Base).len(),
            identified.actuator_params().len(),
            d.p_base,
            model.actuator_params().len()
        ).into());
    }
    let Equations {
        fc,
        joints,
        used,
        w,
        y,
    } = equations(model, &mut data, cutoff, origin)?;
    let m = data.t.len();
    let a_nom = model.param_values(ParamSet::Base).to_vec();
    let a_id = identified.param_values(ParamSet::Base).to_vec();
    let rows = w.nrows();
    let residuals = residual_series(&w, &y, [&a_nom, &a_id], &data.t, &used, joints.len());
    Ok(Identified {
        joints: joints
            .iter()
            .map(|&i| model.z_names()[i].to_string())
            .collect(),
        rmse_nominal: joint_rmse(&w, &y, &a_nom, joints.len(), used.len()),
        rmse_identified: joint_rmse(&w, &y, &a_id, joints.len(), used.len()),
        method: Method::Validate,
        samples: m,
        rows,
        cutoff_hz: fc,
        resampled: data.resampled,
        base_names: model
            .param_names(ParamSet::Base)
            .iter()
            .map(|s| s.to_string())
            .collect(),
        base_std_percent: vec![None; d.p_base],
        base_nominal: a_nom,
        base_identified: a_id,
        base_std: vec![0.0; d.p_base],
        margins: Vec::new(),
        rmse_written: None,
        write_error: None,
        identifiable: vec![true; d.p_base],
        rank: d.p_base,
        rank_tolerance: RANK_TOLERANCE,
        condition: f64::NAN,
        residuals,
        standard_identified: None,
        min_pseudo_inertia_eigenvalue: None,
    })
}

/// The residual figure: one panel per joint, the description's and the fit's residuals.
pub fn residual_figure(r: &Identified, path: &Path) -> crate::Result<()> {
    use mm_runtime::plot::{Figure, Panel, Series};
    // Each joint's traces clipped at RESIDUAL_CLIP times its larger RMSE, so that a few
    // outliers (a filter's edge, a spike in the data) do not flatten the rest: (the clipped
    // traces, the limit, whether any point was cut), once per joint.
    let clipped: Vec<(Traces, f64, bool)> = r
        .residuals
        .iter()
        .enumerate()
        .map(|(j, pair)| {
            let lim = clip_limit(r, j);
            let cut = pair.iter().flatten().any(|p| p.1.abs() > lim);
            let traces = pair.clone().map(|s| {
                s.into_iter()
                    .map(|(t, e)| (t, e.clamp(-lim, lim)))
                    .collect()
            });
            (traces, lim, cut)
        })
        .collect();
    let panels = r
        .joints
        .iter()
        .zip(&clipped)
        .enumerate()
        .map(|(j, (name, ([nom, id], lim, cut)))| {
            Panel::new(
                format!(
                    "{name}: RMSE {:.3e} (description), {:.3e} (identified){}",
                    r.rmse_nominal[j],
                    r.rmse_identified[j],
                    if *cut {
                        format!("; clipped at +-{lim:.2e}")
                    } else {
                        String::new()
                    }
                ),
                "t [s]",
                "measured - predicted [N m or N]",
            )
            // The description's residual thin on top of the identified one, so that both show
            // where they agree.
            .with(Series::new("identified", id, 0).width(3))
            .with(Series::new("description", nom, 3).width(1))
        })
        .collect();
    Ok(Figure::column(panels).save(path)?)
}

/// One joint's residual traces in the figure: the description's and the fit's (t, residual).
type Traces = [Vec<(f64, f64)>; 2];

/// The residual figure's traces are clipped at this many times the joint's larger RMSE.
pub const RESIDUAL_CLIP: f64 = 5.0;

/// Joint `j`'s clip limit in the residual figure (none where both RMSEs are 0: exact data).
fn clip_limit(r: &Identified, j: usize) -> f64 {
    let lim = RESIDUAL_CLIP * r.rmse_nominal[j].max(r.rmse_identified[j]);
    if lim > 0.0 {
        lim
    } else {
        f64::INFINITY
    }
}
