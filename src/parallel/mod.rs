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
use crate::counterparts::{self as kernels, OutputView, Outputs};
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

mod bezier;
use bezier::bezier_positions;
mod bspline;
pub use bezier::{BLOCK_VERTICES, WIDE_VERTICES};
use bspline::bspline_positions;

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
            1 => return bspline_positions::<R, 1, 2, UNIT>(batch, rec, out, q, stream),
            2 => return bspline_positions::<R, 2, 3, UNIT>(batch, rec, out, q, stream),
            3 => return bspline_positions::<R, 3, 4, UNIT>(batch, rec, out, q, stream),
            4 => return bspline_positions::<R, 4, 5, UNIT>(batch, rec, out, q, stream),
            5 => return bspline_positions::<R, 5, 6, UNIT>(batch, rec, out, q, stream),
            6 => return bspline_positions::<R, 6, 7, UNIT>(batch, rec, out, q, stream),
            7 => return bspline_positions::<R, 7, 8, UNIT>(batch, rec, out, q, stream),
            _ => {}
        }
    }
    kernels::run_record(batch, family, degree, rec, flags, out);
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
