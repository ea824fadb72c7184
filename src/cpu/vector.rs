//! The vector space the reference algorithms run in.
//!
//! Every algorithm in [`crate::cpu`] is written once over [`Vector`], so the same
//! de Casteljau or de Boor code evaluates scalars (basis functions), 3D points and
//! homogeneous 4D points (rational curves). 2D curves are stored with `z = 0`.

use glam::{DVec2, DVec3, DVec4};
use std::ops::{Add, Mul, Sub};

/// A real vector space element: what a control point of a curve can be.
pub trait Vector: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> {
    /// The zero vector.
    const ZERO: Self;

    /// Affine combination `(1 - t)·self + t·other`, the step of de Casteljau and de Boor.
    #[inline]
    fn lerp_to(self, other: Self, t: f64) -> Self {
        self * (1.0 - t) + other * t
    }

    /// Largest absolute coordinate (the max norm), used for relative tolerances.
    fn max_abs(self) -> f64;

    /// True when every coordinate is finite.
    fn is_finite(self) -> bool {
        self.max_abs().is_finite()
    }
}

impl Vector for f64 {
    const ZERO: Self = 0.0;
    fn max_abs(self) -> f64 {
        self.abs()
    }
}

impl Vector for DVec2 {
    const ZERO: Self = DVec2::ZERO;
    fn max_abs(self) -> f64 {
        self.abs().max_element()
    }
}

impl Vector for DVec3 {
    const ZERO: Self = DVec3::ZERO;
    fn max_abs(self) -> f64 {
        self.abs().max_element()
    }
}

impl Vector for DVec4 {
    const ZERO: Self = DVec4::ZERO;
    fn max_abs(self) -> f64 {
        self.abs().max_element()
    }
}

/// Position and the first two derivatives with respect to the curve parameter.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Derivs<V = DVec3> {
    /// p(t)
    pub point: V,
    /// p'(t)
    pub d1: V,
    /// p''(t)
    pub d2: V,
}

/// Binomial coefficient `n choose k` as f64, exact while it fits in 53 bits.
pub fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut c = 1.0;
    for i in 0..k {
        // c·(n-i)/(i+1) stays an integer at every step.
        c = c * (n - i) as f64 / (i + 1) as f64;
    }
    // Below 2^53 the true value is an integer: undo the rounding of the divisions.
    if c < 9.007_199_254_740_992e15 {
        c.round()
    } else {
        c
    }
}

/// The falling factorial `n·(n-1)···(n-k+1)` = n!/(n-k)!, the derivative scale of Bézier curves.
pub fn falling_factorial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    (0..k).map(|i| (n - i) as f64).product()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomials_are_exact() {
        assert_eq!(binomial(0, 0), 1.0);
        assert_eq!(binomial(5, 2), 10.0);
        assert_eq!(binomial(5, 6), 0.0);
        assert_eq!(binomial(31, 15), 300_540_195.0);
        let c = binomial(60, 30);
        assert!((c - 118_264_581_564_861_424.0).abs() <= 1e-15 * c);
    }

    #[test]
    fn falling_factorials() {
        assert_eq!(falling_factorial(5, 0), 1.0);
        assert_eq!(falling_factorial(5, 2), 20.0);
        assert_eq!(falling_factorial(2, 3), 0.0);
    }
}
