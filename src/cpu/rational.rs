//! Rational curves in homogeneous coordinates: `R(t) = Σ w_i b_i B_i(t) / Σ w_i B_i(t)`.
//!
//! The curve is the central projection of the polynomial curve with homogeneous control
//! points `(w_i·b_i, w_i)`: evaluate that curve (de Casteljau or de Boor), divide last.

use super::bezier;
use super::vector::Derivs;
use glam::{DVec3, DVec4};

/// The homogeneous control point `(w·x, w·y, w·z, w)`.
pub fn homogeneous(point: DVec3, weight: f64) -> DVec4 {
    (point * weight).extend(weight)
}

/// The largest coordinate magnitude of the projected points of homogeneous `controls`
/// (weights positive, as validated), 0 for none.
pub fn largest_coordinate<'a>(controls: impl IntoIterator<Item = &'a DVec4>) -> f64 {
    controls
        .into_iter()
        .map(|h| h.truncate().abs().max_element() / h.w)
        .fold(0.0, f64::max)
}

/// Homogeneous control points of a weighted control polygon.
pub fn homogeneous_points(points: &[DVec3], weights: &[f64]) -> Vec<DVec4> {
    points
        .iter()
        .zip(weights)
        .map(|(&p, &w)| homogeneous(p, w))
        .collect()
}

/// The point and its first two derivatives of the projected curve from the homogeneous
/// derivatives `A^(k)` (xyz) and `w^(k)`: by Leibniz on `A = w·R`,
/// `R = A/w`, `R' = (A' - w'R)/w`, `R'' = (A'' - 2w'R' - w''R)/w`.
pub fn project_derivs(h: Derivs<DVec4>) -> Derivs<DVec3> {
    let w = h.point.w;
    let point = h.point.truncate() / w;
    let d1 = (h.d1.truncate() - point * h.d1.w) / w;
    let d2 = (h.d2.truncate() - d1 * (2.0 * h.d1.w) - point * h.d2.w) / w;
    Derivs { point, d1, d2 }
}

/// A rational Bézier curve at `t` with its first two derivatives.
///
/// ```
/// use glam::DVec3;
/// // The quarter circle: weights 1, √2/2, 1.
/// let b = [DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
/// let w = [1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0];
/// let p = curvetess::cpu::rational::rational_bezier_derivs(&b, &w, 0.3).point;
/// assert!((p.length() - 1.0).abs() < 1e-15);
/// ```
pub fn rational_bezier_derivs(points: &[DVec3], weights: &[f64], t: f64) -> Derivs<DVec3> {
    let h = homogeneous_points(points, weights);
    project_derivs(bezier::eval_derivs(&h, t))
}

/// A rational Bézier curve at `t`.
pub fn rational_bezier(points: &[DVec3], weights: &[f64], t: f64) -> DVec3 {
    let h = bezier::de_casteljau(&homogeneous_points(points, weights), t);
    h.truncate() / h.w
}

/// Derivative of any order `k` of a rational curve, from the homogeneous derivatives
/// `hd[0..=k]` by the recurrence `R^(k) = (A^(k) - Σ_{i=1}^{k} C(k,i) w^(i) R^(k-i)) / w`.
pub fn project_derivative_k(hd: &[DVec4]) -> Vec<DVec3> {
    let mut out: Vec<DVec3> = Vec::with_capacity(hd.len());
    let Some(w) = hd.first().map(|h| h.w) else {
        return out;
    };
    for k in 0..hd.len() {
        let mut v = hd[k].truncate();
        for i in 1..=k {
            v -= out[k - i] * (super::vector::binomial(k, i) * hd[i].w);
        }
        out.push(v / w);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_circle_lies_on_circle_with_unit_derivative_direction() {
        let b = [DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let w = [1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0];
        for j in 0..=50 {
            let t = j as f64 / 50.0;
            let d = rational_bezier_derivs(&b, &w, t);
            assert!((d.point.length() - 1.0).abs() < 1e-15);
            // The tangent of a circle is orthogonal to the radius.
            assert!(d.point.dot(d.d1).abs() < 1e-14);
            assert!((d.point - rational_bezier(&b, &w, t)).length() < 1e-15);
        }
    }

    #[test]
    fn general_order_recurrence_matches_closed_form() {
        let b = [
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 2.0, 0.0),
            DVec3::new(3.0, 1.0, -1.0),
            DVec3::new(4.0, 0.0, 2.0),
        ];
        let w = [1.0, 3.0, 0.5, 2.0];
        let h = homogeneous_points(&b, &w);
        for j in 0..=8 {
            let t = j as f64 / 8.0;
            let hd: Vec<DVec4> = (0..3)
                .map(|k| bezier::derivative_from_scheme(&h, t, k))
                .collect();
            let general = project_derivative_k(&hd);
            let closed = rational_bezier_derivs(&b, &w, t);
            assert!((general[0] - closed.point).length() < 1e-12);
            assert!((general[1] - closed.d1).length() < 1e-12);
            assert!((general[2] - closed.d2).length() < 1e-11);
        }
    }
}
