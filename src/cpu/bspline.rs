//! B-spline curves `p(t) = Σ d_i N_i^p(t)` over a knot vector `t_0 ≤ … ≤ t_{m+p+1}`:
//! Cox–de Boor basis, de Boor evaluation, derivatives, Boehm knot insertion and the
//! decomposition into Bézier pieces.
//!
//! The curve is defined on `[t_p, t_{m+1}]` (m+1 control points, degree p). Clamped and
//! unclamped knot vectors are both supported. On a knot the curve is evaluated from the
//! right (the span `t_l ≤ t < t_{l+1}`), except at the end of the domain, where it is
//! evaluated from the left, so the whole closed domain is covered.

use super::vector::{Derivs, Vector};
use crate::error::{CurveError, Field, Loc};
use crate::validate;

/// A B-spline curve with a checked knot vector. `V` is [`glam::DVec3`] for ordinary
/// B-splines and [`glam::DVec4`] (homogeneous points) for NURBS.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline<V> {
    degree: usize,
    knots: Vec<f64>,
    points: Vec<V>,
}

/// The Cox–de Boor recursion `N_i^k(t)` exactly as defined: `N_i^0` is the indicator of
/// `[t_i, t_{i+1})`, and `N_i^k = (t-t_i)/(t_{i+k}-t_i) N_i^{k-1} + (t_{i+k+1}-t)/(t_{i+k+1}-t_{i+1}) N_{i+1}^{k-1}`
/// with `0/0 = 0`. Exponential in `k`: a reference for the fast [`BSpline::basis_functions`].
/// Returns 0 when `i + k + 1` is outside the knot vector.
pub fn cox_de_boor(knots: &[f64], i: usize, k: usize, t: f64) -> f64 {
    if i + k + 1 >= knots.len() {
        return 0.0;
    }
    if k == 0 {
        return if knots[i] <= t && t < knots[i + 1] {
            1.0
        } else {
            0.0
        };
    }
    let ratio = |num: f64, den: f64| if den == 0.0 { 0.0 } else { num / den };
    ratio(t - knots[i], knots[i + k] - knots[i]) * cox_de_boor(knots, i, k - 1, t)
        + ratio(knots[i + k + 1] - t, knots[i + k + 1] - knots[i + 1])
            * cox_de_boor(knots, i + 1, k - 1, t)
}

impl<V: Vector> BSpline<V> {
    /// A B-spline of degree `degree ≥ 1` with `knots.len() == points.len() + degree + 1`,
    /// non-decreasing finite knots of multiplicity at most `degree + 1` and a non-empty
    /// domain. Errors name the offending field.
    pub fn new(degree: usize, knots: Vec<f64>, points: Vec<V>) -> Result<Self, CurveError> {
        validate::degree_fits(degree, points.len())?;
        validate::knot_vector(&knots, degree, points.len())?;
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            let value = points[i].max_abs();
            return Err(CurveError::NonFinite {
                loc: Loc::entry(Field::Points, i),
                value,
            });
        }
        Ok(Self {
            degree,
            knots,
            points,
        })
    }

    /// Builds from parts known to be valid (derivative curves, refined knot vectors); degree 0
    /// is allowed here.
    pub(crate) fn from_valid_parts(degree: usize, knots: Vec<f64>, points: Vec<V>) -> Self {
        debug_assert_eq!(knots.len(), points.len() + degree + 1);
        Self {
            degree,
            knots,
            points,
        }
    }

    /// The degree p.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The knot vector.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The de Boor points.
    pub fn points(&self) -> &[V] {
        &self.points
    }

    /// The parameter domain `[t_p, t_{m+1}]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.points.len()])
    }

    /// The distinct knot values inside the domain, ends included: the curve is polynomial
    /// between consecutive ones.
    pub fn breakpoints(&self) -> Vec<f64> {
        let (a, b) = self.domain();
        let mut out: Vec<f64> = self
            .knots
            .iter()
            .copied()
            .filter(|&u| u >= a && u <= b)
            .collect();
        out.dedup();
        out
    }

    /// The span index `l` with `t_l ≤ t < t_{l+1}`, `p ≤ l ≤ m`, and a non-empty span; at
    /// (or beyond) the end of the domain the last non-empty span. Parameters outside the
    /// domain map to the first or last span (the curve is then extrapolated).
    pub fn find_span(&self, t: f64) -> usize {
        let p = self.degree;
        let m = self.points.len() - 1;
        // Number of knots among t_p..=t_m that are <= t.
        let count = self.knots[p..=m].partition_point(|&u| u <= t);
        let mut l = (p + count).saturating_sub(1).clamp(p, m);
        while l > p && self.knots[l] == self.knots[l + 1] {
            l -= 1;
        }
        l
    }

    /// The `p+1` basis functions `N_{l-p}^p(t) … N_l^p(t)` that can be non-zero on span `l`
    /// (the triangular scheme of the Cox–de Boor recursion, without zero terms).
    pub fn basis_functions(&self, l: usize, t: f64) -> Vec<f64> {
        let p = self.degree;
        let k = &self.knots;
        let mut n = vec![0.0; p + 1];
        let mut left = vec![0.0; p + 1];
        let mut right = vec![0.0; p + 1];
        n[0] = 1.0;
        for j in 1..=p {
            left[j] = t - k[l + 1 - j];
            right[j] = k[l + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                let temp = n[r] / (right[r + 1] + left[j - r]);
                n[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            n[j] = saved;
        }
        n
    }

    /// All `m+1` basis functions at `t` (zero outside their support), using the same span
    /// convention as evaluation, so they sum to one on the whole closed domain.
    pub fn basis_all(&self, t: f64) -> Vec<f64> {
        let l = self.find_span(t);
        let mut all = vec![0.0; self.points.len()];
        for (j, v) in self.basis_functions(l, t).into_iter().enumerate() {
            all[l - self.degree + j] = v;
        }
        all
    }

    /// `p(t)` by de Boor's algorithm on span `l`: `d_i^k = (1-α) d_i^{k-1} + α d_{i+1}^{k-1}`
    /// with `α = (t - t_{i+k}) / (t_{i+p+1} - t_{i+k})`; the result is `d_{l-p}^p`.
    pub fn de_boor(&self, t: f64) -> V {
        self.de_boor_on_span(self.find_span(t), t)
    }

    /// The span whose parameter range `(t_l, t_{l+1}]` holds `t` (the limit from the left;
    /// [`Self::find_span`] at the domain's start).
    pub fn find_span_left(&self, t: f64) -> usize {
        let p = self.degree;
        let m = self.points.len() - 1;
        if t <= self.knots[p] {
            return self.find_span(t);
        }
        // Number of knots among t_p..=t_m that are < t.
        let count = self.knots[p..=m].partition_point(|&u| u < t);
        let mut l = (p + count).saturating_sub(1).clamp(p, m);
        while l > p && self.knots[l] == self.knots[l + 1] {
            l -= 1;
        }
        l
    }

    /// `p(t)` as the limit from the left: differs from [`Self::de_boor`] only at an
    /// interior knot of multiplicity `p + 1`, where the curve jumps.
    pub fn de_boor_left(&self, t: f64) -> V {
        self.de_boor_on_span(self.find_span_left(t), t)
    }

    /// de Boor's algorithm on span `l`.
    fn de_boor_on_span(&self, l: usize, t: f64) -> V {
        let p = self.degree;
        let mut d: Vec<V> = self.points[l - p..=l].to_vec();
        for k in 1..=p {
            for j in 0..=(p - k) {
                let i = l - p + j;
                let alpha = (t - self.knots[i + k]) / (self.knots[i + p + 1] - self.knots[i + k]);
                d[j] = d[j].lerp_to(d[j + 1], alpha);
            }
        }
        d[0]
    }

    /// The derivative curve: degree `p-1`, knots without the first and last, control points
    /// `p·(d_{i+1} - d_i)/(t_{i+p+1} - t_{i+1})` (zero where that span is empty). For degree
    /// 0 the derivative is the zero curve of degree 0.
    pub fn derivative(&self) -> BSpline<V> {
        let p = self.degree;
        if p == 0 {
            return BSpline::from_valid_parts(
                0,
                self.knots.clone(),
                vec![V::ZERO; self.points.len()],
            );
        }
        let pts = (0..self.points.len() - 1)
            .map(|i| {
                let span = self.knots[i + p + 1] - self.knots[i + 1];
                if span > 0.0 {
                    (self.points[i + 1] - self.points[i]) * (p as f64 / span)
                } else {
                    V::ZERO
                }
            })
            .collect();
        BSpline::from_valid_parts(p - 1, self.knots[1..self.knots.len() - 1].to_vec(), pts)
    }

    /// Boehm's algorithm: inserts the knot `t` (in the domain) once and returns the refined
    /// curve, which is the same curve. New points `d*_i = a_i d_i + (1 - a_i) d_{i-1}` with
    /// `a_i = 1` for `i ≤ l-p`, `(t - t_i)/(t_{i+p} - t_i)` for `l-p < i ≤ l`, `0` above.
    /// Errors if `t` lies outside the domain or would exceed multiplicity `p + 1`.
    pub fn insert_knot(&self, t: f64) -> Result<BSpline<V>, CurveError> {
        let (a, b) = self.domain();
        if !(t >= a && t <= b) {
            return Err(CurveError::InsertOutsideDomain {
                value: t,
                start: a,
                end: b,
            });
        }
        let p = self.degree;
        let mult = self.multiplicity(t);
        if mult > p {
            return Err(CurveError::InsertAboveMultiplicity {
                value: t,
                multiplicity: mult,
                degree: p,
            });
        }
        // Any l with t_l ≤ t ≤ t_{l+1} gives the same result; take it in p..=m so every
        // point the formula reads exists.
        let l = self.find_span(t);
        let k = &self.knots;
        let mut pts = Vec::with_capacity(self.points.len() + 1);
        for i in 0..=self.points.len() {
            let ai = if i + p <= l {
                1.0
            } else if i > l {
                0.0
            } else {
                (t - k[i]) / (k[i + p] - k[i])
            };
            let cur = if i < self.points.len() {
                self.points[i]
            } else {
                V::ZERO
            };
            let prev = if i > 0 { self.points[i - 1] } else { V::ZERO };
            pts.push(if ai == 1.0 {
                cur
            } else if ai == 0.0 {
                prev
            } else {
                cur * ai + prev * (1.0 - ai)
            });
        }
        let pos = k.partition_point(|&u| u <= t);
        let mut knots = k.clone();
        knots.insert(pos, t);
        Ok(BSpline::from_valid_parts(p, knots, pts))
    }

    /// Inserts `t` until it has multiplicity `target` (at most `p`; more would not change the
    /// control polygon's shape at that knot). Inserting up to multiplicity `p` puts a control
    /// point on the curve at `t`: the last point of the de Boor scheme.
    pub fn insert_knot_to_multiplicity(
        &self,
        t: f64,
        target: usize,
    ) -> Result<BSpline<V>, CurveError> {
        let mut out = self.clone();
        while out.multiplicity(t) < target.min(self.degree) {
            out = out.insert_knot(t)?;
        }
        Ok(out)
    }

    /// How many knots equal `t`.
    pub fn multiplicity(&self, t: f64) -> usize {
        self.knots.iter().filter(|&&u| u == t).count()
    }

    /// Splits the curve into its polynomial pieces as Bézier control polygons, by inserting
    /// every breakpoint (domain ends included) up to multiplicity `p`. Returns the
    /// breakpoints and one control polygon of `p+1` points per non-empty span.
    ///
    /// Each span is refined on its own: only its `p + 1` de Boor points and the `2p + 2`
    /// knots around them take part in inserting its two ends (Boehm), so a curve of `n`
    /// spans costs `O(n·p²)` rather than the `O(n²)` of refining the whole curve once per
    /// breakpoint.
    pub fn to_bezier_pieces(&self) -> (Vec<f64>, Vec<Vec<V>>) {
        let breaks = self.breakpoints();
        let p = self.degree;
        let pieces = breaks
            .windows(2)
            .map(|w| {
                let l = self.find_span(w[0]);
                let mut span = BSpline::from_valid_parts(
                    p,
                    self.knots[l - p..=l + p + 1].to_vec(),
                    self.points[l - p..=l].to_vec(),
                );
                for u in [w[0], w[1]] {
                    // Cannot fail: u is an end of the span's domain and the target is p.
                    if let Ok(r) = span.insert_knot_to_multiplicity(u, p) {
                        span = r;
                    }
                }
                let j = span.find_span(w[0]);
                span.points[j - p..=j].to_vec()
            })
            .collect::<Vec<Vec<V>>>();
        let mut pieces = pieces;
        // Where the curve is continuous, the two pieces' shared end is one point computed
        // twice (each span is refined on its own); take the left piece's value for both,
        // so that a piece's start differs from its predecessor's end exactly where the
        // curve jumps (an interior knot of multiplicity p + 1 between distinct points).
        for k in 1..pieces.len() {
            // The knots are sorted: the multiplicity by two binary searches, so that a
            // curve of n spans still costs O(n log n) here.
            let t = breaks[k];
            let multiplicity =
                self.knots.partition_point(|&u| u <= t) - self.knots.partition_point(|&u| u < t);
            if multiplicity <= p {
                let end = *pieces[k - 1].last().expect("p + 1 points per piece");
                pieces[k][0] = end;
            }
        }
        (breaks, pieces)
    }
}

/// A B-spline with its first two derivative curves precomputed, for repeated evaluation.
#[derive(Clone, Debug)]
pub struct BSplineEvaluator<V> {
    curve: BSpline<V>,
    d1: BSpline<V>,
    d2: BSpline<V>,
}

impl<V: Vector> BSplineEvaluator<V> {
    /// Precomputes the derivative curves of `curve`.
    pub fn new(curve: BSpline<V>) -> Self {
        let d1 = curve.derivative();
        let d2 = d1.derivative();
        Self { curve, d1, d2 }
    }

    /// The curve itself.
    pub fn curve(&self) -> &BSpline<V> {
        &self.curve
    }

    /// Point and first two derivatives at `t`, all from the same side of a knot. The
    /// derivative curves share the original's breakpoints, so their span search agrees.
    pub fn eval_derivs(&self, t: f64) -> Derivs<V> {
        Derivs {
            point: self.curve.de_boor(t),
            d1: self.d1.de_boor(t),
            d2: self.d2.de_boor(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn sample() -> BSpline<DVec3> {
        BSpline::new(
            3,
            vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
            vec![
                DVec3::ZERO,
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(2.0, 0.0, 0.0),
                DVec3::new(3.0, 1.0, 0.0),
                DVec3::new(4.0, 0.0, 0.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn clamped_spline_interpolates_ends() {
        let c = sample();
        assert_eq!(c.de_boor(0.0), DVec3::ZERO);
        assert!((c.de_boor(1.0) - DVec3::new(4.0, 0.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn fast_basis_matches_cox_de_boor() {
        let c = sample();
        for j in 0..100 {
            let t = j as f64 / 100.0;
            let fast = c.basis_all(t);
            for (i, &v) in fast.iter().enumerate() {
                let slow = cox_de_boor(c.knots(), i, 3, t);
                assert!((v - slow).abs() < 1e-14, "i={i} t={t}");
            }
        }
    }

    #[test]
    fn span_search_handles_multiplicities_and_ends() {
        let c = BSpline::new(
            2,
            vec![0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.0],
            vec![DVec3::ZERO; 5],
        )
        .unwrap();
        assert_eq!(c.find_span(0.0), 2);
        assert_eq!(c.find_span(0.49), 2);
        assert_eq!(c.find_span(0.5), 4);
        assert_eq!(c.find_span(1.0), 4);
        assert_eq!(c.find_span(7.0), 4);
        assert_eq!(c.find_span(-7.0), 2);
    }

    #[test]
    fn knot_insertion_at_domain_end_of_unclamped_spline() {
        let c = BSpline::new(
            2,
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            vec![DVec3::ZERO, DVec3::X, DVec3::Y],
        )
        .unwrap();
        assert_eq!(c.domain(), (2.0, 3.0));
        let r = c.insert_knot_to_multiplicity(3.0, 2).unwrap();
        assert!((r.de_boor(3.0) - c.de_boor(3.0)).length() < 1e-15);
        assert!((r.de_boor(2.5) - c.de_boor(2.5)).length() < 1e-15);
        assert!(c.insert_knot(3.5).is_err());
    }
}
