//! Adaptive tessellation on the GPU: a counting pass per piece (PASS 0 of one of three
//! kernels, `WalkKernel`: `shaders/adaptive_cubic.comp` for polynomial cubics,
//! `shaders/adaptive_unrolled.comp` for every other piece of degree 1 to 3,
//! `shaders/adaptive.comp` for the rest) that walks the piece and stores the local
//! parameter of each vertex in the piece's room (sized by the host from the piece's uniform
//! count, the walk's most segments), a multi-level exclusive scan of the counts
//! (`shaders/scan.comp`), the total read back so the output is at least its exact size (no
//! fixed cap, nothing dropped), and an emitting pass (PASS 1) that evaluates exactly the
//! counted vertices at the stored parameters (walking again only a piece whose walk outgrew
//! its room) and writes one `VkDrawIndirectCommand` per curve; the draw count follows them
//! in the draws buffer (the layout `vkCmdDrawIndirectCount` reads). [`tessellate`] reads
//! the vertices, the draws and the count back. Every buffer is kept in the [`Tessellator`]
//! for the next call (`AdaptiveResources`). The algorithm and its bounds are in
//! [`crate::adaptive`], whose walk is also this kernel's CPU counterpart.

use super::batch::{MAX_BEZIER_DEGREE, PackError};
use super::error::{GpuError, GpuResult, vk_error};
use super::interface::CurveRecord;
use super::interface::DispatchParams;
use super::memory::GpuBuffer;
use super::pipelines::{Kernel, Specialization};
use super::real::Real;
use super::shaders::{self, Precision};
use super::tessellator::Tessellator;
use crate::Curve;
use crate::adaptive::{AdaptiveError, deviation_bound};
use crate::cpu::bezier;
use crate::tessellate::Tessellation;
use ash::vk;
use glam::DVec3;
use glam::DVec4;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The tolerance, for all curves or one per curve (model units).
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    /// The same for every curve.
    Uniform(f64),
    /// One per curve.
    PerCurve(Vec<f64>),
}

/// How to tessellate adaptively.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// Kernel precision (f32 default).
    pub precision: Precision,
    /// The tolerance.
    pub tolerance: Tolerance,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            precision: Precision::F32,
            tolerance: Tolerance::Uniform(1e-3),
        }
    }
}

/// `VkDrawIndirectCommand`, as the kernel writes it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DrawIndirect {
    /// Vertices of the curve.
    pub vertex_count: u32,
    /// 1.
    pub instance_count: u32,
    /// Its first vertex.
    pub first_vertex: u32,
    /// The curve index (usable as a per-curve colour index).
    pub first_instance: u32,
}

/// The barrier between the emitting pass's writes and a renderer's indirect draws of them
/// (`srcStageMask`, `srcAccessMask`, `dstStageMask`, `dstAccessMask`).
pub const INDIRECT_DRAW_BARRIER: (
    vk::PipelineStageFlags,
    vk::AccessFlags,
    vk::PipelineStageFlags,
    vk::AccessFlags,
) = (
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::COMPUTE_SHADER.as_raw() | vk::PipelineStageFlags::TRANSFER.as_raw(),
    ),
    // The draws are shader writes, the draw count a fill.
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_WRITE.as_raw() | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
    ),
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags::VERTEX_INPUT.as_raw(),
    ),
    vk::AccessFlags::from_raw(
        vk::AccessFlags::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags::VERTEX_ATTRIBUTE_READ.as_raw(),
    ),
);

/// Why a curve did not get its guarantee.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClampReason {
    /// A piece needed more than [`crate::adaptive::MAX_SEGMENTS_PER_PIECE`] segments.
    SegmentCap,
}

/// The result read back to the host.
#[derive(Clone, Debug)]
pub struct AdaptiveOutput {
    /// The vertices (parameters from the kernel's own t).
    pub tessellation: Tessellation,
    /// The indirect draws the GPU wrote, one per curve.
    pub draws: Vec<DrawIndirect>,
    /// The draw count the GPU wrote after the draws (byte `16·draws.len()` of the draws
    /// buffer: the layout `vkCmdDrawIndirectCount` reads).
    pub draw_count: u32,
    /// Curves whose tolerance is not guaranteed, and why.
    pub clamped: Vec<(usize, ClampReason)>,
    /// GPU seconds of the counting pass with the scan, and of the emitting pass (writing
    /// the vertices and draws into the device buffers, as the uniform kernels' time).
    pub kernel_seconds: Option<(f64, f64)>,
    /// GPU seconds of copying the vertices and draws to the host-visible buffer.
    pub readback_seconds: Option<f64>,
}

/// Consecutive values each invocation of `shaders/scan.comp` scans.
pub const SCAN_VALUES_PER_INVOCATION: u64 = 16;

/// Values one workgroup of `shaders/scan.comp` scans (its 64 invocations).
pub const SCAN_BLOCK: u64 = 64 * SCAN_VALUES_PER_INVOCATION;

/// Uniform segments a piece may need before it is split for the kernel: keeps a walk of
/// degree `n` (at most [`crate::adaptive::MAX_SHRINKS`] tries per step, each about
/// `n² + 7n + 6` loop iterations) well inside lavapipe's 65535 loop iterations per
/// invocation.
pub fn max_uniform_segments(n: usize) -> f64 {
    (40_000.0 / (8.0 * (n * n + 7 * n + 6) as f64))
        .floor()
        .max(1.0)
}

/// The batch as the adaptive kernel reads it.
struct AdaptiveBatch<R> {
    records: Vec<CurveRecord>,
    controls: Vec<[R; 4]>,
    knots: Vec<R>,
    tolerances: Vec<R>,
    /// (record, piece, first stored parameter, room for stored parameters) per work item,
    /// grouped by degree and kernel.
    pieces: Vec<[u32; 4]>,
    /// Stored parameters of all work items (the sum of their rooms).
    segment_ends: u64,
    /// (degree, kernel, first work item, work items).
    groups: Vec<(u32, WalkKernel, u32, u32)>,
    slots: u64,
    dims: Vec<u8>,
}

impl<R> AdaptiveBatch<R> {
    fn empty() -> Self {
        Self {
            records: Vec::new(),
            controls: Vec::new(),
            knots: Vec::new(),
            tolerances: Vec::new(),
            pieces: Vec::new(),
            segment_ends: 0,
            groups: Vec::new(),
            slots: 0,
            dims: Vec::new(),
        }
    }

    /// Empties the batch, keeping its vectors' capacity.
    fn clear(&mut self) {
        self.records.clear();
        self.controls.clear();
        self.knots.clear();
        self.tolerances.clear();
        self.pieces.clear();
        self.segment_ends = 0;
        self.groups.clear();
        self.slots = 0;
        self.dims.clear();
    }
}

/// How many parameters the counting pass may store for the emitting pass.
#[derive(Clone, Copy, Debug)]
struct Room {
    /// In all (the storage-buffer range, in values of the precision).
    budget: u64,
    /// Per piece, below what its walk may need (to exercise the emitting pass's second
    /// walk in tests).
    most: u32,
}

impl Room {
    const UNLIMITED: Room = Room {
        budget: u32::MAX as u64,
        most: u32::MAX,
    };
}

/// The room for the stored parameters of a piece whose uniform count (in the kernel's
/// precision, as the kernel computes it) is `uniform`: the walk takes at most `uniform`
/// steps of at least the uniform step, one more for the rounding of the local parameter,
/// and stores the end of all but its last segment. Pieces the host did not split below
/// [`max_uniform_segments`] (capped ones) get no more than that bound's room; a walk
/// outgrowing its room is walked again by the emitting pass.
fn piece_room(uniform: u32, degree: usize) -> u32 {
    uniform.min(max_uniform_segments(degree) as u32 + 1)
}

/// Which adaptive kernel walks a piece (one dispatch group each, in this order). All three
/// keep the piece in named variables (lavapipe made private arrays about 30× slower); the
/// general one is written for up to 32 points, so lavapipe takes a few seconds to create
/// its pipelines, against well under one for the other two.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum WalkKernel {
    /// `adaptive.comp`: any degree and weights (degree 0 and above 3).
    General = 0,
    /// `adaptive_unrolled.comp`: degree 1 to 3, any weights, the same walk written out for
    /// those degrees (all but polynomial cubics).
    Unrolled = 1,
    /// `adaptive_cubic.comp`: polynomial cubics, their bound in closed form.
    Cubic = 2,
}

impl WalkKernel {
    /// The kernel for a piece of `degree` with the homogeneous control points `controls`
    /// (in the kernel's precision), as the CPU walk decides between its two forms.
    fn of<R: Real>(degree: usize, controls: &[[R; 4]]) -> Self {
        match degree {
            3 if crate::adaptive::is_polynomial(controls) => Self::Cubic,
            1..=3 => Self::Unrolled,
            _ => Self::General,
        }
    }
}

/// How many [`WalkKernel`]s there are (`Cubic` is the last).
const WALK_KERNELS: usize = WalkKernel::Cubic as usize + 1;

/// The kernel modules of one precision, indexed by [`WalkKernel`].
type WalkModules = [&'static shaders::ShaderModuleInfo; WALK_KERNELS];

/// Consecutive curves packed by one parallel job of [`pack_adaptive`]: enough that each
/// job's vectors amortise their allocations, few enough that both cores get many jobs.
const PACK_CHUNK: usize = 1024;

/// Where one curve's data ends in its [`PackedChunk`]'s vectors (it begins where the
/// previous curve's ends).
#[derive(Clone, Copy, Debug)]
struct PackedCurve {
    degree: usize,
    controls_end: usize,
    knots_end: usize,
    pieces_end: usize,
}

/// Consecutive curves packed one after another: their pieces (split so that none needs
/// more than [`max_uniform_segments`]) in the kernel's precision, their boundaries, their
/// tolerances less the rounding margin, and per piece the kernel that walks it and the
/// room for its stored parameters.
#[derive(Debug)]
struct PackedChunk<R> {
    controls: Vec<[R; 4]>,
    knots: Vec<R>,
    tolerances: Vec<R>,
    /// (kernel, room) per piece.
    pieces: Vec<(WalkKernel, u32)>,
    curves: Vec<PackedCurve>,
}

impl<R> PackedChunk<R> {
    fn new() -> Self {
        Self {
            controls: Vec::new(),
            knots: Vec::new(),
            tolerances: Vec::new(),
            pieces: Vec::new(),
            curves: Vec::new(),
        }
    }

    /// The ranges of curve `local`'s controls, knots and pieces.
    fn ranges(&self, local: usize) -> [std::ops::Range<usize>; 3] {
        let ends = |c: &PackedCurve| [c.controls_end, c.knots_end, c.pieces_end];
        let end = ends(&self.curves[local]);
        let start = local
            .checked_sub(1)
            .map_or([0; 3], |prev| ends(&self.curves[prev]));
        std::array::from_fn(|k| start[k]..end[k])
    }
}

/// Converts, checks and splits curve `i` and appends it to `out` (the per-curve part of
/// [`pack_adaptive`]). On an error `out` holds part of the curve and is to be dropped.
fn pack_curve<R: Real>(
    i: usize,
    curve: &Curve,
    tol: f64,
    most: u32,
    out: &mut PackedChunk<R>,
) -> Result<(), GpuError> {
    // A (rational) Bézier curve is its own piece: no conversion, no allocation.
    let mut single = [DVec4::ZERO; MAX_BEZIER_DEGREE + 1];
    if let Some(q) = curve.single_bezier_piece(&mut single) {
        return pack_pieces(i, curve, &[0.0, 1.0], &[q], tol, most, out);
    }
    let pw = curve.to_bezier_pieces();
    pack_pieces(i, curve, &pw.breaks, &pw.pieces, tol, most, out)
}

/// [`pack_curve`] for curve `i` as Bézier `pieces` between `breaks`.
fn pack_pieces<R: Real>(
    i: usize,
    curve: &Curve,
    breaks: &[f64],
    pieces: &[impl AsRef<[DVec4]>],
    tol: f64,
    most: u32,
    out: &mut PackedChunk<R>,
) -> Result<(), GpuError> {
    let degree = pieces.first().map_or(1, |p| p.as_ref().len() - 1);
    if degree > MAX_BEZIER_DEGREE {
        return Err(GpuError::Pack(PackError::DegreeTooHigh {
            curve: i,
            kind: curve.kind(),
            degree,
            max: MAX_BEZIER_DEGREE,
        }));
    }
    if !crate::adaptive::is_valid_tolerance(tol) {
        return Err(GpuError::Adaptive(AdaptiveError::BadCurveTolerance {
            curve: i,
            tol,
        }));
    }
    super::batch::check_weights::<R>(i, curve)?;
    crate::adaptive::check_range::<R>(i, pieces, tol)?;
    // The weights scaled into range as for the uniform kernels (batch::weight_scale): the
    // curve, the bound and the margin do not change, no weight rounds to zero.
    let weight_factor = super::batch::weight_scale(
        pieces
            .iter()
            .flat_map(|q| q.as_ref().iter().map(|h| h.w))
            .fold(0.0f64, f64::max),
    );
    let margin = crate::adaptive::margin::<R>(pieces);
    if margin >= 0.5 * tol {
        return Err(GpuError::Adaptive(AdaptiveError::BelowPrecision {
            curve: i,
            tol,
            margin,
            precision: R::NAME,
        }));
    }
    let conv = |v: f64, what| -> Result<R, GpuError> {
        let r = R::from_f64(v);
        if r.is_finite() {
            Ok(r)
        } else {
            Err(GpuError::Pack(PackError::OutOfRange {
                curve: i,
                kind: curve.kind(),
                what,
                value: v,
                precision: R::NAME,
            }))
        }
    };
    let tolerance = R::from_f64(tol - margin);
    let limit = max_uniform_segments(degree);
    let first_knot = out.knots.len();
    out.knots.push(conv(breaks[0], "parameter")?);
    let mut push_piece = |q: &[DVec4], end: f64| -> Result<(), GpuError> {
        let first = out.controls.len();
        for h in q {
            let h = *h * weight_factor;
            out.controls.push([
                conv(h.x, "control point coordinate")?,
                conv(h.y, "control point coordinate")?,
                conv(h.z, "control point coordinate")?,
                conv(h.w, "weight")?,
            ]);
        }
        let controls = &out.controls[first..];
        // As walk_piece decides, in the kernel's precision.
        let kernel = WalkKernel::of(degree, controls);
        let (uniform, _) = crate::adaptive::uniform_segments(controls, tolerance);
        out.pieces
            .push((kernel, piece_room(uniform, degree).min(most)));
        out.knots.push(conv(end, "parameter")?);
        Ok(())
    };
    let mut corners = [[0.0f64; 4]; MAX_BEZIER_DEGREE + 1];
    for (q, w) in pieces.iter().zip(breaks.windows(2)) {
        let q = q.as_ref();
        for (c, h) in corners.iter_mut().zip(q) {
            *c = h.to_array();
        }
        let need = (deviation_bound(&corners[..q.len()], false) / (tol - margin))
            .sqrt()
            .ceil();
        let parts = if need > limit {
            (need / limit).ceil().min(1e6) as usize
        } else {
            1
        };
        if parts == 1 {
            push_piece(q, w[1])?;
            continue;
        }
        for k in 0..parts {
            let (s0, s1) = (k as f64 / parts as f64, (k + 1) as f64 / parts as f64);
            let end = if k + 1 == parts {
                w[1]
            } else {
                w[0] + (w[1] - w[0]) * s1
            };
            push_piece(&bezier::restrict(q, s0, s1), end)?;
        }
    }
    if let Some(k) = out.knots[first_knot..]
        .windows(2)
        .position(|w| w[0] >= w[1])
    {
        return Err(GpuError::Pack(PackError::CollapsedKnots {
            curve: i,
            kind: curve.kind(),
            what: "piece boundaries",
            index: k,
            precision: R::NAME,
        }));
    }
    out.tolerances.push(tolerance);
    out.curves.push(PackedCurve {
        degree,
        controls_end: out.controls.len(),
        knots_end: out.knots.len(),
        pieces_end: out.pieces.len(),
    });
    Ok(())
}

/// The curves from index `first` packed into one chunk; or the chunk's first error, and
/// whether it is a degree beyond the kernels' (the first of those when the chunk has one,
/// since that error comes before any other).
fn pack_chunk<R: Real>(
    first: usize,
    curves: &[Curve],
    tol_of: impl Fn(usize) -> f64,
    most: u32,
) -> Result<PackedChunk<R>, (bool, GpuError)> {
    let mut out = PackedChunk::new();
    let mut first_error = None;
    for (k, curve) in curves.iter().enumerate() {
        let i = first + k;
        if first_error.is_some() {
            // Only a degree error can still take precedence; the data is dropped.
            out = PackedChunk::new();
        }
        match pack_curve(i, curve, tol_of(i), most, &mut out) {
            Ok(()) => {}
            Err(e @ GpuError::Pack(PackError::DegreeTooHigh { .. })) => return Err((true, e)),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    match first_error {
        Some(e) => Err((false, e)),
        None => Ok(out),
    }
}

/// Converts every curve to Bézier pieces, subtracts the rounding margin from its tolerance,
/// and splits pieces (exactly, by de Casteljau) whose uniform count exceeds
/// [`max_uniform_segments`] (in parallel, [`PACK_CHUNK`] curves per job: [`pack_curve`]);
/// gives every piece its room for stored parameters ([`piece_room`]), consecutive in
/// work-item order, as long as `room.budget` lasts (the pieces beyond it get none and are
/// walked twice). Of several bad curves the first in curve order is named, a degree beyond
/// the kernels' before any other error. `reuse`, an earlier batch, lends its vectors.
fn pack_adaptive<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    room: Room,
    reuse: Option<AdaptiveBatch<R>>,
) -> Result<AdaptiveBatch<R>, GpuError> {
    use rayon::prelude::*;
    match tolerance {
        Tolerance::Uniform(t) if !crate::adaptive::is_valid_tolerance(*t) => {
            return Err(GpuError::Adaptive(AdaptiveError::BadTolerance(*t)));
        }
        Tolerance::PerCurve(v) => crate::adaptive::check_tolerance_count(curves, v)?,
        Tolerance::Uniform(_) => {}
    }
    let tol_of = |i: usize| match tolerance {
        Tolerance::Uniform(t) => *t,
        Tolerance::PerCurve(v) => v[i],
    };
    let mut chunks: Vec<Result<PackedChunk<R>, (bool, GpuError)>> = curves
        .par_chunks(PACK_CHUNK)
        .enumerate()
        .map(|(c, list)| pack_chunk(c * PACK_CHUNK, list, tol_of, room.most))
        .collect();
    let degree_error = chunks.iter().position(|r| matches!(r, Err((true, _))));
    if let Some(at) = degree_error.or_else(|| chunks.iter().position(Result::is_err)) {
        return Err(chunks
            .swap_remove(at)
            .expect_err("an error at this index")
            .1);
    }
    let chunks: Vec<PackedChunk<R>> = chunks
        .into_iter()
        .map(|r| r.unwrap_or_else(|_| unreachable!("errors are returned above")))
        .collect();

    let mut b = reuse.unwrap_or_else(AdaptiveBatch::empty);
    b.clear();
    b.records.reserve(curves.len());
    b.controls
        .reserve(chunks.iter().map(|c| c.controls.len()).sum());
    b.knots.reserve(chunks.iter().map(|c| c.knots.len()).sum());
    b.tolerances.reserve(curves.len());
    b.dims.extend(curves.iter().map(|c| c.dim() as u8));
    for c in &chunks {
        b.tolerances.extend_from_slice(&c.tolerances);
    }
    // Slots in input order; records (and their data) in degree order: (degree, chunk,
    // curve in the chunk, its first slot) per curve, sorted stably by degree.
    let mut slot = 0u64;
    let mut order = Vec::with_capacity(curves.len());
    for (c, chunk) in chunks.iter().enumerate() {
        for (local, p) in chunk.curves.iter().enumerate() {
            order.push((p.degree, c, local, slot));
            slot += chunk.ranges(local)[2].len() as u64;
        }
    }
    if slot > u32::MAX as u64 {
        return Err(GpuError::Adaptive(AdaptiveError::TooManyVertices {
            count: slot,
        }));
    }
    b.slots = slot;
    order.sort_by_key(|&(degree, ..)| degree);
    // Work items keyed by (degree, kernel), each group one dispatch.
    let mut items: Vec<((u32, WalkKernel), [u32; 4])> = Vec::with_capacity(slot as usize);
    b.pieces.reserve(slot as usize);
    for (rec_index, &(degree, c, local, first_slot)) in order.iter().enumerate() {
        let chunk = &chunks[c];
        let [controls, knots, pieces] = chunk.ranges(local);
        b.records.push(CurveRecord {
            first_control: b.controls.len() as u32,
            first_knot: b.knots.len() as u32,
            span_count: pieces.len() as u32,
            samples: 2,
            first_vertex: 0,
            sample_offset: first_slot as u32,
            flags: 0,
            curve: (c * PACK_CHUNK + local) as u32,
        });
        b.controls.extend_from_slice(&chunk.controls[controls]);
        b.knots.extend_from_slice(&chunk.knots[knots]);
        for (k, &(kernel, piece_room)) in chunk.pieces[pieces].iter().enumerate() {
            let key = (degree as u32, kernel);
            items.push((key, [rec_index as u32, k as u32, 0, piece_room]));
        }
    }
    items.sort_by_key(|&(key, _)| key);
    for (key, mut item) in items {
        if b.segment_ends + item[3] as u64 > room.budget {
            item[3] = 0;
        }
        item[2] = b.segment_ends as u32;
        b.segment_ends += item[3] as u64;
        if b.groups.last().is_none_or(|g| (g.0, g.1) != key) {
            b.groups.push((key.0, key.1, b.pieces.len() as u32, 0));
        }
        b.pieces.push(item);
        let g = b.groups.last_mut().expect("group pushed above");
        g.3 = b.pieces.len() as u32 - g.2;
    }
    if b.controls.len() as u64 > u32::MAX as u64 {
        return Err(GpuError::Pack(PackError::TooLarge {
            what: "control points",
            count: b.controls.len() as u64,
            max: u32::MAX as u64,
        }));
    }
    Ok(b)
}

/// The CPU counterpart of both passes: the vertices `(x, y, z, t)` the kernel writes for
/// `curves`, in the kernel's precision and output order, from the same packed batch and the
/// same walk ([`crate::adaptive::walk_piece`]); the GPU must match it exactly. As the
/// kernel does, the counting walk stores the local parameter of every vertex but the first
/// (at most the piece's room) and the emitting pass evaluates the vertices there, or walks
/// again when the walk outgrew the room.
pub fn emit_cpu<R: Real>(curves: &[Curve], tolerance: &Tolerance) -> GpuResult<Vec<[R; 4]>> {
    emit_cpu_with_room(curves, tolerance, Room::UNLIMITED)
}

fn emit_cpu_with_room<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    room: Room,
) -> GpuResult<Vec<[R; 4]>> {
    let batch = pack_adaptive::<R>(curves, tolerance, room, None)?;
    let mut degree = vec![0u32; batch.records.len()];
    // Each (record, piece)'s room.
    let mut rooms = vec![Vec::new(); batch.records.len()];
    for &(n, _, first, count) in &batch.groups {
        for item in &batch.pieces[first as usize..(first + count) as usize] {
            degree[item[0] as usize] = n;
            let r = &mut rooms[item[0] as usize];
            if r.len() <= item[1] as usize {
                r.resize(item[1] as usize + 1, 0u32);
            }
            r[item[1] as usize] = item[3];
        }
    }
    let mut order: Vec<usize> = (0..batch.records.len()).collect();
    order.sort_by_key(|&r| batch.records[r].sample_offset);
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let mut ends: Vec<R> = Vec::new();
    let zero = R::from_f64(0.0);
    for r in order {
        let (rec, n) = (&batch.records[r], degree[r]);
        let tol = batch.tolerances[rec.curve as usize];
        let knot = |k: u32| batch.knots[(rec.first_knot + k) as usize];
        for piece in 0..rec.span_count {
            let first = (rec.first_control + piece * (n + 1)) as usize;
            let q = &batch.controls[first..first + n as usize + 1];
            let (t0, t1) = (knot(piece), knot(piece + 1));
            let global = |s: R| if s == zero { t0 } else { t0 + (t1 - t0) * s };
            // The counting pass: the walk, storing what fits.
            let room = rooms[r][piece as usize] as usize;
            ends.clear();
            let (count, _) = crate::adaptive::walk_piece(q, tol, &mut scratch, |s| {
                if s != zero && ends.len() < room {
                    ends.push(s);
                }
            });
            // The emitting pass.
            if count as usize - 1 <= room {
                out.push(crate::adaptive::point_at(q, zero, global(zero)));
                for &s in &ends {
                    out.push(crate::adaptive::point_at(q, s, global(s)));
                }
            } else {
                crate::adaptive::walk_piece(q, tol, &mut scratch, |s| {
                    out.push(crate::adaptive::point_at(q, s, global(s)));
                });
            }
        }
        let last = (rec.first_control + (rec.span_count - 1) * (n + 1)) as usize;
        let q = &batch.controls[last..last + n as usize + 1];
        out.push(crate::adaptive::point_at(
            q,
            R::from_f64(1.0),
            knot(rec.span_count),
        ));
    }
    Ok(out)
}

/// A descriptor set binding whole buffers `(buffer, size)` in order.
fn descriptor_set(
    ctx: &super::GpuContext,
    pool: vk::DescriptorPool,
    kernel: &Kernel,
    buffers: &[(vk::Buffer, u64)],
) -> GpuResult<vk::DescriptorSet> {
    let ranges: Vec<(vk::Buffer, u64, u64)> =
        buffers.iter().map(|&(b, size)| (b, 0, size)).collect();
    kernel.storage_set(ctx, pool, &ranges)
}

/// One group's dispatch of one pass: its parameters, pipeline, layout, set and workgroup
/// size.
type GroupDispatch = (
    DispatchParams,
    vk::Pipeline,
    vk::PipelineLayout,
    vk::DescriptorSet,
    u64,
);

/// Records one dispatch per group, each with its kernel's pipeline of the pass.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
unsafe fn record_groups(
    ctx: &super::GpuContext,
    cmd: vk::CommandBuffer,
    groups: &[GroupDispatch],
    max_x: u64,
) {
    for (params, pipe, layout, set, local) in groups {
        // SAFETY: guaranteed by the caller.
        unsafe {
            record_dispatch(
                ctx,
                cmd,
                *pipe,
                *layout,
                *set,
                params,
                grid(params.record_count as u64, *local, max_x),
            )
        };
    }
}

/// Records one dispatch: pipeline, descriptor set, push constants, workgroup grid.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
unsafe fn record_dispatch(
    ctx: &super::GpuContext,
    cmd: vk::CommandBuffer,
    pipe: vk::Pipeline,
    layout: vk::PipelineLayout,
    set: vk::DescriptorSet,
    params: &DispatchParams,
    groups: [u32; 2],
) {
    let device = ctx.device();
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipe);
        device.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::COMPUTE,
            layout,
            0,
            &[set],
            &[],
        );
        device.cmd_push_constants(
            cmd,
            layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bytemuck::bytes_of(params),
        );
        device.cmd_dispatch(cmd, groups[0], groups[1], 1);
    }
}

fn grid(items: u64, local: u64, max_x: u64) -> [u32; 2] {
    let groups = items.div_ceil(local).max(1);
    let x = groups.min(max_x);
    [x as u32, groups.div_ceil(x) as u32]
}

/// The sizes of the scan's levels over `values` values: level k holds
/// ceil(values / SCAN_BLOCK^k) values, down to a level of one block (at least one
/// block-scan step, also for a single value).
fn scan_level_sizes(values: u64) -> Vec<u64> {
    let mut sizes = vec![values];
    loop {
        let next = sizes.last().expect("one level").div_ceil(SCAN_BLOCK);
        sizes.push(next);
        if next <= 1 {
            return sizes;
        }
    }
}

/// The block-sum buffers of every level above the first, grown as needed; their bindings.
fn ensure_scan_sums(
    ctx: &super::GpuContext,
    sums: &mut Vec<Kept>,
    level_sizes: &[u64],
) -> GpuResult<Vec<(vk::Buffer, u64)>> {
    if sums.len() < level_sizes.len() - 1 {
        sums.resize_with(level_sizes.len() - 1, Kept::default);
    }
    level_sizes[1..]
        .iter()
        .zip(sums.iter_mut())
        .map(|(&size, kept)| {
            let bytes = size.max(1) * 4;
            let b = kept.ensure(
                ctx,
                "scan block sums",
                bytes,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
            )?;
            Ok((b.buffer, bytes))
        })
        .collect()
}

/// One level of the scan: its descriptor set (values, block sums), the block-scan and the
/// add pipelines, their layout, and how many values the level holds.
struct ScanStep {
    set: vk::DescriptorSet,
    scan: vk::Pipeline,
    add: vk::Pipeline,
    layout: vk::PipelineLayout,
    values: u64,
}

/// The scan's steps over `values` (level 0) and the block sums of the levels above.
fn scan_steps(
    tess: &mut Tessellator,
    ctx: &super::GpuContext,
    pool: vk::DescriptorPool,
    module: &'static shaders::ShaderModuleInfo,
    values: (vk::Buffer, u64),
    sums: &[(vk::Buffer, u64)],
    level_sizes: &[u64],
) -> GpuResult<Vec<ScanStep>> {
    let kernel = tess.kernel_for(module)?;
    let (scan, add) = (
        kernel.pipeline(ctx, Specialization::for_pass(0, 0))?,
        kernel.pipeline(ctx, Specialization::for_pass(0, 1))?,
    );
    let mut steps = Vec::with_capacity(sums.len());
    for (k, &size) in level_sizes.iter().enumerate().take(level_sizes.len() - 1) {
        let input = if k == 0 { values } else { sums[k - 1] };
        steps.push(ScanStep {
            set: descriptor_set(ctx, pool, kernel, &[input, sums[k]])?,
            scan,
            add,
            layout: kernel.layout,
            values: size,
        });
    }
    Ok(steps)
}

/// Records the multi-level exclusive scan: block scans from the bottom level up, then the
/// adds from the top down (the top level's single block needs no offset; every lower
/// level adds the scanned sums of the level above), a barrier after each dispatch.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
unsafe fn record_scan(
    ctx: &super::GpuContext,
    cmd: vk::CommandBuffer,
    steps: &[ScanStep],
    max_x: u64,
) {
    let up = steps.iter().map(|s| (s, s.scan));
    let down = steps.iter().rev().skip(1).map(|s| (s, s.add));
    for (step, pipe) in up.chain(down) {
        let params = DispatchParams {
            record_count: step.values as u32,
            ..Default::default()
        };
        let groups = grid(step.values, SCAN_BLOCK, max_x);
        // SAFETY: guaranteed by the caller.
        unsafe { record_dispatch(ctx, cmd, pipe, step.layout, step.set, &params, groups) };
        barrier(ctx, cmd);
    }
}

/// The exclusive prefix sums of `values` (wrapping at 2³², as the kernel adds): the CPU
/// counterpart of `shaders/scan.comp`.
pub fn exclusive_scan_cpu(values: &[u32]) -> Vec<u32> {
    values
        .iter()
        .scan(0u32, |acc, &v| {
            let first = *acc;
            *acc = acc.wrapping_add(v);
            Some(first)
        })
        .collect()
}

/// Runs the scan kernel alone on `values` and reads back their exclusive prefix sums, so
/// that the scan can be checked on its own against [`exclusive_scan_cpu`] at sizes the
/// tessellation tests do not reach (one, two and three levels).
#[doc(hidden)]
pub fn exclusive_scan(tess: &mut Tessellator, values: &[u32]) -> GpuResult<Vec<u32>> {
    if values.is_empty() {
        return Ok(Vec::new());
    }
    let ctx = tess.context().clone();
    let max_x = ctx.info().max_compute_work_group_count[0] as u64;
    let level_sizes = scan_level_sizes(values.len() as u64);
    let mut data = Kept::default();
    let mut sums = Vec::new();
    let mut submitter = None;
    // One set (values, block sums) per level; destroyed below.
    let pool = ctx.storage_descriptor_pool(level_sizes.len() as u32, 2)?;
    let result = (|| -> GpuResult<Vec<u32>> {
        let bytes = std::mem::size_of_val(values) as u64;
        let buffer = data
            .upload(
                &ctx,
                "scan values",
                bytemuck::cast_slice(values),
                vk::BufferUsageFlags::empty(),
            )?
            .buffer;
        let sum_ranges = ensure_scan_sums(&ctx, &mut sums, &level_sizes)?;
        let steps = scan_steps(
            tess,
            &ctx,
            pool,
            &shaders::SCAN_F32,
            (buffer, bytes),
            &sum_ranges,
            &level_sizes,
        )?;
        let sub: &Submitter = submitter.insert(Submitter::new(&ctx)?);
        sub.run(&ctx, |cmd| {
            // SAFETY: `cmd` is recording; every handle lives until the wait in `run`.
            unsafe {
                record_scan(&ctx, cmd, &steps, max_x);
                sub.mark(&ctx, cmd);
                super::memory::memory_barrier(
                    ctx.device(),
                    cmd,
                    (
                        vk::PipelineStageFlags::COMPUTE_SHADER,
                        vk::AccessFlags::SHADER_WRITE,
                    ),
                    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                );
            }
        })?;
        let mapped = data.get().mapped().unwrap_or(&[]);
        Ok(bytemuck::pod_collect_to_vec(&mapped[..bytes as usize]))
    })();
    // SAFETY: no submission is pending (Submitter::run waits before it returns).
    unsafe {
        ctx.device().destroy_descriptor_pool(pool, None);
        if let Some(sub) = submitter {
            sub.destroy(&ctx);
        }
        data.destroy(&ctx);
        for mut kept in sums {
            kept.destroy(&ctx);
        }
    }
    let out = result?;
    tess.check_validation()?;
    Ok(out)
}

/// Command buffer, fence and timestamps for the two submissions: start, a mark the body
/// sets ([`Submitter::mark`]), end.
struct Submitter {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
}

impl Submitter {
    fn new(ctx: &super::GpuContext) -> GpuResult<Submitter> {
        let device = ctx.device();
        let (_, family) = ctx.queue();
        // SAFETY (whole block): valid create infos; `destroy` frees everything.
        unsafe {
            let pool = device
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .map_err(vk_error("vkCreateCommandPool"))?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let cmd = device
                .allocate_command_buffers(&alloc)
                .map_err(vk_error("vkAllocateCommandBuffers"))?[0];
            let fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .map_err(vk_error("vkCreateFence"))?;
            let queries = device
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default()
                        .query_type(vk::QueryType::TIMESTAMP)
                        .query_count(3),
                    None,
                )
                .map_err(vk_error("vkCreateQueryPool"))?;
            Ok(Submitter {
                pool,
                cmd,
                fence,
                queries,
            })
        }
    }

    /// Writes the middle timestamp; `body` of [`Submitter::run`] calls it once.
    fn mark(&self, ctx: &super::GpuContext, cmd: vk::CommandBuffer) {
        if ctx.info().timestamp_valid_bits > 0 {
            // SAFETY: `cmd` is recording (inside `run`), and the query was reset there.
            unsafe {
                ctx.device().cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    self.queries,
                    1,
                )
            };
        }
    }

    /// Records `body` between timestamps, submits, waits; returns the GPU seconds from the
    /// start to the mark and from the mark to the end.
    fn run(
        &self,
        ctx: &super::GpuContext,
        body: impl FnOnce(vk::CommandBuffer),
    ) -> GpuResult<Option<(f64, f64)>> {
        let device = ctx.device();
        let stamps = ctx.info().timestamp_valid_bits > 0;
        // SAFETY: the previous submission (if any) was waited for, so the command buffer
        // and fence can be reset; `body` records only commands on objects that outlive
        // the wait below.
        unsafe {
            ctx.begin_one_time(self.cmd)?;
            if stamps {
                device.cmd_reset_query_pool(self.cmd, self.queries, 0, 3);
                device.cmd_write_timestamp(
                    self.cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    self.queries,
                    0,
                );
            }
            body(self.cmd);
            if stamps {
                device.cmd_write_timestamp(
                    self.cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    self.queries,
                    2,
                );
            }
            ctx.end_submit_and_wait(self.cmd, self.fence)?;
            if !stamps {
                return Ok(None);
            }
            let mut t = [0u64; 3];
            device
                .get_query_pool_results(
                    self.queries,
                    0,
                    &mut t,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .map_err(vk_error("vkGetQueryPoolResults"))?;
            let seconds = |a: u64, b: u64| {
                b.wrapping_sub(a) as f64 * ctx.info().timestamp_period as f64 * 1e-9
            };
            Ok(Some((seconds(t[0], t[1]), seconds(t[1], t[2]))))
        }
    }

    /// # Safety
    /// No submission may be pending.
    unsafe fn destroy(self, ctx: &super::GpuContext) {
        let device = ctx.device();
        // SAFETY: the caller guarantees the last submission finished.
        unsafe {
            device.destroy_query_pool(self.queries, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// A barrier making compute and transfer writes visible to the next compute and transfer
/// work.
fn barrier(ctx: &super::GpuContext, cmd: vk::CommandBuffer) {
    let stages = vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER;
    let writes = vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE;
    let all = writes | vk::AccessFlags::SHADER_READ | vk::AccessFlags::TRANSFER_READ;
    // SAFETY: `cmd` is recording (called from inside Submitter::run).
    unsafe { super::memory::memory_barrier(ctx.device(), cmd, (stages, writes), (stages, all)) };
}

/// Tessellates adaptively on the GPU and reads the result back. The buffers stay in `tess`
/// for the next call (see `AdaptiveResources`: nothing is allocated while batches fit
/// what earlier ones needed); [`Tessellator::release_adaptive_buffers`] frees them.
pub fn tessellate(
    tess: &mut Tessellator,
    curves: &[Curve],
    options: &AdaptiveOptions,
) -> GpuResult<AdaptiveOutput> {
    let emitted = dispatch_precision(tess, curves, options, u32::MAX, true)?;
    Ok(emitted.into_output())
}

/// Tessellates adaptively on the GPU and leaves the vertices and draws on the device, for a
/// renderer to draw with `vkCmdDrawIndirect(Count)`: as [`tessellate`] without copying
/// them to the host. The host still learns each curve's first vertex and count, which it
/// reads back with the total to size the output. The buffers stay valid until the next
/// adaptive call on `tess` or [`Tessellator::release_adaptive_buffers`].
pub fn tessellate_on_device(
    tess: &mut Tessellator,
    curves: &[Curve],
    options: &AdaptiveOptions,
) -> GpuResult<AdaptiveDeviceRun> {
    Ok(dispatch_precision(tess, curves, options, u32::MAX, false)?.run)
}

fn dispatch_precision(
    tess: &mut Tessellator,
    curves: &[Curve],
    options: &AdaptiveOptions,
    most: u32,
    readback: bool,
) -> GpuResult<Emitted> {
    match options.precision {
        Precision::F32 => run::<f32>(
            tess,
            curves,
            options,
            [
                &shaders::ADAPTIVE_F32,
                &shaders::ADAPTIVE_UNROLLED_F32,
                &shaders::ADAPTIVE_CUBIC_F32,
            ],
            &shaders::SCAN_F32,
            most,
            readback,
        ),
        Precision::F64 => {
            if !tess.context().float64_enabled() {
                return Err(GpuError::Unsupported {
                    device: tess.context().info().name.clone(),
                    feature: "shaderFloat64 (f64 kernels)",
                });
            }
            run::<f64>(
                tess,
                curves,
                options,
                [
                    &shaders::ADAPTIVE_F64,
                    &shaders::ADAPTIVE_UNROLLED_F64,
                    &shaders::ADAPTIVE_CUBIC_F64,
                ],
                &shaders::SCAN_F32,
                most,
                readback,
            )
        }
    }
}

/// A buffer the adaptive path keeps between calls, grown when a batch needs more.
#[derive(Debug, Default)]
struct Kept(Option<GpuBuffer>);

impl Kept {
    /// The buffer with at least `size` bytes: the kept one when it is large enough, else a
    /// new one with a quarter more (the kept one is destroyed). No submission may be
    /// pending (every call waits for its submissions).
    fn ensure(
        &mut self,
        ctx: &super::GpuContext,
        name: &'static str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> GpuResult<&mut GpuBuffer> {
        let size = size.max(4);
        if self.0.as_ref().is_some_and(|b| b.size < size)
            && let Some(old) = self.0.take()
        {
            // SAFETY: no submission is pending (see above).
            unsafe { old.destroy(ctx) };
        }
        if self.0.is_none() {
            self.0 = Some(GpuBuffer::new(ctx, name, size + size / 4, usage, location)?);
        }
        Ok(self.0.as_mut().expect("ensured above"))
    }

    /// A host-visible buffer holding `bytes` at its start.
    fn upload(
        &mut self,
        ctx: &super::GpuContext,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<&mut GpuBuffer> {
        let b = self.ensure(
            ctx,
            name,
            bytes.len() as u64,
            usage | vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        if let Some(dst) = b.mapped_mut() {
            dst[..bytes.len()].copy_from_slice(bytes);
        }
        Ok(b)
    }

    fn get(&self) -> &GpuBuffer {
        self.0.as_ref().expect("ensured before use")
    }

    fn bytes(&self) -> u64 {
        self.0.as_ref().map_or(0, |b| b.size)
    }

    /// # Safety
    /// The GPU must have finished every use of the buffer.
    unsafe fn destroy(&mut self, ctx: &super::GpuContext) {
        if let Some(b) = self.0.take() {
            // SAFETY: guaranteed by the caller.
            unsafe { b.destroy(ctx) };
        }
    }
}

/// What [`tessellate`] keeps in the [`Tessellator`] from one call to the next, so that a
/// renderer tessellating every frame allocates nothing in the steady state (and, on CPU
/// devices such as lavapipe, whose kernels pay the page faults of fresh memory, touches
/// only mapped pages): the uploaded inputs (records, control points, knots, tolerances,
/// work items), the per-piece counts and first vertices, the scan's block sums, the stored
/// parameters, the clamp flags, the vertices, the indirect draws, the readback buffer, and
/// the command buffer, fence and timestamp queries, and on the host the last packed batch.
/// Each buffer grows (to a quarter more than the batch needs) only when a batch needs more
/// than it holds, and is freed with the Tessellator or by
/// [`Tessellator::release_adaptive_buffers`].
#[derive(Debug, Default)]
pub(crate) struct AdaptiveResources {
    records: Kept,
    controls: Kept,
    knots: Kept,
    tolerances: Kept,
    counts: Kept,
    firsts: Kept,
    clamped: Kept,
    pieces: Kept,
    segment_ends: Kept,
    spare: Kept,
    sums: Vec<Kept>,
    positions: Kept,
    draws: Kept,
    readback: Kept,
    submitter: Option<Submitter>,
    /// What the last call left in `positions` and `draws`.
    last: Option<AdaptiveDeviceOutput>,
    /// The last call's packed batch (an `AdaptiveBatch` of its precision), whose vectors
    /// the next call of that precision refills: fresh ones would page-fault on every call
    /// (about 5 ms of a 100,000-curve call here).
    spare_batch: Option<Box<dyn std::any::Any + Send + Sync>>,
}

/// Where the last adaptive tessellation left its output on the device, for a renderer
/// that draws it from there: bind `positions` as the vertex buffer (`(x, y, z, t)` per
/// vertex, `vertex_stride` bytes each; f32 or f64 as asked) and call
/// `vkCmdDrawIndirectCount(draws, 0, draws, draw_count_offset, draw_count, 16)` or
/// `vkCmdDrawIndirect(draws, 0, draw_count, 16)`. The buffers belong to the
/// [`Tessellator`] and stay valid, their contents unchanged, until its next adaptive call,
/// [`Tessellator::release_adaptive_buffers`] or its drop. The call that wrote them has
/// finished; before drawing, record [`INDIRECT_DRAW_BARRIER`] on the same queue (a pipeline
/// barrier also orders earlier submissions), which makes the kernel's writes visible to the
/// indirect-command and vertex-input reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdaptiveDeviceOutput {
    /// The vertices (`VERTEX_BUFFER` usage).
    pub positions: vk::Buffer,
    /// Bytes per vertex.
    pub vertex_stride: u64,
    /// Vertices written.
    pub vertices: u64,
    /// One `VkDrawIndirectCommand` per curve, then the draw count (`INDIRECT_BUFFER` usage).
    pub draws: vk::Buffer,
    /// Draws written (the number of curves).
    pub draw_count: u32,
    /// Byte offset of the draw count in `draws`.
    pub draw_count_offset: u64,
}

/// The result of [`tessellate_on_device`]: the output on the device and the per-curve
/// layout the host read back with the total.
#[derive(Clone, Debug)]
pub struct AdaptiveDeviceRun {
    /// Where the vertices and draws lie.
    pub device: AdaptiveDeviceOutput,
    /// Each curve's first vertex in [`AdaptiveDeviceOutput::positions`].
    pub curve_first: Vec<u32>,
    /// Each curve's vertex count (the `vertexCount` of its draw).
    pub curve_count: Vec<u32>,
    /// Curves whose tolerance is not guaranteed, and why.
    pub clamped: Vec<(usize, ClampReason)>,
    /// GPU seconds of the counting pass with the scan, and of the emitting pass.
    pub kernel_seconds: Option<(f64, f64)>,
}

/// What the emitting submission copied to the host, when asked to.
#[derive(Debug, Default)]
struct HostCopy {
    params: Vec<f64>,
    points: Vec<DVec3>,
    draws: Vec<DrawIndirect>,
    draw_count: u32,
    seconds: Option<f64>,
}

/// One adaptive call's result.
struct Emitted {
    run: AdaptiveDeviceRun,
    dims: Vec<u8>,
    host: Option<HostCopy>,
}

impl Emitted {
    /// The read-back output ([`tessellate`]; called only when the host copy was made).
    fn into_output(self) -> AdaptiveOutput {
        let host = self.host.unwrap_or_default();
        let run = self.run;
        AdaptiveOutput {
            tessellation: Tessellation {
                dims: self.dims,
                first: run.curve_first.iter().map(|&f| f as usize).collect(),
                count: run.curve_count.iter().map(|&c| c as usize).collect(),
                params: host.params,
                points: host.points,
                d1: Vec::new(),
                d2: Vec::new(),
            },
            draws: host.draws,
            draw_count: host.draw_count,
            clamped: run.clamped,
            kernel_seconds: run.kernel_seconds,
            readback_seconds: host.seconds,
        }
    }
}

impl std::fmt::Debug for Submitter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Submitter").finish_non_exhaustive()
    }
}

impl AdaptiveResources {
    fn all(&mut self) -> impl Iterator<Item = &mut Kept> {
        [
            &mut self.records,
            &mut self.controls,
            &mut self.knots,
            &mut self.tolerances,
            &mut self.counts,
            &mut self.firsts,
            &mut self.clamped,
            &mut self.pieces,
            &mut self.segment_ends,
            &mut self.spare,
            &mut self.positions,
            &mut self.draws,
            &mut self.readback,
        ]
        .into_iter()
        .chain(self.sums.iter_mut())
    }

    /// Where the last call left its output, if it succeeded.
    pub(crate) fn last(&self) -> Option<AdaptiveDeviceOutput> {
        self.last
    }

    /// Bytes of all kept buffers.
    pub(crate) fn bytes(&mut self) -> u64 {
        self.all().map(|k| k.bytes()).sum()
    }

    /// Frees everything.
    ///
    /// # Safety
    /// No submission may be pending.
    pub(crate) unsafe fn destroy(mut self, ctx: &super::GpuContext) {
        for k in self.all() {
            // SAFETY: guaranteed by the caller.
            unsafe { k.destroy(ctx) };
        }
        if let Some(s) = self.submitter.take() {
            // SAFETY: guaranteed by the caller.
            unsafe { s.destroy(ctx) };
        }
    }
}

/// [`tessellate`] with at most `most` stored parameters per piece, so that the emitting
/// pass walks again every piece with more segments (its fallback, otherwise taken only by
/// pieces the host could not split into the uniform bound); the vertices are the same.
#[doc(hidden)]
pub fn tessellate_with_room(
    tess: &mut Tessellator,
    curves: &[Curve],
    options: &AdaptiveOptions,
    most: u32,
) -> GpuResult<AdaptiveOutput> {
    Ok(dispatch_precision(tess, curves, options, most, true)?.into_output())
}

/// [`emit_cpu`] with at most `most` stored parameters per piece, as
/// [`tessellate_with_room`].
#[doc(hidden)]
pub fn emit_cpu_with_most<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    most: u32,
) -> GpuResult<Vec<[R; 4]>> {
    emit_cpu_with_room(
        curves,
        tolerance,
        Room {
            most,
            ..Room::UNLIMITED
        },
    )
}

fn run<R: Real>(
    tess: &mut Tessellator,
    curves: &[Curve],
    options: &AdaptiveOptions,
    kernels: WalkModules,
    scan: &'static shaders::ShaderModuleInfo,
    most: u32,
    readback: bool,
) -> GpuResult<Emitted> {
    if curves.is_empty() {
        // Nothing on the device: the last output is gone, as after any other call.
        let mut res = tess.take_adaptive_resources();
        res.last = None;
        tess.keep_adaptive_resources(res);
        return Ok(Emitted {
            run: AdaptiveDeviceRun {
                device: AdaptiveDeviceOutput {
                    positions: vk::Buffer::null(),
                    vertex_stride: 4 * std::mem::size_of::<R>() as u64,
                    vertices: 0,
                    draws: vk::Buffer::null(),
                    draw_count: 0,
                    draw_count_offset: 0,
                },
                curve_first: Vec::new(),
                curve_count: Vec::new(),
                clamped: Vec::new(),
                kernel_seconds: None,
            },
            dims: Vec::new(),
            host: Some(HostCopy::default()),
        });
    }
    let ctx = tess.context().clone();
    let info = ctx.info().clone();
    let real = std::mem::size_of::<R>() as u64;
    let room = Room {
        budget: (info.max_storage_buffer_range / real).min(u32::MAX as u64),
        most,
    };
    let mut res = tess.take_adaptive_resources();
    let spare = res
        .spare_batch
        .take()
        .and_then(|b| b.downcast::<AdaptiveBatch<R>>().ok());
    let batch = match pack_adaptive::<R>(curves, &options.tolerance, room, spare.map(|b| *b)) {
        Ok(batch) => batch,
        Err(e) => {
            // Refused before anything changed on the device: the last output stays.
            tess.keep_adaptive_resources(res);
            return Err(e);
        }
    };
    // The buffers are about to change: the last output is gone unless this call succeeds.
    res.last = None;
    let result = run_with(tess, &ctx, &mut res, &batch, kernels, scan, readback);
    res.spare_batch = Some(Box::new(batch));
    tess.keep_adaptive_resources(res);
    let result = result?;
    tess.check_validation()?;
    Ok(result)
}

fn run_with<R: Real>(
    tess: &mut Tessellator,
    ctx: &Arc<super::GpuContext>,
    res: &mut AdaptiveResources,
    batch: &AdaptiveBatch<R>,
    kernels: WalkModules,
    scan: &'static shaders::ShaderModuleInfo,
    readback: bool,
) -> GpuResult<Emitted> {
    let info = ctx.info().clone();
    let n = batch.records.len() as u64;
    let slots = batch.slots;
    let real = std::mem::size_of::<R>() as u64;
    let none = vk::BufferUsageFlags::empty();
    // Uploads, and the buffers the passes write; `range` is each binding's used bytes.
    res.records.upload(
        ctx,
        "curve records",
        bytemuck::cast_slice(&batch.records),
        none,
    )?;
    res.controls.upload(
        ctx,
        "control points",
        bytemuck::cast_slice(&batch.controls),
        none,
    )?;
    res.knots
        .upload(ctx, "knots", bytemuck::cast_slice(&batch.knots), none)?;
    res.tolerances.upload(
        ctx,
        "tolerances",
        bytemuck::cast_slice(&batch.tolerances),
        none,
    )?;
    res.pieces.upload(
        ctx,
        "piece table",
        bytemuck::cast_slice(&batch.pieces),
        none,
    )?;
    let zeros = vec![0u8; (n * 4) as usize];
    res.clamped.upload(ctx, "clamp flags", &zeros, none)?;
    let host_rw = |k: &mut Kept, name, usage| {
        k.ensure(
            ctx,
            name,
            slots * 4,
            usage | vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )
        .map(|_| ())
    };
    host_rw(
        &mut res.counts,
        "vertex counts",
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    host_rw(
        &mut res.firsts,
        "first vertices",
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let ends_bytes = batch.segment_ends * real;
    res.segment_ends.ensure(
        ctx,
        "stored parameters",
        ends_bytes,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuOnly,
    )?;
    res.spare.ensure(
        ctx,
        "scan spare",
        16,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuOnly,
    )?;
    let level_sizes = scan_level_sizes(slots);
    let sums = ensure_scan_sums(ctx, &mut res.sums, &level_sizes)?;
    if res.submitter.is_none() {
        res.submitter = Some(Submitter::new(ctx)?);
    }
    let used = |k: &Kept, bytes: u64| (k.get().buffer, bytes.max(4));
    let counts_range = used(&res.counts, slots * 4);
    let firsts_range = used(&res.firsts, slots * 4);
    // Bindings 0–5 and 8–10 (6 and 7, the vertices and draws, come per pass).
    let inputs = [
        used(
            &res.records,
            std::mem::size_of_val(batch.records.as_slice()) as u64,
        ),
        used(
            &res.controls,
            std::mem::size_of_val(batch.controls.as_slice()) as u64,
        ),
        used(
            &res.knots,
            std::mem::size_of_val(batch.knots.as_slice()) as u64,
        ),
        used(&res.tolerances, n * real),
        counts_range,
        firsts_range,
    ];
    let tail = [
        used(&res.clamped, n * 4),
        used(
            &res.pieces,
            std::mem::size_of_val(batch.pieces.as_slice()) as u64,
        ),
        used(&res.segment_ends, ends_bytes),
    ];
    let spare = used(&res.spare, 16);

    // Pipelines and descriptor sets for both submissions.
    let groups: Vec<(u32, WalkKernel, DispatchParams)> = batch
        .groups
        .iter()
        .map(|&(degree, kernel, first, count)| {
            (
                degree,
                kernel,
                DispatchParams {
                    first_record: first,
                    record_count: count,
                    ..Default::default()
                },
            )
        })
        .collect();
    // Scan steps, and a counting and an emitting set for each adaptive kernel (11
    // bindings); destroyed at the end of this function.
    let pool =
        ctx.storage_descriptor_pool((level_sizes.len() * 2 + 2 * WALK_KERNELS) as u32, 11)?;
    let submitter = res.submitter.as_ref().expect("created above");
    let out = (|| -> GpuResult<Emitted> {
        let scan_steps = scan_steps(tess, ctx, pool, scan, firsts_range, &sums, &level_sizes)?;
        let max_x = info.max_compute_work_group_count[0] as u64;
        // Bindings 0–10: the inputs and counts, positions and draws (placeholders in the
        // counting pass), the clamp flags, the piece table and the stored parameters.
        let bindings = |outputs: [(vk::Buffer, u64); 2]| -> Vec<(vk::Buffer, u64)> {
            inputs.iter().copied().chain(outputs).chain(tail).collect()
        };
        // Each group's dispatch of `pass`, with its kernel's set from `sets` (indexed by
        // `WalkKernel`).
        let dispatches = |tess: &mut Tessellator,
                          pass: u32,
                          sets: [vk::DescriptorSet; WALK_KERNELS]|
         -> GpuResult<Vec<GroupDispatch>> {
            let mut out = Vec::new();
            for &(degree, walk, params) in &groups {
                let kernel = tess.kernel_for(kernels[walk as usize])?;
                let pipe = kernel.pipeline(ctx, Specialization::for_pass(degree, pass))?;
                let local = kernel.info.workgroup_size[0] as u64;
                out.push((params, pipe, kernel.layout, sets[walk as usize], local));
            }
            Ok(out)
        };
        let sets_for = |tess: &mut Tessellator,
                        outputs: [(vk::Buffer, u64); 2]|
         -> GpuResult<[vk::DescriptorSet; WALK_KERNELS]> {
            let list = bindings(outputs);
            let mut sets = [vk::DescriptorSet::null(); WALK_KERNELS];
            for (set, &module) in sets.iter_mut().zip(&kernels) {
                *set = descriptor_set(ctx, pool, tess.kernel_for(module)?, &list)?;
            }
            Ok(sets)
        };
        let count_sets = sets_for(tess, [spare, spare])?;
        let count_groups = dispatches(tess, 0, count_sets)?;

        // Submission 1: count, copy counts to firsts, scan down and up.
        let count_seconds = submitter.run(ctx, |cmd| {
            let device = ctx.device();
            // SAFETY: `cmd` is recording; every handle lives until the wait in `run`.
            unsafe {
                record_groups(ctx, cmd, &count_groups, max_x);
                barrier(ctx, cmd);
                device.cmd_copy_buffer(
                    cmd,
                    counts_range.0,
                    firsts_range.0,
                    &[vk::BufferCopy {
                        src_offset: 0,
                        dst_offset: 0,
                        size: slots * 4,
                    }],
                );
                barrier(ctx, cmd);
                record_scan(ctx, cmd, &scan_steps, max_x);
                submitter.mark(ctx, cmd);
                super::memory::memory_barrier(
                    device,
                    cmd,
                    (
                        vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                        vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE,
                    ),
                    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                );
            }
        })?;
        let read_u32 = |b: &GpuBuffer, len: u64| -> Vec<u32> {
            b.mapped()
                .map(|bytes| bytemuck::pod_collect_to_vec::<u8, u32>(&bytes[..(len * 4) as usize]))
                .unwrap_or_default()
        };
        let counts = read_u32(res.counts.get(), slots);
        let firsts = read_u32(res.firsts.get(), slots);
        let flags = read_u32(res.clamped.get(), n);
        if let Some(curve) = flags.iter().position(|&f| f == 3) {
            return Err(GpuError::Adaptive(AdaptiveError::DeviceLoopLimit { curve }));
        }
        let total =
            firsts.last().copied().unwrap_or(0) as u64 + counts.last().copied().unwrap_or(0) as u64;
        // Per curve: its first slot's first vertex and all its slots' counts.
        let mut curve_first = vec![0u32; n as usize];
        let mut curve_count = vec![0u32; n as usize];
        for r in &batch.records {
            let (s0, s1) = (
                r.sample_offset as usize,
                (r.sample_offset + r.span_count) as usize,
            );
            curve_first[r.curve as usize] = firsts[s0];
            curve_count[r.curve as usize] = counts[s0..s1].iter().sum();
        }
        let stride = 4 * real;
        if total * stride > info.max_storage_buffer_range {
            return Err(GpuError::Pack(PackError::TooLarge {
                what: "bytes of adaptive output (one storage-buffer range)",
                count: total * stride,
                max: info.max_storage_buffer_range,
            }));
        }

        // Submission 2: emit exactly `total` vertices and the draws (into buffers of at
        // least that size), copy them to the readback buffer.
        let positions = res.positions.ensure(
            ctx,
            "adaptive positions",
            total * stride,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::VERTEX_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let positions = (positions.buffer, (total * stride).max(4));
        // The draws, then their count.
        let draws = res.draws.ensure(
            ctx,
            "indirect draws",
            n * 16 + 4,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let draws = (draws.buffer, n * 16);
        let readback_buffer = if readback {
            res.readback
                .ensure(
                    ctx,
                    "adaptive readback",
                    total * stride + n * 16 + 4,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                )?
                .buffer
        } else {
            vk::Buffer::null()
        };
        let emit_sets = sets_for(tess, [positions, draws])?;
        let emit_groups = dispatches(tess, 1, emit_sets)?;
        let emit_seconds = submitter.run(ctx, |cmd| {
            let device = ctx.device();
            // SAFETY: as for the first submission.
            unsafe {
                device.cmd_fill_buffer(cmd, draws.0, n * 16, 4, n as u32);
                record_groups(ctx, cmd, &emit_groups, max_x);
                submitter.mark(ctx, cmd);
                if !readback {
                    // A renderer's own barrier makes the writes visible to its draws.
                    return;
                }
                // The kernel's vertices and draws and the filled count, for the copies.
                barrier(ctx, cmd);
                if total > 0 {
                    device.cmd_copy_buffer(
                        cmd,
                        positions.0,
                        readback_buffer,
                        &[vk::BufferCopy {
                            src_offset: 0,
                            dst_offset: 0,
                            size: total * stride,
                        }],
                    );
                }
                device.cmd_copy_buffer(
                    cmd,
                    draws.0,
                    readback_buffer,
                    &[vk::BufferCopy {
                        src_offset: 0,
                        dst_offset: total * stride,
                        size: n * 16 + 4,
                    }],
                );
                super::memory::memory_barrier(
                    device,
                    cmd,
                    (
                        vk::PipelineStageFlags::TRANSFER,
                        vk::AccessFlags::TRANSFER_WRITE,
                    ),
                    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                );
            }
        })?;
        let device = AdaptiveDeviceOutput {
            positions: positions.0,
            vertex_stride: stride,
            vertices: total,
            draws: draws.0,
            draw_count: n as u32,
            draw_count_offset: n * 16,
        };
        res.last = Some(device);
        let host = readback.then(|| {
            let bytes = res.readback.get().mapped().unwrap_or(&[]);
            let vertices: Vec<[R; 4]> =
                bytemuck::pod_collect_to_vec(&bytes[..(total * stride) as usize]);
            let draws_at = (total * stride) as usize;
            let count_at = draws_at + (n * 16) as usize;
            HostCopy {
                params: vertices.iter().map(|v| v[3].to_f64()).collect(),
                points: vertices
                    .iter()
                    .map(|v| DVec3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64()))
                    .collect(),
                draws: bytemuck::pod_collect_to_vec(&bytes[draws_at..count_at]),
                draw_count: bytemuck::pod_read_unaligned::<u32>(&bytes[count_at..count_at + 4]),
                seconds: emit_seconds.map(|e| e.1),
            }
        });
        let clamped = flags
            .iter()
            .enumerate()
            .filter_map(|(i, &f)| (f == 2).then_some((i, ClampReason::SegmentCap)))
            .collect();
        Ok(Emitted {
            run: AdaptiveDeviceRun {
                device,
                curve_first,
                curve_count,
                clamped,
                kernel_seconds: count_seconds.zip(emit_seconds).map(|(c, e)| (c.0, e.0)),
            },
            dims: batch.dims.clone(),
            host,
        })
    })();
    // SAFETY: no submission is pending (Submitter::run waits).
    unsafe { ctx.device().destroy_descriptor_pool(pool, None) };
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Curves of every degree from 1 to 6 (every third a clamped B-spline of 2 to 4 spans,
    /// every fifth rational), `n` of them, within [0, 11] × [0, 0.4].
    fn varied_curves(n: usize) -> Vec<Curve> {
        (0..n)
            .map(|i| {
                let degree = 1 + i % 6;
                let x = (i % 10) as f64;
                let point = |k: usize| vec![x + k as f64 * 0.1, ((i + k) % 3) as f64 * 0.2];
                if i % 3 == 0 {
                    let spans = 2 + i % 3;
                    let points: Vec<Vec<f64>> = (0..degree + spans).map(point).collect();
                    let mut knots = vec![0.0; degree];
                    knots.extend((0..=spans).map(|k| k as f64));
                    knots.extend(vec![spans as f64; degree]);
                    Curve::bspline(degree, knots, points).unwrap()
                } else if i % 5 == 0 {
                    let points: Vec<Vec<f64>> = (0..=degree).map(point).collect();
                    let weights = (0..=degree).map(|k| 1.0 + (k % 2) as f64).collect();
                    Curve::rational_bezier(points, weights).unwrap()
                } else {
                    Curve::bezier((0..=degree).map(point).collect()).unwrap()
                }
            })
            .collect()
    }

    /// Packing in chunks, in parallel, gives every curve what packing it alone gives: the
    /// same control points, breaks, tolerance, kernels and rooms; records in degree order
    /// (curve order within a degree), slots in curve order.
    #[test]
    fn chunked_packing_matches_one_curve_at_a_time() {
        let curves = varied_curves(2 * PACK_CHUNK + 300);
        let tol = |i: usize| 1e-3 * (1 + i % 7) as f64;
        let tolerance = Tolerance::PerCurve((0..curves.len()).map(tol).collect());
        let batch = pack_adaptive::<f32>(&curves, &tolerance, Room::UNLIMITED, None).unwrap();
        assert_eq!(batch.records.len(), curves.len());
        let alone: Vec<AdaptiveBatch<f32>> = (0..curves.len())
            .map(|i| {
                let tolerance = Tolerance::Uniform(tol(i));
                pack_adaptive::<f32>(&curves[i..=i], &tolerance, Room::UNLIMITED, None).unwrap()
            })
            .collect();
        let mut slot = vec![0u32; curves.len()];
        for i in 1..curves.len() {
            slot[i] = slot[i - 1] + alone[i - 1].records[0].span_count;
        }
        let degree = |i: usize| curves[i].to_bezier_pieces().pieces[0].len() - 1;
        for (r, rec) in batch.records.iter().enumerate() {
            let i = rec.curve as usize;
            if r > 0 {
                let prev = batch.records[r - 1].curve as usize;
                assert!(
                    (degree(prev), prev) < (degree(i), i),
                    "record {r}: curve {i} after {prev}"
                );
            }
            let alone = &alone[i];
            let one = alone.records[0];
            let n = one.span_count as usize;
            assert_eq!(rec.span_count, one.span_count, "curve {i}");
            assert_eq!(rec.sample_offset, slot[i], "curve {i}");
            let controls = |b: &AdaptiveBatch<f32>, rec: &CurveRecord| {
                let first = rec.first_control as usize;
                b.controls[first..first + n * (degree(i) + 1)].to_vec()
            };
            assert_eq!(controls(&batch, rec), controls(alone, &one), "curve {i}");
            let knots = |b: &AdaptiveBatch<f32>, rec: &CurveRecord| {
                let first = rec.first_knot as usize;
                b.knots[first..=first + n].to_vec()
            };
            assert_eq!(knots(&batch, rec), knots(alone, &one), "curve {i}");
            assert_eq!(batch.tolerances[i], alone.tolerances[0], "curve {i}");
            let pieces = |b: &AdaptiveBatch<f32>, r: u32| -> Vec<(u32, u32, u32)> {
                let mut v: Vec<(u32, u32, u32)> = b
                    .groups
                    .iter()
                    .flat_map(|g| {
                        let items = &b.pieces[g.2 as usize..(g.2 + g.3) as usize];
                        items
                            .iter()
                            .filter(|it| it[0] == r)
                            .map(|it| (it[1], g.1 as u32, it[3]))
                    })
                    .collect();
                v.sort();
                v
            };
            assert_eq!(pieces(&batch, r as u32), pieces(alone, 0), "curve {i}");
        }
    }

    /// Of several bad curves in several chunks, the first in curve order is named, and a
    /// degree beyond the kernels' before any other error, wherever it lies.
    #[test]
    fn packing_names_the_first_bad_curve_across_chunks() {
        let n = 3 * PACK_CHUNK;
        let first_error = |too_fine: &[usize], too_high: &[usize]| {
            let mut curves = varied_curves(n);
            for &i in too_high {
                curves[i] = Curve::bezier(
                    (0..=MAX_BEZIER_DEGREE + 1)
                        .map(|k| vec![k as f64, 0.0])
                        .collect(),
                )
                .unwrap();
            }
            // Below what f32 can certify at these coordinates.
            let tol = (0..n)
                .map(|i| if too_fine.contains(&i) { 1e-9 } else { 1e-3 })
                .collect();
            match pack_adaptive::<f32>(&curves, &Tolerance::PerCurve(tol), Room::UNLIMITED, None) {
                Err(GpuError::Pack(PackError::DegreeTooHigh { curve, .. })) => ("degree", curve),
                Err(GpuError::Adaptive(AdaptiveError::BelowPrecision { curve, .. })) => {
                    ("precision", curve)
                }
                Err(e) => panic!("{e}"),
                Ok(_) => panic!("packed"),
            }
        };
        assert_eq!(first_error(&[2500, 1200], &[]), ("precision", 1200));
        assert_eq!(first_error(&[5], &[2100]), ("degree", 2100));
        assert_eq!(first_error(&[100], &[2500, 2100]), ("degree", 2100));
        assert_eq!(first_error(&[3], &[700]), ("degree", 700));
        assert_eq!(first_error(&[3, 1500], &[700, 1400]), ("degree", 700));
    }

    /// Every kernel gives the same vertices (the counterpart test checks them), so only this
    /// test notices a piece sent to a slower kernel than its own.
    #[test]
    fn pieces_go_to_their_kernels() {
        let p = |x: f64, y: f64| vec![x, y];
        let curves = vec![
            Curve::bezier(vec![p(0.0, 0.0), p(1.0, 1.0)]).unwrap(),
            Curve::bezier(vec![p(0.0, 0.0), p(1.0, 1.0), p(2.0, 0.0)]).unwrap(),
            Curve::rational_bezier(
                vec![p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
                vec![1.0, 0.5, 1.0],
            )
            .unwrap(),
            Curve::rational_bezier(
                vec![p(0.0, 0.0), p(1.0, 2.0), p(2.0, -1.0), p(3.0, 0.0)],
                vec![1.0, 2.0, 0.5, 1.0],
            )
            .unwrap(),
            Curve::bezier(vec![p(0.0, 0.0), p(1.0, 2.0), p(2.0, -1.0), p(3.0, 0.0)]).unwrap(),
            Curve::bezier((0..6).map(|k| p(k as f64, (k % 2) as f64)).collect()).unwrap(),
        ];
        let batch = pack_adaptive::<f32>(&curves, &Tolerance::Uniform(1e-3), Room::UNLIMITED, None)
            .unwrap();
        let groups: Vec<(u32, WalkKernel)> = batch.groups.iter().map(|g| (g.0, g.1)).collect();
        assert_eq!(
            groups,
            [
                (1, WalkKernel::Unrolled),
                (2, WalkKernel::Unrolled),
                (3, WalkKernel::Unrolled),
                (3, WalkKernel::Cubic),
                (5, WalkKernel::General),
            ]
        );
    }
}
