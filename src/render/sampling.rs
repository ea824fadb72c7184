//! Sample counts from a tolerance in pixels.
//!
//! The tessellator samples every curve uniformly on its domain `[a, b]` with `N` samples,
//! so the polyline's segments are `Δ = (b − a)/(N − 1)` long in the parameter. Within one
//! polynomial piece the distance of a chord from the curve is at most `Δ²/8 · max|p''|`;
//! where a segment straddles a break at which `p'` jumps by `J` it is at most `J·Δ/4` more.
//! `N` is the smallest count with `max|p''|·Δ²/8 + J·Δ/4 ≤ tol`, in pixels:
//!
//! - polynomial pieces (every kind but the rational ones, seen through a 2D view or an
//!   orthographic projection): `max|p''|` over a piece is bounded by Wang's formula,
//!   `n(n−1)·max_i |b_{i+2} − 2b_{i+1} + b_i| / h²` with the piece's Bézier points `b_i` in
//!   pixels and its parameter length `h` — a guaranteed bound;
//! - rational pieces (rational Bézier, NURBS, or any curve seen through the perspective
//!   camera, which makes it rational in pixels): `|p''|` sampled at 33 parameters per piece,
//!   times 1.5 — an estimate, not a guarantee.
//!
//! When the breaks are equally spaced, `N − 1` is rounded up to a multiple of the piece
//! count so that samples fall on the breaks and kinks (degree-1 B-splines, multiple knots)
//! stay sharp; then `J` does not count.

use super::framing::{Aabb, Projection};
use crate::Curve;
use crate::cpu::{bezier, rational};
use glam::{DVec3, DVec4};

/// One tolerance per curve in model units, for adaptive tessellation within `tol_px`
/// pixels on the image of `projection`: the pixel tolerance over the largest stretch of the
/// projection across the box of the curve's Bézier control points
/// ([`Projection::model_tolerance`]). The curve and every chord between its points lie in
/// that box, and the projection maps segments in front of the camera to segments, so a
/// polyline within the model tolerance stays within `tol_px` on the image.
///
/// Errors name the first curve the projection collapses (no finite tolerance) or whose box
/// reaches behind the camera.
pub fn model_tolerances(
    curves: &[Curve],
    projection: &Projection,
    tol_px: f64,
) -> Result<Vec<f64>, String> {
    use rayon::prelude::*;
    let tolerance = |(i, c): (usize, &Curve)| {
        let mut bounds = Aabb::EMPTY;
        for piece in c.to_bezier_pieces().pieces {
            for q in piece {
                bounds.extend(q.truncate() / q.w);
            }
        }
        match projection.model_tolerance(&bounds, tol_px) {
            Some(tol) if tol.is_finite() => Ok(tol),
            Some(_) => Err(format!(
                "curves[{i}] ({}): the projection collapses it, so a tolerance in pixels gives none in model units",
                c.kind()
            )),
            None => Err(format!(
                "curves[{i}] ({}): its control points reach behind the camera, where a tolerance in pixels means nothing",
                c.kind()
            )),
        }
    };
    // In parallel; the first failing curve in order is the one named.
    let tolerances: Vec<Result<f64, String>> =
        curves.par_iter().enumerate().map(tolerance).collect();
    tolerances.into_iter().collect()
}

/// Most segments a curve gets from a tolerance.
pub const MAX_SEGMENTS: u64 = 1 << 16;

/// Samples of `curve` for a polyline within `tol_px` pixels of it under `projection`.
pub fn samples_for_tolerance(curve: &Curve, projection: &Projection, tol_px: f64) -> u32 {
    let pw = curve.to_bezier_pieces();
    let pieces: Vec<Vec<DVec3>> = pw
        .pieces
        .iter()
        .map(|p| p.iter().map(|&h| projection.pixel_homogeneous(h)).collect())
        .collect();
    let count = pieces.len();
    let (a, b) = curve.domain();
    let length = b - a;
    if count == 0 || length.is_nan() || length <= 0.0 || tol_px.is_nan() || tol_px <= 0.0 {
        return 2;
    }
    let spans: Vec<f64> = pw.breaks.windows(2).map(|w| w[1] - w[0]).collect();
    let mut second = 0.0f64;
    for (piece, &h) in pieces.iter().zip(&spans) {
        second = second.max(second_derivative_bound(piece) / (h * h));
    }
    let mut jump = 0.0f64;
    for j in 0..count.saturating_sub(1) {
        let left = derivs(&pieces[j], 1.0).d1 / spans[j];
        let right = derivs(&pieces[j + 1], 0.0).d1 / spans[j + 1];
        jump = jump.max((left - right).truncate().length());
    }
    let even = spans
        .iter()
        .all(|&h| (h - length / count as f64).abs() <= 1e-9 * length);
    let hits_breaks = even && count > 1;
    let (qa, qb) = (second / 8.0, if hits_breaks { 0.0 } else { jump / 4.0 });
    let step = if qa > 0.0 {
        (-qb + (qb * qb + 4.0 * qa * tol_px).sqrt()) / (2.0 * qa)
    } else if qb > 0.0 {
        tol_px / qb
    } else {
        f64::INFINITY
    };
    let mut segments = if step.is_finite() && step > 0.0 {
        let s = (length / step).ceil();
        if s.is_finite() {
            (s as u64).clamp(1, MAX_SEGMENTS)
        } else {
            MAX_SEGMENTS
        }
    } else if step.is_nan() {
        64
    } else {
        1
    };
    if hits_breaks {
        let p = count as u64;
        segments = segments.div_ceil(p) * p;
    }
    (segments + 1).min(u32::MAX as u64) as u32
}

/// Largest number of equal steps into which the domain is divided to put a sample on
/// every corner ([`samples_on_corners`]).
pub const MAX_CORNER_GRID: u64 = 4096;

/// The smallest sample count of at least `samples` whose uniform samples on `domain` fall
/// on every one of `corners` (parameters inside it): the domain is cut into the fewest
/// equal steps that have every corner on a step's end, and the segments rounded up to a
/// multiple of them. `None` when that takes more than [`MAX_CORNER_GRID`] steps, more than
/// four times the segments asked for (at least 16), or more than [`MAX_SEGMENTS`]
/// segments: the corners are on no grid that uniform samples give at a fair cost.
///
/// ```
/// use curvetess::render::sampling::samples_on_corners;
/// // Corners at a quarter and at 0.7 of [0, 1]: steps of 1/20.
/// assert_eq!(samples_on_corners(30, &[0.25, 0.7], (0.0, 1.0)), Some(41));
/// assert_eq!(samples_on_corners(30, &[], (0.0, 1.0)), Some(30));
/// // 1/1000 steps for 29 segments asked for: too many.
/// assert_eq!(samples_on_corners(30, &[0.123], (0.0, 1.0)), None);
/// assert_eq!(samples_on_corners(30, &[0.123456789], (0.0, 1.0)), None);
/// ```
pub fn samples_on_corners(samples: u32, corners: &[f64], (a, b): (f64, f64)) -> Option<u32> {
    if corners.is_empty() {
        return Some(samples);
    }
    let length = b - a;
    let on_grid = |m: u64| {
        corners.iter().all(|&c| {
            let x = (c - a) / length * m as f64;
            (x - x.round()).abs() <= 1e-9 * m as f64
        })
    };
    let asked = samples.max(2) as u64 - 1;
    let most = MAX_CORNER_GRID.min(4 * asked.max(16));
    let grid = (1..=most).find(|&m| on_grid(m))?;
    let segments = asked.div_ceil(grid) * grid;
    (segments <= MAX_SEGMENTS).then_some(segments as u32 + 1)
}

/// Point and derivatives of a rational Bézier piece in homogeneous pixels at `s`.
fn derivs(piece: &[DVec3], s: f64) -> crate::cpu::Derivs<DVec3> {
    let h: Vec<DVec4> = piece
        .iter()
        .map(|p| DVec4::new(p.x, p.y, 0.0, p.z))
        .collect();
    rational::project_derivs(bezier::eval_derivs(&h, s))
}

/// A bound (polynomial pieces) or estimate (rational ones) of `max |p''(s)|` on [0, 1].
fn second_derivative_bound(piece: &[DVec3]) -> f64 {
    let n = piece.len().saturating_sub(1);
    let w0 = piece[0].z;
    let polynomial = piece.iter().all(|p| (p.z - w0).abs() <= 1e-12 * w0.abs());
    if polynomial {
        if n < 2 {
            return 0.0;
        }
        let q: Vec<glam::DVec2> = piece.iter().map(|p| p.truncate() / p.z).collect();
        let worst = q
            .windows(3)
            .map(|w| (w[2] - 2.0 * w[1] + w[0]).length())
            .fold(0.0, f64::max);
        (n * (n - 1)) as f64 * worst
    } else {
        let worst = (0..=32)
            .map(|i| derivs(piece, i as f64 / 32.0).d2.truncate().length())
            .fold(0.0, f64::max);
        1.5 * worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::options::ViewRect;

    fn unit_view(pixels_per_unit: f64) -> Projection {
        let size = 100.0 / pixels_per_unit;
        Projection::view(
            &ViewRect {
                xmin: 0.0,
                ymin: 0.0,
                xmax: size,
                ymax: size,
            },
            100,
            100,
        )
    }

    /// Largest distance from the polyline of `n` uniform samples to the curve (dense check).
    fn chord_error(curve: &Curve, n: u32, proj: &Projection) -> f64 {
        let (a, b) = curve.domain();
        let t = |i: u32| a + (b - a) * i as f64 / (n - 1) as f64;
        let mut worst = 0.0f64;
        for i in 0..n - 1 {
            let p0 = proj.to_pixels(curve.eval(t(i))).unwrap();
            let p1 = proj.to_pixels(curve.eval(t(i + 1))).unwrap();
            for k in 1..16 {
                let s = t(i) + (t(i + 1) - t(i)) * k as f64 / 16.0;
                let q = proj.to_pixels(curve.eval(s)).unwrap();
                let d = p1 - p0;
                let dist = if d.length() > 0.0 {
                    (q - p0).perp_dot(d).abs() / d.length()
                } else {
                    (q - p0).length()
                };
                worst = worst.max(dist);
            }
        }
        worst
    }

    #[test]
    fn counts_keep_the_polyline_within_the_tolerance() {
        let proj = unit_view(50.0);
        let curves = [
            Curve::bezier(vec![
                vec![0.0, 0.0],
                vec![0.5, 1.5],
                vec![1.5, 1.5],
                vec![2.0, 0.0],
            ])
            .unwrap(),
            Curve::rational_bezier(
                vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
                vec![1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0],
            )
            .unwrap(),
            Curve::bspline(
                3,
                vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.3, 1.0, 1.0, 1.0, 1.0],
                vec![
                    vec![0.0, 0.0],
                    vec![0.5, 1.0],
                    vec![1.0, 0.0],
                    vec![1.5, 1.0],
                    vec![1.8, 0.2],
                    vec![1.9, 1.5],
                    vec![0.3, 1.7],
                ],
            )
            .unwrap(),
        ];
        for tol in [1.0, 0.25, 0.05] {
            for c in &curves {
                let n = samples_for_tolerance(c, &proj, tol);
                let err = chord_error(c, n, &proj);
                assert!(
                    err <= tol,
                    "{:?}: {n} samples, error {err} > {tol}",
                    c.kind()
                );
                // Not wildly more than needed either.
                let fewer = (n / 3).max(2);
                assert!(chord_error(c, fewer, &proj) > tol * 0.2 || n <= 8);
            }
        }
    }

    #[test]
    fn polylines_hit_their_corners() {
        // A degree-1 B-spline with equal spans: samples land on every knot.
        let c = Curve::bspline(
            1,
            vec![0.0, 0.0, 1.0, 2.0, 3.0, 3.0],
            vec![
                vec![0.0, 0.0],
                vec![1.0, 1.0],
                vec![2.0, 0.0],
                vec![3.0, 1.0],
            ],
        )
        .unwrap();
        let n = samples_for_tolerance(&c, &unit_view(50.0), 0.25);
        assert_eq!((n - 1) % 3, 0);
        assert_eq!(n, 4);
    }
}
