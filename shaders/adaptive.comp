#version 460
// Adaptive tessellation of (rational) Bézier pieces to a guaranteed tolerance. Each piece
// is walked with steps whose sub-curve passes a proven deviation test (trials predicted
// from the bound's scaling with the step), never shorter than the uniform step Wang's
// formula guarantees for the piece (see src/adaptive.rs for the bounds). PASS 0 walks
// every piece, counts its vertices and stores the local parameter of each (but the first)
// in the piece's range of segment_ends, whose room the host sizes from the piece's uniform
// count (the walk's most segments); after an exclusive scan of the counts (in curve
// order), PASS 1 evaluates exactly those vertices at the stored parameters (a piece whose
// walk outgrew its room is walked again instead), and the last piece of each curve writes
// its end point and its indirect draw.
// One invocation per piece; the host splits pieces so that no walk needs more than a few
// hundred steps, which keeps every invocation inside lavapipe's budget of 65535 loop
// iterations (it silently ends loops beyond it); a walk that still ends early is flagged.
// CPU counterpart: src/adaptive.rs (walk_piece, deviation_bound) and
// src/counterparts/adaptive.rs (emit_cpu).
#extension GL_GOOGLE_include_directive : require
// Any degree and weights, the piece in named variables written out for up to 32 points
// (adaptive.glsl, point_lists.glsl); the host sends polynomial cubic pieces to
// adaptive_cubic.comp and every other piece of degree 1 to 3 to adaptive_unrolled.comp
// (the same walk written out for those degrees, whose pipelines lavapipe creates several
// times faster).
#define ADAPTIVE_CUBIC 0
#define ADAPTIVE_UNROLLED 0
#include "adaptive.glsl"
