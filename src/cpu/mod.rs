//! The f64 CPU reference: every algorithm of the product, one file per family, written
//! once over [`vector::Vector`]. GPU results are checked against these.

pub mod arclength;
pub mod bernstein;
pub mod bezier;
pub mod bspline;
pub mod catmull_rom;
pub mod compensated;
pub mod continuity;
pub mod convert;
pub mod differential;
pub mod hermite;
pub mod lagrange;
pub mod polynomial;
pub mod rational;
pub mod vector;

use glam::DVec3;
pub use vector::Derivs;

/// A curve that can be evaluated with its first two derivatives: what the differential
/// geometry, arc length and continuity routines need. [`crate::Curve`] implements it; so
/// can any closed-form curve (tests use `(cos t², sin t²)`).
pub trait ParametricCurve {
    /// The parameter interval `[a, b]`.
    fn domain(&self) -> (f64, f64);

    /// `p(t)`, `p'(t)`, `p''(t)`.
    fn eval_derivs(&self, t: f64) -> Derivs<DVec3>;

    /// Parameters where derivatives may jump, ends included; integration and searches
    /// split there. The default is the domain ends.
    fn breakpoints(&self) -> Vec<f64> {
        let (a, b) = self.domain();
        vec![a, b]
    }
}

impl ParametricCurve for crate::Curve {
    fn domain(&self) -> (f64, f64) {
        crate::Curve::domain(self)
    }
    fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
        crate::Curve::eval_derivs(self, t)
    }
    fn breakpoints(&self) -> Vec<f64> {
        crate::Curve::breakpoints(self)
    }
}
