//! Packing for adaptive tessellation, device-neutral: every curve converted to Bézier
//! pieces in the kernel's precision, its tolerance less the rounding margin, pieces split
//! (exactly, by de Casteljau) so that no walk needs more than [`max_uniform_segments`],
//! each piece given its walk kernel ([`WalkKernel`]) and its room for stored parameters, in
//! the order of the dispatches; and the sizes of the scan's levels. The walk and its bounds
//! are in [`crate::adaptive`]; the kernels' CPU counterpart is
//! [`crate::counterparts::adaptive`]; `gpu::adaptive` uploads and dispatches.

use super::PackingError;
use super::batch::{MAX_BEZIER_DEGREE, PackError};
use super::interface::CurveRecord;
use crate::Curve;
use crate::adaptive::{AdaptiveError, deviation_bound};
use crate::cpu::bezier;
use crate::real::{Precision, Real};
use crate::tessellate::Tessellation;
use glam::DVec4;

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

impl AdaptiveOptions {
    /// The options of the curves `range` of the batch (their own tolerances).
    pub fn for_curves(&self, range: std::ops::Range<usize>) -> AdaptiveOptions {
        AdaptiveOptions {
            precision: self.precision,
            tolerance: match &self.tolerance {
                Tolerance::Uniform(t) => Tolerance::Uniform(*t),
                Tolerance::PerCurve(list) => {
                    Tolerance::PerCurve(list.get(range).map(<[f64]>::to_vec).unwrap_or_default())
                }
            },
        }
    }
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

impl AdaptiveOutput {
    /// Appends the output of the next curves of the batch, `other` (its curves numbered
    /// from 0), after this output's `curves` curves: its draws and clamp notes follow on.
    pub fn append(&mut self, other: AdaptiveOutput, curves: usize) {
        let base = self.tessellation.params.len() as u32;
        self.tessellation.append(other.tessellation);
        self.draws
            .extend(other.draws.into_iter().map(|d| DrawIndirect {
                first_vertex: d.first_vertex + base,
                first_instance: d.first_instance + curves as u32,
                ..d
            }));
        self.draw_count += other.draw_count;
        self.clamped
            .extend(other.clamped.into_iter().map(|(c, why)| (c + curves, why)));
        let sum = |a: Option<f64>, b: Option<f64>| Some(a? + b?);
        self.kernel_seconds = match (self.kernel_seconds, other.kernel_seconds) {
            (Some(a), Some(b)) => Some((a.0 + b.0, a.1 + b.1)),
            _ => None,
        };
        self.readback_seconds = sum(self.readback_seconds, other.readback_seconds);
    }
}

/// Consecutive values each invocation of `shaders/scan.comp` scans.
pub const SCAN_VALUES_PER_INVOCATION: u64 =
    crate::shader_constants::SCAN_VALUES_PER_INVOCATION as u64;

/// Values one workgroup of `shaders/scan.comp` scans.
pub const SCAN_BLOCK: u64 =
    crate::shader_constants::SCAN_WORKGROUP as u64 * SCAN_VALUES_PER_INVOCATION;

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
pub(crate) struct AdaptiveBatch<R> {
    pub(crate) records: Vec<CurveRecord>,
    pub(crate) controls: Vec<[R; 4]>,
    pub(crate) knots: Vec<R>,
    pub(crate) tolerances: Vec<R>,
    /// (record, piece, first stored parameter, room for stored parameters) per work item,
    /// grouped by degree and kernel; the piece index has
    /// [`crate::shader_constants::PIECE_BEFORE_JUMP`] set where the curve jumps after it.
    pub(crate) pieces: Vec<[u32; 4]>,
    /// Stored parameters of all work items (the sum of their rooms).
    pub(crate) segment_ends: u64,
    /// The work items in runs of one degree and kernel.
    pub(crate) groups: Vec<PieceGroup>,
    pub(crate) slots: u64,
    pub(crate) dims: Vec<u8>,
}

impl<R> AdaptiveBatch<R> {
    pub(crate) fn empty() -> Self {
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
    pub(crate) fn clear(&mut self) {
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
pub(crate) struct Room {
    /// In all (the storage-buffer range, in values of the precision).
    pub(crate) budget: u64,
    /// Per piece, below what its walk may need (to exercise the emitting pass's second
    /// walk in tests).
    pub(crate) most: u32,
}

impl Room {
    pub(crate) const UNLIMITED: Room = Room {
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
pub(crate) fn piece_room(uniform: u32, degree: usize) -> u32 {
    uniform.min(max_uniform_segments(degree) as u32 + 1)
}

/// Which adaptive kernel walks a piece (one dispatch group each, in this order): modules of
/// `shaders/adaptive.comp`. All keep the piece in named variables (lavapipe made private
/// arrays about 30× slower), so the statements they compile grow with the points they are
/// written for, and with them the time lavapipe takes to create their pipelines: the
/// general one is written for up to 32 points (about 1 s), the small one for 8, the low
/// one for 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum WalkKernel {
    /// `adaptive`: any degree and weights (the pieces of degree 8 and above).
    General = 0,
    /// `adaptive_small` (`MAX_POINTS=8`): the general walk for degree 0 and 4 to 7.
    Small = 1,
    /// `adaptive_low` (`MAX_POINTS=4`): the general walk for degree 1 to 3 but polynomial
    /// cubics.
    Low = 2,
    /// `adaptive_cubic` (`ADAPTIVE_CUBIC=1`): polynomial cubics, their bound in closed form.
    Cubic = 3,
}

impl WalkKernel {
    /// The kernel for a piece of `degree` with the homogeneous control points `controls`
    /// (in the kernel's precision), as the CPU walk decides between its two forms.
    pub(crate) fn of<R: Real>(degree: usize, controls: &[[R; 4]]) -> Self {
        match degree {
            3 if crate::adaptive::is_polynomial(controls) => Self::Cubic,
            1..=3 => Self::Low,
            0 | 4..=7 => Self::Small,
            _ => Self::General,
        }
    }
}

/// How many [`WalkKernel`]s there are (`Cubic` is the last).
pub(crate) const WALK_KERNELS: usize = WalkKernel::Cubic as usize + 1;

/// Consecutive curves packed by one parallel job of [`pack_adaptive`]: enough that each
/// job's vectors amortise their allocations, few enough that both cores get many jobs.
pub(crate) const PACK_CHUNK: usize = 1024;

/// Where one curve's data ends in its [`PackedChunk`]'s vectors (it begins where the
/// previous curve's ends).
#[derive(Clone, Copy, Debug)]
struct PackedCurve {
    degree: usize,
    controls_end: usize,
    knots_end: usize,
    pieces_end: usize,
}

/// How the kernels walk one packed piece.
#[derive(Clone, Copy, Debug)]
struct PackedPiece {
    kernel: WalkKernel,
    /// Room for its stored parameters ([`piece_room`]).
    room: u32,
    /// The curve jumps after it: its end point is a vertex too
    /// ([`crate::shader_constants::PIECE_BEFORE_JUMP`]).
    before_jump: bool,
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
    pieces: Vec<PackedPiece>,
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
) -> Result<(), PackingError> {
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
) -> Result<(), PackingError> {
    let degree = pieces.first().map_or(1, |p| p.as_ref().len() - 1);
    if degree > MAX_BEZIER_DEGREE {
        return Err(PackingError::Pack(PackError::DegreeTooHigh {
            curve: i,
            kind: curve.kind(),
            degree,
            max: MAX_BEZIER_DEGREE,
        }));
    }
    if !crate::adaptive::is_valid_tolerance(tol) {
        return Err(PackingError::Adaptive(AdaptiveError::BadCurveTolerance {
            curve: i,
            tol,
        }));
    }
    crate::packing::batch::check_weights::<R>(i, curve)?;
    crate::adaptive::check_range::<R>(i, pieces, tol)?;
    // The weights scaled into range as for the uniform kernels (batch::weight_scale): the
    // curve, the bound and the margin do not change, no weight rounds to zero.
    let weight_factor = crate::packing::batch::weight_scale(
        pieces
            .iter()
            .flat_map(|q| q.as_ref().iter().map(|h| h.w))
            .fold(0.0f64, f64::max),
    );
    // The walk bounds the distance to the pieces; the pieces are within the conversion
    // error of the curve.
    let margin = crate::adaptive::margin::<R>(pieces) + curve.conversion_error();
    if margin >= 0.5 * tol {
        return Err(PackingError::Adaptive(AdaptiveError::BelowPrecision {
            curve: i,
            tol,
            margin,
            precision: R::NAME,
        }));
    }
    let conv = |v: f64, what| -> Result<R, PackingError> {
        let r = R::from_f64(v);
        if r.is_finite() {
            Ok(r)
        } else {
            Err(PackingError::Pack(PackError::OutOfRange {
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
    let mut push_piece = |q: &[DVec4], end: f64, before_jump: bool| -> Result<(), PackingError> {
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
        out.pieces.push(PackedPiece {
            kernel,
            room: piece_room(uniform, degree).min(most),
            before_jump,
        });
        out.knots.push(conv(end, "parameter")?);
        Ok(())
    };
    let mut corners = [[0.0f64; 4]; MAX_BEZIER_DEGREE + 1];
    for (j, (q, w)) in pieces.iter().zip(breaks.windows(2)).enumerate() {
        let q = q.as_ref();
        let jumps = crate::cpu::convert::jumps_between(
            q,
            pieces.get(j + 1).map_or(&[][..], |next| next.as_ref()),
        );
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
            push_piece(q, w[1], jumps)?;
            continue;
        }
        for k in 0..parts {
            let (s0, s1) = (k as f64 / parts as f64, (k + 1) as f64 / parts as f64);
            let end = if k + 1 == parts {
                w[1]
            } else {
                w[0] + (w[1] - w[0]) * s1
            };
            push_piece(&bezier::restrict(q, s0, s1), end, jumps && k + 1 == parts)?;
        }
    }
    if let Some(k) = out.knots[first_knot..]
        .windows(2)
        .position(|w| w[0] >= w[1])
    {
        return Err(PackingError::Pack(PackError::CollapsedKnots {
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
) -> Result<PackedChunk<R>, (bool, PackingError)> {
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
            Err(e @ PackingError::Pack(PackError::DegreeTooHigh { .. })) => return Err((true, e)),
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
pub(crate) fn pack_adaptive<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    room: Room,
    reuse: Option<AdaptiveBatch<R>>,
) -> Result<AdaptiveBatch<R>, PackingError> {
    use rayon::prelude::*;
    match tolerance {
        Tolerance::Uniform(t) if !crate::adaptive::is_valid_tolerance(*t) => {
            return Err(PackingError::Adaptive(AdaptiveError::BadTolerance(*t)));
        }
        Tolerance::PerCurve(v) => crate::adaptive::check_tolerance_count(curves, v)?,
        Tolerance::Uniform(_) => {}
    }
    let tol_of = |i: usize| match tolerance {
        Tolerance::Uniform(t) => *t,
        Tolerance::PerCurve(v) => v[i],
    };
    let mut chunks: Vec<Result<PackedChunk<R>, (bool, PackingError)>> = curves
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
    // Below 2³¹, so that a piece index leaves the work item's PIECE_BEFORE_JUMP bit free
    // (far beyond what fits in memory: every slot holds a piece of at least two points).
    if slot >= crate::shader_constants::PIECE_BEFORE_JUMP as u64 {
        return Err(PackingError::Adaptive(AdaptiveError::TooManyVertices {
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
        for (k, piece) in chunk.pieces[pieces].iter().enumerate() {
            let key = (degree as u32, piece.kernel);
            let jump = if piece.before_jump {
                crate::shader_constants::PIECE_BEFORE_JUMP
            } else {
                0
            };
            items.push((key, [rec_index as u32, k as u32 | jump, 0, piece.room]));
        }
    }
    items.sort_by_key(|&(key, _)| key);
    for (key, mut item) in items {
        if b.segment_ends + item[3] as u64 > room.budget {
            item[3] = 0;
        }
        item[2] = b.segment_ends as u32;
        b.segment_ends += item[3] as u64;
        if b.groups.last().is_none_or(|g| (g.degree, g.kernel) != key) {
            b.groups.push(PieceGroup {
                degree: key.0,
                kernel: key.1,
                first_item: b.pieces.len() as u32,
                items: 0,
            });
        }
        b.pieces.push(item);
        let g = b.groups.last_mut().expect("group pushed above");
        g.items = b.pieces.len() as u32 - g.first_item;
    }
    if b.controls.len() as u64 > u32::MAX as u64 {
        return Err(PackingError::Pack(PackError::TooLarge {
            what: "control points",
            count: b.controls.len() as u64,
            max: u32::MAX as u64,
        }));
    }
    Ok(b)
}

/// A run of work items of one degree and walk kernel, dispatched together in each pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PieceGroup {
    /// Degree of the pieces.
    pub(crate) degree: u32,
    /// The kernel that walks them.
    pub(crate) kernel: WalkKernel,
    /// Index of the first work item in the piece table.
    pub(crate) first_item: u32,
    /// Work items in the group.
    pub(crate) items: u32,
}

impl PieceGroup {
    /// The group's work items in the piece table.
    pub(crate) fn items_range(&self) -> std::ops::Range<usize> {
        self.first_item as usize..(self.first_item + self.items) as usize
    }
}

/// The bytes each buffer of an adaptive call binds (at least 4, the least a binding
/// holds), planned from its batch before anything is allocated; the outputs follow from
/// the counting pass's total ([`AdaptiveSizes::outputs`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct AdaptiveSizes {
    /// Records (one per curve).
    pub(crate) curves: u64,
    /// Count slots: one per piece or span of every record.
    pub(crate) slots: u64,
    /// Bytes of one real.
    pub(crate) real: u64,
    /// Bindings 0–5: records, control points, knots, tolerances, counts, first vertices.
    pub(crate) records: u64,
    pub(crate) controls: u64,
    pub(crate) knots: u64,
    pub(crate) tolerances: u64,
    pub(crate) counts: u64,
    pub(crate) firsts: u64,
    /// Bindings 8–10: clamp flags, the piece table, the stored parameters.
    pub(crate) clamped: u64,
    pub(crate) pieces: u64,
    pub(crate) segment_ends: u64,
    /// Values of each level of the scan over the counts.
    pub(crate) scan_levels: Vec<u64>,
    /// Dispatch groups of each pass (one descriptor set each).
    pub(crate) groups: u64,
}

/// The emitting pass's outputs for a counted total of vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct EmitSizes {
    /// Vertices the pass writes.
    pub(crate) vertices: u64,
    /// Bytes of the vertices (binding 6).
    pub(crate) positions: u64,
    /// Bytes of the draws (binding 7); the draw count follows at this offset.
    pub(crate) draws: u64,
    /// Bytes of the draws buffer: the draws and their count.
    pub(crate) draws_buffer: u64,
    /// Bytes of the readback: the vertices, then the draws and their count.
    pub(crate) readback: u64,
    /// Draws: one per curve.
    pub(crate) draw_count: u32,
}

impl AdaptiveSizes {
    /// The sizes of `batch`'s buffers.
    pub(crate) fn plan<R: Real>(batch: &AdaptiveBatch<R>) -> AdaptiveSizes {
        let bytes = |b: usize| (b as u64).max(4);
        let curves = batch.records.len() as u64;
        let real = std::mem::size_of::<R>() as u64;
        AdaptiveSizes {
            curves,
            slots: batch.slots,
            real,
            records: bytes(std::mem::size_of_val(batch.records.as_slice())),
            controls: bytes(std::mem::size_of_val(batch.controls.as_slice())),
            knots: bytes(std::mem::size_of_val(batch.knots.as_slice())),
            tolerances: (curves * real).max(4),
            counts: (batch.slots * 4).max(4),
            firsts: (batch.slots * 4).max(4),
            clamped: (curves * 4).max(4),
            pieces: bytes(std::mem::size_of_val(batch.pieces.as_slice())),
            segment_ends: (batch.segment_ends * real).max(4),
            scan_levels: scan_level_sizes(batch.slots),
            groups: batch.groups.len() as u64,
        }
    }

    /// Descriptor sets of a call: two per scan level, and a counting and an emitting set
    /// per group (each binds its own slot of the status).
    pub(crate) fn descriptor_sets(&self) -> u32 {
        (2 * self.scan_levels.len() as u64 + 2 * self.groups) as u32
    }

    /// Bytes between the groups' status slots (8 bytes each, at offsets `alignment`
    /// allows), and the status buffer's size.
    pub(crate) fn status_slots(&self, alignment: u64) -> (u64, u64) {
        let stride = 8u64.next_multiple_of(alignment.max(1));
        (stride, stride * self.groups.max(1))
    }

    /// The outputs of `vertices` counted vertices, refused when the vertices exceed one
    /// storage-buffer range of `max_range` bytes.
    pub(crate) fn outputs(&self, vertices: u64, max_range: u64) -> Result<EmitSizes, PackError> {
        let positions = vertices * 4 * self.real;
        if positions > max_range {
            return Err(PackError::AdaptiveOutputTooLarge {
                bytes: positions,
                max: max_range,
            });
        }
        let draws = self.curves * std::mem::size_of::<DrawIndirect>() as u64;
        Ok(EmitSizes {
            vertices,
            positions,
            draws,
            draws_buffer: draws + 4,
            readback: positions + draws + 4,
            draw_count: self.curves as u32,
        })
    }
}

/// Each curve's first vertex and vertex count, and the total, from the scan's per-slot
/// counts and first vertices.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct CurveVertexRanges {
    /// First vertex of each curve (caller's order).
    pub(crate) first: Vec<u32>,
    /// Vertices of each curve.
    pub(crate) count: Vec<u32>,
    /// Vertices in all.
    pub(crate) total: u64,
}

/// [`CurveVertexRanges`] of `records` from the counts and the exclusive scan of them.
pub(crate) fn curve_vertex_ranges(
    records: &[CurveRecord],
    counts: &[u32],
    firsts: &[u32],
) -> CurveVertexRanges {
    let total = firsts.last().map_or(0, |&f| f as u64) + counts.last().map_or(0, |&c| c as u64);
    let mut ranges = CurveVertexRanges {
        first: vec![0; records.len()],
        count: vec![0; records.len()],
        total,
    };
    for r in records {
        let slots = r.sample_offset as usize..(r.sample_offset + r.span_count) as usize;
        ranges.first[r.curve as usize] = firsts[slots.start];
        ranges.count[r.curve as usize] = counts[slots].iter().sum();
    }
    ranges
}

pub(crate) fn grid(items: u64, local: u64, max_x: u64) -> [u32; 2] {
    let groups = items.div_ceil(local).max(1);
    let x = groups.min(max_x);
    [x as u32, groups.div_ceil(x) as u32]
}

/// The sizes of the scan's levels over `values` values: level k holds
/// ceil(values / SCAN_BLOCK^k) values, down to a level of one block (at least one
/// block-scan step, also for a single value).
pub fn scan_level_sizes(values: u64) -> Vec<u64> {
    let mut sizes = vec![values];
    loop {
        let next = sizes.last().expect("one level").div_ceil(SCAN_BLOCK);
        sizes.push(next);
        if next <= 1 {
            return sizes;
        }
    }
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
                        let items = &b.pieces[g.items_range()];
                        items
                            .iter()
                            .filter(|it| it[0] == r)
                            .map(|it| (it[1], g.kernel as u32, it[3]))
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
                Err(PackingError::Pack(PackError::DegreeTooHigh { curve, .. })) => {
                    ("degree", curve)
                }
                Err(PackingError::Adaptive(AdaptiveError::BelowPrecision { curve, .. })) => {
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
            Curve::bezier((0..8).map(|k| p(k as f64, (k % 2) as f64)).collect()).unwrap(),
            Curve::bezier((0..9).map(|k| p(k as f64, (k % 2) as f64)).collect()).unwrap(),
        ];
        let batch = pack_adaptive::<f32>(&curves, &Tolerance::Uniform(1e-3), Room::UNLIMITED, None)
            .unwrap();
        let groups: Vec<(u32, WalkKernel)> =
            batch.groups.iter().map(|g| (g.degree, g.kernel)).collect();
        assert_eq!(
            groups,
            [
                (1, WalkKernel::Low),
                (2, WalkKernel::Low),
                (3, WalkKernel::Low),
                (3, WalkKernel::Cubic),
                (5, WalkKernel::Small),
                (7, WalkKernel::Small),
                (8, WalkKernel::General),
            ]
        );
    }
    /// The planned sizes are the batch's bytes (at least 4), the outputs refused past one
    /// storage range, and the curves' ranges sums of their slots.
    #[test]
    fn adaptive_sizes_and_curve_ranges() {
        let p = |x: f64, y: f64| vec![x, y];
        let curves = vec![
            Curve::bezier(vec![p(0.0, 0.0), p(1.0, 2.0), p(2.0, -1.0), p(3.0, 0.0)]).unwrap(),
            Curve::bezier(vec![p(0.0, 0.0), p(1.0, 1.0)]).unwrap(),
        ];
        let batch = pack_adaptive::<f32>(&curves, &Tolerance::Uniform(1e-3), Room::UNLIMITED, None)
            .unwrap();
        let sizes = AdaptiveSizes::plan(&batch);
        assert_eq!(sizes.curves, 2);
        assert_eq!(sizes.real, 4);
        assert_eq!(sizes.records, 2 * std::mem::size_of::<CurveRecord>() as u64);
        assert_eq!(sizes.controls, batch.controls.len() as u64 * 16);
        assert_eq!(sizes.counts, batch.slots * 4);
        assert_eq!(sizes.tolerances, 8);
        assert_eq!(sizes.scan_levels, scan_level_sizes(batch.slots));
        assert_eq!(
            sizes.descriptor_sets(),
            (2 * sizes.scan_levels.len() + 2 * batch.groups.len()) as u32
        );
        assert_eq!(sizes.status_slots(64), (64, 64 * batch.groups.len() as u64));
        assert_eq!(sizes.status_slots(4).0, 8);
        let out = sizes.outputs(100, 1600).unwrap();
        assert_eq!(
            out,
            EmitSizes {
                vertices: 100,
                positions: 1600,
                draws: 32,
                draws_buffer: 36,
                readback: 1636,
                draw_count: 2,
            }
        );
        assert!(matches!(
            sizes.outputs(101, 1600),
            Err(PackError::AdaptiveOutputTooLarge {
                bytes: 1616,
                max: 1600,
            })
        ));
        // Two records of 2 and 1 slots, the second curve first in the slots.
        let record = |curve, sample_offset, span_count| CurveRecord {
            curve,
            sample_offset,
            span_count,
            ..CurveRecord::default()
        };
        let records = [record(0, 1, 2), record(1, 0, 1)];
        let ranges = curve_vertex_ranges(&records, &[4, 5, 6], &[0, 4, 9]);
        assert_eq!(
            ranges,
            CurveVertexRanges {
                first: vec![4, 0],
                count: vec![11, 4],
                total: 15,
            }
        );
    }
}
