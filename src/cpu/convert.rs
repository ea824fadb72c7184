//! Exact changes of basis: monomial ↔ Bézier, Hermite and Catmull–Rom → cubic Bézier
//! pieces, Lagrange → monomial and Bézier. B-spline → Bézier pieces is
//! [`super::bspline::BSpline::to_bezier_pieces`].
//!
//! Every curve kind becomes a [`PiecewiseBezier`], which is what the GPU kernels consume.

use super::lagrange::NewtonForm;
use super::vector::{Derivs, Vector, binomial};
use super::{bezier, catmull_rom, compensated, hermite};
use glam::DVec3;

/// A curve made of Bézier pieces: piece `i` covers `[breaks[i], breaks[i+1]]`, mapped
/// affinely to its control polygon's [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseBezier<V> {
    /// `pieces.len() + 1` strictly increasing parameters.
    pub breaks: Vec<f64>,
    /// One control polygon per piece.
    pub pieces: Vec<Vec<V>>,
}

impl<V: PartialEq> PiecewiseBezier<V> {
    /// Whether the curve jumps at the end of piece `k`: the next piece starts elsewhere
    /// (B-splines and NURBS with an interior knot of multiplicity `p + 1`; every other
    /// kind is continuous). Pieces meet exactly where the curve is continuous (the
    /// conversions share the end point), so the comparison is exact.
    pub fn jumps_after(&self, k: usize) -> bool {
        jumps_between(&self.pieces[k], self.pieces.get(k + 1).map_or(&[], |p| p))
    }
}

/// Whether a curve jumps between consecutive Bézier pieces `left` and `right` of a
/// [`PiecewiseBezier`] (false when `right` is empty: there is no next piece).
pub fn jumps_between<V: PartialEq>(left: &[V], right: &[V]) -> bool {
    match (left.last(), right.first()) {
        (Some(end), Some(start)) => end != start,
        _ => false,
    }
}

impl<V: Vector> PiecewiseBezier<V> {
    /// Point and derivatives with respect to the global parameter `t` (chain rule through
    /// the affine map of each piece). On a break the piece to the right is used, at the end
    /// the last piece.
    pub fn eval_derivs(&self, t: f64) -> Derivs<V> {
        if self.pieces.is_empty() || self.breaks.len() != self.pieces.len() + 1 {
            return Derivs {
                point: V::ZERO,
                d1: V::ZERO,
                d2: V::ZERO,
            };
        }
        let i = hermite::find_segment(&self.breaks, t);
        let h = self.breaks[i + 1] - self.breaks[i];
        let d = bezier::eval_derivs(&self.pieces[i], (t - self.breaks[i]) / h);
        Derivs {
            point: d.point,
            d1: d.d1 * (1.0 / h),
            d2: d.d2 * (1.0 / (h * h)),
        }
    }
}

/// Bézier points on [0, 1] of the polynomial with monomial coefficients `c_0 … c_n` in
/// `s ∈ [0, 1]`: `b_j = Σ_{i≤j} C(j,i)/C(n,i) c_i`.
pub fn monomial_to_bezier<V: Vector>(c: &[V]) -> Vec<V> {
    let n = c.len().saturating_sub(1);
    (0..c.len())
        .map(|j| {
            (0..=j).fold(V::ZERO, |acc, i| {
                acc + c[i] * (binomial(j, i) / binomial(n, i))
            })
        })
        .collect()
}

/// Monomial coefficients in `s ∈ [0, 1]` of a Bézier curve:
/// `c_i = C(n,i) Σ_{j≤i} (-1)^(i-j) C(i,j) b_j`.
pub fn bezier_to_monomial<V: Vector>(b: &[V]) -> Vec<V> {
    let n = b.len().saturating_sub(1);
    (0..b.len())
        .map(|i| {
            let s = (0..=i).fold(V::ZERO, |acc, j| {
                let sign = if (i - j) % 2 == 0 { 1.0 } else { -1.0 };
                acc + b[j] * (sign * binomial(i, j))
            });
            s * binomial(n, i)
        })
        .collect()
}

/// The polynomial `Σ c_i t^i` on `[a, b]` as one Bézier piece (reparameterised to [0, 1]),
/// computed in double-double ([`compensated::polynomial_bezier_points`]) so that a wide or
/// far domain loses no more than the rounding of the result. A constant polynomial becomes
/// a degree-1 piece, so every piece has at least two points.
pub fn polynomial_to_bezier(c: &[DVec3], a: f64, b: f64) -> PiecewiseBezier<DVec3> {
    let mut pts = compensated::polynomial_bezier_points(c, a, b);
    if pts.len() == 1 {
        pts = bezier::elevate(&pts);
    }
    PiecewiseBezier {
        breaks: vec![a, b],
        pieces: vec![pts],
    }
}

/// Cubic Bézier points of one Hermite segment on an interval of length `delta`:
/// `b_0 = p_0`, `b_1 = p_0 + Δ m_0/3`, `b_2 = p_1 - Δ m_1/3`, `b_3 = p_1`.
pub fn hermite_segment_to_bezier<V: Vector>(p0: V, m0: V, m1: V, p1: V, delta: f64) -> [V; 4] {
    [p0, p0 + m0 * (delta / 3.0), p1 - m1 * (delta / 3.0), p1]
}

/// A Hermite spline as cubic Bézier pieces with the spline's params as breaks.
pub fn hermite_to_bezier<V: Vector>(
    params: &[f64],
    points: &[V],
    tangents: &[V],
) -> PiecewiseBezier<V> {
    let n = params.len().min(points.len()).min(tangents.len());
    let pieces = (0..n.saturating_sub(1))
        .map(|i| {
            hermite_segment_to_bezier(
                points[i],
                tangents[i],
                tangents[i + 1],
                points[i + 1],
                params[i + 1] - params[i],
            )
            .to_vec()
        })
        .collect();
    PiecewiseBezier {
        breaks: params[..n].to_vec(),
        pieces,
    }
}

/// A Catmull–Rom spline as cubic Bézier pieces, through its Hermite form.
pub fn catmull_rom_to_bezier(points: &[DVec3], alpha: f64) -> PiecewiseBezier<DVec3> {
    hermite_to_bezier(
        &catmull_rom::knots(points, alpha),
        points,
        &catmull_rom::tangents(points, alpha),
    )
}

/// Monomial coefficients (in `t`) of the Lagrange interpolant.
pub fn lagrange_to_monomial<V: Vector>(params: &[f64], points: &[V]) -> Vec<V> {
    NewtonForm::new(params, points).to_monomial()
}

/// The Lagrange interpolant on `[t_0, t_n]` as one Bézier piece of degree n, by solving the
/// Bernstein collocation system `Σ_i b_i B_i^n(s_k) = P_k` (`s_k` the params mapped to
/// [0, 1]) in double-double ([`compensated::lagrange_bezier_points`]). This avoids the
/// monomial basis, whose conversion to Bézier form loses digits quickly with the degree,
/// and the f64 solve, which loses the system's condition number times the rounding.
pub fn lagrange_to_bezier(params: &[f64], points: &[DVec3]) -> PiecewiseBezier<DVec3> {
    let (a, b) = match (params.first(), params.last()) {
        (Some(&a), Some(&b)) if b > a && params.len() == points.len() => (a, b),
        _ => {
            return PiecewiseBezier {
                breaks: Vec::new(),
                pieces: Vec::new(),
            };
        }
    };
    PiecewiseBezier {
        breaks: vec![a, b],
        pieces: vec![compensated::lagrange_bezier_points(params, points)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::polynomial::horner;

    #[test]
    fn monomial_bezier_round_trip() {
        let c = [1.0, -2.0, 3.0, 0.5, -1.5];
        let b = monomial_to_bezier(&c);
        let back = bezier_to_monomial(&b);
        for (x, y) in c.iter().zip(&back) {
            assert!((x - y).abs() < 1e-13);
        }
        for j in 0..=10 {
            let s = j as f64 / 10.0;
            assert!((bezier::de_casteljau(&b, s) - horner(&c, s)).abs() < 1e-13);
        }
    }

    #[test]
    fn lagrange_bezier_interpolates() {
        let params = [-1.0, 0.5, 2.0, 4.0];
        let points = [1.0, -2.0, 0.5, 3.0].map(|x| DVec3::new(x, -x, 0.0));
        let pw = lagrange_to_bezier(&params, &points);
        for (t, p) in params.iter().zip(points) {
            assert!((pw.eval_derivs(*t).point - p).length() < 1e-12);
        }
    }
}
