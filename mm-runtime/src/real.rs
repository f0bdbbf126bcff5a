//! The scalars of the kinematic layer and the trajectories: `f64` and forward-mode dual numbers,
//! without `std` or allocation.
//!
//! The controllers need exact time derivatives of the desired trajectories and of the kinematic
//! law's output eta_r along the measured motion. [`Dual`] carries a value and one directional
//! derivative; nesting it (`Dual<Dual<f64>>`) gives second derivatives. Everything generic over
//! [`Real`] runs with either, on a microcontroller as on a desktop.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// A real scalar: `f64` or a dual number over one.
pub trait Real:
    Copy
    + core::fmt::Debug
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The value (the real part of a dual number).
    fn re(&self) -> f64;
    /// sin(x).
    fn sin(self) -> Self;
    /// cos(x).
    fn cos(self) -> Self;
    /// sqrt(x).
    fn sqrt(self) -> Self;
    /// atan2(self, x): the angle of the point (x, self).
    fn atan2(self, x: Self) -> Self;
}

impl Real for f64 {
    #[inline]
    fn re(&self) -> f64 {
        *self
    }
    #[inline]
    fn sin(self) -> f64 {
        libm::sin(self)
    }
    #[inline]
    fn cos(self) -> f64 {
        libm::cos(self)
    }
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline]
    fn atan2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
}

/// A dual number `re + eps e` (e^2 = 0): the value and one directional derivative.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual<T> {
    /// The value.
    pub re: T,
    /// The derivative.
    pub eps: T,
}

/// A first-order dual number over `f64`.
pub type Dual64 = Dual<f64>;
/// A second-order jet over `f64`: value, first and second derivative along one direction
/// (`re.re`, `re.eps` = `eps.re`, `eps.eps`).
pub type Dual2 = Dual<Dual<f64>>;

impl<T> Dual<T> {
    /// A dual number from its value and derivative.
    pub const fn new(re: T, eps: T) -> Self {
        Dual { re, eps }
    }
}

impl Dual2 {
    /// The variable `t` with unit first and zero second derivative.
    pub fn variable2(t: f64) -> Self {
        Dual::new(Dual::new(t, 1.0), Dual::new(1.0, 0.0))
    }
    /// (value, first derivative, second derivative).
    pub fn parts(&self) -> (f64, f64, f64) {
        (self.re.re, self.re.eps, self.eps.eps)
    }
}

impl<T: Real> From<f64> for Dual<T> {
    fn from(v: f64) -> Self {
        Dual::new(T::from(v), T::from(0.0))
    }
}

impl<T: Real> Add for Dual<T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Dual::new(self.re + o.re, self.eps + o.eps)
    }
}

impl<T: Real> Sub for Dual<T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Dual::new(self.re - o.re, self.eps - o.eps)
    }
}

impl<T: Real> Mul for Dual<T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Dual::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}

impl<T: Real> Div for Dual<T> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = T::from(1.0) / o.re;
        let q = self.re * inv;
        Dual::new(q, (self.eps - q * o.eps) * inv)
    }
}

impl<T: Real> Neg for Dual<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Dual::new(-self.re, -self.eps)
    }
}

impl<T: Real> Add<f64> for Dual<T> {
    type Output = Self;
    #[inline]
    fn add(self, o: f64) -> Self {
        Dual::new(self.re + o, self.eps)
    }
}

impl<T: Real> Sub<f64> for Dual<T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: f64) -> Self {
        Dual::new(self.re - o, self.eps)
    }
}

impl<T: Real> Mul<f64> for Dual<T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Dual::new(self.re * o, self.eps * o)
    }
}

impl<T: Real> Div<f64> for Dual<T> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        Dual::new(self.re / o, self.eps / o)
    }
}

impl<T: Real> Real for Dual<T> {
    #[inline]
    fn re(&self) -> f64 {
        self.re.re()
    }
    #[inline]
    fn sin(self) -> Self {
        Dual::new(self.re.sin(), self.eps * self.re.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        Dual::new(self.re.cos(), -(self.eps * self.re.sin()))
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        Dual::new(s, self.eps / (s * 2.0))
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
        let r2 = x.re * x.re + self.re * self.re;
        Dual::new(
            self.re.atan2(x.re),
            (x.re * self.eps - self.re * x.eps) / r2,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<D: Real>(t: D) -> D {
        // A mix of every operation.
        let a = (t * 2.0).sin() * t.cos() + (t * t + 1.0).sqrt() / (t + 3.0);
        a - (t * 0.5).atan2(-(t + 2.0)) * 0.3
    }

    #[test]
    fn derivatives_match_central_differences() {
        for &t in &[-1.3, 0.2, 0.7, 2.9] {
            let h = 1e-4;
            let fd1 = (f(t + h) - f(t - h)) / (2.0 * h);
            let fd2 = (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h);
            let d = f(Dual64::new(t, 1.0));
            assert!((d.re - f(t)).abs() < 1e-15);
            assert!((d.eps - fd1).abs() < 1e-7, "{} vs {fd1}", d.eps);
            let (v, d1, d2) = f(Dual2::variable2(t)).parts();
            assert!((v - f(t)).abs() < 1e-15 && (d1 - d.eps).abs() < 1e-14);
            assert!((d2 - fd2).abs() < 1e-5, "{d2} vs {fd2}");
        }
    }
}
