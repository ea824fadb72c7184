//! The `cpu-parallel` backend: uniform tessellation on every core of the host (rayon), in
//! f32 or f64, from the same [`PackedBatch`] the GPU kernels read and into the same vertex
//! layout they write (`(x, y, z, t)` per vertex, derivatives in arrays of their own).
//!
//! It is the baseline a user would otherwise write, so it is made fast rather than
//! literal: whole curves go to tasks of about [`TASK_VERTICES`] vertices; positions of
//! (rational) Bézier pieces are evaluated with the piece held in locals across samples,
//! pieces [`LANES`] samples at a time (vector instructions; AVX2 where the CPU
//! has it), by a de Casteljau whose loops the compiler unrolls up to degree
//! [`MAX_UNROLLED_DEGREE`]; outputs of [`STREAM_MIN_BYTES`] and more are written with
//! non-temporal stores. Every value is computed with exactly the operations, in the same
//! order, of the kernels' CPU counterparts ([`crate::counterparts`]), so the output is
//! bit-identical to them (and so meets the GPU's documented error bound); B-splines and
//! derivatives run the counterparts themselves.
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
/// vertices and the derivative arrays `derivatives` asks for (see [`Outputs::zeroed`]).
///
/// # Panics
/// If `out` does not have those sizes (a caller's bug, not an input error).
pub fn run_batch_into<R: Real>(batch: &PackedBatch<R>, derivatives: u8, out: &mut Outputs<R>) {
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
    let avx2 = has_avx2();
    tasks.into_par_iter().for_each(|(curves, mut view)| {
        let records = &batch.record_of_curve[curves];
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (`has_avx2`), the one requirement of the function.
            unsafe { run_task_avx2(batch, records, flags, &mut view, stream) };
            return;
        }
        run_task(batch, records, flags, &mut view, stream);
    });
}

/// Whether the host has AVX2 (twice the lanes of the x86-64 baseline's SSE2).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The records of one task, in input order.
#[inline(always)]
fn run_task<R: Real>(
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
        run_record(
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

/// [`run_task`] compiled for AVX2. Only AVX2 (no FMA: Rust never fuses a multiply and an
/// add on its own), so the results are the same bits as [`run_task`]'s.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_task_avx2<R: Real>(
    batch: &PackedBatch<R>,
    records: &[u32],
    flags: u32,
    view: &mut OutputView<'_, R>,
    stream: bool,
) {
    run_task(batch, records, flags, view, stream);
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
fn run_record<R: Real>(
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
            1 => return bezier_positions::<R, 2>(batch, rec, out, stream, 2, fractions),
            2 => return bezier_positions::<R, 3>(batch, rec, out, stream, 3, fractions),
            3 => return bezier_positions::<R, 4>(batch, rec, out, stream, 4, fractions),
            4 => return bezier_positions::<R, 5>(batch, rec, out, stream, 5, fractions),
            5 => return bezier_positions::<R, 6>(batch, rec, out, stream, 6, fractions),
            6 => return bezier_positions::<R, 7>(batch, rec, out, stream, 7, fractions),
            7 => return bezier_positions::<R, 8>(batch, rec, out, stream, 8, fractions),
            // Loops bounded at run time over arrays of the largest size.
            d => {
                return bezier_positions::<R, { MAX_BEZIER_DEGREE + 1 }>(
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

/// Samples evaluated together by the polynomial path (in lanes the compiler vectorises).
pub const LANES: usize = 8;

/// Positions of a piecewise (rational) Bézier curve of degree `N − 1`: the arithmetic of
/// [`kernels::bezier::bezier_sample`] with the piece's data loaded once per piece.
///
/// Samples are evaluated [`LANES`] at a time, coordinates apart, which the compiler turns
/// into vector instructions. Polynomial pieces (every weight exactly 1) skip the weight:
/// de Casteljau keeps it at exactly 1 (`(1 − s) + s` rounds to 1 for every s in [0, 1],
/// in f32 and f64), so the projection divides by 1 and dropping both changes no bit.
#[inline(always)]
fn bezier_positions<R: Real, const N: usize>(
    batch: &PackedBatch<R>,
    rec: &CurveRecord,
    out: &mut OutputView<'_, R>,
    stream: bool,
    count: usize,
    fractions: &mut Fractions<R>,
) {
    let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (knot(0), knot(rec.span_count));
    let one = R::from_f64(1.0);
    let load = |piece: u32| -> Piece<R, N> {
        let first = (rec.first_control + piece * count as u32) as usize;
        let mut points = [[R::from_f64(0.0); 4]; N];
        points[..count].copy_from_slice(&batch.controls[first..first + count]);
        let t0 = knot(piece);
        Piece {
            polynomial: points[..count].iter().all(|p| p[3] == one),
            points,
            count,
            t0,
            h: knot(piece + 1) - t0,
            end: if piece + 1 < rec.span_count {
                Some(knot(piece + 1))
            } else {
                None
            },
        }
    };
    let mut index = 0;
    let mut piece = load(0);
    let first = (rec.first_vertex - out.base) as usize;
    let slots = &mut out.positions[first..first + rec.samples as usize];
    let n = rec.samples;
    let lanes = LANES as u32;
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
            piece = load(index);
        }
        // The vector path takes a whole block in this piece; a curve's tail block starts
        // early (evaluating a few samples twice, to the same bits) when those samples are
        // in this piece too.
        let start = if i + lanes > n && n >= lanes && uniform_param(a, b, n - lanes, n) >= piece.t0
        {
            n - lanes
        } else {
            i
        };
        let end = start + lanes;
        if end <= n
            && piece
                .end
                .is_none_or(|e| uniform_param(a, b, end - 1, n) < e)
        {
            let block: &mut [V4<R>; LANES] = (&mut slots[start as usize..end as usize])
                .try_into()
                .expect("a block of LANES slots");
            let q = table.map(|q| &q[start as usize..end as usize]);
            let (mut xyz, mut ts) = bezier_block(&piece, a, b, start, n, q);
            if end == n {
                // The last sample is exactly at the domain's end (uniform_param's branch).
                let p = piece.eval(b);
                for (coord, v) in xyz.iter_mut().zip(p) {
                    coord[LANES - 1] = v;
                }
                ts[LANES - 1] = b;
            }
            store_interleaved(block, &xyz, &ts, stream);
            i = end;
            continue;
        }
        slots[i as usize] = piece.eval(t);
        i += 1;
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
        let w = p[0][3];
        [p[0][0] / w, p[0][1] / w, p[0][2] / w, t]
    }
}

/// Samples `i .. i + LANES` of a piece, coordinate by coordinate, projected, with the
/// parameters of [`uniform_param`] (from `fractions[l] = fl((i + l) / (n − 1))` where
/// given) without its branch for the last sample (the caller redoes that one).
#[inline(always)]
fn bezier_block<R: Real, const N: usize>(
    piece: &Piece<R, N>,
    a: R,
    b: R,
    i: u32,
    n: u32,
    fractions: Option<&[R]>,
) -> ([[R; LANES]; 3], [R; LANES]) {
    let one = R::from_f64(1.0);
    let zero = R::from_f64(0.0);
    let t: [R; LANES] = match fractions {
        Some(q) => std::array::from_fn(|l| a + (b - a) * q[l]),
        None => {
            let last = R::from_u32(n - 1);
            std::array::from_fn(|l| a + (b - a) * (R::from_u32(i + l as u32) / last))
        }
    };
    // On [0, 1] the local parameter is t itself: (t − 0)/1 is exact.
    let s: [R; LANES] = if piece.t0 == zero && piece.h == one {
        t
    } else {
        std::array::from_fn(|l| (t[l] - piece.t0) / piece.h)
    };
    let one_minus: [R; LANES] = std::array::from_fn(|l| one - s[l]);
    // Homogeneous coordinates; a polynomial piece's weight stays exactly 1 (see
    // bezier_positions) and is left out.
    let coords = if piece.polynomial { 3 } else { 4 };
    let mut h = [[zero; LANES]; 4];
    for (c, coord) in h.iter_mut().enumerate().take(coords) {
        let mut p: [[R; LANES]; N] = std::array::from_fn(|k| [piece.points[k][c]; LANES]);
        for level in (1..piece.len()).rev() {
            for k in 0..level {
                for l in 0..LANES {
                    p[k][l] = p[k][l] * one_minus[l] + p[k + 1][l] * s[l];
                }
            }
        }
        *coord = p[0];
    }
    let [x, y, z, w] = h;
    let mut xyz = [x, y, z];
    if !piece.polynomial {
        for coord in &mut xyz {
            for l in 0..LANES {
                coord[l] = coord[l] / w[l];
            }
        }
    }
    (xyz, t)
}

/// Writes a block given coordinate by coordinate as `(x, y, z, t)` vertices (see
/// [`store_block`] for `stream`). f32 on x86-64 transposes in SSE registers (built from
/// the lanes element by element, the compiler goes through the stack and stalls on it).
#[inline(always)]
fn store_interleaved<R: Real>(
    dst: &mut [V4<R>; LANES],
    xyz: &[[R; LANES]; 3],
    t: &[R; LANES],
    stream: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if std::mem::size_of::<R>() == 4 {
        // f32 is the one 4-byte Real: the casts reinterpret the same floats.
        store_interleaved_f32(
            bytemuck::cast_mut(dst),
            bytemuck::cast_ref(xyz),
            bytemuck::cast_ref(t),
            stream,
        );
        return;
    }
    let values = std::array::from_fn(|l| [xyz[0][l], xyz[1][l], xyz[2][l], t[l]]);
    store_block(dst, &values, stream);
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn store_interleaved_f32(
    dst: &mut [[f32; 4]; LANES],
    xyz: &[[f32; LANES]; 3],
    t: &[f32; LANES],
    stream: bool,
) {
    use std::arch::x86_64::*;
    for h in 0..LANES / 4 {
        // SAFETY: SSE is part of x86-64. Each load reads 4 floats at 4h of a LANES-long
        // array (4h + 4 ≤ LANES); each store writes one 16-byte vertex of `dst`, and
        // `stream` (an aligned store) is set only for 16-byte aligned outputs.
        unsafe {
            let x = _mm_loadu_ps(xyz[0].as_ptr().add(4 * h));
            let y = _mm_loadu_ps(xyz[1].as_ptr().add(4 * h));
            let z = _mm_loadu_ps(xyz[2].as_ptr().add(4 * h));
            let w = _mm_loadu_ps(t.as_ptr().add(4 * h));
            let (xy_lo, xy_hi) = (_mm_unpacklo_ps(x, y), _mm_unpackhi_ps(x, y));
            let (zw_lo, zw_hi) = (_mm_unpacklo_ps(z, w), _mm_unpackhi_ps(z, w));
            let vertices = [
                _mm_movelh_ps(xy_lo, zw_lo),
                _mm_movehl_ps(zw_lo, xy_lo),
                _mm_movelh_ps(xy_hi, zw_hi),
                _mm_movehl_ps(zw_hi, xy_hi),
            ];
            for (k, v) in vertices.into_iter().enumerate() {
                let p = dst[4 * h + k].as_mut_ptr();
                if stream {
                    _mm_stream_ps(p, v);
                } else {
                    _mm_storeu_ps(p, v);
                }
            }
        }
    }
}

/// Writes a block of vertices; with `stream`, by non-temporal stores (they skip reading
/// the destination's cache lines first, which halves the memory traffic of outputs far
/// larger than the caches).
#[inline(always)]
fn store_block<R: Real>(dst: &mut [V4<R>; LANES], values: &[V4<R>; LANES], stream: bool) {
    #[cfg(target_arch = "x86_64")]
    if stream {
        use std::arch::x86_64::{_mm_loadu_ps, _mm_stream_ps};
        let floats = std::mem::size_of::<[V4<R>; LANES]>() / 4;
        let d = dst.as_mut_ptr().cast::<f32>();
        let v = values.as_ptr().cast::<f32>();
        for k in (0..floats).step_by(4) {
            // SAFETY: `stream` is set only for 16-byte aligned output arrays, and every
            // vertex is 16 (f32) or 32 (f64) bytes, so `d + k` is 16-byte aligned; `k + 4 ≤
            // floats` keeps both pointers inside `dst` and `values`; SSE is part of x86-64.
            // The bits are moved, not interpreted, so f64 vertices are copied exactly.
            unsafe { _mm_stream_ps(d.add(k), _mm_loadu_ps(v.add(k))) };
        }
        return;
    }
    *dst = *values;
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
