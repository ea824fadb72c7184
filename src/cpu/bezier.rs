//! Bézier curves `p(t) = Σ b_i B_i^n(t)` on [0, 1]: de Casteljau evaluation, derivatives,
//! subdivision and degree elevation.
//!
//! All functions take the control points as a slice of any [`Vector`]; an empty slice is
//! the zero curve (evaluates to zero, subdivides into empty halves), so none of them panics.

use super::vector::{Derivs, Vector, falling_factorial};

/// The full de Casteljau scheme at `t`: row `k` holds the `n+1-k` points `b_i^k(t)`.
/// Row 0 is the control polygon, the last row is `[p(t)]`.
pub fn de_casteljau_scheme<V: Vector>(points: &[V], t: f64) -> Vec<Vec<V>> {
    let mut rows = Vec::with_capacity(points.len());
    if points.is_empty() {
        return rows;
    }
    rows.push(points.to_vec());
    while rows.last().is_some_and(|r| r.len() > 1) {
        let prev = rows.last().expect("scheme has a row");
        let next = prev.windows(2).map(|w| w[0].lerp_to(w[1], t)).collect();
        rows.push(next);
    }
    rows
}

/// Runs de Casteljau in place down to `remaining` points: afterwards `work[..remaining]`
/// holds `b_0^{n+1-remaining}(t) …`.
fn reduce_in_place<V: Vector>(work: &mut [V], t: f64, remaining: usize) {
    let n = work.len();
    for len in (remaining..n).rev() {
        for i in 0..len {
            work[i] = work[i].lerp_to(work[i + 1], t);
        }
    }
}

/// `p(t)` by de Casteljau's algorithm: repeated convex combinations, backward stable,
/// O(n²) for degree n.
///
/// ```
/// use glam::DVec2;
/// let p = curvetess::cpu::bezier::de_casteljau(&[DVec2::new(0.0, 0.0), DVec2::new(1.0, 2.0), DVec2::new(2.0, 0.0)], 0.5);
/// assert_eq!(p, DVec2::new(1.0, 1.0));
/// ```
pub fn de_casteljau<V: Vector>(points: &[V], t: f64) -> V {
    if points.is_empty() {
        return V::ZERO;
    }
    let mut work = points.to_vec();
    reduce_in_place(&mut work, t, 1);
    work[0]
}

/// The control points of the k-th derivative, from forward differences:
/// `p^(k)(t) = n!/(n-k)! Σ Δ^k b_i B_i^{n-k}(t)`. Empty when `k > n`
/// (the derivative is zero; [`de_casteljau`] of an empty slice is zero).
pub fn derivative_points<V: Vector>(points: &[V], k: usize) -> Vec<V> {
    let n = points.len().saturating_sub(1);
    if points.is_empty() || k > n {
        return Vec::new();
    }
    let mut diff = points.to_vec();
    for _ in 0..k {
        diff = diff.windows(2).map(|w| w[1] - w[0]).collect();
    }
    let scale = falling_factorial(n, k);
    diff.into_iter().map(|d| d * scale).collect()
}

/// The k-th derivative at `t` read off the de Casteljau scheme:
/// `p^(k)(t) = n!/(n-k)! Σ_{i=0}^{k} C(k,i)(-1)^(k-i) b_i^{n-k}(t)`, i.e. the k-th forward
/// difference of the `k+1` points of level `n-k`.
pub fn derivative_from_scheme<V: Vector>(points: &[V], t: f64, k: usize) -> V {
    let n = points.len().saturating_sub(1);
    if points.is_empty() || k > n {
        return V::ZERO;
    }
    let mut work = points.to_vec();
    reduce_in_place(&mut work, t, k + 1);
    let mut level = work[..=k].to_vec();
    for _ in 0..k {
        level = level.windows(2).map(|w| w[1] - w[0]).collect();
    }
    level[0] * falling_factorial(n, k)
}

/// Position, first and second derivative from one de Casteljau run (the last three levels
/// of the scheme give all three).
pub fn eval_derivs<V: Vector>(points: &[V], t: f64) -> Derivs<V> {
    let n = points.len().saturating_sub(1);
    if points.is_empty() {
        return Derivs {
            point: V::ZERO,
            d1: V::ZERO,
            d2: V::ZERO,
        };
    }
    let mut work = points.to_vec();
    let keep = (n + 1).min(3);
    reduce_in_place(&mut work, t, keep);
    match keep {
        1 => Derivs {
            point: work[0],
            d1: V::ZERO,
            d2: V::ZERO,
        },
        2 => Derivs {
            point: work[0].lerp_to(work[1], t),
            d1: (work[1] - work[0]) * n as f64,
            d2: V::ZERO,
        },
        _ => {
            let (a, b, c) = (work[0], work[1], work[2]);
            let (ab, bc) = (a.lerp_to(b, t), b.lerp_to(c, t));
            Derivs {
                point: ab.lerp_to(bc, t),
                d1: (bc - ab) * n as f64,
                d2: (c - b * 2.0 + a) * falling_factorial(n, 2),
            }
        }
    }
}

/// Splits the curve at `t` into the control polygons of `p|[0,t]` and `p|[t,1]`: the lower
/// and upper edges of the de Casteljau scheme. Any `t` works (outside `[0, 1]` it extrapolates).
pub fn subdivide<V: Vector>(points: &[V], t: f64) -> (Vec<V>, Vec<V>) {
    let scheme = de_casteljau_scheme(points, t);
    let left = scheme.iter().map(|row| row[0]).collect();
    let mut right: Vec<V> = scheme.iter().map(|row| row[row.len() - 1]).collect();
    right.reverse();
    (left, right)
}

/// The control polygon of `p` restricted to `[t0, t1]` and reparameterised to [0, 1].
pub fn restrict<V: Vector>(points: &[V], t0: f64, t1: f64) -> Vec<V> {
    if t1 == 1.0 {
        return subdivide(points, t0).1;
    }
    let (left, _) = subdivide(points, t1);
    if t0 == 0.0 || t1 == 0.0 {
        return left;
    }
    subdivide(&left, t0 / t1).1
}

/// Degree elevation by one: `b*_0 = b_0`, `b*_k = k/(n+1) b_{k-1} + (1 - k/(n+1)) b_k`,
/// `b*_{n+1} = b_n`. The curve is unchanged.
pub fn elevate<V: Vector>(points: &[V]) -> Vec<V> {
    let Some((&first, _)) = points.split_first() else {
        return Vec::new();
    };
    let n1 = points.len() as f64; // n + 1
    let mut out = Vec::with_capacity(points.len() + 1);
    out.push(first);
    for k in 1..points.len() {
        let a = k as f64 / n1;
        out.push(points[k - 1] * a + points[k] * (1.0 - a));
    }
    out.push(points[points.len() - 1]);
    out
}

/// Degree elevation repeated `times` times.
pub fn elevate_by<V: Vector>(points: &[V], times: usize) -> Vec<V> {
    let mut out = points.to_vec();
    for _ in 0..times {
        out = elevate(&out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn cubic() -> Vec<DVec2> {
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 3.0),
            DVec2::new(3.0, 3.0),
            DVec2::new(4.0, 0.0),
        ]
    }

    #[test]
    fn endpoints_and_midpoint() {
        let b = cubic();
        assert_eq!(de_casteljau(&b, 0.0), b[0]);
        assert_eq!(de_casteljau(&b, 1.0), b[3]);
        assert_eq!(de_casteljau(&b, 0.5), DVec2::new(2.0, 2.25));
    }

    #[test]
    fn derivatives_agree_three_ways() {
        let b = cubic();
        for k in 0..=4 {
            for j in 0..=10 {
                let t = j as f64 / 10.0;
                let a = de_casteljau(&derivative_points(&b, k), t);
                let s = derivative_from_scheme(&b, t, k);
                assert!((a - s).length() < 1e-12, "k={k} t={t}");
                let d = eval_derivs(&b, t);
                match k {
                    0 => assert!((d.point - a).length() < 1e-12),
                    1 => assert!((d.d1 - a).length() < 1e-12),
                    2 => assert!((d.d2 - a).length() < 1e-12),
                    _ => {}
                }
            }
        }
    }

    #[test]
    fn low_degrees_and_empty() {
        let line = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 4.0)];
        let d = eval_derivs(&line, 0.25);
        assert_eq!(d.point, DVec2::new(0.5, 1.0));
        assert_eq!(d.d1, DVec2::new(2.0, 4.0));
        assert_eq!(d.d2, DVec2::ZERO);
        let empty: [DVec2; 0] = [];
        assert_eq!(de_casteljau(&empty, 0.5), DVec2::ZERO);
        assert_eq!(subdivide(&empty, 0.5), (vec![], vec![]));
        assert!(elevate(&empty).is_empty());
    }

    #[test]
    fn restrict_matches_curve() {
        let b = cubic();
        let r = restrict(&b, 0.2, 0.7);
        for j in 0..=10 {
            let s = j as f64 / 10.0;
            let t = 0.2 + 0.5 * s;
            assert!((de_casteljau(&r, s) - de_casteljau(&b, t)).length() < 1e-13);
        }
    }
}
