//! Scalar functions for the emitted models, available with and without `std` (through libm).

/// sin(x).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos(x).
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin(x), cos(x)) from one call.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// x^n for a non-negative integer n.
#[inline(always)]
pub fn powi(x: f64, n: u32) -> f64 {
    let mut r = 1.0;
    let mut b = x;
    let mut e = n;
    while e > 0 {
        if e & 1 == 1 {
            r *= b;
        }
        b *= b;
        e >>= 1;
    }
    r
}

/// The Coulomb friction shape of a velocity v: `sign(v)` (0 at v = 0) for a smoothing velocity
/// `v_s = 0`, `tanh(v / v_s)` for `v_s > 0`.
#[inline(always)]
pub fn coulomb(v: f64, v_s: f64) -> f64 {
    if v_s > 0.0 {
        libm::tanh(v / v_s)
    } else if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}
