//! The B-spline path of [`super`]: a curve's samples in wide blocks of [`WIDE_VERTICES`],
//! each lane with its own span (at 64 points a curve has about one sample per span, too
//! few for blocks within a span to pay), then one by one.

use super::V4;
use super::bezier::{WIDE_VERTICES, sample_params, store_vertices, wide_blocks};
use crate::counterparts::{self as kernels, OutputView, uniform_param};
use crate::packing::batch::PackedBatch;
use crate::packing::interface::CurveRecord;
use crate::real::Real;

/// Curves with fewer samples a span than this, on average, are sampled in wide blocks
/// (measured: at 64 samples, wide blocks take 0.6–0.7× the time at 64 control points and
/// 1.2× at 16).
const WIDE_SAMPLES_PER_SPAN: u64 = 3;

/// Positions of a (rational) B-spline of degree `P` (`N = P + 1` points per span), with
/// the kernel's arithmetic ([`kernels::bspline::bspline_sample`]) and its span search: in
/// wide blocks where the vector unit has them, the rest one by one; `stream` as for the
/// Bézier path.
#[inline(always)]
pub(super) fn bspline_positions<R: Real, const P: usize, const N: usize, const UNIT: u8>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    out: &mut OutputView<'_, R>,
    fractions: Option<&[R]>,
    stream: bool,
) {
    let n = rec.samples;
    let first = (rec.first_vertex - out.base) as usize;
    let slots = &mut out.positions[first..first + n as usize];
    let mut l = P as u32;
    let mut i = 0u32;
    // Wide blocks load every lane's span apart, which pays where samples rarely share a
    // span; with several samples a span, loading each span once does better.
    let spans = rec.span_count.saturating_sub(P as u32).max(1) as u64;
    if wide_blocks::<UNIT>() && (n as u64) < WIDE_SAMPLES_PER_SPAN * spans {
        while n - i >= WIDE_VERTICES as u32 {
            l = wide_block::<R, P, N, UNIT>(batch, rec, slots, fractions, i, l, stream);
            i += WIDE_VERTICES as u32;
        }
    }
    one_by_one::<R, P, N>(batch, rec, slots, fractions, i, l);
}

/// Samples `start .. start + WIDE_VERTICES` of the curve, lane by lane with each sample's
/// own span (found in turn from `l` on), coordinate by coordinate: the same operations on
/// the same values as [`one_by_one`], so the same bits, with every step one vector
/// operation over the block. Returns the last sample's span.
#[inline(always)]
fn wide_block<R: Real, const P: usize, const N: usize, const UNIT: u8>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    slots: &mut [V4<R>],
    fractions: Option<&[R]>,
    start: u32,
    mut l: u32,
    stream: bool,
) -> u32 {
    // Loops throughout, not `array::from_fn`: a closure the compiler leaves out of line
    // runs without the task's vector unit.
    const L: usize = WIDE_VERTICES;
    let degree = P as u32;
    let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (knot(degree), knot(rec.span_count));
    let n = rec.samples;
    let l_last = kernels::bspline::last_nonempty_span(&knot, rec, degree);
    let one = R::from_f64(1.0);
    let zero = R::from_f64(0.0);
    let end = start + L as u32;
    let mut t: [R; L] = sample_params(a, b, start, n, fractions);
    if end == n {
        // The last sample is exactly at the domain's end (uniform_param's branch).
        t[L - 1] = b;
    }
    let mut spans = [0u32; L];
    for (lane, span) in spans.iter_mut().enumerate() {
        l = kernels::bindings::gallop(&knot, t[lane], l, l_last);
        *span = l;
    }
    // The lanes' points, coordinate by coordinate: d[j][c][lane].
    let mut d = [[[zero; L]; 4]; N];
    for (lane, &span) in spans.iter().enumerate() {
        let base = (rec.first_control + span - degree) as usize;
        for (j, p) in batch.controls[base..base + N].iter().enumerate() {
            for c in 0..4 {
                d[j][c][lane] = p[c];
            }
        }
    }
    for k in 1..=degree {
        for j in 0..=(degree - k) {
            let (mut low, mut high) = ([zero; L], [zero; L]);
            for (lane, &span) in spans.iter().enumerate() {
                let idx = span - degree + j;
                low[lane] = knot(idx + k);
                high[lane] = knot(idx + degree + 1);
            }
            let mut s = [zero; L];
            let mut one_minus = [zero; L];
            for lane in 0..L {
                s[lane] = (t[lane] - low[lane]) / (high[lane] - low[lane]);
                one_minus[lane] = one - s[lane];
            }
            let j = j as usize;
            // Indexed, not zipped: the compiler keeps these loops in registers then.
            #[allow(clippy::needless_range_loop)]
            for c in 0..4 {
                for lane in 0..L {
                    d[j][c][lane] = d[j][c][lane] * one_minus[lane] + d[j + 1][c][lane] * s[lane];
                }
            }
        }
    }
    // A polynomial span's weight is exactly 1 (see one_by_one), so dividing by it leaves
    // the bits as they are.
    let [x, y, z, w] = d[0];
    let mut v = [[zero; 4]; L];
    for lane in 0..L {
        v[lane] = [
            x[lane] / w[lane],
            y[lane] / w[lane],
            z[lane] / w[lane],
            t[lane],
        ];
    }
    let dst: &mut [V4<R>; L] = (&mut slots[start as usize..end as usize])
        .try_into()
        .expect("a block of WIDE_VERTICES slots");
    store_vertices(dst, &v, stream);
    l
}

/// de Boor ratios of one span for degree ≤ [`MAX_UNROLLED_DEGREE`]: `P(P+1)/2`.
const MAX_RATIOS: usize = 28;

/// Samples `from ..` of the curve one at a time, from span `l` on, into `slots` (the
/// curve's): the arithmetic of [`kernels::bspline::bspline_sample`] and the span search of
/// the kernel's per-curve loop, with the span's points, knots and ratio denominators
/// loaded once per span and every ratio of a sample divided at once (they depend on t and
/// the knots only). A polynomial span's weight stays exactly 1 (every ratio is in [0, 1]:
/// fl(t − t_i) ≤ fl(t_j − t_i) for t ≤ t_j, and rounding is monotone), so it is not
/// divided by.
#[inline(always)]
fn one_by_one<R: Real, const P: usize, const N: usize>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    slots: &mut [V4<R>],
    fractions: Option<&[R]>,
    from: u32,
    mut l: u32,
) {
    let degree = P as u32;
    let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (knot(degree), knot(rec.span_count));
    let n = rec.samples;
    let param = |i: u32| match fractions {
        Some(q) if i + 1 < n => a + (b - a) * q[i as usize],
        _ => uniform_param(a, b, i, n),
    };
    let l_last = kernels::bspline::last_nonempty_span(&knot, rec, degree);
    let one = R::from_f64(1.0);
    let zero = R::from_f64(0.0);
    let mut loaded = u32::MAX;
    let mut points = [[zero; 4]; N];
    let mut low = [zero; MAX_RATIOS];
    let mut span = [one; MAX_RATIOS];
    let mut polynomial = true;
    for (i, slot) in (from..).zip(slots[from as usize..].iter_mut()) {
        let t = param(i);
        l = kernels::bindings::gallop(&knot, t, l, l_last);
        if l != loaded {
            let base = (rec.first_control + l - degree) as usize;
            points.copy_from_slice(&batch.controls[base..base + N]);
            polynomial = points.iter().all(|p| p[3] == one);
            let mut m = 0;
            for k in 1..=degree {
                for j in 0..=(degree - k) {
                    let idx = l - degree + j;
                    low[m] = knot(idx + k);
                    span[m] = knot(idx + degree + 1) - knot(idx + k);
                    m += 1;
                }
            }
            loaded = l;
        }
        let ratios = P * (P + 1) / 2;
        let mut alpha = [zero; MAX_RATIOS];
        for m in 0..ratios {
            alpha[m] = (t - low[m]) / span[m];
        }
        // Level k replaces d[j] by mix(d[j], d[j + 1], α) for j ≤ P − k, as the
        // counterpart does in place; a new array per level keeps every index constant.
        let mut d = points;
        let mut m = 0;
        for k in 1..=P {
            let len = N - k;
            d = std::array::from_fn(|j| {
                if j < len {
                    let s = alpha[m + j];
                    let one_minus = one - s;
                    std::array::from_fn(|c| d[j][c] * one_minus + d[j + 1][c] * s)
                } else {
                    d[j]
                }
            });
            m += len;
        }
        let p = d[0];
        *slot = if polynomial {
            [p[0], p[1], p[2], t]
        } else {
            [p[0] / p[3], p[1] / p[3], p[2] / p[3], t]
        };
    }
}
