//! Numbers as the initial scenario writes them: rounded to a few digits, in TOML.

/// A TOML float: the shortest text that reads back as `v` (always with a point or exponent).
pub(super) fn num(v: f64) -> String {
    format!("{:?}", if v == 0.0 { 0.0 } else { v })
}

/// A TOML array of floats.
pub(super) fn array(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| num(*x)).collect();
    format!("[{}]", items.join(", "))
}

/// `v` to 10 significant digits (no rounding noise in the file).
pub(super) fn round(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.9e}").parse().unwrap_or(v)
}

/// `v` to `digits` significant digits.
pub(super) fn round_sig(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(digits - 1 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// `v` (> 0) rounded down to 2 significant digits.
pub(super) fn round_down(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return v.max(0.0);
    }
    let scale = 10f64.powi(1 - v.log10().floor() as i32);
    round((v * scale).floor() / scale)
}
