//! Catmull–Rom splines through all points, with the parameterisation exponent `alpha`:
//! 0 uniform, 0.5 centripetal (the default), 1 chordal.
//!
//! Parameter values (knots) are `t_0 = 0`, `t_{i+1} = t_i + |P_{i+1} - P_i|^alpha`, so the
//! domain is `[0, t_n]` (for `alpha = 0` it is `[0, n]`) and the curve passes through `P_i`
//! at `t_i`. End conditions: phantom points `P_{-1} = 2P_0 - P_1` and
//! `P_{n+1} = 2P_n - P_{n-1}` (reflection), with knot intervals equal to the neighbouring
//! ones. Each segment is the Barry–Goldman pyramid on four points, which equals the cubic
//! Hermite segment with tangents
//! `m_i = (P_i - P_{i-1})/d_{i-1} - (P_{i+1} - P_{i-1})/(d_{i-1} + d_i) + (P_{i+1} - P_i)/d_i`
//! (`d_i = t_{i+1} - t_i`), so a Catmull–Rom spline converts exactly to a Hermite spline
//! and from there to cubic Bézier pieces.

use super::vector::Vector;
use glam::DVec3;

/// The knot interval `|b - a|^alpha` (1 for `alpha = 0`, even for coincident points).
pub fn knot_interval(a: DVec3, b: DVec3, alpha: f64) -> f64 {
    if alpha == 0.0 {
        1.0
    } else {
        (b - a).length().powf(alpha)
    }
}

/// The knots `t_0 = 0 … t_n` of the spline through `points`.
pub fn knots(points: &[DVec3], alpha: f64) -> Vec<f64> {
    let mut t = Vec::with_capacity(points.len());
    let mut acc = 0.0;
    t.push(acc);
    for w in points.windows(2) {
        acc += knot_interval(w[0], w[1], alpha);
        t.push(acc);
    }
    t
}

/// The control points extended by the two phantom end points, and the knots extended by
/// the matching intervals: `(P_{-1} … P_{n+1}, t_{-1} … t_{n+1})`.
pub fn extended(points: &[DVec3], alpha: f64) -> (Vec<DVec3>, Vec<f64>) {
    let n = points.len();
    if n < 2 {
        return (points.to_vec(), vec![0.0; n]);
    }
    let mut p = Vec::with_capacity(n + 2);
    p.push(points[0] * 2.0 - points[1]);
    p.extend_from_slice(points);
    p.push(points[n - 1] * 2.0 - points[n - 2]);
    let k = knots(points, alpha);
    let mut t = Vec::with_capacity(n + 2);
    t.push(-(k[1] - k[0]));
    t.extend_from_slice(&k);
    t.push(k[n - 1] + (k[n - 1] - k[n - 2]));
    (p, t)
}

/// The Hermite tangents `m_i` (derivatives with respect to `t`) at every point.
pub fn tangents(points: &[DVec3], alpha: f64) -> Vec<DVec3> {
    let (p, t) = extended(points, alpha);
    (1..p.len().saturating_sub(1))
        .map(|i| {
            let (d0, d1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
            (p[i] - p[i - 1]) * (1.0 / d0) - (p[i + 1] - p[i - 1]) * (1.0 / (d0 + d1))
                + (p[i + 1] - p[i]) * (1.0 / d1)
        })
        .collect()
}

/// The Barry–Goldman pyramid: the Catmull–Rom segment between `p[1]` and `p[2]` at `t`
/// from four points and their knots, by three levels of linear interpolation. The
/// definition-level reference for [`tangents`].
pub fn barry_goldman<V: Vector>(p: [V; 4], k: [f64; 4], t: f64) -> V {
    let lerp = |a: V, b: V, ta: f64, tb: f64| a.lerp_to(b, (t - ta) / (tb - ta));
    let a1 = lerp(p[0], p[1], k[0], k[1]);
    let a2 = lerp(p[1], p[2], k[1], k[2]);
    let a3 = lerp(p[2], p[3], k[2], k[3]);
    let b1 = lerp(a1, a2, k[0], k[2]);
    let b2 = lerp(a2, a3, k[1], k[3]);
    lerp(b1, b2, k[1], k[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::hermite;

    #[test]
    fn hermite_form_equals_barry_goldman_for_every_alpha() {
        let pts = vec![
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.5, 3.0, 1.0),
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(4.1, 0.2, 0.0),
        ];
        for alpha in [0.0, 0.5, 1.0, 0.3] {
            let (p, k) = extended(&pts, alpha);
            let m = tangents(&pts, alpha);
            let kn = knots(&pts, alpha);
            for seg in 0..pts.len() - 1 {
                for j in 0..=10 {
                    let t = kn[seg] + (kn[seg + 1] - kn[seg]) * j as f64 / 10.0;
                    let bg = barry_goldman(
                        [p[seg], p[seg + 1], p[seg + 2], p[seg + 3]],
                        [k[seg], k[seg + 1], k[seg + 2], k[seg + 3]],
                        t,
                    );
                    let h = hermite::spline_derivs(&kn, &pts, &m, t).point;
                    assert!((bg - h).length() < 1e-13, "alpha={alpha} seg={seg} t={t}");
                }
            }
        }
    }

    #[test]
    fn uniform_knots_are_integers() {
        let pts = vec![DVec3::ZERO, DVec3::ZERO, DVec3::X];
        assert_eq!(knots(&pts, 0.0), vec![0.0, 1.0, 2.0]);
    }
}
