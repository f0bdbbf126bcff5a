//! What the `mm inspect` and `mm eval` commands print.

use crate::error::{Error, Result};
use crate::expr::OpCount;
use crate::mechanism::LockedJoint;
use crate::model::{Model, ParamSet};
use crate::quantity::Quantity;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// One parameter with its value.
#[derive(Serialize)]
pub struct NamedValue {
    /// Name.
    pub name: String,
    /// Value from the description.
    pub value: f64,
}

/// One base parameter.
#[derive(Serialize)]
pub struct BaseParam {
    /// Name (the standard parameter whose regressor column it keeps).
    pub name: String,
    /// Value from the description.
    pub value: f64,
    /// The combination of standard parameters it stands for.
    pub definition: String,
}

/// A body after merging.
#[derive(Serialize)]
pub struct BodyReport {
    /// Body name (its frame's link).
    pub name: String,
    /// The joint that moves it (`None` for the platform).
    pub joint: Option<String>,
    /// The links merged into it.
    pub links: Vec<String>,
}

/// Everything `mm inspect` reports.
#[derive(Serialize)]
pub struct Inspection {
    /// Robot name.
    pub robot: String,
    /// Description file.
    pub source: String,
    /// The root link (its frame's planar pose is (x, y, theta)).
    pub root_link: String,
    /// q.
    pub coordinates: Vec<String>,
    /// z = (eta, qdot_r).
    pub z: Vec<String>,
    /// Names of u: the actuated joints (z's joints, plus the wheels whose rates follow from eta
    /// on an over-actuated platform).
    pub u: Vec<String>,
    /// The drive kind: `differential`, `omnidirectional` or `fixed`.
    pub platform: &'static str,
    /// The wheel joints in q and u order (right first on a (2,0) platform); the first m are
    /// eta.
    pub drive_wheels: Vec<String>,
    /// The rate of each wheel after the first m per unit rate of each entry of eta (a mecanum
    /// base's fourth wheel); empty unless the platform is over-actuated.
    pub dependent_wheel_rates: Vec<Vec<f64>>,
    /// Wheel radius r.
    pub wheel_radius: f64,
    /// Per wheel: where its centre (the point of its axis its contact point lies under) comes
    /// from: `"collision cylinder"` (the cylinder's centre projected onto the axis) or
    /// `"joint origin"` (no collision cylinder along the axis).
    pub wheel_centres_from: Vec<&'static str>,
    /// Per wheel: its centre in the root frame.
    pub wheel_centres: Vec<[f64; 3]>,
    /// The largest distance between two wheel centres (2 b on a (2,0) platform).
    pub track: f64,
    /// The point the kinematic law tracks in the root frame (the axle midpoint of a (2,0)
    /// platform).
    pub tracked_point: [f64; 3],
    /// Each wheel's roller angle gamma (rad; 0 on a (2,0) platform).
    pub roller_angles: Vec<f64>,
    /// Root-frame (v_x, v_y, omega) per unit wheel rate (rows), one column per wheel.
    pub platform_velocity_map: Vec<Vec<f64>>,
    /// Locked joints.
    pub locked_joints: Vec<LockedJoint>,
    /// The friction and actuator terms of the actuated joints (empty: none, the default).
    pub friction_terms: Vec<&'static str>,
    /// Smoothing velocity v_s of the Coulomb term (0: sign(v)).
    pub coulomb_velocity: f64,
    /// Warnings about the description.
    pub warnings: Vec<String>,
    /// Bodies after merging.
    pub bodies: Vec<BodyReport>,
    /// Standard parameters with their values.
    pub parameters: Vec<NamedValue>,
    /// Number of base parameters.
    pub base_parameter_count: usize,
    /// Relative tolerance of the base-parameter rank decision.
    pub base_parameter_tolerance: f64,
    /// The base parameters.
    pub base_parameters: Vec<BaseParam>,
    /// The Property 2 verdict.
    pub property2: crate::model::Property2,
    /// Operation counts per emitted quantity (the chosen forms).
    pub op_counts: BTreeMap<String, OpCount>,
    /// The strategy asked for (`auto`, `closed` or `recursive`).
    pub strategy: crate::strategy::Strategy,
    /// Per quantity: operations of the closed form and of the recursion, and the form emitted.
    pub forms: Vec<crate::strategy::Choice>,
    /// Operations of the fused `control_terms` and `step_terms` in each form.
    pub fused: Vec<crate::model::FusedOps>,
    /// Generation times, milliseconds.
    pub generation_ms: BTreeMap<String, f64>,
    /// Number of nodes in the expression DAG.
    pub dag_nodes: usize,
}

/// `c_1 eta_1 + c_2 eta_2 + ...`: a combination of the wheel rates eta.
fn eta_combination(c: &[f64]) -> String {
    c.iter()
        .enumerate()
        .map(|(i, v)| format!("{v} eta_{}", i + 1))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// Builds the inspection report of a model.
pub fn inspect(model: &Model) -> Inspection {
    let m = &model.mechanism;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let t = &model.timings;
    Inspection {
        robot: m.name.clone(),
        source: m.source.display().to_string(),
        root_link: m.root_link.clone(),
        coordinates: m.coords.clone(),
        z: m.z_names(),
        u: m.u_names(),
        platform: m.platform.kind.name(),
        drive_wheels: m.platform.wheels.to_vec(),
        dependent_wheel_rates: m.platform.followers.clone(),
        wheel_radius: m.platform.radius,
        wheel_centres_from: m
            .platform
            .centre_from_cylinder
            .iter()
            .map(|&c| {
                if c {
                    "collision cylinder"
                } else {
                    "joint origin"
                }
            })
            .collect(),
        wheel_centres: m.platform.centres.iter().map(|c| (*c).into()).collect(),
        track: m.platform.track,
        tracked_point: m.platform.tracked_point.into(),
        roller_angles: m.platform.roller_angles.clone(),
        platform_velocity_map: (0..3)
            .map(|r| m.platform.velocity_map.iter().map(|c| c[r]).collect())
            .collect(),
        locked_joints: m.locked.clone(),
        friction_terms: m.actuation.terms.names(),
        coulomb_velocity: m.actuation.coulomb_velocity,
        warnings: m.warnings.clone(),
        bodies: m
            .bodies
            .iter()
            .map(|b| BodyReport {
                name: b.name.clone(),
                joint: b.joint.as_ref().map(|j| j.name.clone()),
                links: b.links.clone(),
            })
            .collect(),
        parameters: model
            .param_names
            .iter()
            .zip(&model.param_values)
            .map(|(n, &v)| NamedValue {
                name: n.clone(),
                value: v,
            })
            .collect(),
        base_parameter_count: model.base.independent.len(),
        base_parameter_tolerance: model.base.tolerance,
        base_parameters: model
            .base_param_names()
            .into_iter()
            .zip(model.base_param_values())
            .zip(model.base_param_definitions())
            .map(|((name, value), definition)| BaseParam {
                name,
                value,
                definition,
            })
            .collect(),
        property2: model.property2.clone(),
        op_counts: model
            .op_counts()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
        strategy: model.strategy,
        forms: model.choices.clone(),
        fused: model.fused_op_counts(),
        generation_ms: [
            ("derive", ms(t.derive)),
            ("property2", ms(t.property2)),
            ("regressor", ms(t.regressor)),
            ("base_parameters", ms(t.base_params)),
            ("strategies", ms(t.strategies)),
            ("total", ms(t.total)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect(),
        dag_nodes: model.graph.len(),
    }
}

impl Inspection {
    /// The line saying where the wheel centres (and so the contact points) come from.
    fn wheel_centre_line(&self, s: &mut String) {
        use std::fmt::Write;
        let from = &self.wheel_centres_from;
        let all = |w: &str| from.iter().all(|f| *f == w);
        let _ = if all("collision cylinder") {
            writeln!(
                s,
                "wheel centres: the collision cylinders' centres, projected onto the wheels' axes (the contact points lie r below them)"
            )
        } else if all("joint origin") {
            writeln!(
                s,
                "wheel centres: the wheel joints' origins (no collision cylinder along the axes; the contact points lie r below them)"
            )
        } else {
            let each: Vec<String> = self
                .drive_wheels
                .iter()
                .zip(from)
                .map(|(w, f)| format!("{w}: {f}"))
                .collect();
            writeln!(
                s,
                "wheel centres (the contact points lie r below them): {}",
                each.join("; ")
            )
        };
    }

    /// The lines about the platform: its wheels, geometry and velocity map.
    fn platform_lines(&self, s: &mut String) {
        use std::fmt::Write;
        let p = &self.tracked_point;
        match self.platform {
            "fixed" => {
                let _ = writeln!(s, "platform: fixed base (no pose, no wheels)");
                return;
            }
            "omnidirectional" => {
                let _ = writeln!(
                    s,
                    "omnidirectional wheels: {}; roller angles (rad) = {}; radius r = {}; largest distance between wheel centres = {}; wheel-centre centroid in {} frame = ({}, {}, {})",
                    self.drive_wheels.join(", "),
                    self.roller_angles
                        .iter()
                        .map(|g| g.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    self.wheel_radius,
                    self.track,
                    self.root_link,
                    p[0],
                    p[1],
                    p[2]
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "drive wheels (right first): {}; radius r = {}; track 2b = {}; axle midpoint in {} frame = ({}, {}, {})",
                    self.drive_wheels.join(", "),
                    self.wheel_radius,
                    self.track,
                    self.root_link,
                    p[0],
                    p[1],
                    p[2]
                );
            }
        }
        self.wheel_centre_line(s);
        let row = |r: usize| eta_combination(&self.platform_velocity_map[r]);
        let _ = writeln!(
            s,
            "platform velocity per wheel rate: v_x = {}, v_y = {}, omega = {}",
            row(0),
            row(1),
            row(2)
        );
        let m = self.drive_wheels.len() - self.dependent_wheel_rates.len();
        for (name, rates) in self.drive_wheels[m..]
            .iter()
            .zip(&self.dependent_wheel_rates)
        {
            let _ = writeln!(
                s,
                "over-actuated: the rate of {name} is {}; its torque is in u, and the controllers allocate the wheel torques by minimum norm",
                eta_combination(rates)
            );
        }
    }

    /// The line that says which friction and actuator terms the model has.
    fn friction_line(&self) -> String {
        if self.friction_terms.is_empty() {
            return "friction and actuator terms: none (enable them in a JSON description's actuators block)".into();
        }
        let shape = if self.coulomb_velocity > 0.0 {
            format!("tanh(v / {})", self.coulomb_velocity)
        } else {
            "sign(v)".into()
        };
        format!(
            "friction and actuator terms: {} (Coulomb shape {shape}), per actuated joint after the inertial parameters",
            self.friction_terms.join(", ")
        )
    }

    /// The human-readable form.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "robot {} ({})", self.robot, self.source);
        let _ = writeln!(
            s,
            "coordinates q (N = {}): {}",
            self.coordinates.len(),
            self.coordinates.join(", ")
        );
        let _ = writeln!(
            s,
            "velocities z (m + p = {}): {}",
            self.z.len(),
            self.z.join(", ")
        );
        if self.u != self.z {
            let _ = writeln!(
                s,
                "torques u (NU = {}): {}",
                self.u.len(),
                self.u.join(", ")
            );
        }
        self.platform_lines(&mut s);
        if self.locked_joints.is_empty() {
            let _ = writeln!(s, "locked joints: none");
        } else {
            let _ = writeln!(s, "locked joints:");
            for l in &self.locked_joints {
                let _ = writeln!(s, "  {} at {} ({:?})", l.joint, l.value, l.reason);
            }
        }
        let _ = writeln!(s, "{}", self.friction_line());
        for w in &self.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        let _ = writeln!(s, "bodies ({}):", self.bodies.len());
        for b in &self.bodies {
            let _ = writeln!(
                s,
                "  {} [{}] links: {}",
                b.name,
                b.joint.as_deref().unwrap_or(if self.platform == "fixed" {
                    "fixed"
                } else {
                    "x, y, theta"
                }),
                b.links.join(", ")
            );
        }
        let _ = writeln!(s, "standard parameters ({}):", self.parameters.len());
        for p in &self.parameters {
            let _ = writeln!(s, "  {:<32} {:>14.8}", p.name, p.value);
        }
        let _ = writeln!(
            s,
            "base parameters: {} (rank-revealing QR, relative tolerance {:e})",
            self.base_parameter_count, self.base_parameter_tolerance
        );
        for p in &self.base_parameters {
            let _ = writeln!(s, "  {:<32} {:>14.8} = {}", p.name, p.value, p.definition);
        }
        let p2 = &self.property2;
        let _ = writeln!(
            s,
            "Property 2: dQ*/dt = (C* + C_k) + (C* + C_k)^T {} (largest residual {:.1e} of max |dQ*/dt|, |C*|, tolerance {:.0e}, dQ*/dt by dual numbers at {} random states and parameter vectors); C_k {} (derived max |C_k| / max |C*| = {:.1e})",
            if p2.holds { "holds" } else { "FAILS" },
            p2.residual,
            p2.tolerance,
            p2.samples,
            if p2.c_k_is_zero {
                "= 0 (Christoffel factorization), emitted as zero"
            } else {
                "is nonzero and emitted as derived"
            },
            p2.max_relative_c_k,
        );
        let _ = writeln!(
            s,
            "forms (strategy {}; operations, shared subexpressions once per quantity):",
            serde_json::to_value(self.strategy)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default()
        );
        let _ = writeln!(
            s,
            "  {:<8} {:>10} {:>10}  emitted",
            "", "closed", "recursive"
        );
        for c in &self.forms {
            let _ = writeln!(
                s,
                "  {:<14} {:>10} {:>10}  {}",
                c.quantity,
                c.closed.total(),
                c.recursive
                    .map_or_else(|| "-".to_string(), |r| r.total().to_string()),
                if c.chosen == crate::strategy::Strategy::Recursive {
                    "recursive"
                } else {
                    "closed"
                }
            );
        }
        for f in &self.fused {
            let _ = writeln!(
                s,
                "  {:<14} {:>10} {:>10}  emitted {}",
                f.function,
                f.closed.total(),
                f.recursive
                    .map_or_else(|| "-".to_string(), |r| r.total().to_string()),
                f.emitted.total()
            );
        }
        let _ = writeln!(
            s,
            "operation counts of the emitted forms (adds, muls, trig):"
        );
        for (k, v) in &self.op_counts {
            let _ = writeln!(s, "  {:<8} {:>8} {:>8} {:>6}", k, v.adds, v.muls, v.trig);
        }
        let _ = writeln!(s, "expression DAG: {} nodes", self.dag_nodes);
        let _ = write!(s, "generation time (ms):");
        for (k, v) in &self.generation_ms {
            let _ = write!(s, " {k} {v:.1};");
        }
        s.push('\n');
        s
    }
}

/// One state of an `mm eval` input file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// q (N).
    pub q: Vec<f64>,
    /// z (m+p).
    pub z: Vec<f64>,
    /// zd (m+p).
    pub zd: Vec<f64>,
    /// zd_dot (m+p).
    pub zd_dot: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StatesFile {
    states: Vec<State>,
}

/// One evaluation in `mm eval`'s output: each quantity of [`Quantity::EVAL`] by its name, a
/// matrix as a list of rows, a vector as a list.
pub type EvalOut = serde_json::Map<String, serde_json::Value>;

/// `mm eval`'s output.
#[derive(Serialize)]
pub struct EvalReport {
    /// Robot name.
    pub robot: String,
    /// q names (G's rows).
    pub q_names: Vec<String>,
    /// z names (the rows of Q*, C*, D*, F*, B*, Y_k and C_k; the columns of G, Q*, C*, C_k).
    pub z_names: Vec<String>,
    /// u names: the actuated joints, B*'s columns (one more than z on a four-wheel mecanum
    /// base).
    pub u_names: Vec<String>,
    /// Parameter names (standard or base: Y_k's columns).
    pub param_names: Vec<String>,
    /// Their values.
    pub param_values: Vec<f64>,
    /// Wheel radius.
    pub wheel_radius: f64,
    /// One entry per state.
    pub evaluations: Vec<EvalOut>,
}

fn rows(v: &[f64], cols: usize) -> Vec<Vec<f64>> {
    if cols == 0 {
        return Vec::new();
    }
    v.chunks(cols).map(|c| c.to_vec()).collect()
}

/// Parses an `mm eval` states file; `path` names the file in errors.
pub fn parse_states(text: &str, path: &Path) -> Result<Vec<State>> {
    let f: StatesFile = serde_json::from_str(text).map_err(|e| Error::Syntax {
        path: path.to_path_buf(),
        message: crate::error::one_line(e),
    })?;
    Ok(f.states)
}

/// Checks the vectors of state `i`: each (name, values, needed length) has that length and
/// finite entries. The message names the state, the vector and the entry.
pub fn check_state(i: usize, parts: &[(&str, &[f64], usize)]) -> std::result::Result<(), String> {
    for &(what, v, len) in parts {
        if v.len() != len {
            return Err(format!(
                "state {i}: '{what}' has {} entries, the model needs {len}",
                v.len()
            ));
        }
        if let Some((j, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!("state {i}: '{what}'[{j}] = {x}: must be finite"));
        }
    }
    Ok(())
}

/// Evaluates a model at states, as `mm eval` prints it.
pub fn evaluate(model: &Model, states: &[State], set: ParamSet, path: &Path) -> Result<EvalReport> {
    let m = &model.mechanism;
    let (n, nz) = (m.n(), m.nz());
    let (param_names, param_values) = model.params(set);
    let evaluator = model.closed_evaluator();
    let mut evaluations = Vec::with_capacity(states.len());
    for (i, s) in states.iter().enumerate() {
        check_state(
            i,
            &[
                ("q", &s.q, n),
                ("z", &s.z, nz),
                ("zd", &s.zd, nz),
                ("zd_dot", &s.zd_dot, nz),
            ],
        )
        .map_err(|message| Error::Input {
            path: path.to_path_buf(),
            message,
        })?;
        let mut inputs = Vec::with_capacity(model.layout().len());
        inputs.extend_from_slice(&s.q);
        inputs.extend_from_slice(&s.z);
        inputs.extend_from_slice(&s.zd);
        inputs.extend_from_slice(&s.zd_dot);
        inputs.extend(s.z.iter().zip(&s.zd).map(|(z, zd)| z - zd));
        let e = evaluator.eval(set, &inputs, &model.param_values);
        let mut out = EvalOut::new();
        for q in Quantity::EVAL {
            let v = e
                .get(q)
                .expect("the evaluator computes every quantity of EVAL");
            let (_, cols) = q.shape(n, nz, model.layout().n_u, evaluator.y_cols(set));
            let value = if q.is_vector() {
                serde_json::json!(v)
            } else {
                serde_json::json!(rows(v, cols))
            };
            out.insert(q.name().to_string(), value);
        }
        evaluations.push(out);
    }
    Ok(EvalReport {
        robot: m.name.clone(),
        q_names: m.coords.clone(),
        z_names: m.z_names(),
        u_names: m.u_names(),
        param_names,
        param_values,
        wheel_radius: m.platform.radius,
        evaluations,
    })
}
