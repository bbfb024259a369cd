//! The scalar types the runtime computes in: `f32` and `f64`, with `libm`
//! for the few functions `core` lacks.

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// `f32` or `f64`.
pub trait Float:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + core::fmt::Debug
{
    /// `0`.
    fn zero() -> Self;
    /// `1`.
    fn one() -> Self;
    /// The nearest value of this type.
    fn from_f64(x: f64) -> Self;
    /// `√x` (`libm`).
    fn sqrt(self) -> Self;
    /// The machine epsilon.
    fn epsilon() -> Self;
    /// `eˣ` (`libm`).
    fn exp(self) -> Self;
    /// The natural logarithm (`libm`).
    fn ln(self) -> Self;
    /// `atan2(self, x)` (`libm`).
    fn atan2(self, x: Self) -> Self;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// `(sin x, cos x)` (`libm`).
    fn sin_cos(self) -> (Self, Self);
    /// `|x|`.
    fn abs(self) -> Self {
        if self < Self::zero() { -self } else { self }
    }
    /// `min(max(self, lo), hi)`.
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        if self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
}

impl Float for f64 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn from_f64(x: f64) -> Self {
        x
    }
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    fn exp(self) -> Self {
        libm::exp(self)
    }
    fn ln(self) -> Self {
        libm::log(self)
    }
    fn epsilon() -> Self {
        f64::EPSILON
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

impl Float for f32 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    fn atan2(self, x: Self) -> Self {
        libm::atan2f(self, x)
    }
    fn exp(self) -> Self {
        libm::expf(self)
    }
    fn ln(self) -> Self {
        libm::logf(self)
    }
    fn epsilon() -> Self {
        f32::EPSILON
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    fn sin_cos(self) -> (Self, Self) {
        libm::sincosf(self)
    }
}
