//! Double-double arithmetic — a value as the unevaluated sum `hi + lo` of two f64 — for
//! the checks that must see differences below f64's own rounding: how far a curve's
//! converted Bézier form is from the curve ([`crate::Curve::conversion_accuracy`]).
//! Sums and products are exact transformations (Knuth's TwoSum, TwoProd by a fused
//! multiply-add) renormalised, so each operation is accurate to a few `u²` relative
//! (`u = 2⁻⁵³`), after Dekker (1971) and the QD library's "accurate" sum.

use glam::DVec3;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// `hi + lo` with `|lo| ≤ ulp(hi) / 2`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DoubleDouble {
    /// The value rounded to f64.
    pub hi: f64,
    /// What rounding left over.
    pub lo: f64,
}

/// `a + b = s + e` exactly (Knuth).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a + b = s + e` exactly, given `|a| ≥ |b|` (Dekker).
fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a · b = p + e` exactly (a fused multiply-add gives the error).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl DoubleDouble {
    /// An f64, exactly.
    pub const fn new(x: f64) -> DoubleDouble {
        DoubleDouble { hi: x, lo: 0.0 }
    }

    /// `a - b` of two f64, exactly.
    pub fn difference(a: f64, b: f64) -> DoubleDouble {
        let (hi, lo) = two_sum(a, -b);
        DoubleDouble { hi, lo }
    }

    /// The nearest f64 (to within one rounding).
    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
}

impl From<f64> for DoubleDouble {
    fn from(x: f64) -> Self {
        DoubleDouble::new(x)
    }
}

impl Add for DoubleDouble {
    type Output = DoubleDouble;
    fn add(self, o: DoubleDouble) -> DoubleDouble {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let (s, e) = quick_two_sum(s, e + t);
        let (hi, lo) = quick_two_sum(s, e + f);
        DoubleDouble { hi, lo }
    }
}

impl Neg for DoubleDouble {
    type Output = DoubleDouble;
    fn neg(self) -> DoubleDouble {
        DoubleDouble {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for DoubleDouble {
    type Output = DoubleDouble;
    fn sub(self, o: DoubleDouble) -> DoubleDouble {
        self + -o
    }
}

impl Mul for DoubleDouble {
    type Output = DoubleDouble;
    fn mul(self, o: DoubleDouble) -> DoubleDouble {
        let (p, e) = two_prod(self.hi, o.hi);
        let (hi, lo) = quick_two_sum(p, e + (self.hi * o.lo + self.lo * o.hi));
        DoubleDouble { hi, lo }
    }
}

impl Div for DoubleDouble {
    type Output = DoubleDouble;
    fn div(self, o: DoubleDouble) -> DoubleDouble {
        // A quotient and one correction from the remainder.
        let q1 = self.hi / o.hi;
        let r = self - o * DoubleDouble::new(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * DoubleDouble::new(q2);
        let (hi, lo) = quick_two_sum(q1, q2 + r.hi / o.hi);
        DoubleDouble { hi, lo }
    }
}

/// A point in double-double coordinates.
pub type DdPoint = [DoubleDouble; 3];

fn point(p: DVec3) -> DdPoint {
    [p.x, p.y, p.z].map(DoubleDouble::new)
}

fn scale(p: DdPoint, f: DoubleDouble) -> DdPoint {
    p.map(|c| c * f)
}

fn plus(p: DdPoint, q: DdPoint) -> DdPoint {
    [p[0] + q[0], p[1] + q[1], p[2] + q[2]]
}

/// The Bézier curve of `points` at `s`, by de Casteljau's algorithm in double-double.
pub fn de_casteljau(points: &[DVec3], s: DoubleDouble) -> DdPoint {
    let mut b: Vec<DdPoint> = points.iter().map(|&p| point(p)).collect();
    let r = DoubleDouble::new(1.0) - s;
    for level in 1..b.len() {
        for i in 0..b.len() - level {
            b[i] = plus(scale(b[i], r), scale(b[i + 1], s));
        }
    }
    b.first().copied().unwrap_or_default()
}

/// `Σ c_i t^i` by Horner's rule in double-double.
pub fn horner(coefficients: &[DVec3], t: DoubleDouble) -> DdPoint {
    coefficients
        .iter()
        .rev()
        .fold(DdPoint::default(), |p, &c| plus(scale(p, t), point(c)))
}

/// The Lagrange interpolant of `points` at `params` (distinct) at `t`, in double-double
/// from the definition `Σ_j P_j Π_{k≠j} (t − x_k)/(x_j − x_k)`, with the sum of its terms'
/// magnitudes `Σ_j |P_j| |ℓ_j(t)|` (the scale of its rounding).
pub fn lagrange(params: &[f64], points: &[DVec3], t: DoubleDouble) -> (DdPoint, f64) {
    let mut sum = DdPoint::default();
    let mut terms = 0.0;
    for (j, (&xj, &pj)) in params.iter().zip(points).enumerate() {
        let mut basis = DoubleDouble::new(1.0);
        for (k, &xk) in params.iter().enumerate() {
            if k != j {
                basis = basis * (t - DoubleDouble::new(xk)) / DoubleDouble::difference(xj, xk);
            }
        }
        sum = plus(sum, scale(point(pj), basis));
        terms += pj.length() * basis.to_f64().abs();
    }
    (sum, terms)
}

fn minus(p: DdPoint, q: DdPoint) -> DdPoint {
    [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
}

fn rounded(p: DdPoint) -> DVec3 {
    DVec3::from_array(p.map(DoubleDouble::to_f64))
}

/// The Bézier points on [0, 1] of the polynomial `Σ c_i t^i` on `[a, b]`, each the f64
/// nearest to its exact value but for a few u² of the terms' magnitudes: the
/// reparameterisation to `s ∈ [0, 1]` (a Taylor shift to `a`, then powers of `b − a`) and
/// `b_j = Σ_{i≤j} C(j,i)/C(n,i) c_i` in double-double.
pub fn polynomial_bezier_points(coefficients: &[DVec3], a: f64, b: f64) -> Vec<DVec3> {
    let mut c: Vec<DdPoint> = coefficients.iter().map(|&p| point(p)).collect();
    let n = c.len();
    let shift = DoubleDouble::new(a);
    for k in 0..n {
        for j in (k..n.saturating_sub(1)).rev() {
            c[j] = plus(c[j], scale(c[j + 1], shift));
        }
    }
    let h = DoubleDouble::difference(b, a);
    let mut power = DoubleDouble::new(1.0);
    for ck in c.iter_mut() {
        *ck = scale(*ck, power);
        power = power * h;
    }
    let degree = n.saturating_sub(1);
    (0..n)
        .map(|j| {
            let sum = (0..=j).fold(DdPoint::default(), |acc, i| {
                let ratio = DoubleDouble::new(super::vector::binomial(j, i))
                    / DoubleDouble::new(super::vector::binomial(degree, i));
                plus(acc, scale(c[i], ratio))
            });
            rounded(sum)
        })
        .collect()
}

/// The Bézier points on [0, 1] of the Lagrange interpolant of `points` at `params`
/// (strictly increasing, as many as the points), mapped from `[t_0, t_n]`: the Bernstein
/// collocation system `Σ_i b_i B_i^n(s_k) = P_k` built and solved (Gaussian elimination
/// with partial pivoting) in double-double, then rounded. The solve loses about
/// `κ·u²` of the points' size, `κ` the system's condition, so the rounding to f64 is
/// what remains unless `κ` approaches `1/u`; the packing's check
/// ([`crate::Curve::conversion_accuracy`]) measures what is left either way.
pub fn lagrange_bezier_points(params: &[f64], points: &[DVec3]) -> Vec<DVec3> {
    let (Some(&a), Some(&b)) = (params.first(), params.last()) else {
        return Vec::new();
    };
    let n = params.len().min(points.len());
    let width = DoubleDouble::difference(b, a);
    let mut matrix: Vec<Vec<DoubleDouble>> = params[..n]
        .iter()
        .map(|&t| bernstein_all(n - 1, DoubleDouble::difference(t, a) / width))
        .collect();
    let mut rhs: Vec<DdPoint> = points[..n].iter().map(|&p| point(p)).collect();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| matrix[i][col].hi.abs().total_cmp(&matrix[j][col].hi.abs()))
            .unwrap_or(col);
        matrix.swap(col, pivot);
        rhs.swap(col, pivot);
        let (upper, lower) = matrix.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for (offset, row) in lower.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            if f.hi == 0.0 {
                continue;
            }
            for (x, &p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x = *x - f * p;
            }
            rhs[col + 1 + offset] = minus(rhs[col + 1 + offset], scale(rhs[col], f));
        }
    }
    for col in (0..n).rev() {
        let mut acc = rhs[col];
        for k in col + 1..n {
            acc = minus(acc, scale(rhs[k], matrix[col][k]));
        }
        rhs[col] = scale(acc, DoubleDouble::new(1.0) / matrix[col][col]);
    }
    rhs.into_iter().map(rounded).collect()
}

/// `B_0^n(s) … B_n^n(s)` by the recursion, in double-double.
fn bernstein_all(n: usize, s: DoubleDouble) -> Vec<DoubleDouble> {
    let mut b = vec![DoubleDouble::default(); n + 1];
    b[0] = DoubleDouble::new(1.0);
    let r = DoubleDouble::new(1.0) - s;
    for k in 1..=n {
        for i in (1..=k).rev() {
            b[i] = s * b[i - 1] + r * b[i];
        }
        b[0] = b[0] * r;
    }
    b
}

/// `|p − q|`, to within a few f64 roundings of the result.
pub fn distance(p: DdPoint, q: DdPoint) -> f64 {
    let d = [0, 1, 2].map(|i| (p[i] - q[i]).to_f64());
    DVec3::from_array(d).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_and_products_keep_what_f64_rounds_away() {
        let one = DoubleDouble::new(1.0);
        let tiny = DoubleDouble::new(1e-20);
        let s = one + tiny - one;
        assert_eq!(s.to_f64(), 1e-20);
        // (1 + 2⁻⁴⁰)² − 1 − 2⁻³⁹ = 2⁻⁸⁰, which f64 loses.
        let x = DoubleDouble::new(1.0 + 2f64.powi(-40));
        let r = x * x - one - DoubleDouble::new(2f64.powi(-39));
        assert_eq!(r.to_f64(), 2f64.powi(-80));
        assert_eq!(DoubleDouble::difference(1.0, 1e-30).lo, -1e-30);
    }

    #[test]
    fn evaluations_agree_with_f64_on_exact_cases() {
        let pts = [
            DVec3::ZERO,
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(4.0, 0.0, 1.0),
        ];
        let s = DoubleDouble::new(0.25);
        let p = de_casteljau(&pts, s);
        let f = crate::cpu::bezier::de_casteljau(&pts, 0.25);
        assert_eq!([p[0].to_f64(), p[1].to_f64(), p[2].to_f64()], f.to_array());
        // 1 + 2t + 3t² at t = 0.5 is 2.75.
        let c = [DVec3::X, DVec3::X * 2.0, DVec3::X * 3.0];
        assert_eq!(horner(&c, DoubleDouble::new(0.5))[0].to_f64(), 2.75);
        // The same through its values 1, 6, 17 at 0, 1, 2.
        let p = [DVec3::X, DVec3::X * 6.0, DVec3::X * 17.0];
        let (value, terms) = lagrange(&[0.0, 1.0, 2.0], &p, DoubleDouble::new(0.5));
        assert_eq!(value[0].to_f64(), 2.75);
        // |ℓ_0| = 3/8, |ℓ_1| = 3/4, |ℓ_2| = 1/8.
        assert_eq!(terms, 1.0 * 0.375 + 6.0 * 0.75 + 17.0 * 0.125);
    }

    #[test]
    fn divisions_are_correct_to_double_double() {
        let third = DoubleDouble::new(1.0) / DoubleDouble::new(3.0);
        let back = third * DoubleDouble::new(3.0) - DoubleDouble::new(1.0);
        assert!(back.to_f64().abs() < 1e-31, "{back:?}");
    }

    #[test]
    fn conversions_reproduce_the_curve() {
        // p(t) = (1, 2, 0) + (−3, 0, 1) t + (0.5, 1, 0) t² on [−2, 5].
        let c = [
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(-3.0, 0.0, 1.0),
            DVec3::new(0.5, 1.0, 0.0),
        ];
        let b = polynomial_bezier_points(&c, -2.0, 5.0);
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let t = -2.0 + 7.0 * s;
            let expect = c[0] + c[1] * t + c[2] * t * t;
            let got = crate::cpu::bezier::de_casteljau(&b, s);
            assert!((got - expect).length() < 1e-13, "{s}: {got} {expect}");
        }
        // The interpolant passes through its points.
        let params = [-1.0, 0.5, 2.0, 4.0];
        let points = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(-2.0, 1.0, 0.0),
            DVec3::new(0.5, 3.0, 1.0),
            DVec3::new(3.0, -1.0, 0.0),
        ];
        let b = lagrange_bezier_points(&params, &points);
        for (t, p) in params.iter().zip(points) {
            let got = crate::cpu::bezier::de_casteljau(&b, (t + 1.0) / 5.0);
            assert!((got - p).length() < 1e-14, "{t}: {got} {p}");
        }
    }

    #[test]
    fn cancellation_that_defeats_f64_does_not_defeat_it() {
        // (t − 1)^8 expanded, at t = 1 + 2⁻⁵: the value is 2⁻⁴⁰ ≈ 9e-13, and f64 Horner's
        // rounding of the terms (up to 70) is of order 1e-14, a few per cent of it.
        let binomial = [1.0, -8.0, 28.0, -56.0, 70.0, -56.0, 28.0, -8.0, 1.0];
        let c: Vec<DVec3> = binomial.iter().map(|&b| DVec3::X * b).collect();
        let t = 1.0 + 2f64.powi(-5);
        let value = horner(&c, DoubleDouble::new(t))[0].to_f64();
        let exact = 2f64.powi(-40);
        assert!((value - exact).abs() < 1e-12 * exact, "{value} vs {exact}");
    }
}
