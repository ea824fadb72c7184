//! What the uniform kernels' derivative arithmetic can reach, bounded before anything runs.
//!
//! A curve whose points fit a precision can still have derivatives that do not (control
//! points near f32's largest value, or knot spans of 1e-30): the kernels would write ±∞
//! or NaN. [`check_derivative_range`] bounds, from each curve's packed control points and
//! knots, every quantity the kernels form on the way to the derivatives asked for, and
//! refuses the curve (naming it and the order) when a bound reaches the precision's largest
//! value. The bounds are the convex-hull bounds of the hodographs (a Bézier or B-spline
//! derivative is a convex combination of its derivative control points) carried through the
//! quotient rule of `project_and_store` (`shaders/include/bindings.glsl`):
//!
//! - `|d1| ≤ B1 = (D1 + r·W1) / w_min`, `|d2| ≤ (D2 + 2·B1·W1 + r·W2) / w_min`, with `D1`,
//!   `W1` (`D2`, `W2`) the largest first (second) derivative control point's `xyz` and `w`,
//!   `r` the largest projected control point and `w_min` the smallest weight;
//! - Bézier pieces (`bezier.comp`): the derivatives with respect to the piece's own
//!   parameter, then scaled by `1/h` (once for d1, twice for d2), so each of those steps is
//!   bounded too;
//! - B-spline spans (`bspline.comp`): `(f1 − f0)·(p/span)` and the second derivative's two
//!   divided differences times `p(p−1)/span`, whose factors are bounded as well.
//!
//! Bounds, not values: a curve within a factor of a few of the limit may be refused though
//! its derivatives would just fit; the message says so.

use super::batch::{Family, PackError, PackedBatch};
use crate::real::Real;
use glam::DVec4;

/// Headroom for the rounding of the kernels' own arithmetic on the bounded quantities.
const HEADROOM: f64 = 2.0;

/// The largest magnitude reached on the way to each derivative, `[first, second]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DerivativeBounds {
    /// Every quantity formed for the first derivative is at most this.
    pub first: f64,
    /// Every quantity formed for the second derivative is at most this.
    pub second: f64,
}

impl DerivativeBounds {
    fn max(self, other: Self) -> Self {
        Self {
            first: self.first.max(other.first),
            second: self.second.max(other.second),
        }
    }
}

/// Largest `xyz` length and `|w|` of a set of homogeneous points.
fn extent(points: impl IntoIterator<Item = DVec4>) -> (f64, f64) {
    points.into_iter().fold((0.0f64, 0.0f64), |(xyz, w), p| {
        (xyz.max(p.truncate().length()), w.max(p.w.abs()))
    })
}

/// The largest projected control point and the smallest weight.
fn radius_and_min_weight(points: &[DVec4]) -> (f64, f64) {
    points.iter().fold((0.0f64, f64::INFINITY), |(r, w), p| {
        (r.max((p.truncate() / p.w).length()), w.min(p.w))
    })
}

/// The quotient rule's bounds from the hodographs' extents `(D1, W1)`, `(D2, W2)`.
fn projected(r: f64, w_min: f64, (d1, w1): (f64, f64), (d2, w2): (f64, f64)) -> (f64, f64) {
    let first = (d1 + r * w1) / w_min;
    let second = (d2 + 2.0 * first * w1 + r * w2) / w_min;
    (first, second)
}

/// Bounds for one Bézier piece `q` on a parameter interval of length `h`.
pub fn bezier_piece_bounds(q: &[DVec4], h: f64) -> DerivativeBounds {
    let n = q.len().saturating_sub(1) as f64;
    let first_diff = q.windows(2).map(|w| (w[1] - w[0]) * n);
    let second_diff = q
        .windows(3)
        .map(|w| (w[2] - w[1] * 2.0 + w[0]) * (n * (n - 1.0)));
    let (e1, e2) = (extent(first_diff), extent(second_diff));
    let (r, w_min) = radius_and_min_weight(q);
    let (b1, b2) = projected(r, w_min, e1, e2);
    let scale = 1.0 / h;
    DerivativeBounds {
        first: [scale, e1.0, e1.1, b1, b1 * scale]
            .into_iter()
            .fold(0.0, f64::max),
        second: [scale, e2.0, e2.1, b2, b2 * scale, b2 * scale * scale]
            .into_iter()
            .fold(0.0, f64::max),
    }
}

/// Bounds for a B-spline of degree `p` with homogeneous control points `points` and knot
/// vector `knots` (`points.len() + p + 1` of them).
pub fn bspline_bounds(p: usize, points: &[DVec4], knots: &[f64]) -> DerivativeBounds {
    let pf = p as f64;
    // Derivative control points Q_i = p (P_{i+1} − P_i) / (t_{i+p+1} − t_{i+1}) and
    // R_i = (p − 1)(Q_{i+1} − Q_i) / (t_{i+p+1} − t_{i+2}); an empty denominator's term has
    // no basis function to weigh it and is left out.
    let ratio = |v: DVec4, den: f64| if den > 0.0 { v / den } else { DVec4::ZERO };
    let q: Vec<DVec4> = (0..points.len().saturating_sub(1))
        .map(|i| {
            ratio(
                (points[i + 1] - points[i]) * pf,
                knots[i + p + 1] - knots[i + 1],
            )
        })
        .collect();
    let second: Vec<DVec4> = (0..q.len().saturating_sub(1))
        .map(|i| {
            ratio(
                (q[i + 1] - q[i]) * (pf - 1.0),
                knots[i + p + 1] - knots[i + 2],
            )
        })
        .collect();
    let (e1, e2) = (extent(q.iter().copied()), extent(second.iter().copied()));
    let (r, w_min) = radius_and_min_weight(points);
    let (b1, b2) = projected(r, w_min, e1, e2);
    // The kernel's factors p/span and p(p−1)/span, and its divided differences of de Boor
    // points (at most the control points' diameter) over knot gaps of at least the span.
    let span = knots[p..=points.len()]
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&s| s > 0.0)
        .fold(f64::INFINITY, f64::min);
    let (diameter_xyz, diameter_w) = extent(points.iter().copied());
    let diameter = 2.0 * diameter_xyz.max(diameter_w);
    DerivativeBounds {
        first: [pf / span, e1.0, e1.1, b1].into_iter().fold(0.0, f64::max),
        second: [pf * (pf - 1.0) / span, diameter / span, e2.0, e2.1, b2]
            .into_iter()
            .fold(0.0, f64::max),
    }
}

/// Bounds for record `r` of `batch`, from its packed values (in f64).
fn record_bounds<R: Real>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: usize,
    r: usize,
) -> DerivativeBounds {
    let rec = &batch.records[r];
    let point = |k: usize| {
        let c = batch.controls[rec.first_control as usize + k];
        DVec4::new(c[0].to_f64(), c[1].to_f64(), c[2].to_f64(), c[3].to_f64())
    };
    let knot = |k: usize| batch.knots[rec.first_knot as usize + k].to_f64();
    let spans = rec.span_count as usize;
    match family {
        Family::Bezier => (0..spans)
            .map(|k| {
                let q: Vec<DVec4> = (0..=degree).map(|j| point(k * (degree + 1) + j)).collect();
                bezier_piece_bounds(&q, knot(k + 1) - knot(k))
            })
            .fold(DerivativeBounds::default(), DerivativeBounds::max),
        Family::BSpline => {
            let points: Vec<DVec4> = (0..spans).map(point).collect();
            let knots: Vec<f64> = (0..spans + degree + 1).map(knot).collect();
            bspline_bounds(degree, &points, &knots)
        }
    }
}

/// Refuses the first curve (in input order) of `batch` for which some quantity the kernels
/// form on the way to the derivatives up to order `derivatives` may exceed the precision's
/// largest value ([`PackError::DerivativeOutOfRange`]). Nothing to check for positions
/// only: packing has checked that the points fit.
pub fn check_derivative_range<R: Real>(
    batch: &PackedBatch<R>,
    derivatives: u8,
) -> Result<(), PackError> {
    use rayon::prelude::*;
    if derivatives == 0 {
        return Ok(());
    }
    let max = R::MAX.to_f64() / HEADROOM;
    let mut group_of = vec![0usize; batch.records.len()];
    for (g, group) in batch.groups.iter().enumerate() {
        let first = group.first_record as usize;
        group_of[first..first + group.record_count as usize].fill(g);
    }
    let refusal = (0..batch.record_of_curve.len())
        .into_par_iter()
        .find_first(|&curve| {
            let r = batch.record_of_curve[curve] as usize;
            let g = &batch.groups[group_of[r]];
            let b = record_bounds(batch, g.family, g.degree as usize, r);
            // A NaN bound (from values packing let through) counts as beyond.
            let within = |v: f64| v <= max;
            !within(b.first) || (derivatives >= 2 && !within(b.second))
        });
    let Some(curve) = refusal else {
        return Ok(());
    };
    let r = batch.record_of_curve[curve] as usize;
    let g = &batch.groups[group_of[r]];
    let b = record_bounds(batch, g.family, g.degree as usize, r);
    let (order, bound) = if b.first <= max {
        (2, b.second)
    } else {
        (1, b.first)
    };
    Err(PackError::DerivativeOutOfRange {
        curve,
        kind: batch.kinds[curve],
        order,
        bound,
        max: R::MAX.to_f64(),
        precision: R::NAME,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn poly(points: &[[f64; 2]]) -> Vec<DVec4> {
        points
            .iter()
            .map(|p| DVec4::new(p[0], p[1], 0.0, 1.0))
            .collect()
    }

    /// On a polynomial cubic the bounds are at least the derivatives' true maxima.
    #[test]
    fn bezier_bounds_hold_the_derivatives() {
        let q = poly(&[[0.0, 0.0], [1.0, 3.0], [2.0, -3.0], [3.0, 0.0]]);
        let h = 0.25;
        let b = bezier_piece_bounds(&q, h);
        let pts: Vec<DVec3> = q.iter().map(|p| p.truncate()).collect();
        for k in 0..=100 {
            let s = k as f64 / 100.0;
            let d = crate::cpu::bezier::eval_derivs(&pts, s);
            assert!(d.d1.length() / h <= b.first, "d1 at {s}");
            assert!(d.d2.length() / (h * h) <= b.second, "d2 at {s}");
        }
    }

    /// A B-spline span of 1e-30 gives derivatives f32 cannot hold; a unit span does not.
    #[test]
    fn short_spans_raise_the_bspline_bounds() {
        let points = poly(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]]);
        let knots = [0.0, 0.0, 0.0, 0.0, 1e-30, 1.0, 1.0, 1.0, 1.0];
        let b = bspline_bounds(3, &points, &knots);
        assert!(b.first > f32::MAX as f64 / 1e9 && b.second > f32::MAX as f64);
        let knots = [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0];
        let b = bspline_bounds(3, &points, &knots);
        assert!(b.first < 100.0 && b.second < 1000.0, "{b:?}");
    }
}
