//! Identification of the base inertial parameters from measured data (`mm identify`).
//!
//! **Data.** A CSV file with a header: column `t` (s, strictly increasing), then any of
//! `q:<name>` (a coordinate of q: `x`, `y`, `theta` or a joint), `qd:<joint>` and
//! `qdd:<joint>` (rates and accelerations of the entries of z: the drive wheels and the
//! manipulator joints) and `tau:<joint>` (the actuator's torque in N m, or force in N), in SI
//! units. Coordinates that are absent are at rest at 0, so an arm identified with the base parked
//! is one file. Every field must be a finite number: an empty field, `NaN` or text is an error
//! naming the file, line and column, and nothing is fitted.
//!
//! **Derivatives.** A rate or acceleration that the file does not give comes from the position
//! (or the rate): the signal is low-pass filtered without phase lag (a second-order Butterworth
//! filter run forward and backward, so fourth order in magnitude, cut-off `--cutoff`, default
//! the smaller of 10 Hz and a fifth of the sampling rate) and differentiated by central
//! differences; the `ceil(fs / cutoff)` samples at either end, where the filter has not
//! settled, give no rows. The measured torques are filtered the same way when any derivative is
//! computed, so that the equations see one delay-free bandwidth. Non-uniform sampling is first
//! resampled by linear interpolation onto the uniform grid of the same span and count.
//!
//! **Rows.** At every sample the model gives `Y_base(zdot, z, 0, z, q) a_base = B* u`
//! (Q* zdot + C* z + D* + F*(z) = B* u with z_d = z and e_z = 0); only the entries of z with a `tau:`
//! column give rows.
//!
//! **Identifiability.** The stacked regressor's columns are scaled to unit norm and factored by
//! the generator's rank-revealing pivoted QR; a base parameter is identifiable when its pivot
//! exceeds `RANK_TOLERANCE` times the largest. The others are reported as unidentifiable and
//! held at their description values.
//!
//! **Methods.** `ols`: least squares on the identifiable base parameters. `wls`: each joint's
//! rows weighted by the inverse of that joint's residual standard deviation from a first OLS
//! fit. Standard deviations come from the residual covariance, `sigma^2 (W^T W)^-1`.
//! `consistent`: the standard parameters with every body physical ([`crate::consistent`]); the
//! deviations reported are the unconstrained fit's.
//!
//! **Output.** The identified description (`-o`, [`identified_description`]) is the description
//! with `inertials` overrides; its standard parameters are the consistent fit's, or for least
//! squares the description's moved by the least change that gives the identified base
//! parameters ([`standard_estimate`]). A body that is not physical is refused.

use mm_runtime::RobotModel;
use std::path::Path;

mod data;
mod filter;
mod fit;
mod output;

pub use data::{parse_csv, read_csv, Data};
pub use filter::filtfilt;
pub use fit::{
    excited_columns, identify, strictly_physical_bodies, BodyMargin, Identified, Method,
};
pub use output::{
    identified_description, residual_figure, standard_estimate, to_text, validate, RESIDUAL_CLIP,
};

/// Relative pivot below which a base parameter counts as unidentifiable from the data.
pub const RANK_TOLERANCE: f64 = 1e-8;

/// The default cut-off frequency, Hz (or a fifth of the sampling rate, if lower).
pub const DEFAULT_CUTOFF: f64 = 10.0;

/// What `mm identify` is asked.
pub struct Request<'a> {
    /// The robot description.
    pub robot: &'a Path,
    /// The data file (or, with [`Request::data_text`], the name its errors give the data).
    pub data: &'a Path,
    /// The data's CSV text, read instead of the file `data` (the Python package's data frames).
    pub data_text: Option<&'a str>,
    /// The method.
    pub method: Method,
    /// The low-pass cut-off, Hz.
    pub cutoff: Option<f64>,
    /// Where to write the identified description.
    pub output: Option<&'a Path>,
    /// An identified description to check instead of fitting.
    pub validate: Option<&'a Path>,
    /// Friction and actuator terms to identify, replacing the description's (`None`: the
    /// description's, none unless it enables some).
    pub friction: Option<mm_codegen::actuation::Terms>,
}

/// Runs `mm identify`: the compiled-in model for rtr_2_0 (without friction terms), the
/// generator's evaluator otherwise.
pub fn run(req: &Request<'_>) -> crate::Result<Identified> {
    let mut desc = mm_codegen::load_description(req.robot).map_err(|e| e.to_string())?;
    let other = match req.validate {
        Some(v) => Some(mm_codegen::load_model(v).map_err(|e| e.to_string())?),
        None => None,
    };
    // The terms asked for; when validating, by default those of the identified description.
    let terms = req
        .friction
        .or_else(|| other.as_ref().map(|o| o.mechanism.actuation.terms));
    if let Some(terms) = terms {
        desc.options.actuation.terms = terms;
    }
    let mech = mm_codegen::mechanism::build(&desc).map_err(|e| e.to_string())?;
    let model = mm_codegen::Model::build(mech);
    let bytes =
        std::fs::read(req.robot).map_err(crate::Error::io(req.robot, "cannot read file"))?;
    let evaluated;
    let compiled =
        crate::compiled::is_rtr_2_0(&bytes) && model.mechanism.actuation.terms.is_empty();
    let m: &dyn RobotModel = if compiled {
        &crate::compiled::Rtr20
    } else {
        evaluated = model.evaluator();
        &evaluated
    };
    let data = request_data(req, m)?;
    if let Some(other) = &other {
        let other = other.evaluator();
        return validate(m, &other, data, req.cutoff, req.data);
    }
    let mut r = identify(m, data, req.method, req.cutoff, req.data)?;
    if let Some(out) = req.output {
        // The fit stands even where its description cannot be written: the table is printed,
        // then the refusal.
        r.write_error = write_identified(req.robot, &model, m, &mut r, out)
            .and_then(|()| read_back(req, m, &mut r, out))
            .err();
    }
    Ok(r)
}

/// The request's data: its text, or its file.
fn request_data(req: &Request<'_>, m: &dyn RobotModel) -> crate::Result<Data> {
    match req.data_text {
        Some(text) => parse_csv(text, req.data, m),
        None => read_csv(req.data, m),
    }
}

/// `-o`, after writing: the written description loads (a description the loader would refuse
/// is an error here, not later), and where a body needed a margin, its torque RMSE on the same
/// data ([`Identified::rmse_written`]: the margins' effect on the fit).
fn read_back(
    req: &Request<'_>,
    m: &dyn RobotModel,
    r: &mut Identified,
    out: &Path,
) -> Result<(), String> {
    let written = mm_codegen::load_model(out)
        .map_err(|e| format!("the written description does not load back: {e}"))?;
    if !r.margins.is_empty() {
        let data = request_data(req, m)?;
        let v = validate(m, &written.evaluator(), data, req.cutoff, req.data)?;
        r.rmse_written = Some(v.rmse_identified);
    }
    Ok(())
}

/// `-o`: the identified description (its bodies moved strictly inside the physical set where
/// they sit at the boundary, [`Identified::margins`]) and the residual figure beside it.
fn write_identified(
    robot: &Path,
    model: &mm_codegen::Model,
    m: &dyn RobotModel,
    r: &mut Identified,
    out: &Path,
) -> Result<(), String> {
    let mut a = match &r.standard_identified {
        Some(a) => a.clone(),
        None => standard_estimate(m, &r.base_identified)?,
    };
    r.margins = strictly_physical_bodies(&model.mechanism, &mut a);
    let desc = identified_description(robot, &model.mechanism, &a)?;
    let text = serde_json::to_string_pretty(&desc).map_err(|e| e.to_string())?;
    std::fs::write(out, text + "\n").map_err(crate::Error::io(out, "cannot write file"))?;
    Ok(residual_figure(r, &out.with_extension("residuals.png"))?)
}
