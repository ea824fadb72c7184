//! The `cpu-parallel` backend: uniform tessellation on every core of the host (rayon), in
//! f32 or f64, from the same [`PackedBatch`] the GPU kernels read and into the same vertex
//! layout they write (`(x, y, z, t)` per vertex, derivatives in arrays of their own).
//!
//! It is the baseline a user would otherwise write, so it is made fast rather than
//! literal: whole curves go to tasks of about [`TASK_VERTICES`] vertices; positions of
//! (rational) Bézier pieces are evaluated with the piece held in locals across samples,
//! by a de Casteljau whose loops the compiler unrolls up to degree [`MAX_UNROLLED_DEGREE`]:
//! under AVX-512 and AVX2 [`WIDE_VERTICES`] samples at a time coordinate by coordinate
//! (f32 ones transposed into vertices in registers as they are stored), then
//! [`BLOCK_VERTICES`] at a time with each vertex's `(x, y, z, w)` side by side, then one by
//! one. Tasks are compiled for the widest
//! [`VectorUnit`] the host has, chosen at run time (AVX-512 or AVX2 on x86-64); outputs of
//! [`STREAM_MIN_BYTES`] and more are written with non-temporal stores. Every value is
//! computed with exactly the operations, in the same order, of the kernels' CPU
//! counterparts ([`crate::counterparts`]), so the output is bit-identical to them on every
//! vector unit (and so meets the GPU's documented error bound). B-spline positions take
//! the span's data once per span and evaluate one sample at a time; derivatives run the
//! counterparts themselves.
//!
//! Adaptive tessellation ([`tessellate_adaptive`]) runs the f64 reference walk
//! ([`crate::adaptive::tessellate_curve`]) curve by curve in parallel.
//!
//! ```
//! use curvetess::{Curve, gpu::shaders::Precision, parallel};
//! let curve = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap();
//! let out = parallel::tessellate(&[curve], &[5], Precision::F32, 0).unwrap();
//! assert_eq!(out.count, vec![5]);
//! assert_eq!(out.points[2].y, 1.0); // the apex at t = 0.5
//! ```

use crate::Curve;
use crate::adaptive::{AdaptiveCurve, AdaptiveError};
use crate::counterparts::{self as kernels, OutputView, Outputs, uniform_param};
use crate::packing::adaptive::Tolerance;
use crate::packing::batch::{Family, MAX_BEZIER_DEGREE, PackError, PackedBatch, pack};
use crate::packing::interface::CurveRecord;
use crate::real::Precision;
use crate::real::Real;
use crate::tessellate::Tessellation;
use rayon::prelude::*;

/// Vertices a task aims at (whole curves: a task may get more).
pub const TASK_VERTICES: usize = 1 << 14;
/// Highest degree evaluated by the unrolled de Casteljau.
pub const MAX_UNROLLED_DEGREE: u32 = 7;

type V4<R> = [R; 4];

/// Threads the backend runs on (rayon's global pool: one per core unless
/// `RAYON_NUM_THREADS` says otherwise).
pub fn threads() -> usize {
    rayon::current_num_threads()
}

/// Packs and tessellates `curves` with `samples[i]` uniform samples each, in `precision`,
/// with derivatives up to order `derivatives` (0, 1 or 2).
pub fn tessellate(
    curves: &[Curve],
    samples: &[u32],
    precision: Precision,
    derivatives: u8,
) -> Result<Tessellation, PackError> {
    fn run<R: Real>(
        curves: &[Curve],
        samples: &[u32],
        derivatives: u8,
    ) -> Result<Tessellation, PackError> {
        let batch = pack::<R>(curves, samples)?;
        crate::packing::range::check_derivative_range(&batch, derivatives)?;
        let mut out = Outputs::try_zeroed(batch.total_vertices as usize, derivatives)
            .map_err(|bytes| PackError::OutOfMemory { bytes })?;
        run_batch_into(&batch, derivatives, &mut out);
        let (first, count) = batch.curve_vertices();
        let parts = [
            &out.positions[..],
            &out.first_derivatives[..],
            &out.second_derivatives[..],
        ];
        crate::counterparts::try_tessellation_of(parts, &batch.dims, &first, &count)
            .map_err(|bytes| PackError::OutOfMemory { bytes })
    }
    match precision {
        Precision::F32 => run::<f32>(curves, samples, derivatives),
        Precision::F64 => run::<f64>(curves, samples, derivatives),
    }
}

/// Evaluates every curve of `batch` into `out`, which holds `batch.total_vertices`
/// vertices and the derivative arrays `derivatives` asks for (see [`Outputs::zeroed`]),
/// with tasks compiled for the host's widest [`VectorUnit`].
///
/// # Panics
/// If `out` does not have those sizes (a caller's bug, not an input error).
pub fn run_batch_into<R: Real>(batch: &PackedBatch<R>, derivatives: u8, out: &mut Outputs<R>) {
    run_batch_into_with(batch, derivatives, out, VectorUnit::of_host());
}

/// [`run_batch_into`] on a vector unit of the caller's choice (the same bits on each, which
/// the tests check on every unit the host has).
///
/// # Panics
/// If `out` does not have the batch's sizes, or the host lacks `unit`
/// ([`VectorUnit::is_available`]).
pub fn run_batch_into_with<R: Real>(
    batch: &PackedBatch<R>,
    derivatives: u8,
    out: &mut Outputs<R>,
    unit: VectorUnit,
) {
    assert!(unit.is_available(), "this host has no {unit:?}");
    let n = batch.total_vertices as usize;
    let size = |k: u8| if derivatives >= k { n } else { 0 };
    assert!(
        out.positions.len() == n
            && out.first_derivatives.len() == size(1)
            && out.second_derivatives.len() == size(2),
        "output arrays do not match the batch"
    );
    let flags = crate::packing::interface::derivative_flags(derivatives);
    // Curves in input order own consecutive vertex ranges; cut them into tasks.
    let bytes = std::mem::size_of_val(out.positions.as_slice());
    let stream = cfg!(target_arch = "x86_64")
        && bytes >= STREAM_MIN_BYTES
        && (out.positions.as_ptr() as usize).is_multiple_of(16);
    let mut rest = out.view(0);
    let mut tasks: Vec<(std::ops::Range<usize>, OutputView<'_, R>)> = Vec::new();
    let mut start = 0;
    let mut vertices = 0;
    for (i, &r) in batch.record_of_curve.iter().enumerate() {
        vertices += batch.records[r as usize].samples as usize;
        if vertices >= TASK_VERTICES || i + 1 == batch.record_of_curve.len() {
            tasks.push((start..i + 1, rest.split_off_front(vertices)));
            start = i + 1;
            vertices = 0;
        }
    }
    tasks.into_par_iter().for_each(|(curves, mut view)| {
        let records = &batch.record_of_curve[curves];
        match unit {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX-512F (asserted above), the one requirement.
            VectorUnit::Avx512 => unsafe {
                run_task_avx512(batch, records, flags, &mut view, stream)
            },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 (asserted above), the one requirement.
            VectorUnit::Avx2 => unsafe { run_task_avx2(batch, records, flags, &mut view, stream) },
            // The baseline (on x86-64, and the one unit elsewhere, asserted above).
            _ => run_task::<R, { VectorUnit::BASELINE }>(batch, records, flags, &mut view, stream),
        }
    });
}

/// The widest vector instructions the tasks are compiled for, chosen once per batch from
/// what the host has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorUnit {
    /// x86-64 with AVX-512F: 16 f32 (8 f64) per register.
    Avx512,
    /// x86-64 with AVX2: 8 f32 (4 f64) per register.
    Avx2,
    /// What the target has without run-time detection (SSE2 on x86-64, NEON on aarch64:
    /// 4 f32 per register).
    Baseline,
}

impl std::fmt::Display for VectorUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            VectorUnit::Avx512 => "AVX-512",
            VectorUnit::Avx2 => "AVX2",
            VectorUnit::Baseline => "baseline vectors",
        })
    }
}

// The x86-64 codes are compared only in the x86-64 code paths.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
impl VectorUnit {
    /// [`VectorUnit::Avx512`] as the tasks' const parameter (an enum cannot be one).
    const AVX512: u8 = 2;
    /// [`VectorUnit::Avx2`] as a const parameter.
    const AVX2: u8 = 1;
    /// [`VectorUnit::Baseline`] as a const parameter.
    const BASELINE: u8 = 0;

    /// Every unit, widest first.
    pub const ALL: [VectorUnit; 3] = [VectorUnit::Avx512, VectorUnit::Avx2, VectorUnit::Baseline];

    /// The widest unit this host has.
    pub fn of_host() -> VectorUnit {
        VectorUnit::ALL
            .into_iter()
            .find(|u| u.is_available())
            .unwrap_or(VectorUnit::Baseline)
    }

    /// Whether this host can run tasks compiled for the unit.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            // The AVX-512 tasks are compiled with AVX2 too (avx512f implies it).
            VectorUnit::Avx512 => {
                std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx2")
            }
            #[cfg(target_arch = "x86_64")]
            VectorUnit::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            VectorUnit::Avx512 | VectorUnit::Avx2 => false,
            VectorUnit::Baseline => true,
        }
    }
}

/// The records of one task, in input order.
#[inline(always)]
fn run_task<R: Real, const UNIT: u8>(
    batch: &PackedBatch<R>,
    records: &[u32],
    flags: u32,
    view: &mut OutputView<'_, R>,
    stream: bool,
) {
    let mut fractions = Fractions {
        n: 0,
        q: Vec::new(),
    };
    for &r in records {
        let group = batch
            .groups
            .partition_point(|g| g.first_record + g.record_count <= r);
        let g = batch.groups[group];
        let rec = &batch.records[r as usize];
        run_record::<R, UNIT>(
            batch,
            g.family,
            g.degree,
            rec,
            flags,
            view,
            stream,
            &mut fractions,
        );
    }
    #[cfg(target_arch = "x86_64")]
    if stream {
        // SAFETY: SSE is part of x86-64. The fence orders this task's non-temporal stores
        // before the task's completion is signalled to the thread that reads the output.
        unsafe { std::arch::x86_64::_mm_sfence() };
    }
}

/// [`run_task`] compiled for AVX2, with the wide blocks and the register stores that need
/// it. The arithmetic is the same: Rust never fuses a multiply and an add on its own, so
/// the results are the same bits as the baseline's.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_task_avx2<R: Real>(
    batch: &PackedBatch<R>,
    records: &[u32],
    flags: u32,
    view: &mut OutputView<'_, R>,
    stream: bool,
) {
    run_task::<R, { VectorUnit::AVX2 }>(batch, records, flags, view, stream);
}

/// [`run_task`] compiled for AVX-512F, with the same bits as [`run_task`]'s (see
/// [`run_task_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_task_avx512<R: Real>(
    batch: &PackedBatch<R>,
    records: &[u32],
    flags: u32,
    view: &mut OutputView<'_, R>,
    stream: bool,
) {
    run_task::<R, { VectorUnit::AVX512 }>(batch, records, flags, view, stream);
}

/// The fractions `i / (n − 1)` of [`uniform_param`] for one sample count, kept while
/// consecutive curves share it (divisions are the slowest step of a cubic's sample).
struct Fractions<R> {
    n: u32,
    q: Vec<R>,
}

/// Sample counts up to this get a table of fractions; longer curves divide per sample.
const MAX_TABLE_SAMPLES: u32 = 1 << 16;

impl<R: Real> Fractions<R> {
    /// `fl(i / (n − 1))` for `i < n`, or none for a curve longer than the table takes.
    fn of(&mut self, n: u32) -> Option<&[R]> {
        if n > MAX_TABLE_SAMPLES {
            return None;
        }
        if self.n != n {
            let last = R::from_u32(n - 1);
            self.q.clear();
            self.q.extend((0..n).map(|i| R::from_u32(i) / last));
            self.n = n;
        }
        Some(&self.q)
    }
}

/// One curve: the unrolled path where it applies, else the kernels' counterpart.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn run_record<R: Real, const UNIT: u8>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: u32,
    rec: &CurveRecord,
    flags: u32,
    out: &mut OutputView<'_, R>,
    stream: bool,
    fractions: &mut Fractions<R>,
) {
    if family == Family::Bezier && flags == 0 {
        match degree {
            1 => return bezier_positions::<R, 2, UNIT>(batch, rec, out, stream, 2, fractions),
            2 => return bezier_positions::<R, 3, UNIT>(batch, rec, out, stream, 3, fractions),
            3 => return bezier_positions::<R, 4, UNIT>(batch, rec, out, stream, 4, fractions),
            4 => return bezier_positions::<R, 5, UNIT>(batch, rec, out, stream, 5, fractions),
            5 => return bezier_positions::<R, 6, UNIT>(batch, rec, out, stream, 6, fractions),
            6 => return bezier_positions::<R, 7, UNIT>(batch, rec, out, stream, 7, fractions),
            7 => return bezier_positions::<R, 8, UNIT>(batch, rec, out, stream, 8, fractions),
            // Loops bounded at run time over arrays of the largest size.
            d => {
                return bezier_positions::<R, { MAX_BEZIER_DEGREE + 1 }, UNIT>(
                    batch,
                    rec,
                    out,
                    stream,
                    d as usize + 1,
                    fractions,
                );
            }
        }
    }
    if family == Family::BSpline && flags == 0 {
        let q = fractions.of(rec.samples);
        match degree {
            1 => return bspline_positions::<R, 1, 2>(batch, rec, out, q),
            2 => return bspline_positions::<R, 2, 3>(batch, rec, out, q),
            3 => return bspline_positions::<R, 3, 4>(batch, rec, out, q),
            4 => return bspline_positions::<R, 4, 5>(batch, rec, out, q),
            5 => return bspline_positions::<R, 5, 6>(batch, rec, out, q),
            6 => return bspline_positions::<R, 6, 7>(batch, rec, out, q),
            7 => return bspline_positions::<R, 7, 8>(batch, rec, out, q),
            _ => {}
        }
    }
    kernels::run_record(batch, family, degree, rec, flags, out);
}

/// The first sample after `i` whose parameter is at least `e` (`n` if none), given that
/// sample `i`'s is below it and parameters grow with the index: a galloping search, so a
/// piece of k samples costs about `2 log2 k` parameters, one where it has one.
#[inline(always)]
fn first_sample_from<R: Real>(param: &impl Fn(u32) -> R, e: R, i: u32, n: u32) -> u32 {
    // Invariant: param(lo) < e, and param(hi) >= e or hi = n.
    let (mut lo, mut hi) = (i, n);
    let mut step = 1u32;
    while step < hi - lo {
        if param(lo + step) >= e {
            hi = lo + step;
            break;
        }
        lo += step;
        step = step.saturating_mul(2);
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if param(mid) < e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// The parameters of samples `start .. start + L` of a curve of `n` samples on `[a, b]`:
/// those of [`uniform_param`], from the fractions `fractions[i] = fl(i / (n − 1))` where
/// there is a table (the same bits), without its branch for the last sample (the callers
/// put that one at `b`).
#[inline(always)]
fn sample_params<R: Real, const L: usize>(
    a: R,
    b: R,
    start: u32,
    n: u32,
    fractions: Option<&[R]>,
) -> [R; L] {
    // Loops, not `array::from_fn`: called from the tasks compiled for a vector unit, a
    // closure the compiler leaves out of line runs without that unit's instructions.
    let mut t = [a; L];
    match fractions {
        Some(q) => {
            for (l, t) in t.iter_mut().enumerate() {
                *t = a + (b - a) * q[start as usize + l];
            }
        }
        None => {
            let last = R::from_u32(n - 1);
            for (l, t) in t.iter_mut().enumerate() {
                *t = a + (b - a) * (R::from_u32(start + l as u32) / last);
            }
        }
    }
    t
}

/// de Boor ratios of one span for degree ≤ [`MAX_UNROLLED_DEGREE`]: `P(P+1)/2`.
const MAX_RATIOS: usize = 28;

/// Positions of a (rational) B-spline of degree `P` (`N = P + 1` points per span): the
/// arithmetic of [`kernels::bspline::bspline_sample`] and the span search of the kernel's per-curve
/// loop, with the span's points, knots and ratio denominators loaded once per span and
/// every ratio of a sample divided at once (they depend on t and the knots only). A
/// polynomial span's weight stays exactly 1 (every ratio is in [0, 1]: fl(t − t_i) ≤
/// fl(t_j − t_i) for t ≤ t_j, and rounding is monotone), so it is not divided by.
#[inline(always)]
fn bspline_positions<R: Real, const P: usize, const N: usize>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    out: &mut OutputView<'_, R>,
    fractions: Option<&[R]>,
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
    let mut l = degree;
    let mut loaded = u32::MAX;
    let mut points = [[zero; 4]; N];
    let mut low = [zero; MAX_RATIOS];
    let mut span = [one; MAX_RATIOS];
    let mut polynomial = true;
    let first = (rec.first_vertex - out.base) as usize;
    let slots = &mut out.positions[first..first + n as usize];
    for (i, slot) in (0u32..).zip(slots.iter_mut()) {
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

/// Vertices evaluated together by the Bézier path: four, a 64-byte cache line of f32
/// vertices.
pub const BLOCK_VERTICES: usize = 4;
// The register paths store blocks four vertices (one 512-bit register of f32) at a time.
const _: () = assert!(BLOCK_VERTICES.is_multiple_of(4));
/// Values of a block.
const BLOCK_VALUES: usize = 4 * BLOCK_VERTICES;
/// The values of a block, laid out as they are stored: `(x, y, z, w)` of each vertex side
/// by side. Every step is the same operation on all of them, which the compiler turns into
/// the widest vector instructions the CPU has (one 512-bit register for f32 under
/// AVX-512, two 256-bit ones under AVX2), and the block is stored as it is, with no
/// transposition.
type Values<R> = [R; BLOCK_VALUES];

/// Positions of a piecewise (rational) Bézier curve of degree `N − 1`: the arithmetic of
/// [`kernels::bezier::bezier_sample`] with the piece's data loaded once per piece. A
/// piece's samples go in wide blocks of [`WIDE_VERTICES`] where the vector unit has them
/// ([`store_wide`]), then in blocks of [`BLOCK_VERTICES`] (see [`Values`]), then one by
/// one.
///
/// Polynomial pieces (every weight exactly 1) are not projected: de Casteljau keeps the
/// weight at exactly 1 (`(1 − s) + s` rounds to 1 for every s in [0, 1], in f32 and f64),
/// so the projection divides by 1 and dropping it changes no bit.
#[inline(always)]
fn bezier_positions<R: Real, const N: usize, const UNIT: u8>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    out: &mut OutputView<'_, R>,
    stream: bool,
    count: usize,
    fractions: &mut Fractions<R>,
) {
    let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (knot(0), knot(rec.span_count));
    let mut index = 0;
    let mut piece = Piece::<R, N>::empty(count);
    piece.reload(batch, rec, 0);
    let first = (rec.first_vertex - out.base) as usize;
    let slots = &mut out.positions[first..first + rec.samples as usize];
    let n = rec.samples;
    let block = BLOCK_VERTICES as u32;
    let table = fractions.of(n);
    // uniform_param, with the table's fraction where there is one (the same bits).
    let param = |i: u32| match table {
        Some(q) if i + 1 < n => a + (b - a) * q[i as usize],
        _ => uniform_param(a, b, i, n),
    };
    let mut i = 0u32;
    while i < n {
        let t = param(i);
        if piece.end.is_some_and(|e| t >= e) {
            // The kernels' bounded search: a curve of many pieces sampled sparsely costs
            // a logarithm of its pieces per sample, not a walk over them.
            index = kernels::bindings::gallop(&knot, t, index + 1, rec.span_count - 1);
            piece.reload(batch, rec, index);
        }
        // Samples i..stop are this piece's (parameters grow with the index).
        let stop = match piece.end {
            None => n,
            Some(e) => first_sample_from(&param, e, i, n),
        };
        // Whole blocks, with no test in between: wide ones first where the unit has them.
        if wide_blocks::<UNIT>() {
            while stop - i >= WIDE_VERTICES as u32 {
                store_wide::<R, N, UNIT>(slots, &piece, i, a, b, n, table, stream);
                i += WIDE_VERTICES as u32;
            }
        }
        while stop - i >= block {
            store_narrow::<R, N, UNIT>(slots, &piece, i, a, b, n, table, stream);
            i += block;
        }
        if i == stop {
            continue;
        }
        // The curve's tail block starts early (evaluating a few samples twice, to the same
        // bits) when those samples are in this piece too; else the rest one by one.
        if stop == n && n >= block && param(n - block) >= piece.t0 {
            store_narrow::<R, N, UNIT>(slots, &piece, n - block, a, b, n, table, stream);
            i = n;
            continue;
        }
        while i < stop {
            slots[i as usize] = piece.eval(param(i));
            i += 1;
        }
    }
}

/// Evaluates and stores samples `start..start + BLOCK_VERTICES` of a curve, all in `piece`,
/// into `slots` (the curve's vertices); the block that ends the curve has its last sample
/// exactly at the domain's end (uniform_param's branch). A function, not a closure, so
/// that it is inlined into the task compiled for the host's vector unit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn store_narrow<R: Real, const N: usize, const UNIT: u8>(
    slots: &mut [V4<R>],
    piece: &Piece<R, N>,
    start: u32,
    a: R,
    b: R,
    n: u32,
    table: Option<&[R]>,
    stream: bool,
) {
    let end = start + BLOCK_VERTICES as u32;
    let dst: &mut [V4<R>; BLOCK_VERTICES] = (&mut slots[start as usize..end as usize])
        .try_into()
        .expect("a block of BLOCK_VERTICES slots");
    let (mut values, mut ts) = bezier_block(piece, a, b, start, n, table);
    if end == n {
        let p = piece.eval(b);
        let last = BLOCK_VERTICES - 1;
        values[4 * last..4 * last + 3].copy_from_slice(&p[..3]);
        ts[last] = b;
    }
    store_block::<R, UNIT>(dst, &values, &ts, stream);
}

/// Vertices of a wide block: one 512-bit register per coordinate in f32.
pub const WIDE_VERTICES: usize = 16;

/// Whether [`store_wide`] runs: under AVX-512 or AVX2 (f32 blocks are transposed into
/// vertices in their registers, [`store_wide_f32`]; f64 ones as the compiler finds).
#[inline(always)]
const fn wide_blocks<const UNIT: u8>() -> bool {
    UNIT != VectorUnit::BASELINE
}

/// [`store_narrow`] for [`WIDE_VERTICES`] samples, coordinate by coordinate: each de
/// Casteljau step is one vector operation per coordinate over the block's samples, with
/// no lane spent on a polynomial piece's weight, and the coordinates are transposed into
/// vertices in registers as they are stored. Only where [`wide_blocks`] says so.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn store_wide<R: Real, const N: usize, const UNIT: u8>(
    slots: &mut [V4<R>],
    piece: &Piece<R, N>,
    start: u32,
    a: R,
    b: R,
    n: u32,
    table: Option<&[R]>,
    stream: bool,
) {
    use std::array::from_fn;
    type Lanes<R> = [R; WIDE_VERTICES];
    let one = R::from_f64(1.0);
    let zero = R::from_f64(0.0);
    let end = start + WIDE_VERTICES as u32;
    let mut t: Lanes<R> = sample_params(a, b, start, n, table);
    let s = piece.local_params(&t);
    let one_minus: Lanes<R> = from_fn(|l| one - s[l]);
    let coords = if piece.polynomial { 3 } else { 4 };
    let mut h = [[zero; WIDE_VERTICES]; 4];
    for (c, coord) in h.iter_mut().enumerate().take(coords) {
        let mut p: [Lanes<R>; N] = from_fn(|k| [piece.points[k][c]; WIDE_VERTICES]);
        for level in (1..piece.len()).rev() {
            for k in 0..level {
                p[k] = from_fn(|l| p[k][l] * one_minus[l] + p[k + 1][l] * s[l]);
            }
        }
        *coord = p[0];
    }
    let [mut x, mut y, mut z, w] = h;
    if !piece.polynomial {
        x = from_fn(|l| x[l] / w[l]);
        y = from_fn(|l| y[l] / w[l]);
        z = from_fn(|l| z[l] / w[l]);
    }
    if end == n {
        // The last sample is exactly at the domain's end (uniform_param's branch).
        let p = piece.eval(b);
        let last = WIDE_VERTICES - 1;
        (x[last], y[last], z[last], t[last]) = (p[0], p[1], p[2], b);
    }
    let dst: &mut [V4<R>; WIDE_VERTICES] = (&mut slots[start as usize..end as usize])
        .try_into()
        .expect("a block of WIDE_VERTICES slots");
    #[cfg(target_arch = "x86_64")]
    if std::mem::size_of::<R>() == 4 {
        // f32 is the one 4-byte Real: the casts reinterpret the same floats.
        store_wide_f32::<UNIT>(
            bytemuck::cast_mut(dst),
            [
                bytemuck::cast_ref(&x),
                bytemuck::cast_ref(&y),
                bytemuck::cast_ref(&z),
                bytemuck::cast_ref(&t),
            ],
            stream,
        );
        return;
    }
    store_vertices(dst, &from_fn(|l| [x[l], y[l], z[l], t[l]]), stream);
}

/// Stores a wide block given as its `x`, `y`, `z` and `t` lanes, transposed into `(x, y, z,
/// t)` vertices in AVX-512 or AVX2 registers; `stream` as in [`store_block`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn store_wide_f32<const UNIT: u8>(
    dst: &mut [[f32; 4]; WIDE_VERTICES],
    [x, y, z, t]: [&[f32; WIDE_VERTICES]; 4],
    stream: bool,
) {
    use std::arch::x86_64::*;
    let d = dst.as_mut_ptr().cast::<f32>();
    if UNIT == VectorUnit::AVX512 {
        // SAFETY: UNIT is AVX512 only in `run_task_avx512`'s instantiation, which runs
        // only on CPUs with AVX-512F (`run_batch_into_with` asserts it). Loads read the
        // four 16-float arrays; stores write the 256 bytes of `dst`, as `store_block_f32`
        // does (64-byte form where aligned, 16-byte forms where `stream` allows).
        unsafe {
            let (x, y, z, t) = (
                _mm512_loadu_ps(x.as_ptr()),
                _mm512_loadu_ps(y.as_ptr()),
                _mm512_loadu_ps(z.as_ptr()),
                _mm512_loadu_ps(t.as_ptr()),
            );
            // Within each 128-bit lane j: v_k holds vertex 4j + k.
            let (xy0, xy1) = (_mm512_unpacklo_ps(x, y), _mm512_unpackhi_ps(x, y));
            let (zt0, zt1) = (_mm512_unpacklo_ps(z, t), _mm512_unpackhi_ps(z, t));
            let pd = _mm512_castps_pd;
            let ps = _mm512_castpd_ps;
            let v0 = ps(_mm512_unpacklo_pd(pd(xy0), pd(zt0)));
            let v1 = ps(_mm512_unpackhi_pd(pd(xy0), pd(zt0)));
            let v2 = ps(_mm512_unpacklo_pd(pd(xy1), pd(zt1)));
            let v3 = ps(_mm512_unpackhi_pd(pd(xy1), pd(zt1)));
            // Regroup 128-bit lanes so that register r holds vertices 4r .. 4r + 3.
            let a0 = _mm512_shuffle_f32x4::<0b01_00_01_00>(v0, v1);
            let a1 = _mm512_shuffle_f32x4::<0b11_10_11_10>(v0, v1);
            let a2 = _mm512_shuffle_f32x4::<0b01_00_01_00>(v2, v3);
            let a3 = _mm512_shuffle_f32x4::<0b11_10_11_10>(v2, v3);
            let rows = [
                _mm512_shuffle_f32x4::<0b10_00_10_00>(a0, a2),
                _mm512_shuffle_f32x4::<0b11_01_11_01>(a0, a2),
                _mm512_shuffle_f32x4::<0b10_00_10_00>(a1, a3),
                _mm512_shuffle_f32x4::<0b11_01_11_01>(a1, a3),
            ];
            for (r, v) in rows.into_iter().enumerate() {
                let p = d.add(16 * r);
                put_512(p, v, stream);
            }
        }
        return;
    }
    assert!(
        UNIT == VectorUnit::AVX2,
        "wide f32 blocks need AVX2 or AVX-512"
    );
    // SAFETY: UNIT is AVX2 (asserted), set only in `run_task_avx2`'s instantiation, which
    // runs only on CPUs with AVX2 (asserted as above). Loads read the arrays 8 floats at a
    // time; stores write `dst` 32 bytes at a time through `put_256`.
    unsafe {
        for half in 0..2 {
            let (x, y, z, t) = (
                _mm256_loadu_ps(x.as_ptr().add(8 * half)),
                _mm256_loadu_ps(y.as_ptr().add(8 * half)),
                _mm256_loadu_ps(z.as_ptr().add(8 * half)),
                _mm256_loadu_ps(t.as_ptr().add(8 * half)),
            );
            let (xy0, xy1) = (_mm256_unpacklo_ps(x, y), _mm256_unpackhi_ps(x, y));
            let (zt0, zt1) = (_mm256_unpacklo_ps(z, t), _mm256_unpackhi_ps(z, t));
            let pd = _mm256_castps_pd;
            let ps = _mm256_castpd_ps;
            // Within each 128-bit lane j: v_k holds vertex 4j + k of this half.
            let v = [
                ps(_mm256_unpacklo_pd(pd(xy0), pd(zt0))),
                ps(_mm256_unpackhi_pd(pd(xy0), pd(zt0))),
                ps(_mm256_unpacklo_pd(pd(xy1), pd(zt1))),
                ps(_mm256_unpackhi_pd(pd(xy1), pd(zt1))),
            ];
            let rows = [
                _mm256_permute2f128_ps::<0x20>(v[0], v[1]),
                _mm256_permute2f128_ps::<0x20>(v[2], v[3]),
                _mm256_permute2f128_ps::<0x31>(v[0], v[1]),
                _mm256_permute2f128_ps::<0x31>(v[2], v[3]),
            ];
            for (r, v) in rows.into_iter().enumerate() {
                let p = d.add(32 * half + 8 * r);
                put_256(p, v, stream);
            }
        }
    }
}

/// A Bézier piece's control points and parameter range.
struct Piece<R, const N: usize> {
    /// The first `count` entries are the control points.
    points: [V4<R>; N],
    count: usize,
    t0: R,
    h: R,
    /// The next piece's first parameter (none for the last piece).
    end: Option<R>,
    polynomial: bool,
}

impl<R: Real, const N: usize> Piece<R, N> {
    /// A piece of `count` control points, to be [`Piece::reload`]ed where it lives (a
    /// piece loaded and returned by value was copied through the stack, see `reload`).
    #[inline(always)]
    fn empty(count: usize) -> Self {
        let zero = R::from_f64(0.0);
        Piece {
            points: [[zero; 4]; N],
            count,
            t0: zero,
            h: zero,
            end: None,
            polynomial: true,
        }
    }

    /// Makes this piece `piece` of the record, in place: a piece returned by value was
    /// copied through the stack in parts and stalled the wide loads that read it back.
    #[inline(always)]
    fn reload(&mut self, batch: &PackedBatch<R>, rec: &CurveRecord, piece: u32) {
        let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
        let count = self.count;
        let first = (rec.first_control + piece * count as u32) as usize;
        let source = &batch.controls[first..first + count];
        for (point, s) in self.points.iter_mut().zip(source) {
            *point = *s;
        }
        self.polynomial = source.iter().all(|p| p[3] == R::from_f64(1.0));
        self.t0 = knot(piece);
        self.h = knot(piece + 1) - self.t0;
        self.end = if piece + 1 < rec.span_count {
            Some(knot(piece + 1))
        } else {
            None
        };
    }

    /// The piece's local parameters `(t − t0) / h` of the global ones `t`; on [0, 1] they
    /// are t itself ((t − 0)/1 is exact).
    #[inline(always)]
    fn local_params<const L: usize>(&self, t: &[R; L]) -> [R; L] {
        let mut s = *t;
        if !(self.t0 == R::from_f64(0.0) && self.h == R::from_f64(1.0)) {
            // A loop for the reason given in `sample_params`.
            for s in &mut s {
                *s = (*s - self.t0) / self.h;
            }
        }
        s
    }

    /// Control points: `N` itself in the unrolled instantiations, so that their loops have
    /// constant bounds.
    #[inline(always)]
    fn len(&self) -> usize {
        if N <= MAX_UNROLLED_DEGREE as usize + 1 {
            N
        } else {
            self.count
        }
    }

    /// The projected point at global parameter `t`, with `t` as the fourth coordinate.
    #[inline(always)]
    fn eval(&self, t: R) -> V4<R> {
        let s = (t - self.t0) / self.h;
        let one_minus = R::from_f64(1.0) - s;
        let mut p = self.points;
        for level in (1..self.len()).rev() {
            for k in 0..level {
                p[k] = std::array::from_fn(|c| p[k][c] * one_minus + p[k + 1][c] * s);
            }
        }
        if self.polynomial {
            // w is exactly 1 (see bezier_positions): dividing by it changes no bit.
            return [p[0][0], p[0][1], p[0][2], t];
        }
        let w = p[0][3];
        [p[0][0] / w, p[0][1] / w, p[0][2] / w, t]
    }
}

/// Samples `i .. i + BLOCK_VERTICES` of a curve of `n` samples on `[a, b]`, all in
/// `piece`, as [`Values`], projected (the fourth value of each vertex is left undefined),
/// and their parameters ([`sample_params`]: the caller redoes the last sample).
#[inline(always)]
fn bezier_block<R: Real, const N: usize>(
    piece: &Piece<R, N>,
    a: R,
    b: R,
    i: u32,
    n: u32,
    fractions: Option<&[R]>,
) -> (Values<R>, [R; BLOCK_VERTICES]) {
    use std::array::from_fn;
    let one = R::from_f64(1.0);
    let t: [R; BLOCK_VERTICES] = sample_params(a, b, i, n, fractions);
    let s = piece.local_params(&t);
    // Each vertex's parameter in all four of its values.
    let s: Values<R> = from_fn(|k| s[k / 4]);
    let one_minus: Values<R> = from_fn(|k| one - s[k]);
    let mut p: [Values<R>; N] = from_fn(|j| from_fn(|k| piece.points[j][k % 4]));
    for level in (1..piece.len()).rev() {
        for j in 0..level {
            p[j] = from_fn(|k| p[j][k] * one_minus[k] + p[j + 1][k] * s[k]);
        }
    }
    let h = p[0];
    if piece.polynomial {
        (h, t)
    } else {
        (from_fn(|k| h[k] / h[k | 3]), t)
    }
}

/// Writes a block of vertices: `(x, y, z)` from `values`, `t` as the fourth coordinate;
/// with `stream`, by non-temporal stores (they skip reading the destination's cache lines
/// first, which halves the memory traffic of outputs far larger than the caches). f32
/// blocks under AVX2 and AVX-512 are put together in vector registers (see
/// [`store_block_f32`]): written value by value, the compiler stores each `t` on its own.
#[inline(always)]
fn store_block<R: Real, const UNIT: u8>(
    dst: &mut [V4<R>; BLOCK_VERTICES],
    values: &Values<R>,
    t: &[R; BLOCK_VERTICES],
    stream: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if std::mem::size_of::<R>() == 4 && UNIT != VectorUnit::BASELINE {
        // f32 is the one 4-byte Real: the casts reinterpret the same floats.
        store_block_f32::<UNIT>(
            bytemuck::cast_mut(dst),
            bytemuck::cast_ref(values),
            bytemuck::cast_ref(t),
            stream,
        );
        return;
    }
    let vertices: [V4<R>; BLOCK_VERTICES] = std::array::from_fn(|v| {
        let p = &values[4 * v..4 * v + 3];
        [p[0], p[1], p[2], t[v]]
    });
    store_vertices(dst, &vertices, stream);
}

/// Copies vertices put together elsewhere into `dst`; with `stream`, by non-temporal
/// stores (see [`store_block`]).
#[inline(always)]
fn store_vertices<R: Real, const V: usize>(
    dst: &mut [V4<R>; V],
    vertices: &[V4<R>; V],
    stream: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if stream {
        use std::arch::x86_64::{_mm_loadu_ps, _mm_stream_ps};
        let floats = std::mem::size_of::<[V4<R>; V]>() / 4;
        let d = dst.as_mut_ptr().cast::<f32>();
        let v = vertices.as_ptr().cast::<f32>();
        for k in (0..floats).step_by(4) {
            // SAFETY: `stream` is set only for 16-byte aligned output arrays, and every
            // vertex is 16 (f32) or 32 (f64) bytes, so `d + k` is 16-byte aligned; `k + 4 ≤
            // floats` keeps both pointers inside `dst` and `vertices` (the same size); SSE
            // is part of x86-64. The bits are moved, not interpreted, so f64 vertices are
            // copied exactly.
            unsafe { _mm_stream_ps(d.add(k), _mm_loadu_ps(v.add(k))) };
        }
        return;
    }
    *dst = *vertices;
}

/// [`store_block`] of f32 vertices in AVX-512 or AVX2 registers: the values with each
/// vertex's `t` blended in as its fourth lane, stored whole.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn store_block_f32<const UNIT: u8>(
    dst: &mut [[f32; 4]; BLOCK_VERTICES],
    values: &[f32; BLOCK_VALUES],
    t: &[f32; BLOCK_VERTICES],
    stream: bool,
) {
    use std::arch::x86_64::*;
    let d = dst.as_mut_ptr().cast::<f32>();
    if UNIT == VectorUnit::AVX512 {
        // SAFETY: UNIT is AVX512 only in `run_task_avx512`'s instantiation, which runs
        // only on CPUs with AVX-512F (`run_batch_into_with` asserts it). Loads read
        // inside `values` and `t`; stores write inside `dst` (64 bytes at a time), the
        // 64-byte form only where `d` is 64-byte aligned, the 16-byte form only where
        // `stream` (a 16-byte aligned output) says so.
        unsafe {
            for quarter in 0..BLOCK_VERTICES / 4 {
                let h = _mm512_loadu_ps(values.as_ptr().add(16 * quarter));
                let t = _mm512_castps128_ps512(_mm_loadu_ps(t.as_ptr().add(4 * quarter)));
                let spread = _mm512_set_epi32(3, 3, 3, 3, 2, 2, 2, 2, 1, 1, 1, 1, 0, 0, 0, 0);
                let v = _mm512_mask_blend_ps(0x8888, h, _mm512_permutexvar_ps(spread, t));
                let p = d.add(16 * quarter);
                put_512(p, v, stream);
            }
        }
        return;
    }
    assert!(
        UNIT == VectorUnit::AVX2,
        "f32 blocks in registers need AVX2 or AVX-512"
    );
    // SAFETY: UNIT is AVX2 (asserted), set only in `run_task_avx2`'s instantiation, which
    // runs only on CPUs with AVX2 (asserted as above). Loads and stores stay inside
    // `values`, `t` and `dst` (32 bytes at a time, through `put_256`).
    unsafe {
        for half in 0..BLOCK_VERTICES / 2 {
            let t = _mm256_castps128_ps256(_mm_loadu_ps(t.as_ptr().add(4 * (half / 2))));
            let h = _mm256_loadu_ps(values.as_ptr().add(8 * half));
            let (hi, lo) = (2 * (half % 2) as i32 + 1, 2 * (half % 2) as i32);
            let spread = _mm256_set_epi32(hi, hi, hi, hi, lo, lo, lo, lo);
            let v = _mm256_blend_ps::<0b1000_1000>(h, _mm256_permutevar8x32_ps(t, spread));
            let p = d.add(8 * half);
            put_256(p, v, stream);
        }
    }
}

/// Stores the sixteen floats of `v` at `p`: with `stream` by non-temporal stores, one of
/// 64 bytes where `p` is 64-byte aligned, else four of 16.
///
/// # Safety
/// The CPU has AVX-512F; `p` is valid for 64 bytes of writes and, with `stream`, 16-byte
/// aligned.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn put_512(p: *mut f32, v: std::arch::x86_64::__m512, stream: bool) {
    use std::arch::x86_64::*;
    // SAFETY: the caller's contract; each store stays inside the 64 bytes at `p`, and the
    // aligned forms are used only at addresses of their alignment.
    unsafe {
        if !stream {
            _mm512_storeu_ps(p, v);
        } else if (p as usize).is_multiple_of(64) {
            _mm512_stream_ps(p, v);
        } else {
            _mm_stream_ps(p, _mm512_castps512_ps128(v));
            _mm_stream_ps(p.add(4), _mm512_extractf32x4_ps::<1>(v));
            _mm_stream_ps(p.add(8), _mm512_extractf32x4_ps::<2>(v));
            _mm_stream_ps(p.add(12), _mm512_extractf32x4_ps::<3>(v));
        }
    }
}

/// [`put_512`] for the eight floats of a 256-bit register.
///
/// # Safety
/// The CPU has AVX2; `p` is valid for 32 bytes of writes and, with `stream`, 16-byte
/// aligned.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn put_256(p: *mut f32, v: std::arch::x86_64::__m256, stream: bool) {
    use std::arch::x86_64::*;
    // SAFETY: as in `put_512`, for 32 bytes.
    unsafe {
        if !stream {
            _mm256_storeu_ps(p, v);
        } else if (p as usize).is_multiple_of(32) {
            _mm256_stream_ps(p, v);
        } else {
            _mm_stream_ps(p, _mm256_castps256_ps128(v));
            _mm_stream_ps(p.add(4), _mm256_extractf128_ps::<1>(v));
        }
    }
}

/// Outputs at least this large are written with non-temporal stores.
pub const STREAM_MIN_BYTES: usize = 16 << 20;

/// Adaptive tessellation of every curve to `tol` by the f64 reference walk, curves in
/// parallel; the result is the same as [`crate::adaptive::tessellate`]'s.
pub fn tessellate_adaptive(
    curves: &[Curve],
    tol: f64,
) -> Result<Vec<AdaptiveCurve>, AdaptiveError> {
    if !crate::adaptive::is_valid_tolerance(tol) {
        return Err(AdaptiveError::BadTolerance(tol));
    }
    tessellate_adaptive_per_curve(curves, &vec![tol; curves.len()])
}

/// [`tessellate_adaptive`] with one tolerance per curve (`tolerances[i]` for curve i).
pub fn tessellate_adaptive_per_curve(
    curves: &[Curve],
    tolerances: &[f64],
) -> Result<Vec<AdaptiveCurve>, AdaptiveError> {
    crate::adaptive::check_tolerance_count(curves, tolerances)?;
    curves
        .par_iter()
        .zip(tolerances)
        .enumerate()
        .map(|(i, (c, &tol))| crate::adaptive::tessellate_curve(c, i, tol))
        .collect()
}

/// Adaptive tessellation on the CPU by the f64 reference walk, as one [`Tessellation`]
/// (curves in input order, parameters and points, no derivatives): on one thread
/// ([`crate::adaptive::tessellate`]) or, with `every_core`, on every core (the same
/// vertices).
pub fn adaptive_tessellation(
    curves: &[Curve],
    tolerance: &Tolerance,
    every_core: bool,
) -> Result<Tessellation, AdaptiveError> {
    use crate::adaptive;
    let per_curve = match (tolerance, every_core) {
        (Tolerance::Uniform(t), true) => tessellate_adaptive(curves, *t),
        (Tolerance::Uniform(t), false) => adaptive::tessellate(curves, *t),
        (Tolerance::PerCurve(v), true) => tessellate_adaptive_per_curve(curves, v),
        (Tolerance::PerCurve(v), false) => adaptive::tessellate_per_curve(curves, v),
    }?;
    let mut out = Tessellation::default();
    for (c, a) in curves.iter().zip(per_curve) {
        out.dims.push(c.dim() as u8);
        out.first.push(out.params.len());
        out.count.push(a.params.len());
        out.params.extend(a.params);
        out.points.extend(a.points);
    }
    Ok(out)
}
