//! Structs shared with the shaders, defined once here and mirrored in
//! `shaders/include/interface.glsl`. `tests/shader_reflection.rs` checks size and field
//! offsets of each against naga's reflection of the compiled SPIR-V.

use bytemuck::{Pod, Zeroable};

/// One curve of a dispatch (see the shader file for the meaning per kernel family).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct CurveRecord {
    /// Index of the first control point in the control-point buffer.
    pub first_control: u32,
    /// Index of the first knot (B-spline) or break (piecewise Bézier) in the knot buffer.
    pub first_knot: u32,
    /// Bézier pieces, or B-spline control points.
    pub span_count: u32,
    /// Uniform samples of this curve (≥ 2).
    pub samples: u32,
    /// Index of the curve's first output vertex in the whole batch.
    pub first_vertex: u32,
    /// Samples of the records before this one in its group (per-sample mapping).
    pub sample_offset: u32,
    /// Per-curve flags (reserved, 0).
    pub flags: u32,
    /// Index of the curve in the caller's input order.
    pub curve: u32,
}

/// Push constants of every compute kernel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct DispatchParams {
    /// First record of this dispatch in the record buffer.
    pub first_record: u32,
    /// Records (curves) in this dispatch.
    pub record_count: u32,
    /// [`FLAG_WRITE_D1`] | [`FLAG_WRITE_D2`].
    pub flags: u32,
    /// Batch vertex index of element 0 of the bound output ranges.
    pub vertex_base: u32,
    /// Record index of element 0 of the bound record range.
    pub record_base: u32,
    /// Control-point index of element 0 of the bound control range.
    pub control_base: u32,
    /// Knot index of element 0 of the bound knot range.
    pub knot_base: u32,
    /// With the caller's vertex layout: the word of the bound output range where the
    /// dispatch's first vertex (`vertex_base`) starts (the range starts aligned, the
    /// caller's vertices need not).
    pub layout_word_base: u32,
    /// Adaptive emitting pass: the vertices the output holds. A curve that would end past
    /// it writes nothing but an empty draw, and is counted in the status.
    pub vertex_capacity: u32,
}

/// Write first derivatives.
pub const FLAG_WRITE_D1: u32 = 1;
/// Write second derivatives.
pub const FLAG_WRITE_D2: u32 = 2;

/// The [`FLAG_WRITE_D1`] / [`FLAG_WRITE_D2`] flags of a derivative order.
pub fn derivative_flags(derivatives: u8) -> u32 {
    match derivatives {
        0 => 0,
        1 => FLAG_WRITE_D1,
        _ => FLAG_WRITE_D1 | FLAG_WRITE_D2,
    }
}

/// Specialisation constant ids shared by all kernels.
pub mod spec {
    /// Polynomial degree of the curves of one dispatch.
    pub const DEGREE: u32 = 0;
    /// Work-to-invocation mapping, see [`super::Mapping`].
    pub const MAPPING: u32 = 1;
    /// Pass of a multi-pass kernel (adaptive: count or emit; scan: block scan or add).
    pub const PASS: u32 = 2;
    /// Samples one invocation of a uniform kernel evaluates, [`super::samples_per_item`].
    pub const SAMPLES_PER_ITEM: u32 = 3;
    /// Uniform kernels: 0 writes the canonical outputs, 1 the caller's vertex layout
    /// ([`crate::packing::layout::VertexLayout`]); the six after it are that layout in
    /// 4-byte words.
    pub const OUTPUT_LAYOUT: u32 = 4;
    /// Words per vertex of the caller's layout.
    pub const LAYOUT_STRIDE: u32 = 5;
    /// Word of the position in a vertex.
    pub const LAYOUT_POSITION: u32 = 6;
    /// f32 components of the position (2, 3, or 4 with w = 1).
    pub const LAYOUT_POSITION_COMPONENTS: u32 = 7;
    /// Word of the parameter t, or [`super::LAYOUT_ABSENT`].
    pub const LAYOUT_PARAM: u32 = 8;
    /// Word of the first derivative (3 f32), or [`super::LAYOUT_ABSENT`].
    pub const LAYOUT_D1: u32 = 9;
    /// Word of the second derivative (3 f32), or [`super::LAYOUT_ABSENT`].
    pub const LAYOUT_D2: u32 = 10;
}

/// An attribute the caller's vertex layout does not have (its word offset).
pub const LAYOUT_ABSENT: u32 = u32::MAX;

/// lavapipe's (gallivm's) loop budget: every pass through any loop of a shader, by one
/// vector of invocations, counts against one counter per vector that starts at this value;
/// when it runs out, every loop of those invocations ends at its next pass, silently.
pub const LOOP_BUDGET: u64 = 65_535;

/// The most samples an invocation of [`Mapping::PerCurve`] takes, whatever the curves: a
/// longer run gives no measurable speed on lavapipe (BENCHMARKS.md).
const MAX_SAMPLES_PER_ITEM: u32 = 1024;

/// `ceil(log2(n))`, 0 for n ≤ 1.
fn ceil_log2(n: u32) -> u32 {
    if n <= 1 {
        0
    } else {
        u32::BITS - (n - 1).leading_zeros()
    }
}

/// The most iterations the kernels' piece search (`gallop` of
/// `shaders/include/bindings.glsl`, [`crate::counterparts::bindings::gallop`]) takes over `n` candidates:
/// `2·floor(log2 n) + 1` (0 for one candidate): at most `floor(log2 n)` probes that fail
/// while galloping (each doubles the stride), one that holds, and a bisection of a gap no
/// wider than the last stride.
pub fn search_iterations(n: u32) -> u32 {
    if n <= 1 { 0 } else { 2 * n.ilog2() + 1 }
}

/// What the run length of the per-curve mapping depends on: the extremes of a dispatch's
/// curves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RunShape {
    /// The most pieces (Bézier kernel) or spans (B-spline kernel) of a curve.
    pub max_spans: u32,
    /// The fewest samples of a curve (at least 2).
    pub min_samples: u32,
}

impl RunShape {
    /// The shape of the curves `records` (of one dispatch).
    pub fn of(records: &[CurveRecord]) -> RunShape {
        RunShape {
            max_spans: records.iter().map(|r| r.span_count).max().unwrap_or(1),
            min_samples: records.iter().map(|r| r.samples).min().unwrap_or(2),
        }
    }
}

/// An upper bound on lavapipe's loop count (see [`LOOP_BUDGET`]) for one vector of `lanes`
/// invocations of the per-curve mapping, each evaluating a run of `samples` consecutive
/// samples of curves of the given shape.
///
/// A loop entered by the vector costs one pass more than its busiest lane's iterations (a
/// pass with no lane active included). With `R = samples / min_samples + 2` records a run
/// can touch, `B = ceil(log2 max_spans)` bisection steps for the last non-empty span, and
/// `G = 2·B + 1` piece-search iterations ([`search_iterations`]):
/// - the record search (at most 32 steps) and the call of the other loop variant, whose
///   six loops each run one pass with no lane active: 33 + 6;
/// - the record loop: `VR = R + 1` passes, each with a bisection of `B + 1` passes;
/// - the piece loop: `VP` passes over all its entries, at most `VR + lanes·samples` (every
///   lane iteration evaluates a sample) and at most `VR·(1 + max_spans)` (a record's
///   pieces are each entered once), each with a search of `G + 1` passes and two sample
///   loops that together take `2·VP + lanes·samples` passes.
///
/// The sum grows with `samples`, so [`samples_per_item`] bisects for the longest run.
pub fn per_curve_loop_bound(samples: u32, shape: RunShape, lanes: u32) -> u64 {
    let (s, lanes) = (samples as u64, lanes.max(1) as u64);
    let bits = ceil_log2(shape.max_spans) as u64;
    let (bisect, search) = (bits, 2 * bits + 1);
    let records = s / shape.min_samples.max(2) as u64 + 2;
    let record_passes = records + 1;
    let piece_passes =
        (record_passes + lanes * s).min(record_passes * (1 + shape.max_spans.max(1) as u64));
    33 + 6 + record_passes * (1 + bisect + 1) + piece_passes * (1 + search + 1 + 2) + lanes * s
}

/// Samples one invocation evaluates: 1 for [`Mapping::PerSample`]; for
/// [`Mapping::PerCurve`] the longest run (at most 1,024, fewer above degree 3:
/// `16384 / (degree + 1)²`) whose [`per_curve_loop_bound`] stays within [`LOOP_BUDGET`]
/// for curves of `shape` on a device whose subgroups have `lanes` invocations. Such a run
/// cannot reach lavapipe's budget with any input, so no loop ends early and no vertex is
/// left unwritten or wrong.
///
/// ```
/// use curvetess::packing::interface::{Mapping, RunShape, samples_per_item};
/// // Curves of 13 spans and 64 samples, or one-piece curves of 2, on an 8-lane device: the
/// // longest run.
/// let ordinary = RunShape { max_spans: 13, min_samples: 64 };
/// assert_eq!(samples_per_item(3, Mapping::PerCurve, ordinary, 8), 1024);
/// let single = RunShape { max_spans: 1, min_samples: 2 };
/// assert_eq!(samples_per_item(3, Mapping::PerCurve, single, 8), 1024);
/// // Curves of 70,000 spans with 2 samples: shorter runs, so that no search can exhaust
/// // the budget.
/// let long = RunShape { max_spans: 70_000, min_samples: 2 };
/// assert!(samples_per_item(1, Mapping::PerCurve, long, 8) < 256);
/// assert_eq!(samples_per_item(3, Mapping::PerSample, long, 8), 1);
/// ```
pub fn samples_per_item(degree: u32, mapping: Mapping, shape: RunShape, lanes: u32) -> u32 {
    match mapping {
        Mapping::PerSample => 1,
        Mapping::PerCurve => {
            let cap = (16384 / ((degree + 1) * (degree + 1))).clamp(1, MAX_SAMPLES_PER_ITEM);
            // The bound grows with the run: bisect for the longest that fits.
            let (mut lo, mut hi) = (1u32, cap);
            while lo < hi {
                let mid = hi - (hi - lo) / 2;
                if per_curve_loop_bound(mid, shape, lanes) <= LOOP_BUDGET {
                    lo = mid;
                } else {
                    hi = mid - 1;
                }
            }
            lo
        }
    }
}

/// How work maps to invocations; the fastest choice depends on the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Mapping {
    /// One invocation per curve, looping over its samples (lavapipe: 40× faster).
    PerCurve = 0,
    /// One invocation per sample, adjacent lanes writing adjacent vertices.
    PerSample = 1,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_stay_within_the_loop_budget_for_every_piece_count() {
        for lanes in [1, 4, 8, 16, 32, 64, 128] {
            for degree in [1, 2, 3, 4, 7, 15, 31] {
                let cap = (16384 / ((degree + 1) * (degree + 1))).clamp(1, 1024);
                for min_samples in [2, 3, 5, 64, 100_000] {
                    let mut previous = u32::MAX;
                    for bits in 0..=32u32 {
                        let max_spans = if bits == 32 { u32::MAX } else { 1u32 << bits };
                        let shape = RunShape {
                            max_spans,
                            min_samples,
                        };
                        let run = samples_per_item(degree, Mapping::PerCurve, shape, lanes);
                        assert!(run >= 1);
                        assert!(
                            per_curve_loop_bound(run, shape, lanes) <= LOOP_BUDGET,
                            "lanes {lanes} degree {degree} {shape:?}: run {run}"
                        );
                        // The longest such run: one more sample would not fit (or the cap).
                        assert!(
                            run == cap || per_curve_loop_bound(run + 1, shape, lanes) > LOOP_BUDGET
                        );
                        // More pieces never lengthen the run.
                        assert!(run <= previous);
                        previous = run;
                        assert_eq!(
                            samples_per_item(degree, Mapping::PerSample, shape, lanes),
                            1
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn search_iterations_by_count() {
        assert_eq!(search_iterations(0), 0);
        assert_eq!(search_iterations(1), 0);
        assert_eq!(search_iterations(2), 3);
        assert_eq!(search_iterations(3), 3);
        assert_eq!(search_iterations(4), 5);
        assert_eq!(search_iterations(u32::MAX), 63);
        // The per-curve bound counts 2·ceil(log2 n) + 1, never less than this.
        for n in 1..5000u32 {
            assert!(search_iterations(n) <= 2 * ceil_log2(n) + 1);
        }
    }
}
