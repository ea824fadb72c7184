//! Cubic Hermite interpolation: points and derivatives at the ends of each segment.
//!
//! Basis on [0, 1]: `H0 = (1-s)²(1+2s)`, `H1 = s(1-s)²`, `H2 = -s²(1-s)`, `H3 = (3-2s)s²`,
//! the solutions of `H_i(0) = δ_i0`, `H_i'(0) = δ_i1`, `H_i'(1) = δ_i2`, `H_i(1) = δ_i3`.
//! A spline segment on `[t_i, t_{i+1}]` with `Δ_i = t_{i+1} - t_i`, `s = (t - t_i)/Δ_i` is
//! `q_i(t) = p_i H0(s) + Δ_i m_i H1(s) + Δ_i m_{i+1} H2(s) + p_{i+1} H3(s)`, so the tangents
//! `m_i` are derivatives with respect to `t`.

use super::vector::{Derivs, Vector};

/// `[H0, H1, H2, H3](s)`.
pub fn hermite_basis(s: f64) -> [f64; 4] {
    let r = 1.0 - s;
    [
        r * r * (1.0 + 2.0 * s),
        s * r * r,
        -s * s * r,
        (3.0 - 2.0 * s) * s * s,
    ]
}

/// First derivatives of the basis with respect to `s`.
pub fn hermite_basis_d1(s: f64) -> [f64; 4] {
    [
        6.0 * s * s - 6.0 * s,
        3.0 * s * s - 4.0 * s + 1.0,
        3.0 * s * s - 2.0 * s,
        6.0 * s - 6.0 * s * s,
    ]
}

/// Second derivatives of the basis with respect to `s`.
pub fn hermite_basis_d2(s: f64) -> [f64; 4] {
    [12.0 * s - 6.0, 6.0 * s - 4.0, 6.0 * s - 2.0, 6.0 - 12.0 * s]
}

/// The matrix `C` of the conditions `(f(0), f'(0), f'(1), f(1))` on the monomial
/// coefficients `(c_0, c_1, c_2, c_3)`.
pub const HERMITE_CONDITIONS: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 1.0, 2.0, 3.0],
    [1.0, 1.0, 1.0, 1.0],
];

/// `C⁻¹`: monomial coefficients from `(p_0, m_0, m_1, p_1)`; column `j` holds the monomial
/// coefficients of `H_j` in the order `(p_0, m_0, m_1, p_1)`.
pub const HERMITE_MATRIX: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [-3.0, -2.0, -1.0, 3.0],
    [2.0, 1.0, 1.0, -2.0],
];

/// Monomial coefficients (in `s ∈ [0,1]`) of the Hermite cubic through `p0, p1` with
/// derivatives `m0, m1` (with respect to `s`), by the matrix form `c = C⁻¹ (p0, m0, m1, p1)`.
pub fn hermite_to_monomial<V: Vector>(p0: V, m0: V, m1: V, p1: V) -> [V; 4] {
    let g = [p0, m0, m1, p1];
    HERMITE_MATRIX.map(|row| row.iter().zip(g).fold(V::ZERO, |acc, (&r, v)| acc + v * r))
}

/// One segment: point and derivatives with respect to `t` at local `s`, for an interval
/// of length `delta` and tangents `m0, m1` with respect to `t`.
pub fn segment_derivs<V: Vector>(p0: V, m0: V, m1: V, p1: V, delta: f64, s: f64) -> Derivs<V> {
    let combine = |b: [f64; 4]| p0 * b[0] + m0 * (delta * b[1]) + m1 * (delta * b[2]) + p1 * b[3];
    Derivs {
        point: combine(hermite_basis(s)),
        d1: combine(hermite_basis_d1(s)) * (1.0 / delta),
        d2: combine(hermite_basis_d2(s)) * (1.0 / (delta * delta)),
    }
}

/// The segment index `i` with `t_i ≤ t < t_{i+1}` (the last segment at and beyond the end).
pub fn find_segment(params: &[f64], t: f64) -> usize {
    let segments = params.len().saturating_sub(1).max(1);
    params
        .partition_point(|&u| u <= t)
        .saturating_sub(1)
        .min(segments - 1)
}

/// The Hermite spline with `params`, `points`, `tangents` (equal lengths ≥ 2, strictly
/// increasing params) at `t`. Shorter inputs give zero.
pub fn spline_derivs<V: Vector>(params: &[f64], points: &[V], tangents: &[V], t: f64) -> Derivs<V> {
    let n = params.len().min(points.len()).min(tangents.len());
    if n < 2 {
        return Derivs {
            point: V::ZERO,
            d1: V::ZERO,
            d2: V::ZERO,
        };
    }
    let i = find_segment(&params[..n], t);
    let delta = params[i + 1] - params[i];
    let s = (t - params[i]) / delta;
    segment_derivs(
        points[i],
        tangents[i],
        tangents[i + 1],
        points[i + 1],
        delta,
        s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_meets_its_conditions() {
        let (b0, b1, d0, d1) = (
            hermite_basis(0.0),
            hermite_basis(1.0),
            hermite_basis_d1(0.0),
            hermite_basis_d1(1.0),
        );
        assert_eq!(b0, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(d0, [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(d1, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(b1, [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // matrix indices read best as i, j
    fn matrix_is_the_inverse_of_the_conditions() {
        for i in 0..4 {
            for j in 0..4 {
                let prod: f64 = (0..4)
                    .map(|k| HERMITE_CONDITIONS[i][k] * HERMITE_MATRIX[k][j])
                    .sum();
                assert_eq!(prod, if i == j { 1.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn matrix_form_equals_basis_form() {
        let (p0, m0, m1, p1) = (1.0, -2.0, 0.5, 3.0);
        let c = hermite_to_monomial(p0, m0, m1, p1);
        for j in 0..=10 {
            let s = j as f64 / 10.0;
            let b = hermite_basis(s);
            let direct = p0 * b[0] + m0 * b[1] + m1 * b[2] + p1 * b[3];
            assert!((crate::cpu::polynomial::horner(&c, s) - direct).abs() < 1e-14);
        }
    }

    #[test]
    fn spline_interpolates_points_and_tangents() {
        let params = [0.0, 1.0, 3.0];
        let points = [0.0, 1.0, 2.0];
        let tangents = [1.0, -1.0, 2.0];
        for i in 0..3 {
            let d = spline_derivs(&params, &points, &tangents, params[i]);
            assert!((d.point - points[i]).abs() < 1e-15);
            assert!((d.d1 - tangents[i]).abs() < 1e-14);
        }
    }
}
