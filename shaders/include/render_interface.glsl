// Shader side of the renderer's interface structs. The Rust side is
// src/render/interface.rs, the single definition; a test checks both against naga's
// reflection of the SPIR-V.

// A run of one polyline to stroke. The polyline: vertices first_vertex .. first_vertex +
// count - 1 of the source positions buffer, output slots slot .. slot + count - 1 (one slot
// per polyline vertex), coloured with paints[paint]. This record expands its local
// vertices run_begin .. run_end - 1: runs are short enough for lavapipe's limit of 65535
// loop iterations per invocation (src/render/frame.rs, run_slots).
//
// What the polyline alone cannot tell, from the curve (src/render/outline.rs):
// - order: the curve's place among the frame's strokes; its triangles get the depth
//   order * StrokeParams.depth_step, and the blended strokes' depth test (not equal, then
//   write) paints each sample once per curve however often its own triangles cover it;
// - flags: STROKE_CURVE_* below;
// - corners[first_corner .. first_corner + corner_count - 1]: the parameters, ascending,
//   of the curve's corners (breaks where its tangent turns): the join the stroke asks for
//   goes at a vertex whose parameter is within corner_eps of one (the rounding of the
//   sampled parameters), everywhere else the curve is smooth and its stroke is the union
//   of discs along it, so vertices get round joins; with STROKE_CURVE_CORNER_VERTICES
//   they are local vertex indices instead (a path's segment joints, src/render/
//   shape_strokes.rs), followed by 4 words per joint: the tangent directions (world x,
//   y) arriving at and leaving it;
// - start_tangent.xyz, end_tangent.xyz: the curve's tangent directions at its ends, in
//   world space: caps are square to them and a closed curve's seam is joined by them.
struct StrokeCurve {
    uint first_vertex;
    uint count;
    uint slot;
    uint paint;
    uint run_begin;
    uint run_end;
    uint order;
    uint flags;
    uint first_corner;
    uint corner_count;
    float corner_eps;
    uint reserved0;
    vec4 start_tangent;
    vec4 end_tangent;
};

// StrokeCurve.flags: STROKE_CURVE_* of constants.glsl.

// Push constants of one stroke-expansion dispatch (one chunk of output slots).
struct StrokeParams {
    // World (x, y, z, 1) to clip space; 2D views have w = 1.
    mat4 world_to_clip;
    // Target size in pixels.
    vec2 viewport;
    // Half the stroke width, in pixels.
    float half_width;
    // Longest miter, in half widths, before a miter join becomes a bevel.
    float miter_limit;
    // STROKE_ROUND_JOIN | STROKE_ROUND_CAP or STROKE_SQUARE_CAP.
    uint flags;
    // Triangles of a join or cap fan (a half circle for caps); slots have fan + 6 vertices
    // and fan + 2 triangles.
    uint fan;
    // The dispatch's curves: curves[first_curve .. first_curve + curve_count - 1].
    uint first_curve;
    uint curve_count;
    // The chunk: slots slot_begin .. slot_end - 1; the bound output range starts at
    // slot_begin.
    uint slot_begin;
    uint slot_end;
    // The bound positions range: vertices vertex_base .. vertex_end - 1.
    uint vertex_base;
    uint vertex_end;
    // Points with clip w at most this are behind the camera (0 for 2D views).
    float near_w;
    // Depth of a stroke's triangles per unit of StrokeCurve.order.
    float depth_step;
    uint reserved0;
    uint reserved1;
};

// StrokeParams.flags: STROKE_ROUND_JOIN | STROKE_ROUND_CAP or STROKE_SQUARE_CAP of
// constants.glsl.

// A run of vertices of one paint, for hairlines: vertices from first_vertex up to the next
// run's first_vertex.
struct PaintRun {
    uint first_vertex;
    uint paint;
};

// Push constants of a hairline draw.
struct HairlineParams {
    mat4 world_to_clip;
    // Source vertex of index 0 (the vertex buffer is bound at this vertex).
    uint vertex_base;
    // Entries of Runs.
    uint run_count;
    uint reserved0;
    uint reserved1;
};

// Push constants of one band of the resolve: pixels first_pixel .. pixel_end - 1 of the
// target in row-major order (top row first), the bound output range starting at
// first_pixel; each invocation resolves `run` consecutive pixels.
struct ResolveParams {
    // Target width in pixels.
    uint width;
    uint first_pixel;
    uint pixel_end;
    // Pixels per invocation, at most RESOLVE_MAX_RUN.
    uint run;
    // Samples per pixel, at most RESOLVE_MAX_SAMPLES.
    uint samples;
    uint reserved0;
    uint reserved1;
    uint reserved2;
};


// Push constants of the fill passes (shaders/render_fill.vert, render_cover.vert,
// render_fill.frag): one shape's stencil fans, then its cover rectangle and its paint.
struct FillParams {
    // Pixel (x, y) to clip space: clip = xy * to_clip.xy + to_clip.zw.
    vec4 to_clip;
    // The cover rectangle in pixels: (x0, y0, x1, y1).
    vec4 rect;
    // A solid paint, premultiplied, sRGB-encoded (blended as encoded values, as SVG does).
    vec4 colour;
    // Gradients: linear (x1, y1, x2, y2); radial (cx, cy, r, fr) of the end circle and
    // the focal radius.
    vec4 geometry;
    // Radial gradients: the focal centre (fx, fy).
    vec4 focus;
    // Pixel to gradient coordinates: g = (m.x x + m.z y + o.x, m.y x + m.w y + o.y) with
    // m = from_pixels and o = from_pixels_offset.
    vec4 from_pixels;
    vec4 from_pixels_offset;
    // (FILL_PAINT_*, FILL_SPREAD_* of constants.glsl, first stop, stop count).
    uvec4 paint;
};

// One colour of a gradient: sRGB-encoded, straight alpha (interpolated unpremultiplied),
// at offset.x.
struct GradientStopRecord {
    vec4 colour;
    vec4 offset;
};

// Push constants of a device stroke's draws into the stencil (render_shape_stroke.vert):
// the expansion's output q (expansion coordinates less 1) to clip space,
// (linear.x q.x + linear.z q.y + offset.x, linear.y q.x + linear.w q.y + offset.y).
struct ShapeStrokeParams {
    vec4 linear;
    vec4 offset;
};
