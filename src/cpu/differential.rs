//! Local differential geometry of a parametric curve: tangent, curvature vector and
//! curvature, and regularity (where `p'` vanishes, a cusp).
//!
//! For a regular curve (`p'(t) ≠ 0`) the arc-length quantities of the notes, `T = dp/ds`,
//! `K = d²p/ds²`, `κ = |K|`, follow from any parameterisation by the chain rule:
//! `T = p'/|p'|`, `K = (p'' - (p''·T)T)/|p'|²`, `κ = |p' × p''|/|p'|³`. Where `p'`
//! vanishes none of them is defined, so the pointwise functions return `None` there
//! instead of dividing by zero.

use super::ParametricCurve;
use super::vector::{Derivs, Vector};
use glam::{DVec2, DVec3};

/// Relative tolerance of [`singular_parameters`] and [`is_singular_at`] when the caller
/// has no better one: `|p'| ≤ 1e-8 × mean speed` counts as vanishing. Far below any
/// derivative a real curve design produces, far above the roundoff of a refined cusp.
pub const DEFAULT_SINGULAR_TOL: f64 = 1e-8;

/// Samples per span used to bracket minima of the speed and to estimate the curve's size:
/// dense enough that two distinct cusps rarely share a sample interval.
pub const SAMPLES_PER_SPAN: usize = 64;

/// `v / |v|` and `|v|`, computed after scaling by the max norm so that neither tiny nor
/// huge vectors under- or overflow. `None` for a zero or non-finite vector.
fn unit_and_length(v: DVec3) -> Option<(DVec3, f64)> {
    let m = v.max_abs();
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let u = v / m;
    let l = u.length();
    Some((u / l, m * l))
}

/// The unit tangent `T = p'/|p'|`: the direction of motion. `None` where `p'` is zero
/// (or not finite), since a cusp has no tangent direction.
///
/// ```
/// use curvetess::cpu::{Derivs, differential::tangent};
/// use glam::DVec3;
/// let d = Derivs { point: DVec3::ZERO, d1: DVec3::new(3.0, 4.0, 0.0), d2: DVec3::ZERO };
/// assert_eq!(tangent(&d), Some(DVec3::new(0.6, 0.8, 0.0)));
/// ```
pub fn tangent(d: &Derivs<DVec3>) -> Option<DVec3> {
    unit_and_length(d.d1).map(|(t, _)| t)
}

/// The curvature vector `K = (p'' - (p''·T)T)/|p'|²`: the part of the acceleration normal to
/// the motion, rescaled to unit speed. It points to the centre of the osculating circle and
/// has length `κ`. `None` where `p'` vanishes or the result overflows.
pub fn curvature_vector(d: &Derivs<DVec3>) -> Option<DVec3> {
    let (t, speed) = unit_and_length(d.d1)?;
    let normal = d.d2 - t * d.d2.dot(t);
    // Divide twice: speed² could underflow where speed itself does not.
    let k = normal / speed / speed;
    k.is_finite().then_some(k)
}

/// The curvature `κ = |p' × p''|/|p'|³ = 1/radius of the osculating circle`, in 3D (and so
/// for 2D curves, stored with `z = 0`). `None` where `p'` vanishes or the result overflows.
pub fn curvature(d: &Derivs<DVec3>) -> Option<f64> {
    let (t, speed) = unit_and_length(d.d1)?;
    let cross = t.cross(d.d2);
    if !cross.is_finite() {
        return None;
    }
    let normal = unit_and_length(cross).map_or(0.0, |(_, l)| l);
    let k = normal / speed / speed;
    k.is_finite().then_some(k)
}

/// The signed curvature `(x'y'' - y'x'')/|p'|³` of the curve's projection to the xy-plane
/// (the curve itself for 2D curves): positive where the curve turns left
/// (counter-clockwise), negative where it turns right. `None` where `(x', y')` vanishes or
/// the result overflows.
pub fn signed_curvature_2d(d: &Derivs<DVec3>) -> Option<f64> {
    let v = DVec2::new(d.d1.x, d.d1.y);
    let (t, speed) = unit_and_length(v.extend(0.0))?;
    let k = (t.x * d.d2.y - t.y * d.d2.x) / speed / speed;
    k.is_finite().then_some(k)
}

/// The spans between consecutive distinct breakpoints, clipped to the domain and covering
/// it: the pieces on which the curve is smooth, so that integration and searches never
/// straddle a jump of a derivative. Empty when the domain is empty, reversed or not finite.
pub fn spans<C: ParametricCurve + ?Sized>(curve: &C) -> Vec<(f64, f64)> {
    let (a, b) = curve.domain();
    if !(a < b && a.is_finite() && b.is_finite()) {
        return Vec::new();
    }
    let mut cuts: Vec<f64> = curve
        .breakpoints()
        .into_iter()
        .filter(|&u| u > a && u < b)
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut out = Vec::with_capacity(cuts.len() + 1);
    let mut lo = a;
    for u in cuts.into_iter().chain(std::iter::once(b)) {
        out.push((lo, u));
        lo = u;
    }
    out
}

/// The sample parameters `SAMPLES_PER_SPAN` per span, span ends included.
fn sample_params<C: ParametricCurve + ?Sized>(curve: &C) -> Vec<f64> {
    let mut ts = Vec::new();
    for (lo, hi) in spans(curve) {
        let h = hi - lo;
        let start = if ts.is_empty() { 0 } else { 1 };
        ts.extend(
            (start..=SAMPLES_PER_SPAN).map(|i| lo + h * (i as f64 / SAMPLES_PER_SPAN as f64)),
        );
    }
    ts
}

/// The mean speed `length / (b - a)`, with the length of a dense inscribed polygon: the
/// typical size of `p'`, against which "`p'` vanishes" is judged, so that the judgement
/// does not change when the curve is scaled or reparameterised linearly. Zero for an empty
/// domain or a point.
pub fn mean_speed<C: ParametricCurve + ?Sized>(curve: &C) -> f64 {
    let (a, b) = curve.domain();
    let ts = sample_params(curve);
    let pts: Vec<DVec3> = ts.iter().map(|&t| curve.eval_derivs(t).point).collect();
    let length: f64 = pts.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    let speed = length / (b - a);
    if speed.is_finite() { speed } else { 0.0 }
}

/// The diagonal of the bounding box of dense samples of the curve: its size, the scale of
/// absolute position tolerances. Zero for an empty domain or a point.
pub fn sampled_extent<C: ParametricCurve + ?Sized>(curve: &C) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for t in sample_params(curve) {
        let p = curve.eval_derivs(t).point;
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let e = (hi - lo).length();
    if e.is_finite() { e } else { 0.0 }
}

/// Whether the derivative `d1` vanishes relative to `scale` (typically the
/// [`mean_speed`]): `|d1| ≤ rel_tol × scale`. A zero `scale` makes only an exact zero
/// vanish. This is the numerical form of the notes' regularity condition `p' ≠ 0`.
pub fn vanishes(d1: DVec3, scale: f64, rel_tol: f64) -> bool {
    d1.length() <= rel_tol.max(0.0) * scale.abs()
}

/// Whether `p'(t)` vanishes at `t` relative to the curve's [`mean_speed`]: a single-point
/// regularity check. Costs a dense sampling of the curve; when testing many parameters,
/// compute the mean speed once and use [`vanishes`].
pub fn is_singular_at<C: ParametricCurve + ?Sized>(curve: &C, t: f64, rel_tol: f64) -> bool {
    vanishes(curve.eval_derivs(t).d1, mean_speed(curve), rel_tol)
}

/// Golden-section search for a minimum of `f` on `[lo, hi]`: robust for any unimodal
/// function, converging to an end when `f` is monotone. Never evaluates the ends, so a
/// breakpoint's one-sided derivative never enters.
fn golden_min(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64, width: f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_8; // (√5 - 1)/2
    let mut x1 = hi - R * (hi - lo);
    let mut x2 = lo + R * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if hi - lo <= width {
            break;
        }
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - R * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + R * (hi - lo);
            f2 = f(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}

/// The parameters where `p'` vanishes (cusps and other singular points), increasing: the
/// places where the curve is not regular in the sense of the notes.
///
/// Each span between breakpoints is sampled ([`SAMPLES_PER_SPAN`] points) for `|p'|²`; every
/// local minimum of the samples is refined by golden-section search and a Newton polish
/// on `p'·p'' = 0`, and kept when `|p'| ≤ rel_tol × mean speed` there. A stretch where `p'`
/// vanishes identically (a curve that stands still) is reported once; a curve that is a
/// single point reports its domain start. An empty domain reports nothing.
///
/// ```
/// use curvetess::{Curve, cpu::differential::{singular_parameters, DEFAULT_SINGULAR_TOL}};
/// // (t³, t²) on [-2, 2] has a cusp at t = 0.
/// let coefficients = vec![vec![0., 0.], vec![0., 0.], vec![0., 1.], vec![1., 0.]];
/// let c = Curve::polynomial(coefficients, [-2., 2.]).unwrap();
/// let s = singular_parameters(&c, DEFAULT_SINGULAR_TOL);
/// assert_eq!(s.len(), 1);
/// assert!(s[0].abs() < 1e-9);
/// ```
pub fn singular_parameters<C: ParametricCurve + ?Sized>(curve: &C, rel_tol: f64) -> Vec<f64> {
    let spans = spans(curve);
    let Some(&(a, _)) = spans.first() else {
        return Vec::new();
    };
    let b = spans.last().map_or(a, |s| s.1);
    let threshold = rel_tol.max(0.0) * mean_speed(curve);
    let speed2 = |t: f64| curve.eval_derivs(t).d1.length_squared();
    let n = SAMPLES_PER_SPAN;
    let mut found: Vec<f64> = Vec::new();
    for (lo, hi) in spans {
        let h = hi - lo;
        let ts: Vec<f64> = (0..n)
            .map(|i| lo + h * ((i as f64 + 0.5) / n as f64))
            .collect();
        let fs: Vec<f64> = ts.iter().map(|&t| speed2(t)).collect();
        for i in 0..n {
            let below_left = i == 0 || fs[i] < fs[i - 1];
            let below_right = i + 1 == n || fs[i] <= fs[i + 1];
            if !(below_left && below_right) {
                continue;
            }
            let l = if i == 0 { lo } else { ts[i - 1] };
            let r = if i + 1 == n { hi } else { ts[i + 1] };
            let (mut t, mut f) = golden_min(&speed2, l, r, 1e-13 * h);
            if fs[i] < f {
                (t, f) = (ts[i], fs[i]);
            }
            // Newton on g = p'·p'' with g' ≈ |p''|² (p'·p''' is negligible where p' ≈ 0):
            // lands on the exact cusp where golden section stops at its bracket width.
            for _ in 0..3 {
                let d = curve.eval_derivs(t);
                let step = d.d1.dot(d.d2) / d.d2.length_squared();
                let next = t - step;
                if !(next > l && next < r) {
                    break;
                }
                let fnext = speed2(next);
                if fnext.is_nan() || fnext >= f {
                    break;
                }
                (t, f) = (next, fnext);
            }
            if f.sqrt() <= threshold {
                // A minimum at a span end converges to within the bracket width of it.
                if t - lo <= 1e-11 * h {
                    t = lo;
                } else if hi - t <= 1e-11 * h {
                    t = hi;
                }
                found.push(t);
            }
        }
    }
    found.sort_by(f64::total_cmp);
    let merge = 1e-8 * (b - a);
    found.dedup_by(|later, kept| *later - *kept <= merge);
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Curve;

    fn derivs(d1: DVec3, d2: DVec3) -> Derivs<DVec3> {
        Derivs {
            point: DVec3::ZERO,
            d1,
            d2,
        }
    }

    #[test]
    fn zero_derivative_has_no_tangent_or_curvature() {
        let d = derivs(DVec3::ZERO, DVec3::X);
        assert_eq!(tangent(&d), None);
        assert_eq!(curvature(&d), None);
        assert_eq!(curvature_vector(&d), None);
        assert_eq!(signed_curvature_2d(&d), None);
        let nan = derivs(DVec3::NAN, DVec3::X);
        assert_eq!(tangent(&nan), None);
        // A 3D curve moving along z has no xy-direction.
        assert_eq!(signed_curvature_2d(&derivs(DVec3::Z, DVec3::X)), None);
    }

    #[test]
    fn tiny_and_huge_derivatives_do_not_under_or_overflow() {
        let tiny = derivs(DVec3::new(3e-200, 4e-200, 0.0), DVec3::ZERO);
        assert!((tangent(&tiny).unwrap() - DVec3::new(0.6, 0.8, 0.0)).length() < 1e-15);
        let huge = derivs(DVec3::new(3e200, 4e200, 0.0), DVec3::new(0.0, 1e200, 0.0));
        assert!((tangent(&huge).unwrap() - DVec3::new(0.6, 0.8, 0.0)).length() < 1e-15);
        assert!(curvature(&huge).unwrap() >= 0.0);
        // Curvature overflowing f64 is reported as undefined rather than infinite.
        assert_eq!(
            curvature(&derivs(DVec3::new(1e-200, 0.0, 0.0), DVec3::Y)),
            None
        );
    }

    #[test]
    fn helix_curvature() {
        // (r cos t, r sin t, c t): κ = r/(r² + c²), the curvature vector points to the axis.
        let (r, c, t) = (2.0_f64, 0.5_f64, 0.7_f64);
        let d = Derivs {
            point: DVec3::new(r * t.cos(), r * t.sin(), c * t),
            d1: DVec3::new(-r * t.sin(), r * t.cos(), c),
            d2: DVec3::new(-r * t.cos(), -r * t.sin(), 0.0),
        };
        let k = r / (r * r + c * c);
        assert!((curvature(&d).unwrap() - k).abs() < 1e-15);
        let kv = curvature_vector(&d).unwrap();
        assert!((kv - DVec3::new(-t.cos(), -t.sin(), 0.0) * k).length() < 1e-15);
    }

    #[test]
    fn spans_are_sanitised() {
        struct Odd;
        impl ParametricCurve for Odd {
            fn domain(&self) -> (f64, f64) {
                (0.0, 2.0)
            }
            fn eval_derivs(&self, t: f64) -> Derivs<DVec3> {
                derivs(DVec3::new(t, 0.0, 0.0), DVec3::X)
            }
            fn breakpoints(&self) -> Vec<f64> {
                vec![1.5, f64::NAN, 0.5, 0.5, -1.0, 3.0, 2.0]
            }
        }
        assert_eq!(spans(&Odd), vec![(0.0, 0.5), (0.5, 1.5), (1.5, 2.0)]);
        struct Empty(f64, f64);
        impl ParametricCurve for Empty {
            fn domain(&self) -> (f64, f64) {
                (self.0, self.1)
            }
            fn eval_derivs(&self, _: f64) -> Derivs<DVec3> {
                Derivs::default()
            }
        }
        for (a, b) in [
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            let e = Empty(a, b);
            assert!(spans(&e).is_empty());
            assert!(singular_parameters(&e, DEFAULT_SINGULAR_TOL).is_empty());
            assert_eq!(mean_speed(&e), 0.0);
            assert_eq!(sampled_extent(&e), 0.0);
        }
    }

    #[test]
    fn bezier_cusp_off_the_sample_grid() {
        // The cubic (0,0),(1,1),(0,1),(1,0) has p'(t) = 3((1-2t)², 1-2t): a cusp at 1/2,
        // between two samples. (t³, t²) on [-1, 2.3] has its cusp off the grid too.
        let c =
            Curve::bezier(vec![vec![0., 0.], vec![1., 1.], vec![0., 1.], vec![1., 0.]]).unwrap();
        let s = singular_parameters(&c, DEFAULT_SINGULAR_TOL);
        assert_eq!(s.len(), 1);
        assert!((s[0] - 0.5).abs() < 1e-9, "{s:?}");
        let p = Curve::polynomial(
            vec![vec![0., 0.], vec![0., 0.], vec![0., 1.], vec![1., 0.]],
            [-1.0, 2.3],
        )
        .unwrap();
        let s = singular_parameters(&p, DEFAULT_SINGULAR_TOL);
        assert_eq!(s.len(), 1);
        assert!(s[0].abs() < 1e-9, "{s:?}");
        assert!(is_singular_at(&p, 0.0, DEFAULT_SINGULAR_TOL));
        assert!(!is_singular_at(&p, 0.1, DEFAULT_SINGULAR_TOL));
    }

    #[test]
    fn standing_still_is_reported_once() {
        let point = Curve::bezier(vec![vec![1., 2.], vec![1., 2.], vec![1., 2.]]).unwrap();
        assert_eq!(singular_parameters(&point, DEFAULT_SINGULAR_TOL), vec![0.0]);
        // A B-spline that pauses on a triple control point: p' ≡ 0 on [1, 2].
        let pause = Curve::bspline(
            1,
            vec![0., 0., 1., 2., 3., 3.],
            vec![vec![0., 0.], vec![1., 0.], vec![1., 0.], vec![1., 1.]],
        )
        .unwrap();
        let s = singular_parameters(&pause, DEFAULT_SINGULAR_TOL);
        assert_eq!(s.len(), 1, "{s:?}");
        assert!((1.0..=2.0).contains(&s[0]));
    }

    #[test]
    fn cusp_at_a_breakpoint() {
        // Linear B-spline out to (1,0) and straight back: a turning point at t = 1, the
        // derivative jumps from (1,0) to (-1,0) without vanishing on either side.
        let back = Curve::bspline(
            1,
            vec![0., 0., 1., 2., 2.],
            vec![vec![0., 0.], vec![1., 0.], vec![0., 0.]],
        )
        .unwrap();
        assert!(singular_parameters(&back, DEFAULT_SINGULAR_TOL).is_empty());
        // Quadratic pieces that both arrive at and leave t = 1 with zero speed.
        let stop = Curve::bspline(
            2,
            vec![0., 0., 0., 1., 1., 2., 2., 2.],
            vec![
                vec![0., 0.],
                vec![1., 0.],
                vec![1., 0.],
                vec![1., 0.],
                vec![1., 1.],
            ],
        )
        .unwrap();
        let s = singular_parameters(&stop, DEFAULT_SINGULAR_TOL);
        assert_eq!(s, vec![1.0]);
    }
}
