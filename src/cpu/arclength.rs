//! Arc length `ŝ(t) = ∫_a^t |p'(τ)| dτ` (the notes' Bogenlängenfunktion), its inverse, and
//! arc-length-uniform sampling.
//!
//! The integral is computed by adaptive Gauss–Legendre quadrature: a 10-point rule on an
//! interval is compared with the sum of the rule on its two halves, and the interval is
//! halved until the two agree within its share of the requested accuracy. Each span
//! between breakpoints is integrated separately, since `p'` may jump there. The recursion
//! depth and the total number of subdivisions are capped, so every call terminates, even on
//! curves whose speed is not finite.
//!
//! Accuracies are absolute, in the units of the curve, as in kurbo: the result is within
//! `accuracy` of the true length, as far as f64 allows (an accuracy below the roundoff of
//! the length itself, about `1e-14 × length`, cannot be reached and acts as that floor).

use super::ParametricCurve;
use super::differential::spans;

/// The accuracy (absolute, in curve units) to use when the caller has no better one: well
/// below anything visible at any practical drawing scale, and still cheap on smooth pieces.
pub const DEFAULT_ACCURACY: f64 = 1e-9;

/// The deepest an interval is halved: 2⁻⁵⁰ of a span is below f64 resolution of most
/// parameters, so deeper levels could not help.
pub const MAX_DEPTH: u32 = 50;

/// The most subdivisions one integration performs before it accepts what it has: bounds the
/// work on pathological input (non-finite or wildly oscillating speed) to a few million
/// evaluations.
pub const MAX_SPLITS: usize = 1 << 16;

/// Nodes in (0, 1) and weights of the 10-point Gauss–Legendre rule on [-1, 1]; the rule
/// uses each node with both signs and is exact for polynomials of degree ≤ 19.
const GAUSS_LEGENDRE_10: [(f64, f64); 5] = [
    (0.148_874_338_981_631_22, 0.295_524_224_714_752_8),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_5),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_4),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_14),
];

/// `∫_a^b f` by the 10-point Gauss–Legendre rule.
fn gauss_legendre(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let sum: f64 = GAUSS_LEGENDRE_10
        .iter()
        .map(|&(x, w)| w * (f(c - h * x) + f(c + h * x)))
        .sum();
    sum * h
}

/// A non-negative accuracy: negative or NaN requests mean "as accurate as f64 allows".
fn sanitize(accuracy: f64) -> f64 {
    if accuracy > 0.0 { accuracy } else { 0.0 }
}

/// Adaptive quadrature of one integrand, with a shared subdivision budget and, when a
/// table is being built, the accepted intervals `(end, integral)` in increasing order.
struct Adaptive<'f, 'l> {
    f: &'f dyn Fn(f64) -> f64,
    budget: usize,
    leaves: Option<&'l mut Vec<(f64, f64)>>,
}

impl Adaptive<'_, '_> {
    /// `∫_a^b f` within `tol` (absolute), for `a ≤ b` inside one smooth span.
    fn integrate(&mut self, a: f64, b: f64, tol: f64) -> f64 {
        if b > a {
            let whole = gauss_legendre(self.f, a, b);
            self.refine(a, b, whole, tol, 0)
        } else {
            0.0
        }
    }

    fn refine(&mut self, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
        let m = 0.5 * (a + b);
        let left = gauss_legendre(self.f, a, m);
        let right = gauss_legendre(self.f, m, b);
        let halves = left + right;
        let diff = (whole - halves).abs();
        // Roundoff of the rule itself: asking for less is asking for noise.
        let floor = 64.0 * f64::EPSILON * (left.abs() + right.abs());
        // A NaN difference is accepted too: nothing would improve it.
        let done = diff.is_nan()
            || diff <= tol.max(floor)
            || depth >= MAX_DEPTH
            || self.budget == 0
            || !(a < m && m < b);
        if done {
            if let Some(leaves) = self.leaves.as_deref_mut() {
                leaves.push((m, left));
                leaves.push((b, right));
            }
            return halves;
        }
        self.budget -= 1;
        self.refine(a, m, left, 0.5 * tol, depth + 1)
            + self.refine(m, b, right, 0.5 * tol, depth + 1)
    }
}

/// The speed `|p'(t)|` as an integrand.
fn speed_of<C: ParametricCurve + ?Sized>(curve: &C) -> impl Fn(f64) -> f64 + '_ {
    move |t| curve.eval_derivs(t).d1.length()
}

/// The arc length of the whole curve, within `accuracy` (absolute; see
/// [`DEFAULT_ACCURACY`]). Zero for a point or an empty domain.
///
/// ```
/// use curvetess::{Curve, cpu::arclength::{arc_length, DEFAULT_ACCURACY}};
/// let c = Curve::bezier(vec![vec![0.0, 0.0], vec![3.0, 4.0]]).unwrap();
/// assert!((arc_length(&c, DEFAULT_ACCURACY) - 5.0).abs() <= DEFAULT_ACCURACY);
/// ```
pub fn arc_length<C: ParametricCurve + ?Sized>(curve: &C, accuracy: f64) -> f64 {
    let (a, b) = curve.domain();
    arc_length_between(curve, a, b, accuracy)
}

/// The arc length from `t0` to `t1`, `ŝ(t1) - ŝ(t0)`, within `accuracy`: negative when
/// `t1 < t0`. Both parameters are clamped to the domain (the curve is not extrapolated);
/// a NaN parameter counts as the domain start.
pub fn arc_length_between<C: ParametricCurve + ?Sized>(
    curve: &C,
    t0: f64,
    t1: f64,
    accuracy: f64,
) -> f64 {
    let (a, b) = curve.domain();
    let clamp = |t: f64| t.max(a).min(b);
    let (t0, t1) = (clamp(t0), clamp(t1));
    let (lo, hi, sign) = if t0 <= t1 {
        (t0, t1, 1.0)
    } else {
        (t1, t0, -1.0)
    };
    let width = hi - lo;
    if width.is_nan() || width <= 0.0 {
        return 0.0;
    }
    let speed = speed_of(curve);
    let mut quad = Adaptive {
        f: &speed,
        budget: MAX_SPLITS,
        leaves: None,
    };
    let accuracy = sanitize(accuracy);
    let mut total = 0.0;
    for (s0, s1) in spans(curve) {
        let (l, r) = (s0.max(lo), s1.min(hi));
        if r > l {
            total += quad.integrate(l, r, accuracy * ((r - l) / width));
        }
    }
    sign * total
}

/// The arc-length function of one curve, tabulated once: the accepted intervals of the
/// adaptive quadrature with the arc length at each of their ends. Evaluating `ŝ(t)` or its
/// inverse then integrates only within one interval, so many queries (uniform sampling)
/// cost a binary search and a short integral each, not a full integration each.
pub struct ArcLengthTable<'c, C: ParametricCurve + ?Sized> {
    curve: &'c C,
    accuracy: f64,
    /// Interval ends, increasing, starting with the domain start.
    params: Vec<f64>,
    /// `ŝ` at each of `params`, non-decreasing, starting with 0.
    lengths: Vec<f64>,
}

impl<'c, C: ParametricCurve + ?Sized> ArcLengthTable<'c, C> {
    /// Tabulates `ŝ` for `curve` so that [`Self::arc_length_at`] and [`Self::param_at`] are
    /// within `accuracy` (absolute, in curve units). Half the accuracy goes to the table,
    /// the rest to the integrals and root finding of the queries.
    pub fn new(curve: &'c C, accuracy: f64) -> Self {
        let accuracy = sanitize(accuracy);
        let (a, b) = curve.domain();
        let mut params = vec![a];
        let mut lengths = vec![0.0];
        let speed = speed_of(curve);
        let mut leaves = Vec::new();
        let mut quad = Adaptive {
            f: &speed,
            budget: MAX_SPLITS,
            leaves: Some(&mut leaves),
        };
        for (l, r) in spans(curve) {
            quad.integrate(l, r, 0.5 * accuracy * ((r - l) / (b - a)));
        }
        let mut s = 0.0;
        for (end, piece) in leaves {
            s += piece;
            params.push(end);
            lengths.push(s);
        }
        ArcLengthTable {
            curve,
            accuracy,
            params,
            lengths,
        }
    }

    /// The length of the whole curve.
    pub fn length(&self) -> f64 {
        self.lengths.last().copied().unwrap_or(0.0)
    }

    /// `∫_l^r |p'|` inside one tabulated interval, to a quarter of the accuracy.
    fn partial(&self, l: f64, r: f64) -> f64 {
        let speed = speed_of(self.curve);
        Adaptive {
            f: &speed,
            budget: MAX_SPLITS,
            leaves: None,
        }
        .integrate(l, r, 0.25 * self.accuracy)
    }

    /// `ŝ(t)`, the arc length from the domain start to `t` (clamped to the domain; NaN
    /// counts as the domain start).
    pub fn arc_length_at(&self, t: f64) -> f64 {
        let (a, b) = (self.params[0], self.params[self.params.len() - 1]);
        let t = t.max(a).min(b);
        // The interval [params[k], params[k+1]] holding t.
        let k = self.params.partition_point(|&p| p <= t).saturating_sub(1);
        if k + 1 >= self.params.len() {
            return self.length();
        }
        self.lengths[k] + self.partial(self.params[k], t)
    }

    /// The parameter `t` with `ŝ(t) = s`, within the accuracy in length: `s` is clamped to
    /// `[0, length]` (so `s ≤ 0` gives the domain start and `s ≥ length` the domain end; NaN
    /// counts as 0). Where the curve stands still (a stretch of zero speed) any parameter of
    /// the stretch is a valid answer; one of them is returned.
    pub fn param_at(&self, s: f64) -> f64 {
        let (a, b) = (self.params[0], self.params[self.params.len() - 1]);
        let total = self.length();
        if !(s > 0.0 && total > 0.0) {
            return a;
        }
        if s >= total {
            return b;
        }
        // First tabulated end beyond s: s lies in interval k-1 .. k.
        let k = self.lengths.partition_point(|&x| x <= s);
        if k == 0 || k >= self.lengths.len() {
            return if k == 0 { a } else { b };
        }
        let (l, r) = (self.params[k - 1], self.params[k]);
        let ds = s - self.lengths[k - 1];
        let delta = self.lengths[k] - self.lengths[k - 1];
        self.solve_in_interval(l, r, ds, delta)
    }

    /// Newton's method on `∫_l^t |p'| = ds` (the derivative is the speed), inside the
    /// bracket `[l, r]`; bisection wherever a Newton step would leave the bracket or the
    /// speed vanishes. At most 64 steps: bisection alone reaches f64 resolution by then.
    fn solve_in_interval(&self, l: f64, r: f64, ds: f64, delta: f64) -> f64 {
        if delta.is_nan() || delta <= 0.0 {
            return l;
        }
        let tol = 0.25 * self.accuracy;
        let (mut lo, mut hi) = (l, r);
        let mut t = l + (r - l) * (ds / delta);
        if !(t > l && t < r) {
            t = 0.5 * (l + r);
        }
        for _ in 0..64 {
            let g = self.partial(l, t) - ds;
            if g.abs() <= tol {
                return t;
            }
            if g < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            if hi - lo <= 4.0 * f64::EPSILON * lo.abs().max(hi.abs()) {
                return t;
            }
            let newton = t - g / self.curve.eval_derivs(t).d1.length();
            t = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        t
    }
}

/// The parameter where the arc length from the domain start equals `s`, within `accuracy`
/// in length: the inverse of `ŝ`, the reparameterisation by arc length of the notes.
/// `s` is clamped to `[0, L]` (see [`ArcLengthTable::param_at`]); a zero-length curve gives
/// its domain start. For many values of `s`, build one [`ArcLengthTable`] instead.
pub fn param_at_arc_length<C: ParametricCurve + ?Sized>(curve: &C, s: f64, accuracy: f64) -> f64 {
    ArcLengthTable::new(curve, accuracy).param_at(s)
}

/// `n` parameters whose arc-length positions are uniform: `ŝ(t_i) = i·L/(n-1)`, the first
/// the domain start and the last the domain end exactly, non-decreasing. The curve is
/// integrated once ([`ArcLengthTable`]); each sample costs a binary search and a short
/// root-finding. `n = 0` gives nothing, `n = 1` the domain start; a curve of zero (or not
/// finite) length gets parameter-uniform samples, since every spacing is then uniform.
pub fn arc_length_params<C: ParametricCurve + ?Sized>(
    curve: &C,
    n: usize,
    accuracy: f64,
) -> Vec<f64> {
    let (a, b) = curve.domain();
    match n {
        0 => return Vec::new(),
        1 => return vec![a],
        _ => {}
    }
    let last = (n - 1) as f64;
    let table = ArcLengthTable::new(curve, accuracy);
    let total = table.length();
    if !(total > 0.0 && total.is_finite()) {
        return (0..n)
            .map(|i| {
                if i + 1 == n {
                    b
                } else {
                    a + (b - a) * (i as f64 / last)
                }
            })
            .collect();
    }
    let mut out = Vec::with_capacity(n);
    out.push(a);
    for i in 1..n - 1 {
        let t = table.param_at(total * (i as f64 / last));
        let prev = out[i - 1];
        out.push(if t < prev { prev } else { t });
    }
    out.push(b);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Curve;
    use crate::cpu::Derivs;
    use glam::DVec3;

    #[test]
    fn gauss_legendre_is_exact_to_degree_19() {
        let w: f64 = GAUSS_LEGENDRE_10.iter().map(|&(_, w)| 2.0 * w).sum();
        assert!((w - 2.0).abs() < 1e-15);
        for k in 0..=19 {
            let exact = (2.0_f64.powi(k + 1) - (-1.0_f64).powi(k + 1)) / (k + 1) as f64;
            let got = gauss_legendre(&|t: f64| t.powi(k), -1.0, 2.0);
            assert!((got - exact).abs() <= 1e-13 * exact.abs().max(1.0), "k={k}");
        }
    }

    /// (t³, t²): |p'| = |t|·√(9t² + 4) has a kink at 0, the adaptive refinement's hard case.
    fn cusp(domain: [f64; 2]) -> Curve {
        Curve::polynomial(
            vec![vec![0., 0.], vec![0., 0.], vec![0., 1.], vec![1., 0.]],
            domain,
        )
        .unwrap()
    }

    fn cusp_length(a: f64, b: f64) -> f64 {
        let prim = |t: f64| (9.0 * t * t + 4.0).powf(1.5) / 27.0;
        (prim(a) - prim(0.0)) + (prim(b) - prim(0.0))
    }

    #[test]
    fn kink_converges_at_every_accuracy() {
        let c = cusp([-1.0, 2.3]);
        let exact = cusp_length(-1.0, 2.3);
        for k in 1..=12 {
            let acc = 10f64.powi(-k);
            let got = arc_length(&c, acc);
            assert!((got - exact).abs() <= acc, "acc={acc} err={}", got - exact);
        }
    }

    #[test]
    fn piecewise_linear_spline_has_polygon_length() {
        let c = Curve::bspline(
            1,
            vec![0., 0., 0.3, 1.0, 1.2, 2.0, 2.0],
            vec![
                vec![0., 0.],
                vec![3., 4.],
                vec![3., 0.],
                vec![0., 0.],
                vec![1., 1.],
            ],
        )
        .unwrap();
        let exact = 5.0 + 4.0 + 3.0 + 2f64.sqrt();
        assert!((arc_length(&c, 1e-12) - exact).abs() <= 1e-12);
        let t = param_at_arc_length(&c, 5.0 + 4.0 + 1.5, 1e-12);
        assert!((t - 1.1).abs() < 1e-11, "{t}");
        assert!((arc_length_between(&c, 1.1, 0.3, 1e-12) + 5.5).abs() < 1e-12);
    }

    #[test]
    fn zero_length_and_empty_domains() {
        let point = Curve::bezier(vec![vec![1., 2.], vec![1., 2.], vec![1., 2.]]).unwrap();
        assert_eq!(arc_length(&point, DEFAULT_ACCURACY), 0.0);
        assert_eq!(param_at_arc_length(&point, 1.0, DEFAULT_ACCURACY), 0.0);
        assert_eq!(
            arc_length_params(&point, 5, DEFAULT_ACCURACY),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert!(arc_length_params(&point, 0, DEFAULT_ACCURACY).is_empty());
        assert_eq!(arc_length_params(&point, 1, DEFAULT_ACCURACY), vec![0.0]);

        struct Flat(f64, f64);
        impl ParametricCurve for Flat {
            fn domain(&self) -> (f64, f64) {
                (self.0, self.1)
            }
            fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
                Derivs {
                    point: DVec3::new(t, 0.0, 0.0),
                    d1: DVec3::X,
                    d2: DVec3::ZERO,
                }
            }
        }
        for (a, b) in [
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            let f = Flat(a, b);
            assert_eq!(arc_length(&f, DEFAULT_ACCURACY), 0.0);
            let _ = param_at_arc_length(&f, 0.5, DEFAULT_ACCURACY);
            assert_eq!(arc_length_params(&f, 3, DEFAULT_ACCURACY).len(), 3);
        }
    }

    #[test]
    fn nan_speed_and_silly_accuracies_terminate() {
        struct Broken;
        impl ParametricCurve for Broken {
            fn domain(&self) -> (f64, f64) {
                (0.0, 1.0)
            }
            fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
                let v = if t > 0.5 { f64::NAN } else { 1.0 };
                Derivs {
                    point: DVec3::splat(v),
                    d1: DVec3::splat(v),
                    d2: DVec3::ZERO,
                }
            }
        }
        assert!(arc_length(&Broken, DEFAULT_ACCURACY).is_nan());
        let t = param_at_arc_length(&Broken, 0.1, DEFAULT_ACCURACY);
        assert!(t.is_nan() || (0.0..=1.0).contains(&t));
        assert_eq!(arc_length_params(&Broken, 4, DEFAULT_ACCURACY).len(), 4);

        let c = cusp([-1.0, 2.3]);
        let exact = cusp_length(-1.0, 2.3);
        for acc in [0.0, -1.0, f64::NAN] {
            assert!((arc_length(&c, acc) - exact).abs() < 1e-12);
        }
        assert!((arc_length(&c, f64::INFINITY) - exact).abs() < 1e-2);
    }

    #[test]
    fn table_queries_agree_with_direct_integration() {
        let c = cusp([-1.0, 2.3]);
        let table = ArcLengthTable::new(&c, 1e-11);
        for j in 0..=20 {
            let t = -1.0 + 3.3 * j as f64 / 20.0;
            let direct = arc_length_between(&c, -1.0, t, 1e-12);
            assert!((table.arc_length_at(t) - direct).abs() < 2e-11, "t={t}");
            let back = table.param_at(direct);
            assert!((table.arc_length_at(back) - direct).abs() < 2e-11, "t={t}");
        }
        assert_eq!(table.param_at(-1.0), -1.0);
        assert_eq!(table.param_at(f64::NAN), -1.0);
        assert_eq!(table.param_at(1e9), 2.3);
    }
}
