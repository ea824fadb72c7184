//! CPU counterparts of the compute kernels, line for line: same inputs (a [`PackedBatch`]
//! and a dispatch's [`DispatchParams`]), same arithmetic in the same precision and order,
//! same outputs. Any stage can so be run and checked without a GPU, and a GPU result that
//! differs from its counterpart by more than rounding points at the device, not the math.
//!
//! `bezier_sample` mirrors `shaders/bezier.comp`, `bspline_sample` mirrors
//! `shaders/bspline.comp`, `project_and_store` and `uniform_param` mirror
//! `shaders/include/bindings.glsl`. The kernels' per-curve loops (`run_bezier`,
//! `run_bspline`) keep a piece's or span's data in locals (degrees up to 3 in named
//! variables) and visit the samples piece by piece, but every sample gets the operations of
//! these functions in the same order. Pieces and spans are found by [`gallop`], whose
//! iterations are bounded by the logarithm of the piece count (lavapipe's loop budget).

use super::batch::{Family, MAX_BEZIER_DEGREE, MAX_BSPLINE_DEGREE, PackedBatch};
use super::interface::{CurveRecord, DispatchParams, FLAG_WRITE_D1, FLAG_WRITE_D2};
use super::real::Real;
use crate::tessellate::Tessellation;
use glam::DVec3;

type V4<R> = [R; 4];

fn zero<R: Real>() -> V4<R> {
    [R::from_f64(0.0); 4]
}

/// GLSL `mix(a, b, s) = a·(1 − s) + b·s`.
fn mix<R: Real>(a: V4<R>, b: V4<R>, s: R) -> V4<R> {
    let one_minus = R::from_f64(1.0) - s;
    std::array::from_fn(|k| a[k] * one_minus + b[k] * s)
}

fn sub<R: Real>(a: V4<R>, b: V4<R>) -> V4<R> {
    std::array::from_fn(|k| a[k] - b[k])
}

fn scale<R: Real>(a: V4<R>, s: R) -> V4<R> {
    std::array::from_fn(|k| a[k] * s)
}

fn div<R: Real>(a: V4<R>, s: R) -> V4<R> {
    std::array::from_fn(|k| a[k] / s)
}

/// The outputs of a batch, indexed by batch vertex − `vertex_base`.
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs<R> {
    /// `(x, y, z, t)` per vertex.
    pub positions: Vec<V4<R>>,
    /// `(dx, dy, dz, 0)` per vertex, when requested (else empty).
    pub first_derivatives: Vec<V4<R>>,
    /// `(d²x, d²y, d²z, 0)` per vertex, when requested (else empty).
    pub second_derivatives: Vec<V4<R>>,
}

impl<R: Real> Outputs<R> {
    /// Zeroed outputs for `vertices` vertices, derivatives up to order `derivatives`.
    pub fn zeroed(vertices: usize, derivatives: u8) -> Self {
        let with = |k: u8| {
            if derivatives >= k {
                vec![zero(); vertices]
            } else {
                Vec::new()
            }
        };
        Outputs {
            positions: vec![zero(); vertices],
            first_derivatives: with(1),
            second_derivatives: with(2),
        }
    }

    /// [`Outputs::zeroed`], or the bytes that could not be had where the allocator cannot
    /// give them.
    pub fn try_zeroed(vertices: usize, derivatives: u8) -> Result<Self, u64> {
        let with = |k: u8| -> Result<Vec<V4<R>>, u64> {
            let n = if derivatives >= k { vertices } else { 0 };
            let mut v = Vec::new();
            v.try_reserve_exact(n)
                .map_err(|_| (n as u64).saturating_mul(std::mem::size_of::<V4<R>>() as u64))?;
            v.resize(n, zero());
            Ok(v)
        };
        Ok(Outputs {
            positions: with(0)?,
            first_derivatives: with(1)?,
            second_derivatives: with(2)?,
        })
    }

    /// The whole outputs as one view, element 0 being batch vertex `base`.
    pub fn view(&mut self, base: u32) -> OutputView<'_, R> {
        OutputView {
            positions: &mut self.positions,
            first_derivatives: &mut self.first_derivatives,
            second_derivatives: &mut self.second_derivatives,
            base,
        }
    }

    /// As a [`Tessellation`] (in f64) of curves with the given dimensions, first vertices
    /// and counts.
    pub fn to_tessellation(&self, dims: &[u8], first: &[u32], count: &[u32]) -> Tessellation {
        let v3 = |v: &V4<R>| DVec3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64());
        Tessellation {
            dims: dims.to_vec(),
            first: first.iter().map(|&f| f as usize).collect(),
            count: count.iter().map(|&c| c as usize).collect(),
            params: self.positions.iter().map(|p| p[3].to_f64()).collect(),
            points: self.positions.iter().map(v3).collect(),
            d1: self.first_derivatives.iter().map(v3).collect(),
            d2: self.second_derivatives.iter().map(v3).collect(),
        }
    }
}

/// Output ranges of consecutive vertices, element 0 being batch vertex `base` (the
/// counterpart of the bound sub-ranges of a dispatch; derivative slices are empty when not
/// requested).
pub struct OutputView<'a, R> {
    /// `(x, y, z, t)` per vertex.
    pub positions: &'a mut [V4<R>],
    /// First derivatives, or empty.
    pub first_derivatives: &'a mut [V4<R>],
    /// Second derivatives, or empty.
    pub second_derivatives: &'a mut [V4<R>],
    /// Batch vertex index of element 0.
    pub base: u32,
}

impl<'a, R> OutputView<'a, R> {
    /// Splits off the first `n` vertices: returns them, `self` keeps the rest.
    pub fn split_off_front(&mut self, n: usize) -> OutputView<'a, R> {
        fn front<'a, T>(s: &mut &'a mut [T], n: usize) -> &'a mut [T] {
            if s.is_empty() {
                return &mut [];
            }
            let (head, tail) = std::mem::take(s).split_at_mut(n);
            *s = tail;
            head
        }
        let head = OutputView {
            positions: front(&mut self.positions, n),
            first_derivatives: front(&mut self.first_derivatives, n),
            second_derivatives: front(&mut self.second_derivatives, n),
            base: self.base,
        };
        self.base += n as u32;
        head
    }
}

/// `uniform_param` of bindings.glsl.
pub fn uniform_param<R: Real>(a: R, b: R, i: u32, n: u32) -> R {
    if i + 1 == n {
        b
    } else {
        a + (b - a) * (R::from_u32(i) / R::from_u32(n - 1))
    }
}

/// A homogeneous point with its first two derivatives.
type Homogeneous<R> = (V4<R>, V4<R>, V4<R>);

/// `project_and_store` of bindings.glsl.
fn project_and_store<R: Real>(
    out: &mut OutputView<'_, R>,
    flags: u32,
    v: u32,
    t: R,
    (h, dh, ddh): Homogeneous<R>,
    s: R,
) {
    let slot = (v - out.base) as usize;
    let w = h[3];
    let p = [h[0] / w, h[1] / w, h[2] / w, t];
    out.positions[slot] = p;
    if flags & (FLAG_WRITE_D1 | FLAG_WRITE_D2) != 0 {
        let d1 = [
            (dh[0] - p[0] * dh[3]) / w,
            (dh[1] - p[1] * dh[3]) / w,
            (dh[2] - p[2] * dh[3]) / w,
            R::from_f64(0.0),
        ];
        if flags & FLAG_WRITE_D1 != 0 {
            out.first_derivatives[slot] = scale(d1, s);
        }
        if flags & FLAG_WRITE_D2 != 0 {
            let two = R::from_f64(2.0);
            let d2: V4<R> = std::array::from_fn(|k| {
                if k == 3 {
                    R::from_f64(0.0)
                } else {
                    (ddh[k] - d1[k] * (two * dh[3]) - p[k] * ddh[3]) / w
                }
            });
            // Scaled twice rather than by s²: for pieces shorter than 1e-19 (f32) s² would
            // overflow where the second derivative itself fits.
            out.second_derivatives[slot] = scale(scale(d2, s), s);
        }
    }
}

/// `de_casteljau` of bezier.comp: point and derivatives of one piece at `s`.
fn de_casteljau<R: Real>(
    controls: &[V4<R>],
    first: usize,
    degree: u32,
    s: R,
) -> (V4<R>, V4<R>, V4<R>) {
    let d = degree as usize;
    let mut b = [zero::<R>(); MAX_BEZIER_DEGREE + 1];
    b[..=d].copy_from_slice(&controls[first..=first + d]);
    let mut level = d;
    while level > 2 {
        for k in 0..level {
            b[k] = mix(b[k], b[k + 1], s);
        }
        level -= 1;
    }
    let n = R::from_u32(degree);
    if degree == 1 {
        (mix(b[0], b[1], s), scale(sub(b[1], b[0]), n), zero())
    } else {
        let ab = mix(b[0], b[1], s);
        let bc = mix(b[1], b[2], s);
        let two = R::from_f64(2.0);
        let ddp: V4<R> = std::array::from_fn(|k| b[2][k] - b[1][k] * two + b[0][k]);
        (
            mix(ab, bc, s),
            scale(sub(bc, ab), n),
            scale(ddp, n * (n - R::from_f64(1.0))),
        )
    }
}

/// `eval_sample` of bezier.comp; returns the piece (the next sample's search hint).
pub fn bezier_sample<R: Real>(
    batch: &PackedBatch<R>,
    degree: u32,
    rec: &CurveRecord,
    i: u32,
    piece: u32,
    flags: u32,
    out: &mut OutputView<'_, R>,
) -> u32 {
    let k = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (k(0), k(rec.span_count));
    let t = uniform_param(a, b, i, rec.samples);
    let piece = gallop(&k, t, piece, rec.span_count - 1);
    let t0 = k(piece);
    let h = k(piece + 1) - t0;
    let first = (rec.first_control + piece * (degree + 1)) as usize;
    let point = de_casteljau(&batch.controls, first, degree, (t - t0) / h);
    project_and_store(
        out,
        flags,
        rec.first_vertex + i,
        t,
        point,
        R::from_f64(1.0) / h,
    );
    piece
}

/// `gallop` of bindings.glsl: the smallest `j` in `[lo, hi]` with `t < key(j + 1)`, or
/// `hi` where there is none (`key` never decreasing), in at most
/// [`search_iterations`]`(hi − lo + 1)` iterations.
///
/// [`search_iterations`]: super::interface::search_iterations
pub(crate) fn gallop<R: Real>(key: &impl Fn(u32) -> R, t: R, lo: u32, hi: u32) -> u32 {
    gallop_counted(key, t, lo, hi).0
}

/// [`gallop`] and the iterations its loop took.
fn gallop_counted<R: Real>(key: &impl Fn(u32) -> R, t: R, mut lo: u32, mut hi: u32) -> (u32, u32) {
    let (mut width, mut iterations) = (1u32, 0u32);
    while lo < hi {
        iterations += 1;
        let mid = lo
            + if width != 0 {
                (width - 1).min(hi - 1 - lo)
            } else {
                (hi - lo) / 2
            };
        if t < key(mid + 1) {
            hi = mid;
            width = 0;
        } else {
            lo = mid + 1;
            width = width.wrapping_mul(2);
        }
    }
    (lo, iterations)
}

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

/// The samples of one record, as an invocation of the per-curve mapping evaluates them.
pub fn run_record<R: Real>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: u32,
    rec: &CurveRecord,
    flags: u32,
    out: &mut OutputView<'_, R>,
) {
    match family {
        Family::Bezier => {
            let mut piece = 0;
            for i in 0..rec.samples {
                piece = bezier_sample(batch, degree, rec, i, piece, flags, out);
            }
        }
        Family::BSpline => {
            // The per-curve loop's capped search gives the hint; find_span keeps it.
            let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
            let (a, b) = (knot(degree), knot(rec.span_count));
            let l_last = last_nonempty_span(&knot, rec, degree);
            let mut l = degree;
            for i in 0..rec.samples {
                l = gallop(&knot, uniform_param(a, b, i, rec.samples), l, l_last);
                l = bspline_sample(batch, degree, rec, i, l, flags, out);
            }
        }
    }
}

/// Runs one dispatch (records `params.first_record ..`) as the per-curve mapping does.
pub fn run_dispatch<R: Real>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: u32,
    params: &DispatchParams,
    out: &mut Outputs<R>,
) {
    let first = params.first_record as usize;
    let mut view = out.view(params.vertex_base);
    for rec in &batch.records[first..first + params.record_count as usize] {
        run_record(batch, family, degree, rec, params.flags, &mut view);
    }
}

/// The [`FLAG_WRITE_D1`] / [`FLAG_WRITE_D2`] flags of a derivative order.
pub fn derivative_flags(derivatives: u8) -> u32 {
    match derivatives {
        0 => 0,
        1 => FLAG_WRITE_D1,
        _ => FLAG_WRITE_D1 | FLAG_WRITE_D2,
    }
}

/// Runs every group of the batch into fresh outputs (one dispatch per group, no chunking).
pub fn run_batch<R: Real>(batch: &PackedBatch<R>, derivatives: u8) -> Outputs<R> {
    let mut out = Outputs::zeroed(batch.total_vertices as usize, derivatives);
    for g in &batch.groups {
        let params = DispatchParams {
            first_record: g.first_record,
            record_count: g.record_count,
            flags: derivative_flags(derivatives),
            ..Default::default()
        };
        run_dispatch(batch, g.family, g.degree, &params, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walks the kernels did before `gallop`, one piece or span at a time: the
    /// specification the bounded searches must agree with.
    fn walk_piece(breaks: &[f32], t: f32, mut piece: u32) -> u32 {
        while piece + 1 < breaks.len() as u32 - 1 && t >= breaks[piece as usize + 1] {
            piece += 1;
        }
        piece
    }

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
    fn gallop_is_the_walk_within_its_iteration_bound() {
        // Every start and every parameter position (below, on and between breaks, repeated
        // breaks included) for up to 70 pieces.
        for pieces in 1..=70u32 {
            for repeat in [1usize, 3] {
                let breaks: Vec<f32> = (0..=pieces).map(|j| (j as usize / repeat) as f32).collect();
                let last = *breaks.last().unwrap();
                let key = |j: u32| breaks[j as usize];
                for lo in 0..pieces {
                    let mut t = -0.5f32;
                    while t <= last + 0.5 {
                        let expected = walk_piece(&breaks, t, lo);
                        let (got, iterations) = gallop_counted(&key, t, lo, pieces - 1);
                        assert_eq!(got, expected, "pieces {pieces} lo {lo} t {t}");
                        let bound = crate::gpu::interface::search_iterations(pieces - lo);
                        assert!(iterations <= bound, "{iterations} > {bound}");
                        t += 0.25;
                    }
                }
            }
        }
        // A curve of 2^31 pieces (breaks 0, 1, 2, …): no index arithmetic wraps.
        let key = |j: u32| j as f64;
        for t in [0.0, 1.5, 1e9, 2147483646.5, 3e9] {
            let (got, iterations) = gallop_counted(&key, t, 0, (1 << 31) - 1);
            assert_eq!(got as f64, t.floor().min(((1u64 << 31) - 1) as f64));
            assert!(iterations <= 63);
        }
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
