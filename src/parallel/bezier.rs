//! The Bézier path of [`super`]: a piece's samples in wide blocks of [`WIDE_VERTICES`]
//! (coordinate by coordinate), then blocks of [`BLOCK_VERTICES`] (vertices as stored),
//! then one by one, and the register stores that write them.

use super::{Fractions, MAX_UNROLLED_DEGREE, V4, VectorUnit};
use crate::counterparts::{self as kernels, OutputView, uniform_param};
use crate::packing::batch::PackedBatch;
use crate::packing::interface::CurveRecord;
use crate::real::Real;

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
pub(super) fn sample_params<R: Real, const L: usize>(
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
pub(super) fn bezier_positions<R: Real, const N: usize, const UNIT: u8>(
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
pub(super) const fn wide_blocks<const UNIT: u8>() -> bool {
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
pub(super) fn store_vertices<R: Real, const V: usize>(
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
