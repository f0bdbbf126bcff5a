//! The scenario's numbers checked by key before anything runs: finite, and within a range
//! where one exists.

use super::format::{ArmSpec, RunTable, Scenario, TrajectorySpec};

/// The range a numeric scenario key must lie in.
#[derive(Clone, Copy)]
enum Range {
    /// Any finite value.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite and != 0.
    NonZero,
    /// In (0, 1).
    Fraction,
}

/// Checks one numeric key: finite, and within its range. The message names the key.
fn check(key: &str, v: f64, range: Range) -> Result<(), String> {
    let (ok, need) = match range {
        Range::Finite => (v.is_finite(), "a finite number"),
        Range::Positive => (v.is_finite() && v > 0.0, "a finite number > 0"),
        Range::NonNegative => (v.is_finite() && v >= 0.0, "a finite number >= 0"),
        Range::NonZero => (v.is_finite() && v != 0.0, "a finite number other than 0"),
        Range::Fraction => (v.is_finite() && v > 0.0 && v < 1.0, "a number in (0, 1)"),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("{key} = {v}: must be {need}"))
    }
}

fn check_all(key: &str, vs: &[f64], range: Range) -> Result<(), String> {
    for (i, &v) in vs.iter().enumerate() {
        check(&format!("{key}[{i}]"), v, range)?;
    }
    Ok(())
}

/// Validates every numeric key of a parsed scenario by name.
pub(super) fn validate(s: &Scenario) -> Result<(), String> {
    use Range::*;
    match &s.trajectory {
        None => {}
        Some(TrajectorySpec::Circle { radius, rate }) => {
            check("trajectory.radius", *radius, Positive)?;
            check("trajectory.rate", *rate, NonZero)?;
        }
        Some(TrajectorySpec::Line {
            start,
            heading,
            speed,
        }) => {
            check_all("trajectory.start", start, Finite)?;
            check("trajectory.heading", *heading, Finite)?;
            check("trajectory.speed", *speed, Finite)?;
        }
        Some(TrajectorySpec::FigureEight { size, rate }) => {
            check("trajectory.size", *size, NonZero)?;
            check("trajectory.rate", *rate, NonZero)?;
        }
        Some(TrajectorySpec::Waypoints { times, points }) => {
            check_all("trajectory.times", times, Finite)?;
            for (i, p) in points.iter().enumerate() {
                check_all(&format!("trajectory.points[{i}]"), p, Finite)?;
            }
        }
    }
    match &s.arm {
        ArmSpec::Constant { position } => check_all("arm.position", position, Finite)?,
        ArmSpec::Sine {
            centre,
            amplitude,
            rate,
        } => {
            check_all("arm.centre", centre, Finite)?;
            check_all("arm.amplitude", amplitude, Finite)?;
            check_all("arm.rate", rate, Finite)?;
        }
        ArmSpec::Table { position, .. } => {
            if let Some(p) = position {
                check_all("arm.position", p, Finite)?;
            }
        }
    }
    if !matches!(s.initial.root_pose.len(), 0 | 3) {
        return Err(format!(
            "initial.root_pose: {} entries; give x, y and theta (3), or none for a fixed base",
            s.initial.root_pose.len()
        ));
    }
    check_all("initial.root_pose", &s.initial.root_pose, Finite)?;
    check_all("initial.arm", &s.initial.arm, Finite)?;
    check_all("initial.eta", &s.initial.eta, Finite)?;
    let k = &s.kinematic;
    check("kinematic.k0", k.k0, Positive)?;
    check("kinematic.k1", k.k1, Positive)?;
    check("kinematic.eps", k.eps, Positive)?;
    check("kinematic.gamma", k.gamma, NonNegative)?;
    check("kinematic.t0", k.t0, Finite)?;
    check("kinematic.delta", k.delta, Positive)?;
    if let Some(m) = &s.measured {
        check("measured.q_std", m.q_std, NonNegative)?;
        check("measured.qd_std", m.qd_std, NonNegative)?;
        check("measured.qdd_std", m.qdd_std, NonNegative)?;
        check("measured.tau_std", m.tau_std, NonNegative)?;
    }
    let d = &s.dynamic;
    check("dynamic.lambda", d.lambda, Positive)?;
    if let Some(k) = d.k0_wheels {
        check("dynamic.k0_wheels", k, Positive)?;
    }
    let from_model = match d.gains.as_deref() {
        None | Some("given") => false,
        Some("model") => true,
        Some(other) => {
            return Err(format!(
                "dynamic.gains: unknown gains '{other}' (given, model)"
            ))
        }
    };
    if let Some(k) = d.k0_arm {
        check("dynamic.k0_arm", k, Positive)?;
    } else if d.k0.is_none() && !from_model {
        return Err(
            "dynamic.k0_arm: missing (give k0_arm, a list k0 = [..], or gains = \"model\")".into(),
        );
    }
    if let Some(k) = &d.k0 {
        check_all("dynamic.k0", k, Positive)?;
    }
    if let Some(k) = &d.k_max {
        check_all("dynamic.k_max", k, Positive)?;
    }
    if from_model && d.k0.is_none() {
        // A run's own K(0) replaces the rule's as a whole: a half the run does not give comes
        // from [dynamic], so it must be there.
        let half_missing = |r: &RunTable| {
            (r.k0_wheels.is_some() && r.k0_arm.is_none() && d.k0_arm.is_none())
                || (r.k0_arm.is_some() && r.k0_wheels.is_none() && d.k0_wheels.is_none())
        };
        if let Some((i, r)) = s
            .runs
            .iter()
            .flatten()
            .enumerate()
            .find(|(_, r)| half_missing(r))
        {
            return Err(format!(
                "runs[{i}] ('{}'): with gains = \"model\" a run gives both k0_wheels and k0_arm, or neither",
                r.name
            ));
        }
    }
    if let Some(w) = d.projection {
        check("dynamic.projection", w, Positive)?;
    }
    if let Some(g) = d.natural_gamma {
        check("dynamic.natural_gamma", g, Positive)?;
    }
    match d.gamma {
        Some(g) => check("dynamic.gamma", g, Positive)?,
        None if !from_model => {
            return Err("dynamic.gamma: missing (give gamma, or gains = \"model\")".into())
        }
        None => {}
    }
    for (key, v) in [
        ("dynamic.bandwidth", d.bandwidth),
        ("dynamic.adaptation_rate", d.adaptation_rate),
    ] {
        match v {
            Some(v) if !from_model => {
                return Err(format!(
                    "{key} = {v}: only the gain rule takes it (set gains = \"model\")"
                ))
            }
            Some(v) => check(key, v, Positive)?,
            None => {}
        }
    }
    check("dynamic.guess_factor", d.guess_factor, NonNegative)?;
    let m = &s.simulation;
    check("simulation.t_end", m.t_end, Positive)?;
    check("simulation.log_interval", m.log_interval, Positive)?;
    for (key, v, range) in [
        ("simulation.rtol", m.rtol, Fraction),
        ("simulation.atol", m.atol, Positive),
        ("simulation.max_step", m.max_step, Positive),
        ("simulation.dt", m.dt, Positive),
        ("simulation.control_rate", m.control_rate, Positive),
    ] {
        if let Some(v) = v {
            check(key, v, range)?;
        }
    }
    for (i, r) in s.runs.iter().flatten().enumerate() {
        for (key, v) in [
            ("k0_wheels", r.k0_wheels),
            ("k0_arm", r.k0_arm),
            ("t_end", r.t_end),
            ("log_interval", r.log_interval),
        ] {
            if let Some(v) = v {
                check(&format!("runs[{i}].{key}"), v, Positive)?;
            }
        }
    }
    Ok(())
}
