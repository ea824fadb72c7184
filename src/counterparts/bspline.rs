//! Counterpart of `shaders/bspline.comp`: B-splines and NURBS by de Boor.

use super::bindings::{gallop, project_and_store, uniform_param};
use super::{OutputView, div, mix, scale, sub, zero};
use crate::packing::batch::{MAX_BSPLINE_DEGREE, PackedBatch};
use crate::packing::interface::CurveRecord;
use crate::real::Real;

/// `find_span` of bspline.comp.
fn find_span<R: Real>(
    knot: &impl Fn(u32) -> R,
    rec: &CurveRecord,
    degree: u32,
    t: R,
    l: u32,
) -> u32 {
    gallop(knot, t, l, last_nonempty_span(knot, rec, degree))
}

/// `last_nonempty_span` of bspline.comp: the largest `l` in `[degree, span_count − 1]` with
/// `t_l < t_{span_count}`, by bisection (the span [`find_span`] gives at the end of the
/// domain).
pub(crate) fn last_nonempty_span<R: Real>(
    knot: &impl Fn(u32) -> R,
    rec: &CurveRecord,
    degree: u32,
) -> u32 {
    let b = knot(rec.span_count);
    let (mut lo, mut hi) = (degree, rec.span_count - 1);
    while lo < hi {
        let mid = hi - (hi - lo) / 2;
        if knot(mid) < b {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// `eval_sample` of bspline.comp; returns the span (the next sample's search hint).
pub fn bspline_sample<R: Real>(
    batch: &PackedBatch<R>,
    degree: u32,
    rec: &CurveRecord,
    i: u32,
    hint: u32,
    flags: u32,
    out: &mut OutputView<'_, R>,
) -> u32 {
    let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (knot(degree), knot(rec.span_count));
    let t = uniform_param(a, b, i, rec.samples);
    let l = find_span(&knot, rec, degree, t, hint);
    let p = degree as usize;
    let base = (rec.first_control + l - degree) as usize;
    let mut d = [zero::<R>(); MAX_BSPLINE_DEGREE + 1];
    d[..=p].copy_from_slice(&batch.controls[base..=base + p]);
    let (mut e0, mut e1, mut e2) = (zero(), zero(), zero());
    let (mut f0, mut f1) = (d[0], d[1]);
    for k in 1..=degree {
        if k + 2 == degree + 1 {
            (e0, e1, e2) = (d[0], d[1], d[2]);
        }
        if k == degree {
            (f0, f1) = (d[0], d[1]);
        }
        for j in 0..=(degree - k) {
            let idx = l - degree + j;
            let alpha = (t - knot(idx + k)) / (knot(idx + degree + 1) - knot(idx + k));
            d[j as usize] = mix(d[j as usize], d[j as usize + 1], alpha);
        }
    }
    let pr = R::from_u32(degree);
    let span = knot(l + 1) - knot(l);
    let dp = scale(sub(f1, f0), pr / span);
    let ddp = if degree >= 2 {
        let left = div(sub(e2, e1), knot(l + 2) - knot(l));
        let right = div(sub(e1, e0), knot(l + 1) - knot(l - 1));
        scale(sub(left, right), pr * (pr - R::from_f64(1.0)) / span)
    } else {
        zero()
    };
    project_and_store(
        out,
        flags,
        rec.first_vertex + i,
        t,
        (d[0], dp, ddp),
        R::from_f64(1.0),
    );
    l
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk the kernels did before `gallop`, one span at a time: the specification the
    /// bounded searches must agree with.
    fn walk_span(knots: &[f32], n: u32, degree: u32, t: f32, mut l: u32) -> u32 {
        let knot = |j: u32| knots[j as usize];
        while l < n - 1 && t >= knot(l + 1) {
            l += 1;
        }
        while l > degree && knot(l) == knot(l + 1) {
            l -= 1;
        }
        l
    }

    #[test]
    fn the_bounded_span_searches_are_the_walk() {
        // Knot vectors with repeated interior and end knots, clamped and not, every degree
        // the kernels take; every uniform parameter of several sample counts, searched as
        // the per-curve loop does (capped at the last non-empty span, from one past the
        // span left) and as the per-sample mapping does (find_span from the previous span).
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        };
        for degree in 1..=15u32 {
            for case in 0..40 {
                let n = degree + 1 + case % 7 + if case % 5 == 0 { 60 } else { 0 };
                let mut knots: Vec<f32> = Vec::new();
                let mut t = 0.0f32;
                for k in 0..n + degree + 1 {
                    let clamped = case % 2 == 0 && (k <= degree || k >= n);
                    if k > 0 && !clamped && next() > 0.3 {
                        t += next() as f32;
                    }
                    knots.push(t);
                }
                // The domain [t_p, t_n] must be non-empty.
                if knots[degree as usize] >= knots[n as usize] {
                    continue;
                }
                let rec = CurveRecord {
                    span_count: n,
                    ..Default::default()
                };
                let knot = |j: u32| knots[j as usize];
                let (a, b) = (knot(degree), knot(n));
                let l_last = last_nonempty_span(&knot, &rec, degree);
                assert_eq!(l_last, walk_span(&knots, n, degree, b, degree));
                for samples in [2u32, 3, 17, 64] {
                    let (mut lower, mut hint) = (degree, degree);
                    for i in 0..samples {
                        let t = uniform_param(a, b, i, samples);
                        let expected = walk_span(&knots, n, degree, t, degree);
                        let l = gallop(&knot, t, lower, l_last);
                        hint = find_span(&knot, &rec, degree, t, hint);
                        assert_eq!(l, expected, "degree {degree} knots {knots:?} t {t}");
                        assert_eq!(hint, expected, "degree {degree} knots {knots:?} t {t}");
                        // The next sample's lower bound, as run_bspline sets it when t
                        // leaves span l.
                        let t_next = uniform_param(a, b, i + 1, samples);
                        if i + 1 < samples && l < l_last && t_next >= knot(l + 1) {
                            lower = l + 1;
                        } else {
                            lower = l;
                        }
                    }
                }
            }
        }
    }
}
