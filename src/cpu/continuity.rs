//! Classification of the joint between two curves: parametric (`C^k`) and geometric (`G^k`)
//! continuity at the end of `q1` and the start of `q2`, for `k ≤ 2`.
//!
//! `C^k`: `q1^(j)(b1) = q2^(j)(a2)` for all `j ≤ k`. `G^k`: `C^k` after a regular
//! reparameterisation of `q2`; by the chain rule this is the β-constraints of the notes,
//!
//! ```text
//! q2(a2)   = q1(b1)                              (G⁰ = C⁰)
//! q2'(a2)  = β1 q1'(b1),            β1 > 0       (G¹: same tangent direction)
//! q2''(a2) = β1² q1''(b1) + β2 q1'(b1)           (G²: same curvature vector)
//! ```
//!
//! Both derivatives must be non-zero for `G¹` (the joint must be regular): as the notes
//! remark, the two halves of a cusp such as `(u³, u²)` at `u = 0` are `C^n` but not `G^1`.
//!
//! Equality is judged with a relative tolerance: positions against the curves' size,
//! derivatives against their own magnitudes and the curves' typical derivative magnitudes,
//! so that the classification does not change when the curves are scaled, moved, or
//! reparameterised linearly together.

use super::ParametricCurve;
use super::differential::{mean_speed, sampled_extent};
use super::vector::{Derivs, Vector};
use glam::DVec3;

/// The relative tolerance to use when the caller has no better one: differences below
/// `1e-9` of the compared magnitudes count as equal, well above f64 roundoff of evaluating
/// ordinary curves and far below any deliberate design difference.
pub const DEFAULT_TOLERANCE: f64 = 1e-9;

/// How two curves join: the highest parametric and geometric continuity orders (at most 2)
/// and the β-constraints that realise the geometric continuity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint {
    /// The highest `k ≤ 2` with `C^k`; `None` when the end points differ (not even `C⁰`).
    pub c: Option<u8>,
    /// The highest `k ≤ 2` with `G^k`; `None` when not even `G⁰ = C⁰`. At a regular joint
    /// normally at least `c`; at a singular one (a vanishing derivative) it stops at 0,
    /// whatever `c` is.
    pub g: Option<u8>,
    /// `β1 > 0` with `q2' = β1 q1'`, when the joint is `G¹` (1 for a `C¹` joint).
    pub beta1: Option<f64>,
    /// `β2` with `q2'' = β1² q1'' + β2 q1'`, when the joint is `G²` (0 for a `C²` joint).
    pub beta2: Option<f64>,
}

impl Joint {
    /// Whether the joint is at least `C^k`.
    pub fn is_c(&self, k: u8) -> bool {
        self.c.is_some_and(|c| c >= k)
    }

    /// Whether the joint is at least `G^k`.
    pub fn is_g(&self, k: u8) -> bool {
        self.g.is_some_and(|g| g >= k)
    }
}

/// The typical magnitudes of position differences, first and second derivatives of two
/// curves: the absolute floor under every relative comparison, so that vectors that are
/// both nearly zero (at a cusp) compare equal instead of by their noise.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointScale {
    /// Size of the curves (larger sampled bounding-box diagonal).
    pub point: f64,
    /// Typical `|p'|` (larger mean speed).
    pub d1: f64,
    /// Typical `|p''|` (larger `size / (domain length)²`).
    pub d2: f64,
}

impl JointScale {
    /// The scales of two curves, from dense samples of both.
    pub fn of<A, B>(q1: &A, q2: &B) -> JointScale
    where
        A: ParametricCurve + ?Sized,
        B: ParametricCurve + ?Sized,
    {
        let accel = |size: f64, (a, b): (f64, f64)| {
            let r = size / ((b - a) * (b - a));
            if r.is_finite() { r } else { 0.0 }
        };
        let (e1, e2) = (sampled_extent(q1), sampled_extent(q2));
        JointScale {
            point: e1.max(e2),
            d1: mean_speed(q1).max(mean_speed(q2)),
            d2: accel(e1, q1.domain()).max(accel(e2, q2.domain())),
        }
    }
}

/// Whether `u` and `v` agree within `tol` relative to the larger of their lengths and
/// `floor`.
fn same(u: DVec3, v: DVec3, floor: f64, tol: f64) -> bool {
    (u - v).length() <= tol * u.length().max(v.length()).max(floor)
}

/// Classifies the joint of the end of `q1` (its derivatives at the domain end, from the
/// left) and the start of `q2`, with relative tolerance `rel_tol` (see
/// [`DEFAULT_TOLERANCE`] and [`JointScale`]).
///
/// ```
/// use curvetess::{Curve, cpu::continuity::{classify_joint, DEFAULT_TOLERANCE}};
/// let q1 = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 1.0], vec![2.0, 0.0]]).unwrap();
/// // b20 = b12 and b21 = b20 + 2(b12 - b11): tangents aligned, twice as fast.
/// let q2 = Curve::bezier(vec![vec![2.0, 0.0], vec![4.0, -2.0], vec![5.0, 0.0]]).unwrap();
/// let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
/// assert_eq!((j.c, j.g), (Some(0), Some(1)));
/// assert!((j.beta1.unwrap() - 2.0).abs() < 1e-12);
/// ```
pub fn classify_joint<A, B>(q1: &A, q2: &B, rel_tol: f64) -> Joint
where
    A: ParametricCurve + ?Sized,
    B: ParametricCurve + ?Sized,
{
    let left = q1.eval_derivs(q1.domain().1);
    let right = q2.eval_derivs(q2.domain().0);
    classify_derivs(&left, &right, &JointScale::of(q1, q2), rel_tol)
}

/// Classifies a joint from the one-sided derivatives `left` (end of `q1`) and `right`
/// (start of `q2`) directly, with the given scales: for joints inside one curve (at a
/// breakpoint, with derivatives from either side) or when the scales are known already.
pub fn classify_derivs(
    left: &Derivs<DVec3>,
    right: &Derivs<DVec3>,
    scale: &JointScale,
    rel_tol: f64,
) -> Joint {
    let tol = rel_tol.max(0.0);
    let mut joint = Joint {
        c: None,
        g: None,
        beta1: None,
        beta2: None,
    };
    // Positions: against the curves' size (not the positions' magnitude, which moving
    // the curves would change), with a floor at the roundoff of the coordinates.
    let magnitude = left.point.max_abs().max(right.point.max_abs());
    let gap = (left.point - right.point).length();
    if gap.is_nan() || gap > (tol * scale.point).max(8.0 * f64::EPSILON * magnitude) {
        return joint;
    }
    joint.c = Some(0);
    joint.g = Some(0);
    if same(left.d1, right.d1, scale.d1, tol) {
        joint.c = Some(1);
        if same(left.d2, right.d2, scale.d2, tol) {
            joint.c = Some(2);
        }
    }

    // G¹: both tangents exist and point the same way.
    let (u, v) = (left.d1, right.d1);
    let (lu, lv) = (u.length(), v.length());
    let regular = lu > tol * scale.d1 && lv > tol * scale.d1 && lu.is_finite() && lv.is_finite();
    if !regular {
        return joint;
    }
    let beta1 = v.dot(u) / (lu * lu);
    if !(beta1 > 0.0 && (v - u * beta1).length() <= tol * lv) {
        return joint;
    }
    joint.g = Some(1);
    joint.beta1 = Some(beta1);

    // G²: the part of q2'' - β1² q1'' normal to the tangent vanishes.
    let r = right.d2 - left.d2 * (beta1 * beta1);
    let beta2 = r.dot(u) / (lu * lu);
    let floor = right
        .d2
        .length()
        .max(beta1 * beta1 * left.d2.length())
        .max(scale.d2);
    if (r - u * beta2).length() <= tol * floor {
        joint.g = Some(2);
        joint.beta2 = Some(beta2);
    }
    joint
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Curve;

    fn cubic(points: [[f64; 2]; 4]) -> Curve {
        Curve::bezier(points.iter().map(|p| p.to_vec()).collect()).unwrap()
    }

    #[test]
    fn separate_curves_are_not_c0() {
        let q1 = cubic([[0., 0.], [1., 1.], [2., 1.], [3., 0.]]);
        let q2 = cubic([[3., 1e-6], [4., -1.], [5., -1.], [6., 0.]]);
        let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
        assert_eq!(j.c, None);
        assert_eq!(j.g, None);
        assert!(!j.is_c(0) && !j.is_g(0));
        // With a loose enough tolerance the gap closes.
        assert!(classify_joint(&q1, &q2, 1e-5).is_c(0));
    }

    #[test]
    fn scale_does_not_matter() {
        // A C1 joint, scaled by 1e-6 and 1e6 and moved far away: still C1, G1, not C2.
        for (s, off) in [(1.0, 0.0), (1e-6, 1e3), (1e6, -1e7)] {
            let p = |x: f64, y: f64| [x * s + off, y * s + off];
            let q1 = cubic([p(0., 0.), p(1., 1.), p(2., 1.), p(3., 0.)]);
            let q2 = cubic([p(3., 0.), p(4., -1.), p(5., 3.), p(6., 0.)]);
            let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
            assert_eq!((j.c, j.g), (Some(1), Some(1)), "s={s}");
        }
    }

    #[test]
    fn opposite_tangents_are_not_g1() {
        let q1 = cubic([[0., 0.], [1., 1.], [2., 1.], [3., 0.]]);
        let q2 = cubic([[3., 0.], [2., 1.], [1., 3.], [0., 0.]]);
        let j = classify_joint(&q1, &q2, DEFAULT_TOLERANCE);
        assert_eq!((j.c, j.g, j.beta1), (Some(0), Some(0), None));
    }

    #[test]
    fn degenerate_joints_do_not_panic() {
        let z = Derivs::<DVec3>::default();
        let j = classify_derivs(&z, &z, &JointScale::default(), DEFAULT_TOLERANCE);
        assert_eq!((j.c, j.g), (Some(2), Some(0)));
        let nan = Derivs {
            point: DVec3::NAN,
            ..z
        };
        let j = classify_derivs(&nan, &nan, &JointScale::default(), DEFAULT_TOLERANCE);
        assert_eq!(j.c, None);
        let point = Curve::bezier(vec![vec![1., 1.], vec![1., 1.]]).unwrap();
        let j = classify_joint(&point, &point, f64::NAN);
        assert_eq!((j.c, j.g), (Some(2), Some(0)));
    }
}
