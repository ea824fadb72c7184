//! Adaptive tessellation with a guaranteed tolerance: every curve gets few segments such
//! that, between consecutive vertices, the curve stays within `tol` of the segment.
//!
//! Every kind is first converted exactly to (rational) Bézier pieces. Each piece is then
//! walked from s = 0 to 1 with the longest steps whose sub-curve passes a proven test
//! ([`segment_within`]); a step is never shorter than the uniform step that Wang's formula
//! (or its rational counterpart, [`uniform_segments`]) guarantees for the whole piece, so
//! the walk ends after at most that many steps, and every step is certified one way or the
//! other. The walk is written once, generic over the precision, and is both the f64 CPU
//! reference and the CPU counterpart of `shaders/adaptive.comp`.
//!
//! The bounds (`q_i` the homogeneous control points of a sub-curve of degree n, `Δ²` the
//! second difference, `|·|` the Euclidean norm):
//! - polynomial, any degree (Wang): `|p(s) − ℓ(s)| ≤ n(n−1)/8 · max|Δ²q_i|` for the linear
//!   interpolant ℓ of the ends, which lies on the segment;
//! - polynomial, sharper: when the control polygon advances along the chord direction ĉ
//!   (`ĉ·Δq_i ≥ 0` for all i), the curve's projection onto the chord stays within the
//!   segment, so the distance to the segment is the distance to its line, at most
//!   `n(n−1)/8 · max|Δ²q_i − ĉ(ĉ·Δ²q_i)|`;
//! - rational: with `c = b_0`, `r = max|b_i − c|` and `w_min = min w_i`, the homogeneous
//!   linear interpolant projects onto the chord, and
//!   `|R(s) − Π(ℓ(s))| ≤ n(n−1)/8 · (max|Δ²(w_i(b_i − c))| + r·max|Δ²w_i|) / w_min`
//!   (the Zheng–Sederberg form).
//!
//! In finite precision the test runs against `tol − margin`, the margin covering the
//! rounding of the control points, of the evaluation and of the test itself
//! ([`margin`]); a tolerance below the margin is refused rather than silently missed.

use crate::Curve;
use crate::real::Real;
pub use crate::shader_constants::{
    FINISH, MAX_GROW, MAX_SEGMENTS_PER_PIECE, MAX_SHRINKS, SHRINK_RANGE,
};
use glam::{DVec3, DVec4};
use thiserror::Error;

type V4<R> = [R; 4];

/// What went wrong with an adaptive request.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum AdaptiveError {
    /// The tolerance (one for every curve) is not a positive finite number.
    #[error("tolerance = {0} must be a positive number")]
    BadTolerance(f64),
    /// A curve's own tolerance is not a positive finite number.
    #[error("curves[{curve}]: tolerance = {tol} must be a positive number")]
    BadCurveTolerance {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// Its tolerance.
        tol: f64,
    },
    /// Per-curve tolerances that are not one per curve.
    #[error("{tolerances} tolerances for {curves} curves: give one per curve")]
    ToleranceCount {
        /// The number of tolerances given.
        tolerances: usize,
        /// The number of curves.
        curves: usize,
    },
    /// The tolerance is below what the precision can certify for this curve.
    #[error(
        "curves[{curve}]: tolerance {tol:e} is below {smallest:.3e}, the smallest that {precision} guarantees at these coordinates (twice its rounding margin {margin:.3e})", smallest = 2.0 * .margin
    )]
    BelowPrecision {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// Its tolerance.
        tol: f64,
        /// The rounding margin of the precision at the curve's coordinates
        /// ([`margin`]); the tolerance must be more than twice it.
        margin: f64,
        /// The precision ("f32" or "f64").
        precision: &'static str,
    },
    /// A tolerance or coordinates whose squares the precision cannot hold: the deviation
    /// bounds are lengths computed from squared coordinate differences, which underflow to
    /// zero (an unsafe bound) or overflow (an infinite one) outside `[min, max]`.
    #[error(
        "curves[{curve}]: {what} {value:.3e} is {relation} {limit:.3e}, beyond which {precision} adaptive tessellation cannot square lengths"
    )]
    OutOfRange {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// "the tolerance" or "the largest coordinate".
        what: &'static str,
        /// The tolerance or the largest coordinate magnitude.
        value: f64,
        /// "below" or "above".
        relation: &'static str,
        /// The end of [`square_range`] that `value` is beyond.
        limit: f64,
        /// The precision ("f32" or "f64").
        precision: &'static str,
    },
    /// The device ended a kernel loop early (lavapipe's loop budget), so the walk of this
    /// curve is incomplete; nothing was written.
    #[error(
        "curves[{curve}]: the device ended the adaptive kernel's loop early; report this with the curve"
    )]
    DeviceLoopLimit {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
    },
    /// The output would exceed 32-bit vertex indices.
    #[error(
        "the adaptive tessellation needs at least {count} vertices (one per Bézier piece after splitting), more than 32-bit indices allow; split the batch"
    )]
    TooManyVertices {
        /// The batch's vertex slots (one per Bézier piece), a lower bound on its vertices.
        count: u64,
    },
}

impl AdaptiveError {
    /// The index of the curve the error is about, if it is about one.
    pub fn curve(&self) -> Option<usize> {
        match self {
            AdaptiveError::BadCurveTolerance { curve, .. }
            | AdaptiveError::BelowPrecision { curve, .. }
            | AdaptiveError::OutOfRange { curve, .. }
            | AdaptiveError::DeviceLoopLimit { curve } => Some(*curve),
            AdaptiveError::BadTolerance(_)
            | AdaptiveError::ToleranceCount { .. }
            | AdaptiveError::TooManyVertices { .. } => None,
        }
    }

    /// The message without its `curves[i]: ` prefix, for a caller that names the curve
    /// its own way.
    pub fn message_without_curve(&self) -> String {
        let text = self.to_string();
        match self.curve() {
            Some(c) => text
                .strip_prefix(&format!("curves[{c}]: "))
                .map_or(text.clone(), str::to_string),
            None => text,
        }
    }

    /// The same error with curve indices shifted by `offset` (for a sub-batch of a larger
    /// one, starting at curve `offset`).
    pub fn with_curve_offset(mut self, offset: usize) -> Self {
        match &mut self {
            AdaptiveError::BadCurveTolerance { curve, .. }
            | AdaptiveError::BelowPrecision { curve, .. }
            | AdaptiveError::OutOfRange { curve, .. }
            | AdaptiveError::DeviceLoopLimit { curve } => *curve += offset,
            AdaptiveError::BadTolerance(_)
            | AdaptiveError::ToleranceCount { .. }
            | AdaptiveError::TooManyVertices { .. } => {}
        }
        self
    }
}

fn zero<R: Real>() -> V4<R> {
    [R::from_f64(0.0); 4]
}

fn lerp<R: Real>(a: V4<R>, b: V4<R>, s: R) -> V4<R> {
    let one_minus = R::from_f64(1.0) - s;
    std::array::from_fn(|k| a[k] * one_minus + b[k] * s)
}

fn norm3<R: Real>(v: [R; 3]) -> R {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The control polygon of `q` restricted to `[s0, s1] ⊆ [0, 1]`, by two de Casteljau
/// subdivisions.
pub fn restrict<R: Real>(q: &[V4<R>], s0: R, s1: R, out: &mut Vec<V4<R>>) {
    let n = q.len();
    out.clear();
    out.extend_from_slice(q);
    let one = R::from_f64(1.0);
    let zero_r = R::from_f64(0.0);
    // Left part [0, s1]: the first point of each de Casteljau level.
    if s1 < one {
        let mut work = out.clone();
        for (level, slot) in out.iter_mut().enumerate().skip(1) {
            for k in 0..n - level {
                work[k] = lerp(work[k], work[k + 1], s1);
            }
            *slot = work[0];
        }
    }
    // Right part [s0/s1, 1] of that: the last point of each level, reversed.
    if s0 > zero_r {
        let u = s0 / s1;
        let mut work = out.clone();
        let mut right = vec![zero(); n];
        right[n - 1] = work[n - 1];
        for level in 1..n {
            for k in 0..n - level {
                work[k] = lerp(work[k], work[k + 1], u);
            }
            right[n - 1 - level] = work[n - 1 - level];
        }
        out.copy_from_slice(&right);
    }
}

fn second_differences<R: Real>(q: &[V4<R>]) -> impl Iterator<Item = V4<R>> + '_ {
    let two = R::from_f64(2.0);
    q.windows(3)
        .map(move |w| std::array::from_fn(|k| w[2][k] - w[1][k] * two + w[0][k]))
}

/// The deviation bound of the sub-curve with homogeneous control points `q` from the
/// segment between its ends (module docs), `sharp` choosing the chord-normal form for
/// polynomial curves when it applies.
pub fn deviation_bound<R: Real>(q: &[V4<R>], sharp: bool) -> R {
    let n = q.len() - 1;
    let zero_r = R::from_f64(0.0);
    if n < 2 {
        return zero_r;
    }
    let factor = R::from_f64((n * (n - 1)) as f64 / 8.0);
    let one = R::from_f64(1.0);
    let polynomial = q.iter().all(|p| p[3] == one);
    if polynomial {
        let chord = [q[n][0] - q[0][0], q[n][1] - q[0][1], q[n][2] - q[0][2]];
        let len = norm3(chord);
        let advancing = sharp
            && len > zero_r
            && q.windows(2).all(|w| {
                (w[1][0] - w[0][0]) * chord[0]
                    + (w[1][1] - w[0][1]) * chord[1]
                    + (w[1][2] - w[0][2]) * chord[2]
                    >= zero_r
            });
        let mut m = zero_r;
        for d in second_differences(q) {
            let v = if advancing {
                let along = (d[0] * chord[0] + d[1] * chord[1] + d[2] * chord[2]) / (len * len);
                norm3([
                    d[0] - chord[0] * along,
                    d[1] - chord[1] * along,
                    d[2] - chord[2] * along,
                ])
            } else {
                norm3([d[0], d[1], d[2]])
            };
            if v > m {
                m = v;
            }
        }
        factor * m
    } else {
        let c = [q[0][0] / q[0][3], q[0][1] / q[0][3], q[0][2] / q[0][3]];
        let shifted: Vec<V4<R>> = q
            .iter()
            .map(|p| {
                [
                    p[0] - p[3] * c[0],
                    p[1] - p[3] * c[1],
                    p[2] - p[3] * c[2],
                    p[3],
                ]
            })
            .collect();
        let (mut mp, mut mw, mut r, mut wmin) = (zero_r, zero_r, zero_r, q[0][3]);
        for d in second_differences(&shifted) {
            let v = norm3([d[0], d[1], d[2]]);
            if v > mp {
                mp = v;
            }
            let w = if d[3] < zero_r { zero_r - d[3] } else { d[3] };
            if w > mw {
                mw = w;
            }
        }
        for p in &shifted {
            let v = norm3([p[0] / p[3], p[1] / p[3], p[2] / p[3]]);
            if v > r {
                r = v;
            }
            if p[3] < wmin {
                wmin = p[3];
            }
        }
        factor * (mp + r * mw) / wmin
    }
}

/// Whether the sub-curve `q` is within `tol` of its chord segment.
pub fn segment_within<R: Real>(q: &[V4<R>], tol: R) -> bool {
    deviation_bound(q, true) <= tol
}

/// Segments that make the whole piece certified when spaced uniformly (Wang's formula, or
/// its rational form), capped at [`MAX_SEGMENTS_PER_PIECE`]; and whether the cap bound.
pub fn uniform_segments<R: Real>(q: &[V4<R>], tol: R) -> (u32, bool) {
    // In the kernel's precision, as the shader computes it.
    let n = (deviation_bound(q, false) / tol).sqrt().to_f64().ceil();
    // NaN (a degenerate bound) counts as too many, like the shader's `!(n <= MAX)`.
    if n.is_nan() || n > MAX_SEGMENTS_PER_PIECE as f64 {
        return (MAX_SEGMENTS_PER_PIECE, true);
    }
    ((n as u32).max(1), false)
}

/// The sharp deviation bound of sub-curves `[s, t]` of one piece, as the walk asks for them.
trait SubCurves<R: Real> {
    /// The bound of `[s, t]`, `h = t − s` (as the walk computed it).
    fn bound(&mut self, s: R, t: R, h: R) -> R;
    /// The walk moved to `s`: the last trial's `t` when `tested`, else the uniform step.
    fn moved(&mut self, s: R, tested: bool);
    /// The walk's first trial, where the sub-curves can predict it from the start alone
    /// (else the walk tries the whole piece first).
    fn first_step(&self, _tol: R) -> Option<R> {
        None
    }
}

/// Any degree and weights: restrict by de Casteljau, then [`deviation_bound`].
struct Restricted<'a, R> {
    q: &'a [V4<R>],
    scratch: &'a mut Vec<V4<R>>,
}

impl<R: Real> SubCurves<R> for Restricted<'_, R> {
    fn bound(&mut self, s: R, t: R, _h: R) -> R {
        restrict(self.q, s, t, self.scratch);
        deviation_bound(self.scratch, true)
    }
    fn moved(&mut self, _s: R, _tested: bool) {}
}

fn sub3<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add3<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale3<R: Real>(a: [R; 3], k: R) -> [R; 3] {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn dot3<R: Real>(a: [R; 3], b: [R; 3]) -> R {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A polynomial cubic in closed form, from its control polygon's differences `Δb_0`,
/// `Δ²b_0` and `Δ³b_0`. At a parameter t it needs `H(t) = p'(t)/3` (the quadratic Bézier
/// of the `Δb_i`) and `D(t) = p''(t)/6 = lerp(Δ²b_0, Δ²b_1, t)`, in power form. The
/// restriction of the cubic to `[s, t]`, `h = t − s`, has first differences `h·H(s)`,
/// `h·(H(s) + h·D(s))`, `h·H(t)` (their sum is the chord) and second differences `h²·D(s)`,
/// `h²·D(t)` — exactly, so the bound is [`deviation_bound`]'s sharp bound of that
/// restriction, computed without restricting: no arrays, one evaluation of `H` and `D` per
/// trial (the start's are kept), and differences only, so the rounding scales with the
/// piece's extent, not with its distance from the origin.
struct Cubic<R> {
    /// `Δb_0`, `Δ²b_0`, `Δ³b_0`.
    d1: [R; 3],
    d2: [R; 3],
    d3: [R; 3],
    /// `(H, D)` at the walk's position and at the last trial's end.
    start: ([R; 3], [R; 3]),
    end: ([R; 3], [R; 3]),
}

impl<R: Real> Cubic<R> {
    fn new(q: &[V4<R>]) -> Self {
        let p = |k: usize| [q[k][0], q[k][1], q[k][2]];
        let d1 = [sub3(p(1), p(0)), sub3(p(2), p(1)), sub3(p(3), p(2))];
        let d2 = [sub3(d1[1], d1[0]), sub3(d1[2], d1[1])];
        let mut c = Cubic {
            d1: d1[0],
            d2: d2[0],
            d3: sub3(d2[1], d2[0]),
            start: (d1[0], d2[0]),
            end: (d1[0], d2[0]),
        };
        c.start = c.at(R::from_f64(0.0));
        c
    }

    /// `(H(t), D(t))` in power form: `D(t) = Δ²b_0 + t·Δ³b_0`,
    /// `H(t) = Δb_0 + t·(Δ²b_0 + D(t))` (five operations per coordinate).
    fn at(&self, t: R) -> ([R; 3], [R; 3]) {
        let d = add3(self.d2, scale3(self.d3, t));
        let h = add3(self.d1, scale3(add3(self.d2, d), t));
        (h, d)
    }
}

impl<R: Real> SubCurves<R> for Cubic<R> {
    fn bound(&mut self, _s: R, t: R, h: R) -> R {
        let zero = R::from_f64(0.0);
        self.end = self.at(t);
        let (ha, da) = self.start;
        let (hb, db) = self.end;
        let mid = add3(ha, scale3(da, h));
        let chord = add3(add3(ha, mid), hb);
        let len2 = dot3(chord, chord);
        let advancing = len2 > zero
            && dot3(ha, chord) >= zero
            && dot3(mid, chord) >= zero
            && dot3(hb, chord) >= zero;
        // The second differences' parts normal to the chord (all of them when the polygon
        // does not advance): one division and one square root for both, as the kernel.
        let (a, b) = if advancing {
            let inv = R::from_f64(1.0) / len2;
            let normal = |d: [R; 3]| sub3(d, scale3(chord, dot3(d, chord) * inv));
            (normal(da), normal(db))
        } else {
            (da, db)
        };
        let (sa, sb) = (dot3(a, a), dot3(b, b));
        let m = (if sb > sa { sb } else { sa }).sqrt();
        R::from_f64(0.75) * (h * h) * m
    }
    fn moved(&mut self, s: R, tested: bool) {
        self.start = if tested { self.end } else { self.at(s) };
    }
    /// The step whose bound from the start alone (`0.75·h²·|D(0)|` normal to `H(0)`)
    /// would just reach `tol`; 1 (the whole piece) when that is zero. A prediction only:
    /// the walk still tests it.
    fn first_step(&self, tol: R) -> Option<R> {
        let zero = R::from_f64(0.0);
        let (h, d) = self.start;
        let hh = dot3(h, h);
        let n = if hh > zero {
            sub3(d, scale3(h, dot3(d, h) / hh))
        } else {
            d
        };
        let b = R::from_f64(0.75) * dot3(n, n).sqrt();
        Some(if b > zero {
            (tol / b).sqrt()
        } else {
            R::from_f64(1.0)
        })
    }
}

/// Whether every weight of `q` is 1 (a polynomial piece).
pub fn is_polynomial<R: Real>(q: &[V4<R>]) -> bool {
    q.iter().all(|p| p[3] == R::from_f64(1.0))
}

/// Walks one piece: calls `emit(s)` for the start of every segment (s = 0 first, the end
/// s = 1 not included) and returns the number of segments and whether the cap bound.
/// Polynomial cubics take the closed form (`Cubic`), everything else restricts.
pub fn walk_piece<R: Real>(
    q: &[V4<R>],
    tol: R,
    scratch: &mut Vec<V4<R>>,
    emit: impl FnMut(R),
) -> (u32, bool) {
    let (uniform, capped) = uniform_segments(q, tol);
    let count = if q.len() == 4 && is_polynomial(q) {
        walk(&mut Cubic::new(q), uniform, tol, emit)
    } else {
        walk(&mut Restricted { q, scratch }, uniform, tol, emit)
    };
    (count, capped)
}

/// The walk over `[0, 1]` with at most `uniform` steps: each step is the first trial that
/// passes the test, or the uniform step after [`MAX_SHRINKS`] failed trials (or once a
/// trial would be shorter than it). Trials are predictions: the bound of a short sub-curve
/// scales with the square of its length, so the longest step passing is about
/// `step·sqrt(tol/bound)`. The first trial is that prediction from the last passed trial
/// (at most [`MAX_GROW`] times the last step, or the rest, see [`FINISH`]); a failed trial
/// predicts the next within [`SHRINK_RANGE`]. A piece's first trial comes from
/// `SubCurves::first_step` where the sub-curves predict it (the cubic's local bound at
/// s = 0), else it is the whole piece. Only the test decides what is taken.
fn walk<R: Real>(
    sub: &mut impl SubCurves<R>,
    uniform: u32,
    tol: R,
    mut emit: impl FnMut(R),
) -> u32 {
    let one = R::from_f64(1.0);
    let zero = R::from_f64(0.0);
    let max_grow = R::from_f64(MAX_GROW);
    let (least, most) = (R::from_f64(SHRINK_RANGE.0), R::from_f64(SHRINK_RANGE.1));
    let finish = R::from_f64(FINISH);
    let hw = one / R::from_u32(uniform);
    let (mut h, mut grow) = match sub.first_step(tol) {
        Some(first) => (first, one),
        None => (one, R::from_f64(2.0)),
    };
    let (mut s, mut count) = (zero, 0u32);
    while s < one {
        emit(s);
        count += 1;
        let rest = one - s;
        let first = h * grow;
        let mut step = if first * finish < rest { first } else { rest };
        let mut shrinks = 0;
        let tested = loop {
            if step <= hw || shrinks == MAX_SHRINKS {
                // The uniform step is certified for any sub-interval of the piece.
                step = if hw < rest { hw } else { rest };
                grow = R::from_f64(2.0);
                break false;
            }
            let t = if step == rest { one } else { s + step };
            let bound = sub.bound(s, t, step);
            if bound <= tol {
                let g = if bound > zero {
                    (tol / bound).sqrt()
                } else {
                    max_grow
                };
                grow = if g < max_grow { g } else { max_grow };
                break true;
            }
            // `f > least` is false for NaN: a NaN bound shortens by `least`.
            let f = (tol / bound).sqrt();
            let f = if f > least { f } else { least };
            step = step * if f < most { f } else { most };
            shrinks += 1;
        };
        s = if step == rest { one } else { s + step };
        sub.moved(s, tested);
        h = step;
    }
    count
}

/// The vertex `(x, y, z, t)` at local parameter `s` of the piece `q`, as the kernel writes
/// it: de Casteljau in homogeneous coordinates, divided last.
pub fn point_at<R: Real>(q: &[V4<R>], s: R, t: R) -> V4<R> {
    let mut b = q.to_vec();
    for len in (1..q.len()).rev() {
        for k in 0..len {
            b[k] = lerp(b[k], b[k + 1], s);
        }
    }
    if is_polynomial(q) {
        [b[0][0], b[0][1], b[0][2], t]
    } else {
        [b[0][0] / b[0][3], b[0][1] / b[0][3], b[0][2] / b[0][3], t]
    }
}

/// How far a vertex computed in precision `R` may be from where the f64 curve is, plus how
/// much the certification test may misjudge: `(8(n+1) + 1)·u·S_abs + 4n²·u·S_piece`, with
/// `S_abs` the largest absolute control coordinate and `S_piece` the piece's extent.
pub fn margin<R: Real>(pieces: &[impl AsRef<[DVec4]>]) -> f64 {
    let u = R::UNIT_ROUNDOFF;
    let mut worst: f64 = 0.0;
    for q in pieces {
        let q = q.as_ref();
        let n = (q.len() - 1) as f64;
        let point = |h: &DVec4| h.truncate() / h.w;
        let start = point(&q[0]);
        let (s_abs, s_piece) = q.iter().map(point).fold((0.0f64, 0.0f64), |(a, e), p| {
            (a.max(p.abs().max_element()), e.max((p - start).length()))
        });
        let weights = q
            .iter()
            .map(|h| h.w)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), w| {
                (lo.min(w), hi.max(w))
            });
        let ratio = weights.1 / weights.0;
        worst =
            worst.max(((8.0 * (n + 1.0) + 1.0) * u * s_abs + 4.0 * n * n * u * s_piece) * ratio);
    }
    worst
}

/// The range in which precision `R` can square the lengths of the deviation bounds:
/// squares at least 2^20 times its smallest normal value (so rounding, not underflow,
/// limits them) and at most 2^-20 times its largest.
pub fn square_range<R: Real>() -> (f64, f64) {
    let (tiny, huge) = (R::MIN_POSITIVE.to_f64(), R::MAX.to_f64());
    (
        (tiny * 2f64.powi(20)).sqrt(),
        (huge * 2f64.powi(-20)).sqrt(),
    )
}

/// [`AdaptiveError::OutOfRange`] for curve `curve` with `pieces` and tolerance `tol` in
/// precision `R`, if either is outside [`square_range`].
pub fn check_range<R: Real>(
    curve: usize,
    pieces: &[impl AsRef<[DVec4]>],
    tol: f64,
) -> Result<(), AdaptiveError> {
    let (min, max) = square_range::<R>();
    let largest = crate::cpu::rational::largest_coordinate(pieces.iter().flat_map(|q| q.as_ref()));
    let out = |what, value, relation, limit| {
        Err(AdaptiveError::OutOfRange {
            curve,
            what,
            value,
            relation,
            limit,
            precision: R::NAME,
        })
    };
    if tol < min {
        return out("the tolerance", tol, "below", min);
    }
    if largest > max {
        return out("the largest coordinate", largest, "above", max);
    }
    Ok(())
}

/// An adaptive tessellation: per curve its vertices' parameters and points.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveCurve {
    /// Global parameter of each vertex.
    pub params: Vec<f64>,
    /// The vertices.
    pub points: Vec<DVec3>,
    /// Whether the per-piece cap bound (the tolerance is then not guaranteed).
    pub capped: bool,
}

/// The f64 reference: tessellates one curve adaptively to `tol`.
pub fn tessellate_curve(
    curve: &Curve,
    index: usize,
    tol: f64,
) -> Result<AdaptiveCurve, AdaptiveError> {
    if !is_valid_tolerance(tol) {
        return Err(AdaptiveError::BadCurveTolerance { curve: index, tol });
    }
    let pieces = curve.to_bezier_pieces();
    check_range::<f64>(index, &pieces.pieces, tol)?;
    // The walk bounds the distance to the pieces, which are within the conversion error
    // of the curve.
    let m = margin::<f64>(&pieces.pieces) + curve.conversion_error();
    if m >= 0.5 * tol {
        return Err(AdaptiveError::BelowPrecision {
            curve: index,
            tol,
            margin: m,
            precision: "f64",
        });
    }
    let tol_eff = tol - m;
    let mut out = AdaptiveCurve {
        params: Vec::new(),
        points: Vec::new(),
        capped: false,
    };
    let mut scratch = Vec::new();
    for (k, (q, w)) in pieces
        .pieces
        .iter()
        .zip(pieces.breaks.windows(2))
        .enumerate()
    {
        let arr: Vec<V4<f64>> = q.iter().map(|h| h.to_array()).collect();
        let (_, capped) = walk_piece(&arr, tol_eff, &mut scratch, |s| {
            let t = if s == 0.0 {
                w[0]
            } else {
                w[0] + (w[1] - w[0]) * s
            };
            out.params.push(t);
            let h = crate::cpu::bezier::de_casteljau(q, s);
            out.points.push(h.truncate() / h.w);
        });
        out.capped |= capped;
        if pieces.jumps_after(k) {
            // Both limits are vertices, at the same parameter: the left one ends this
            // polyline, the next piece's start begins the next.
            out.params.push(w[1]);
            out.points.push(curve.eval_left(w[1]));
        }
    }
    let end = *pieces
        .breaks
        .last()
        .expect("a curve has at least one piece");
    out.params.push(end);
    out.points.push(curve.eval(end));
    Ok(out)
}

/// The f64 reference for a batch, every curve to `tol`.
pub fn tessellate(curves: &[Curve], tol: f64) -> Result<Vec<AdaptiveCurve>, AdaptiveError> {
    if !is_valid_tolerance(tol) {
        return Err(AdaptiveError::BadTolerance(tol));
    }
    curves
        .iter()
        .enumerate()
        .map(|(i, c)| tessellate_curve(c, i, tol))
        .collect()
}

/// The f64 reference for a batch, curve i to `tolerances[i]`.
pub fn tessellate_per_curve(
    curves: &[Curve],
    tolerances: &[f64],
) -> Result<Vec<AdaptiveCurve>, AdaptiveError> {
    check_tolerance_count(curves, tolerances)?;
    curves
        .iter()
        .zip(tolerances)
        .enumerate()
        .map(|(i, (c, &tol))| tessellate_curve(c, i, tol))
        .collect()
}

/// Whether `tol` can be a tolerance: positive and finite.
pub fn is_valid_tolerance(tol: f64) -> bool {
    tol > 0.0 && tol.is_finite()
}

/// Per-curve tolerances must be one per curve.
pub fn check_tolerance_count(curves: &[Curve], tolerances: &[f64]) -> Result<(), AdaptiveError> {
    if tolerances.len() == curves.len() {
        Ok(())
    } else {
        Err(AdaptiveError::ToleranceCount {
            tolerances: tolerances.len(),
            curves: curves.len(),
        })
    }
}

/// Distance from `p` to the segment `[a, b]`.
pub fn distance_to_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).length()
}

/// The true largest distance between `curve` and the polyline with vertices `points` at
/// parameters `params`: each segment's parameter range is sampled densely (32 points),
/// and around the worst sample the maximum is refined by golden-section search. Two
/// vertices at one parameter are a jump's limits, with no segment between them; each
/// segment's curve ends at its end's limit from the left.
pub fn max_deviation(curve: &Curve, params: &[f64], points: &[DVec3]) -> f64 {
    let mut worst: f64 = 0.0;
    for j in 0..params.len().saturating_sub(1) {
        let (t0, t1, a, b) = (params[j], params[j + 1], points[j], points[j + 1]);
        if t0 == t1 {
            continue;
        }
        let on_curve = |t: f64| {
            if t == t1 {
                curve.eval_left(t)
            } else {
                curve.eval(t)
            }
        };
        let dist = |t: f64| distance_to_segment(on_curve(t), a, b);
        const SAMPLES: usize = 32;
        let (mut best_k, mut best) = (0, -1.0);
        for k in 0..=SAMPLES {
            let d = dist(t0 + (t1 - t0) * k as f64 / SAMPLES as f64);
            if d > best {
                (best_k, best) = (k, d);
            }
        }
        // Golden-section refinement in the two cells around the best sample.
        let h = (t1 - t0) / SAMPLES as f64;
        let (mut lo, mut hi) = (
            (t0 + h * (best_k as f64 - 1.0)).max(t0),
            (t0 + h * (best_k as f64 + 1.0)).min(t1),
        );
        let g = 0.618_033_988_749_894_9;
        for _ in 0..40 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if dist(m1) > dist(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        worst = worst.max(best).max(dist(0.5 * (lo + hi)));
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form of a cubic's sub-curve bound is the bound of its restriction.
    #[test]
    fn cubic_closed_form_is_the_restricted_bound() {
        let mut next = crate::test_uniforms(5);
        let mut scratch = Vec::new();
        for _ in 0..2000 {
            let q: Vec<V4<f64>> = (0..4)
                .map(|_| [next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() - 0.5, 1.0])
                .collect();
            let (a, b) = (next(), next());
            let (s, t) = if a < b { (a, b) } else { (b, a) };
            let mut cubic = Cubic::new(&q);
            cubic.moved(s, false);
            let closed = cubic.bound(s, t, t - s);
            restrict(&q, s, t, &mut scratch);
            let restricted = deviation_bound(&scratch, true);
            assert!(
                (closed - restricted).abs() <= 1e-9 * restricted.max(1e-3),
                "{closed} vs {restricted} on [{s}, {t}]"
            );
        }
    }
}
