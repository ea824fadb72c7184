//! Constants the shaders and the host share, written once here. The build script includes
//! this file too and generates `constants.glsl` from [`glsl`], which the shaders include;
//! so a value changed here changes in both, and `tests/shader_reflection.rs` needs no copy.

/// Most segments one Bézier piece may get: keeps every step above the precision of the
/// local parameter (2⁻²⁰ ≫ the f32 ulp of 1), so the walk always advances.
pub const MAX_SEGMENTS_PER_PIECE: u32 = 1 << 20;

/// Most shortenings of one step before the walk takes the uniform step instead (bounds the
/// work per step; the uniform step is certified anyway).
pub const MAX_SHRINKS: u32 = 8;

/// Most growth of the step from one segment to the next.
pub const MAX_GROW: f64 = 4.0;

/// Bounds on the shortening of a failed trial.
pub const SHRINK_RANGE: (f64, f64) = (0.5, 0.875);

/// The first trial is the rest of the piece once the prediction reaches `1/FINISH` of it
/// (no sliver of a last segment).
pub const FINISH: f64 = 1.5;

/// Consecutive values each invocation of `shaders/scan.comp` scans.
pub const SCAN_VALUES_PER_INVOCATION: u32 = 16;

/// Invocations of one workgroup of `shaders/scan.comp`.
pub const SCAN_WORKGROUP: u32 = 64;

/// The clamp flag of a curve one of whose pieces needed more than
/// [`MAX_SEGMENTS_PER_PIECE`] segments (its tolerance is not guaranteed).
pub const CLAMP_SEGMENT_CAP: u32 = 2;

/// The clamp flag of a curve whose walk the device ended early (lavapipe's loop budget):
/// the call fails.
pub const CLAMP_LOOP_LIMIT: u32 = 3;

/// Set in a work item's piece index (the adaptive kernels' piece table) when the curve
/// jumps after the piece (a B-spline or NURBS knot of multiplicity p + 1): the piece's end
/// point is then a vertex of its own, as the last piece's is, and the next piece starts a
/// new polyline at the same parameter.
pub const PIECE_BEFORE_JUMP: u32 = 1 << 31;

/// Most pixels one invocation of `shaders/resolve.comp` loops over (the shader clamps to
/// it): with [`RESOLVE_MAX_SAMPLES`], 16,384 iterations, within lavapipe's 65,535.
pub const RESOLVE_MAX_RUN: u32 = 1024;

/// Most samples per pixel `shaders/resolve.comp` reads (the shader clamps to it).
pub const RESOLVE_MAX_SAMPLES: u32 = 16;

/// `FillParams::paint[0]` (`shaders/render_fill.frag`): a solid colour.
pub const FILL_PAINT_SOLID: u32 = 0;
/// A linear gradient.
pub const FILL_PAINT_LINEAR: u32 = 1;
/// A radial (two-point conical) gradient.
pub const FILL_PAINT_RADIAL: u32 = 2;
/// `FillParams::paint[1]`: the end colours extend.
pub const FILL_SPREAD_PAD: u32 = 0;
/// The gradient repeats mirrored.
pub const FILL_SPREAD_REFLECT: u32 = 1;
/// The gradient repeats.
pub const FILL_SPREAD_REPEAT: u32 = 2;
/// `FillParams::paint[0]` of a mask's step (`shaders/render_composite.frag` with `MASK`):
/// the mask lets content through by its alpha.
pub const FILL_MASK_ALPHA: u32 = 0;
/// By its luminance times its alpha.
pub const FILL_MASK_LUMINANCE: u32 = 1;

/// `StrokeParams::flags` (`shaders/stroke_expand.comp`): round joins (else miter joins).
pub const STROKE_ROUND_JOIN: u32 = 1;
/// `StrokeParams::flags`: round caps (else butt caps).
pub const STROKE_ROUND_CAP: u32 = 2;
/// `StrokeParams::flags`: square caps (half a square beyond each end), where
/// [`STROKE_ROUND_CAP`] is not set; neither is a butt cap.
pub const STROKE_SQUARE_CAP: u32 = 4;
/// `StrokeCurve::flags`: the curve ends where it starts, so its ends are joined, not
/// capped.
pub const STROKE_CURVE_CLOSED: u32 = 1;
/// `StrokeCurve::flags`: `start_tangent` holds the curve's start tangent.
pub const STROKE_CURVE_START_TANGENT: u32 = 2;
/// `StrokeCurve::flags`: `end_tangent` holds the curve's end tangent.
pub const STROKE_CURVE_END_TANGENT: u32 = 4;
/// `StrokeCurve::flags`: every vertex is a corner (a polygon: the overlay's control
/// polygons).
pub const STROKE_CURVE_ALL_CORNERS: u32 = 8;
/// `StrokeCurve::flags`: the corners buffer holds local vertex indices (exact in f32),
/// not parameters: a path's joints, each the last vertex of a segment whose next vertex
/// is the following segment's first (`packing::fill`'s strokes).
pub const STROKE_CURVE_CORNER_VERTICES: u32 = 16;

/// Below this share of the larger of its two squares, a radial gradient's quadratic
/// coefficient `a = |c − f|² − (r − fr)²` is taken as 0: the focal circle touches the end
/// circle (f32 rounds the squares to about 1e-7 of themselves; tiny-skia takes 1/4096
/// for the same test).
pub const RADIAL_FLAT: f64 = 1.0 / 4096.0;

/// `constants.glsl`: every constant above as a GLSL `const`, the reals as `REAL` where the
/// including shader defines it (`interface.glsl`). The reals are exact in f32 and f64, so
/// both precisions of a kernel use the same values as the host.
pub fn glsl() -> String {
    let uints = [
        ("MAX_SEGMENTS_PER_PIECE", MAX_SEGMENTS_PER_PIECE),
        ("MAX_SHRINKS", MAX_SHRINKS),
        ("SCAN_VALUES_PER_INVOCATION", SCAN_VALUES_PER_INVOCATION),
        ("SCAN_WORKGROUP", SCAN_WORKGROUP),
        ("CLAMP_SEGMENT_CAP", CLAMP_SEGMENT_CAP),
        ("CLAMP_LOOP_LIMIT", CLAMP_LOOP_LIMIT),
        ("PIECE_BEFORE_JUMP", PIECE_BEFORE_JUMP),
        ("RESOLVE_MAX_RUN", RESOLVE_MAX_RUN),
        ("RESOLVE_MAX_SAMPLES", RESOLVE_MAX_SAMPLES),
        ("STROKE_ROUND_JOIN", STROKE_ROUND_JOIN),
        ("STROKE_ROUND_CAP", STROKE_ROUND_CAP),
        ("STROKE_SQUARE_CAP", STROKE_SQUARE_CAP),
        ("STROKE_CURVE_CLOSED", STROKE_CURVE_CLOSED),
        ("STROKE_CURVE_START_TANGENT", STROKE_CURVE_START_TANGENT),
        ("STROKE_CURVE_END_TANGENT", STROKE_CURVE_END_TANGENT),
        ("STROKE_CURVE_ALL_CORNERS", STROKE_CURVE_ALL_CORNERS),
        ("STROKE_CURVE_CORNER_VERTICES", STROKE_CURVE_CORNER_VERTICES),
        ("FILL_PAINT_SOLID", FILL_PAINT_SOLID),
        ("FILL_PAINT_LINEAR", FILL_PAINT_LINEAR),
        ("FILL_PAINT_RADIAL", FILL_PAINT_RADIAL),
        ("FILL_SPREAD_PAD", FILL_SPREAD_PAD),
        ("FILL_SPREAD_REFLECT", FILL_SPREAD_REFLECT),
        ("FILL_SPREAD_REPEAT", FILL_SPREAD_REPEAT),
        ("FILL_MASK_ALPHA", FILL_MASK_ALPHA),
        ("FILL_MASK_LUMINANCE", FILL_MASK_LUMINANCE),
    ];
    let reals = [
        ("MAX_GROW", MAX_GROW),
        ("LEAST_SHRINK", SHRINK_RANGE.0),
        ("MOST_SHRINK", SHRINK_RANGE.1),
        ("FINISH", FINISH),
        ("RADIAL_FLAT", RADIAL_FLAT),
    ];
    let mut s = String::from(
        "// @generated by build.rs from src/shader_constants.rs. Do not edit.\n\
         #ifndef CURVETESS_CONSTANTS\n#define CURVETESS_CONSTANTS\n",
    );
    for (name, value) in uints {
        s += &format!("const uint {name} = {value}u;\n");
    }
    s += "#ifdef REAL\n";
    for (name, value) in reals {
        assert_eq!(value as f32 as f64, value, "{name} must be exact in f32");
        s += &format!("const REAL {name} = REAL({value:?});\n");
    }
    s += "#endif\n#endif\n";
    s
}
