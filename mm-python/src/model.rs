//! `load()` and the native model: names, parameters, `inspect()`, and the batched evaluation of
//! the reduced model (`eval`) and of its product forms (`control_terms`, `plant_terms`).

use crate::batch::{check_finite, common, evaluate, rows, Rows, States};
use crate::value_error;
use mm_codegen::Evaluator;
use mm_codegen::{report, GenerateOptions};
use mm_runtime::{ParamSet, RobotModel};
use mm_tool::compiled::{is_rtr_2_0, Rtr20};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A parameter set by name: `standard` or `base`.
fn param_set(name: &str) -> PyResult<ParamSet> {
    match name {
        "standard" => Ok(ParamSet::Standard),
        "base" => Ok(ParamSet::Base),
        other => Err(value_error(format!(
            "params: unknown parameter set '{other}' (standard, base)"
        ))),
    }
}

/// Names as owned strings (for Python lists).
fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn set_name(set: ParamSet) -> &'static str {
    match set {
        ParamSet::Standard => "standard",
        ParamSet::Base => "base",
    }
}

/// A parameter vector of a batch: one for every state, or one per state.
enum Params<'a> {
    Shared(&'a [f64]),
    PerState(Rows<'a>),
}

impl Params<'_> {
    fn row(&self, i: usize) -> &[f64] {
        match self {
            Params::Shared(a) => a,
            Params::PerState(r) => r.row(i),
        }
    }
}

/// What evaluates a model: the code `robot_model!` emitted, compiled into the package, or the
/// generator's tapes of the same expressions.
/// The model's code: compiled in (rtr_2_0) or evaluated from the generator's tapes.
pub(crate) enum Backend {
    Compiled(Rtr20),
    Evaluated(Box<Evaluator>),
}

/// A robot's reduced model, loaded from a description (the Python `Model` wraps it).
#[pyclass(frozen, module = "mobile_manipulators._native")]
pub struct NativeModel {
    backend: std::sync::Arc<Backend>,
    compiled: bool,
    set: ParamSet,
    inspect_json: String,
    /// The description and the options it was loaded with (for `to_mjcf`).
    path: PathBuf,
    options: GenerateOptions,
}

/// Loads a description (URDF or JSON) and derives its model, as `robot_model!` does:
/// `drive_wheels` overrides the detected or described wheel joints (right wheel first on a (2,0)
/// platform, q order on a (3,0) one, eta's first); `params` is
/// the parameter set of `param_names`, `param_values` and Y_k by default.
#[pyfunction]
#[pyo3(signature = (path, drive_wheels=None, params="standard"))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    drive_wheels: Option<Vec<String>>,
    params: &str,
) -> PyResult<NativeModel> {
    let set = param_set(params)?;
    let drive_wheels = match drive_wheels {
        None => None,
        Some(w) if w.len() >= 2 => Some(w),
        Some(w) => {
            return Err(value_error(format!(
                "drive_wheels: give the platform's wheel joint names: two on a (2,0) platform, right wheel first, three or four on a (3,0) one in q order, eta's first (got {} names)",
                w.len()
            )))
        }
    };
    let overridden = drive_wheels.is_some();
    py.detach(move || {
        let options = GenerateOptions {
            drive_wheels,
            ..Default::default()
        };
        let kept = options.clone();
        let model = mm_codegen::model_with_options(&path, &options).map_err(value_error)?;
        let inspect_json = serde_json::to_string(&report::inspect(&model)).map_err(value_error)?;
        let bytes = std::fs::read(&path)
            .map_err(|e| value_error(format!("{}: cannot read file: {e}", path.display())))?;
        let compiled = !overridden && is_rtr_2_0(&bytes);
        let backend = if compiled {
            Backend::Compiled(Rtr20)
        } else {
            Backend::Evaluated(Box::new(model.evaluator()))
        };
        Ok(NativeModel {
            backend: std::sync::Arc::new(backend),
            compiled,
            set,
            inspect_json,
            // Kept absolute: `to_mjcf` and `identify` read it again, perhaps after a chdir.
            path: std::fs::canonicalize(&path).unwrap_or(path),
            options: kept,
        })
    })
}

impl Backend {
    /// The model, whichever its code.
    pub(crate) fn robot(&self) -> &(dyn RobotModel + Sync) {
        match self {
            Backend::Compiled(m) => m,
            Backend::Evaluated(m) => &**m,
        }
    }
}

impl NativeModel {
    fn robot(&self) -> &(dyn RobotModel + Sync) {
        self.backend.robot()
    }

    /// The description's path.
    pub(crate) fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// The model's code, shared (a controller keeps it).
    pub(crate) fn backend(&self) -> std::sync::Arc<Backend> {
        self.backend.clone()
    }

    fn set_or_default(&self, params: Option<&str>) -> PyResult<ParamSet> {
        params.map_or(Ok(self.set), param_set)
    }

    /// The parameters of a batch in `set`: the description's values when `a` is `None`, one
    /// vector for every state (1-D), or one per state (k rows).
    fn batch_params<'a>(
        &'a self,
        a: Option<&'a PyReadonlyArrayDyn<'_, f64>>,
        set: ParamSet,
        states: States,
    ) -> PyResult<Params<'a>> {
        let p = self.robot().dims().params(set);
        let Some(a) = a else {
            return Ok(Params::Shared(self.robot().param_values(set)));
        };
        let (r, s) = rows("a", a, p)?;
        if s.single {
            check_finite(s, &[("a", &r)])?;
            Ok(Params::Shared(r.data))
        } else {
            if s.k != states.k {
                return Err(value_error(format!(
                    "'a' has {} states (2-D), the other inputs have {}: give one parameter vector, or one per state",
                    s.k, states.k
                )));
            }
            check_finite(s, &[("a", &r)])?;
            Ok(Params::PerState(r))
        }
    }
}

#[pymethods]
impl NativeModel {
    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.robot().name().to_string()
    }

    /// Whether the model runs code compiled into the package (else the generator's evaluator).
    #[getter]
    fn compiled(&self) -> bool {
        self.compiled
    }

    /// The default parameter set: `standard` or `base`.
    #[getter]
    fn params(&self) -> &'static str {
        set_name(self.set)
    }

    /// Names of q: x, y, theta (none for a fixed base), then the joints.
    #[getter]
    fn q_names(&self) -> Vec<String> {
        owned(self.robot().q_names())
    }

    /// Names of z: the drive wheels, then the manipulator joints.
    #[getter]
    fn z_names(&self) -> Vec<String> {
        owned(self.robot().z_names())
    }

    /// Names of u: the actuated joints (every wheel, then the manipulator joints); more than z
    /// on an over-actuated platform.
    #[getter]
    fn u_names(&self) -> Vec<String> {
        owned(self.robot().u_names())
    }

    /// Units of q (`m` or `rad`).
    #[getter]
    fn q_units(&self) -> Vec<String> {
        owned(self.robot().q_units())
    }

    /// Names of a parameter set.
    fn param_names_of(&self, params: &str) -> PyResult<Vec<String>> {
        let set = param_set(params)?;
        Ok(owned(self.robot().param_names(set)))
    }

    /// The description's values of a parameter set.
    fn param_values_of<'py>(
        &self,
        py: Python<'py>,
        params: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let set = param_set(params)?;
        Ok(PyArray1::from_slice(py, self.robot().param_values(set)))
    }

    /// The standard-to-base map K (p_base x p): a_base = K a.
    #[getter]
    fn base_map<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.robot().dims();
        let k = Array2::from_shape_vec((d.p_base, d.p), self.robot().base_map().to_vec())
            .map_err(value_error)?;
        Ok(k.into_pyarray(py))
    }

    /// The drive-wheel radius r.
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.robot().platform().radius
    }

    /// The largest distance between two wheel centres (2 b on a (2,0) platform, 0 for a fixed
    /// base).
    #[getter]
    fn track(&self) -> f64 {
        self.robot().platform().track
    }

    /// The description's path, as loaded.
    fn source(&self) -> PathBuf {
        self.path.clone()
    }

    /// What `mm inspect --json` prints, as JSON text.
    fn inspect_json(&self) -> String {
        self.inspect_json.clone()
    }

    /// `mm identify --json` on data given as CSV text (`origin` names it in errors): the
    /// fit's JSON text, or with `validate`, the check of that identified description.
    #[pyo3(signature = (text, origin, method="ols", cutoff=None, friction=None, output=None, validate=None))]
    #[allow(clippy::too_many_arguments)]
    fn identify(
        &self,
        py: Python<'_>,
        text: &str,
        origin: PathBuf,
        method: &str,
        cutoff: Option<f64>,
        friction: Option<&str>,
        output: Option<PathBuf>,
        validate: Option<PathBuf>,
    ) -> PyResult<String> {
        use mm_tool::identify::{Method, Request};
        if self.options.drive_wheels.is_some() {
            return Err(value_error(
                "identify: the model was loaded with drive_wheels; identification takes the description's drive wheels (load it without drive_wheels)",
            ));
        }
        let method = match method {
            "ols" => Method::Ols,
            "wls" => Method::Wls,
            "consistent" => Method::Consistent,
            m => {
                return Err(value_error(format!(
                    "method: unknown method '{m}' (ols, wls, consistent)"
                )))
            }
        };
        let friction = friction
            .map(mm_codegen::actuation::Terms::parse_list)
            .transpose()
            .map_err(|e| value_error(format!("friction: {e}")))?;
        py.detach(|| {
            let r = mm_tool::identify::run(&Request {
                robot: &self.path,
                data: &origin,
                data_text: Some(text),
                method,
                cutoff,
                output: output.as_deref(),
                validate: validate.as_deref(),
                friction,
            })
            .map_err(value_error)?;
            if let Some(e) = &r.write_error {
                return Err(value_error(e));
            }
            serde_json::to_string(&r).map_err(value_error)
        })
    }

    /// The robot as a MuJoCo model (MJCF text) and the export's warnings: the platform on a
    /// free joint, or held by the model's x, y, theta (`held`).
    #[pyo3(signature = (held=false, timestep=1e-3))]
    fn to_mjcf(
        &self,
        py: Python<'_>,
        held: bool,
        timestep: f64,
    ) -> PyResult<(String, Vec<String>)> {
        let opts = mm_codegen::mjcf::MjcfOptions::new(held, timestep)
            .map_err(|e| value_error(format!("timestep: {e}")))?;
        py.detach(|| {
            mm_codegen::mjcf_with_options(&self.path, &self.options, &opts)
                .map(|m| (m.xml, m.warnings))
                .map_err(value_error)
        })
    }

    /// Gbar, Q*, C*, D*, F*, B*, C_k and Y_k (with e_z = z - zd, Y_k in `params`) at each state.
    #[pyo3(signature = (q, z, zd, zd_dot, params=None))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        z: PyReadonlyArrayDyn<'py, f64>,
        zd: PyReadonlyArrayDyn<'py, f64>,
        zd_dot: PyReadonlyArrayDyn<'py, f64>,
        params: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let set = self.set_or_default(params)?;
        let d = self.robot().dims();
        let (n, nz, p) = (d.n, d.nz, d.params(set));
        let (q, sq) = rows("q", &q, n)?;
        let (z, sz) = rows("z", &z, nz)?;
        let (zd, s_zd) = rows("zd", &zd, nz)?;
        let (zdd, s_zdd) = rows("zd_dot", &zd_dot, nz)?;
        let states = common(&[("q", sq), ("z", sz), ("zd", s_zd), ("zd_dot", s_zdd)])?;
        check_finite(
            states,
            &[("q", &q), ("z", &z), ("zd", &zd), ("zd_dot", &zdd)],
        )?;
        let a = self.robot().param_values(ParamSet::Standard);
        let robot = self.robot();
        // The quantities in mm eval's order, vectors one-dimensional.
        let outputs: Vec<(&str, Vec<usize>)> = mm_codegen::Quantity::EVAL
            .iter()
            .map(|q| {
                let (rows, cols) = q.shape(n, nz, d.nu, p);
                let shape = if q.is_vector() {
                    vec![rows]
                } else {
                    vec![rows, cols]
                };
                (q.name(), shape)
            })
            .collect();
        let backend = &*self.backend;
        evaluate(py, states, &outputs, |i, out| {
            let (qi, zi, zdi, zddi) = (q.row(i), z.row(i), zd.row(i), zdd.row(i));
            let e_z: Vec<f64> = zi.iter().zip(zdi).map(|(a, b)| a - b).collect();
            if let Backend::Evaluated(m) = backend {
                // One tape for every quantity: shared subexpressions evaluated once.
                m.eval_all(set, qi, zi, zdi, zddi, &e_z, a, out);
                return;
            }
            let (g, out) = out.split_at_mut(n * nz);
            robot.gbar(qi, g);
            let (qs, out) = out.split_at_mut(nz * nz);
            robot.q_star(qi, a, qs);
            let (cs, out) = out.split_at_mut(nz * nz);
            robot.c_star(qi, zi, a, cs);
            let (ds, out) = out.split_at_mut(nz);
            robot.d_star(qi, a, ds);
            let (fs, out) = out.split_at_mut(nz);
            robot.f_star(qi, zi, a, fs);
            let (bs, out) = out.split_at_mut(nz * d.nu);
            robot.b_star(qi, bs);
            let (ck, yk) = out.split_at_mut(nz * nz);
            robot.c_k(qi, zi, a, ck);
            robot.y_k(set, zddi, zdi, &e_z, zi, qi, yk);
        })
    }

    /// The product forms of a control step: Y_a = Y_k a, Y_t_e = Y_k^T e_z and B*, with
    /// e_z = z - zd unless given and `a` in `params` (the description's values unless given).
    #[pyo3(signature = (q, z, zd, zd_dot, e_z=None, a=None, params=None))]
    #[allow(clippy::too_many_arguments)]
    fn control_terms<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        z: PyReadonlyArrayDyn<'py, f64>,
        zd: PyReadonlyArrayDyn<'py, f64>,
        zd_dot: PyReadonlyArrayDyn<'py, f64>,
        e_z: Option<PyReadonlyArrayDyn<'py, f64>>,
        a: Option<PyReadonlyArrayDyn<'py, f64>>,
        params: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let set = self.set_or_default(params)?;
        let d = self.robot().dims();
        let (n, nz, p) = (d.n, d.nz, d.params(set));
        let (q, sq) = rows("q", &q, n)?;
        let (z, sz) = rows("z", &z, nz)?;
        let (zd, s_zd) = rows("zd", &zd, nz)?;
        let (zdd, s_zdd) = rows("zd_dot", &zd_dot, nz)?;
        let mut shapes = vec![("q", sq), ("z", sz), ("zd", s_zd), ("zd_dot", s_zdd)];
        let e = match &e_z {
            Some(e) => {
                let (r, s) = rows("e_z", e, nz)?;
                shapes.push(("e_z", s));
                Some(r)
            }
            None => None,
        };
        let states = common(&shapes)?;
        let mut values = vec![("q", &q), ("z", &z), ("zd", &zd), ("zd_dot", &zdd)];
        if let Some(e) = &e {
            values.push(("e_z", e));
        }
        check_finite(states, &values)?;
        let a = self.batch_params(a.as_ref(), set, states)?;
        let robot = self.robot();
        let outputs = [
            ("Y_a", vec![nz]),
            ("Y_t_e", vec![p]),
            ("B_star", vec![nz, d.nu]),
        ];
        evaluate(py, states, &outputs, |i, out| {
            let (qi, zi, zdi) = (q.row(i), z.row(i), zd.row(i));
            let e_z: Vec<f64> = match &e {
                Some(e) => e.row(i).to_vec(),
                None => zi.iter().zip(zdi).map(|(a, b)| a - b).collect(),
            };
            let (y_a, out) = out.split_at_mut(nz);
            let (y_t_e, b_star) = out.split_at_mut(p);
            robot.control_terms(
                set,
                qi,
                zi,
                zdi,
                zdd.row(i),
                &e_z,
                a.row(i),
                y_a,
                y_t_e,
                b_star,
            );
        })
    }

    /// The reduced forward dynamics zdot = Q*^-1 (B* u - C* z - D*) for torques u and standard
    /// parameters `a` (the description's values unless given).
    #[pyo3(signature = (q, z, u, a=None))]
    fn plant_terms<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        z: PyReadonlyArrayDyn<'py, f64>,
        u: PyReadonlyArrayDyn<'py, f64>,
        a: Option<PyReadonlyArrayDyn<'py, f64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.robot().dims();
        let (q, sq) = rows("q", &q, d.n)?;
        let (z, sz) = rows("z", &z, d.nz)?;
        let (u, su) = rows("u", &u, d.nu)?;
        let states = common(&[("q", sq), ("z", sz), ("u", su)])?;
        check_finite(states, &[("q", &q), ("z", &z), ("u", &u)])?;
        let a = self.batch_params(a.as_ref(), ParamSet::Standard, states)?;
        let robot = self.robot();
        let dict = evaluate(py, states, &[("zdot", vec![d.nz])], |i, out| {
            robot.plant_terms(q.row(i), z.row(i), a.row(i), u.row(i), out);
        })?;
        dict.as_any().get_item("zdot")
    }
}
