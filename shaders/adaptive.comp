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
// its end point and its indirect draw (a piece before a jump writes its end point too).
// One invocation per piece; the host splits pieces so that no walk needs more than a few
// hundred steps, which keeps every invocation inside lavapipe's budget of 65535 loop
// iterations (it silently ends loops beyond it); a walk that still ends early is flagged.
// CPU counterpart: src/adaptive.rs (walk_piece, deviation_bound) and
// src/counterparts/adaptive.rs (emit_cpu).
#extension GL_GOOGLE_include_directive : require
// One source, two bodies (shaders/modules.txt): by default any degree and weights, the
// piece in named variables written out for the module's MAX_POINTS (point_lists.glsl: 32,
// 8 or 4 points; the fewer, the faster lavapipe creates the pipelines); ADAPTIVE_CUBIC=1
// polynomial cubics, their sub-curve bound in closed form (adaptive::Cubic). The host
// (packing::adaptive::WalkKernel) sends each piece to one module.
#ifndef ADAPTIVE_CUBIC
#define ADAPTIVE_CUBIC 0
#endif
#include "interface.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) readonly buffer Records { CurveRecord records[]; };
layout(set = 0, binding = 1, std430) readonly buffer Controls { VEC4 controls[]; };
layout(set = 0, binding = 2, std430) readonly buffer Knots { REAL knots[]; };
// Tolerance of each curve (input order), less the rounding margin.
layout(set = 0, binding = 3, std430) readonly buffer Tolerances { REAL tolerances[]; };
// Vertex count of each piece slot (curves in input order, their pieces in order; the last
// piece, and a piece before a jump, counts its end point); PASS 0 writes it. Records hold their first slot in
// `sample_offset`.
layout(set = 0, binding = 4, std430) buffer Counts { uint counts[]; };
// First vertex of each piece slot: the exclusive scan of counts.
layout(set = 0, binding = 5, std430) buffer Firsts { uint firsts[]; };
// (x, y, z, t) per vertex; PASS 1 writes it.
layout(set = 0, binding = 6, std430) buffer Positions { VEC4 positions[]; };
// VkDrawIndirectCommand per curve: vertexCount, instanceCount, firstVertex, firstInstance.
layout(set = 0, binding = 7, std430) buffer Draws { uvec4 draws[]; };
// Per curve: 2 when a piece hit the segment cap, 3 when a walk ended early (device limit).
layout(set = 0, binding = 8, std430) buffer Clamped { uint clamped[]; };
// The dispatch's work items: (record, piece, first stored parameter, stored parameters it
// may hold) per invocation.
layout(set = 0, binding = 9, std430) readonly buffer Pieces { uvec4 pieces[]; };
// The local parameter of every vertex but the first of each walk (the end of every segment
// but the last), written by PASS 0 at the work item's range, read by PASS 1.
layout(set = 0, binding = 10, std430) buffer SegmentEnds { REAL segment_ends[]; };
// PASS 1: the vertices the batch needs (the largest end of any curve) and the curves that
// did not fit params.vertex_capacity (packing::adaptive::AdaptiveStatus).
layout(set = 0, binding = 11, std430) buffer Status { uint needed_vertices; uint curves_not_fitted; };

layout(push_constant) uniform Push { DispatchParams params; };

// MAX_SEGMENTS_PER_PIECE, MAX_SHRINKS, MAX_GROW, LEAST_SHRINK and MOST_SHRINK
// (adaptive::SHRINK_RANGE), FINISH and the clamp codes: src/shader_constants.rs.
#include "constants.glsl"

#ifdef CURVETESS_F64
#define VEC3 dvec3
#else
#define VEC3 vec3
#endif

#if !ADAPTIVE_CUBIC
// The length of v's xyz, for the kernels that restrict (all but the cubic one).
REAL norm3(VEC4 v) {
    precise REAL sq = v.x * v.x + v.y * v.y + v.z * v.z;
    return sqrt(sq);
}
#endif

#if !ADAPTIVE_CUBIC
// The counting and the emitting pass are separate pipelines and must take the same steps:
// everything the walk decides on is `precise` (no fused multiply-adds the compiler might
// use in one pipeline and not the other), which also makes it match the CPU counterpart.
// The piece (q), its restriction (sub) and a working copy (w) are named variables, the
// loops over their indices written out statement by statement (point_lists.glsl, which
// the build generates for the module's MAX_POINTS), each statement guarded by DEGREE, in
// the loops' order: the CPU counterpart's loops.
#include "point_lists.glsl"
VEC4 POINT_VARIABLES(q);
VEC4 POINT_VARIABLES(sub);
VEC4 POINT_VARIABLES(w);

#define SUB_FROM_Q(k) if (DEGREE >= uint(k)) { sub##k = q##k; }
#define W_FROM_SUB(k) if (DEGREE >= uint(k)) { w##k = sub##k; }
#define W_FROM_Q(k) if (DEGREE >= uint(k)) { w##k = q##k; }
#define LAST_OF_W(k) if (DEGREE == uint(k)) { last = w##k; }
#define SUB_LAST(k) if (DEGREE == uint(k)) { sub##k = last; }
// Level j of the left subdivision at s1: w[k] for k ≤ DEGREE − j, then sub[j] = w[0].
#define LEFT_STEP(k, l) \
    if (DEGREE >= uint(k) + level) { precise VEC4 m = mix(w##k, w##l, s1); w##k = m; }
#define LEFT_LEVEL(j) \
    if (DEGREE >= uint(j)) { const uint level = uint(j); EACH_PAIR(LEFT_STEP) sub##j = w0; }
// The level of l = DEGREE … 1 steps of the right subdivision at u: w[k] for k < l, then
// sub[l − 1] = w[l − 1].
#define RIGHT_STEP(k, l) { precise VEC4 m = mix(w##k, w##l, u); w##k = m; }
#define RIGHT_LEVEL(k, l) if (DEGREE >= uint(l)) { FIRST_PAIRS_##l(RIGHT_STEP) sub##k = w##k; }

// sub = q restricted to [s0, s1] (two de Casteljau subdivisions), as adaptive::restrict.
void restrict_piece(REAL s0, REAL s1) {
    EACH_POINT(SUB_FROM_Q)
    if (s1 < REAL(1.0)) {
        EACH_POINT(W_FROM_SUB)
        EACH_LEVEL(LEFT_LEVEL)
    }
    if (s0 > REAL(0.0)) {
        precise REAL u = s0 / s1;
        EACH_POINT(W_FROM_SUB)
        VEC4 last = w0;
        EACH_POINT(LAST_OF_W)
        EACH_PAIR_DOWN(RIGHT_LEVEL)
        EACH_POINT(SUB_LAST)
    }
}

#define W_FROM_SUB_OR_Q(k) if (DEGREE >= uint(k)) { w##k = use_sub ? sub##k : q##k; }
#define W_IS_POLYNOMIAL(k) \
    if (DEGREE >= uint(k)) { polynomial = polynomial && w##k.w == REAL(1.0); }
#define ADVANCES(k, l) \
    if (DEGREE >= uint(l)) { \
        VEC4 d = w##l - w##k; \
        precise REAL dot_c = d.x * chord.x + d.y * chord.y + d.z * chord.z; \
        advancing = advancing && dot_c >= REAL(0.0); \
    }
#define POLYNOMIAL_MAX(i0, i1, i2) \
    if (DEGREE >= uint(i2)) { \
        precise VEC4 d = w##i2 - w##i1 * REAL(2.0) + w##i0; \
        precise REAL v; \
        if (advancing) { \
            precise REAL along = (d.x * chord.x + d.y * chord.y + d.z * chord.z) / (len * len); \
            v = norm3(d - chord * along); \
        } else { \
            v = norm3(d); \
        } \
        m = max(m, v); \
    }
#define CENTRE(k) \
    if (DEGREE >= uint(k)) { \
        precise VEC4 centred = VEC4(w##k.xyz - c.xyz * w##k.w, w##k.w); \
        w##k = centred; \
    }
#define RATIONAL_MAX(i0, i1, i2) \
    if (DEGREE >= uint(i2)) { \
        precise VEC4 d = w##i2 - w##i1 * REAL(2.0) + w##i0; \
        mp = max(mp, norm3(d)); \
        mw = max(mw, abs(d.w)); \
    }
#define RADIUS(k) \
    if (DEGREE >= uint(k)) { \
        r = max(r, norm3(VEC4(w##k.xyz / w##k.w, REAL(0.0)))); \
        wmin = min(wmin, w##k.w); \
    }

// adaptive::deviation_bound of sub[0..=DEGREE] (sharp) or q (not sharp).
REAL deviation_bound(bool use_sub, bool sharp) {
    if (DEGREE < 2u) {
        return REAL(0.0);
    }
    EACH_POINT(W_FROM_SUB_OR_Q)
    precise REAL factor = REAL(DEGREE * (DEGREE - 1u)) / REAL(8.0);
    bool polynomial = true;
    EACH_POINT(W_IS_POLYNOMIAL)
    if (polynomial) {
        VEC4 last = w0;
        EACH_POINT(LAST_OF_W)
        VEC4 chord = last - w0;
        chord.w = REAL(0.0);
        precise REAL len = norm3(chord);
        bool advancing = sharp && len > REAL(0.0);
        EACH_PAIR(ADVANCES)
        precise REAL m = REAL(0.0);
        EACH_TRIPLE(POLYNOMIAL_MAX)
        precise REAL polynomial_bound = factor * m;
        return polynomial_bound;
    }
    precise VEC4 c = VEC4(w0.xyz / w0.w, REAL(0.0));
    EACH_POINT(CENTRE)
    precise REAL mp = REAL(0.0), mw = REAL(0.0), r = REAL(0.0), wmin = w0.w;
    EACH_TRIPLE(RATIONAL_MAX)
    EACH_POINT(RADIUS)
    precise REAL rational_bound = factor * (mp + r * mw) / wmin;
    return rational_bound;
}

#endif


#if ADAPTIVE_CUBIC
// A polynomial cubic in closed form, in named variables (lavapipe turns private arrays
// indexed by loop counters into per-lane gathers and scatters): adaptive::Cubic. The
// control points, their differences Δb_0 (d1_0), Δ²b_0 (d2_0) and Δ³b_0 (d3), and
// H = p'/3, D = p''/6 at the walk's position (start) and at the last trial's end (end).
VEC3 c0, c1, c2, c3;
VEC3 d1_0, d2_0, d3;
VEC3 h_start, d_start, h_end, d_end;

VEC3 lerp3(VEC3 a, VEC3 b, REAL s) {
    precise REAL one_minus = REAL(1.0) - s;
    precise VEC3 r = a * one_minus + b * s;
    return r;
}

REAL dot3(VEC3 a, VEC3 b) {
    precise REAL d = a.x * b.x + a.y * b.y + a.z * b.z;
    return d;
}

REAL length3(VEC3 a) {
    precise REAL sq = a.x * a.x + a.y * a.y + a.z * a.z;
    return sqrt(sq);
}

void cubic_load(uint first) {
    c0 = controls[first].xyz;
    c1 = controls[first + 1u].xyz;
    c2 = controls[first + 2u].xyz;
    c3 = controls[first + 3u].xyz;
    precise VEC3 a = c1 - c0, b = c2 - c1, c = c3 - c2;
    precise VEC3 e = b - a, f = c - b;
    precise VEC3 g = f - e;
    d1_0 = a;
    d2_0 = e;
    d3 = g;
}

// (H, D) at t into (h_end, d_end), in power form: D(t) = Δ²b_0 + t·Δ³b_0 and
// H(t) = Δb_0 + t·(Δ²b_0 + D(t)).
void cubic_end(REAL t) {
    precise VEC3 d = d2_0 + d3 * t;
    precise VEC3 h = d1_0 + (d2_0 + d) * t;
    h_end = h;
    d_end = d;
}

// deviation_bound(q, false) of the cubic, as the generic function computes it.
REAL cubic_uniform_bound() {
    precise VEC3 a = c2 - c1 * REAL(2.0) + c0;
    precise VEC3 b = c3 - c2 * REAL(2.0) + c1;
    precise REAL m = max(max(REAL(0.0), length3(a)), length3(b));
    precise REAL bound = REAL(0.75) * m;
    return bound;
}

// The sharp bound of the cubic restricted to [s, t], h = t - s (Cubic::bound).
REAL cubic_bound(REAL t, REAL h) {
    cubic_end(t);
    precise VEC3 mid = h_start + d_start * h;
    precise VEC3 chord = h_start + mid + h_end;
    precise REAL len2 = dot3(chord, chord);
    bool advancing = len2 > REAL(0.0) && dot3(h_start, chord) >= REAL(0.0)
        && dot3(mid, chord) >= REAL(0.0) && dot3(h_end, chord) >= REAL(0.0);
    // The second differences' parts normal to the chord (all of them when the polygon
    // does not advance); one division and one square root for both.
    precise VEC3 a = d_start, b = d_end;
    if (advancing) {
        precise REAL inv = REAL(1.0) / len2;
        precise VEC3 pa = d_start - chord * (dot3(d_start, chord) * inv);
        precise VEC3 pb = d_end - chord * (dot3(d_end, chord) * inv);
        a = pa;
        b = pb;
    }
    precise REAL sa = dot3(a, a), sb = dot3(b, b);
    precise REAL m = sqrt(sb > sa ? sb : sa);
    precise REAL bound = REAL(0.75) * (h * h) * m;
    return bound;
}

// The first trial of a walk: the step whose bound, from the walk's start alone
// (0.75·h²·|D(0)| normal to H(0)), would just reach tol; 1 (the whole piece) when that
// is zero (Cubic::first_step).
REAL cubic_first_step(REAL tol) {
    precise REAL hh = dot3(h_start, h_start);
    precise VEC3 n = d_start;
    if (hh > REAL(0.0)) {
        precise VEC3 normal = d_start - h_start * (dot3(d_start, h_start) / hh);
        n = normal;
    }
    precise REAL b = REAL(0.75) * sqrt(dot3(n, n));
    precise REAL step = b > REAL(0.0) ? sqrt(tol / b) : REAL(1.0);
    return step;
}

// de Casteljau of the cubic at s (polynomial: no division).
VEC3 cubic_point(REAL s) {
    precise VEC3 a = lerp3(c0, c1, s), b = lerp3(c1, c2, s), c = lerp3(c2, c3, s);
    precise VEC3 d = lerp3(a, b, s), e = lerp3(b, c, s);
    precise VEC3 p = lerp3(d, e, s);
    return p;
}

#endif

// The global parameter of local s in a piece spanning [t0, t1].
REAL piece_param(REAL t0, REAL t1, REAL s) {
    return s == REAL(0.0) ? t0 : t0 + (t1 - t0) * s;
}

// The global parameter of local s in piece `piece` of `rec`.
REAL global_param(CurveRecord rec, uint piece, REAL s) {
    return piece_param(knots[rec.first_knot + piece], knots[rec.first_knot + piece + 1u], s);
}

// de Casteljau of the piece at s, projected (adaptive::point_at).
VEC4 point_at(REAL s, REAL t) {
#if ADAPTIVE_CUBIC
    return VEC4(cubic_point(s), t);
#else
    // In w (restrict_piece and deviation_bound fill it before each use).
    bool polynomial = true;
#define Q_IS_POLYNOMIAL(k) \
    if (DEGREE >= uint(k)) { polynomial = polynomial && q##k.w == REAL(1.0); }
#define POINT_STEP(k, l) { precise VEC4 m = mix(w##k, w##l, s); w##k = m; }
#define POINT_LEVEL(k, l) if (DEGREE >= uint(l)) { FIRST_PAIRS_##l(POINT_STEP) }
    EACH_POINT(Q_IS_POLYNOMIAL)
    EACH_POINT(W_FROM_Q)
    EACH_PAIR_DOWN(POINT_LEVEL)
    return polynomial ? VEC4(w0.xyz, t) : VEC4(w0.xyz / w0.w, t);
#endif
}

void load_piece(CurveRecord rec, uint piece) {
#if ADAPTIVE_CUBIC
    cubic_load(rec.first_control + piece * 4u);
#else
    uint first = rec.first_control + piece * (DEGREE + 1u);
#define Q_LOAD(k) if (DEGREE >= uint(k)) { q##k = controls[first + uint(k)]; }
    EACH_POINT(Q_LOAD)
#endif
}

// adaptive::walk_piece and walk: counts the segments of the loaded piece and, when
// `emit`, writes the start of every segment from vertex `v`; when `store`, writes the end
// of every segment but the last to segment_ends[ends..] (at most `room` of them). Returns
// the count; sets `capped`. Trials are predicted from the bound's scaling; only passed
// trials or the certified uniform step are taken.
uint walk_piece(CurveRecord rec, uint piece, REAL tol, bool emit, uint v, uint limit, bool store, uint ends, uint room, inout bool capped, inout bool incomplete) {
#if ADAPTIVE_CUBIC
    precise REAL bound0 = cubic_uniform_bound();
#else
    precise REAL bound0 = deviation_bound(false, false);
#endif
    precise REAL n = ceil(sqrt(bound0 / tol));
    uint uniform_count;
    if (!(n <= REAL(MAX_SEGMENTS_PER_PIECE))) {
        uniform_count = MAX_SEGMENTS_PER_PIECE;
        capped = true;
    } else {
        uniform_count = max(uint(n), 1u);
    }
    precise REAL hw = REAL(1.0) / REAL(uniform_count);
    precise REAL s = REAL(0.0), h = REAL(1.0), grow = REAL(2.0);
#if ADAPTIVE_CUBIC
    cubic_end(REAL(0.0));
    h_start = h_end;
    d_start = d_end;
    h = cubic_first_step(tol);
    grow = REAL(1.0);
#endif
    uint count = 0u;
    while (s < REAL(1.0)) {
        // `limit` keeps the writes inside the curve's counted range even if the passes ever
        // disagreed (they take the same steps: see `precise` above).
        if (emit && v + count < limit) {
            positions[v + count] = point_at(s, global_param(rec, piece, s));
        }
        count++;
        precise REAL rest = REAL(1.0) - s;
        precise REAL first = h * grow;
        precise REAL step = first * FINISH < rest ? first : rest;
        uint shrinks = 0u;
        bool tested = false;
        while (!(step <= hw) && shrinks < MAX_SHRINKS) {
            precise REAL t = step == rest ? REAL(1.0) : s + step;
            precise REAL bound;
#if ADAPTIVE_CUBIC
            bound = cubic_bound(t, step);
#else
            restrict_piece(s, t);
            bound = deviation_bound(true, true);
#endif
            if (bound <= tol) {
                precise REAL g = bound > REAL(0.0) ? sqrt(tol / bound) : MAX_GROW;
                grow = g < MAX_GROW ? g : MAX_GROW;
                tested = true;
                break;
            }
            // `f > LEAST_SHRINK` is false for NaN: a NaN bound shortens by LEAST_SHRINK.
            precise REAL f = sqrt(tol / bound);
            precise REAL f_low = f > LEAST_SHRINK ? f : LEAST_SHRINK;
            precise REAL shrink = f_low < MOST_SHRINK ? f_low : MOST_SHRINK;
            step = step * shrink;
            shrinks++;
        }
        if (!tested) {
            // The uniform step, certified for any sub-interval of the piece.
            step = min(hw, rest);
            grow = REAL(2.0);
        }
        s = step == rest ? REAL(1.0) : s + step;
        // `count - 1` segments end before this one: `room` bounds the writes, the count
        // tells PASS 1 whether they all fit.
        if (store && s < REAL(1.0) && count - 1u < room) {
            segment_ends[ends + count - 1u] = s;
        }
#if ADAPTIVE_CUBIC
        if (!tested) {
            cubic_end(s);
        }
        h_start = h_end;
        d_start = d_end;
#endif
        h = step;
    }
    // Only a loop the device ended leaves the walk short of the piece's end.
    incomplete = incomplete || s < REAL(1.0);
    return count;
}

void main() {
    uint item = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (item >= params.record_count) {
        return;
    }
    uvec4 work_item = pieces[params.first_record + item];
    CurveRecord rec = records[work_item.x];
    uint piece = work_item.y & ~PIECE_BEFORE_JUMP;
    uint ends = work_item.z;
    uint room = work_item.w;
    uint slot = rec.sample_offset + piece;
    bool last_piece = piece + 1u == rec.span_count;
    // The piece's end point is a vertex of its own at the curve's end and before a jump.
    bool writes_end = last_piece || (work_item.y & PIECE_BEFORE_JUMP) != 0u;
    REAL tol = tolerances[rec.curve];
    bool capped = false;
    bool incomplete = false;
    load_piece(rec, piece);
    if (PASS == 0u) {
        uint count = walk_piece(rec, piece, tol, false, 0u, 0u, true, ends, room, capped, incomplete);
        counts[slot] = count + (writes_end ? 1u : 0u);
    } else {
        // A curve writes all of its vertices or, past the capacity, none.
        uint curve_last = rec.sample_offset + rec.span_count - 1u;
        uint curve_end = firsts[curve_last] + counts[curve_last];
        if (last_piece) {
            atomicMax(needed_vertices, curve_end);
        }
        if (curve_end > params.vertex_capacity) {
            if (last_piece) {
                draws[rec.curve] = uvec4(0u, 1u, 0u, rec.curve);
                atomicAdd(curves_not_fitted, 1u);
            }
            return;
        }
        uint first = firsts[slot];
        uint count = counts[slot];
        uint walked = count - (writes_end ? 1u : 0u);
        uint limit = first + walked;
        if (walked - 1u <= room) {
            // The walk's vertices at the parameters PASS 0 stored: no second walk.
            REAL t0 = knots[rec.first_knot + piece];
            REAL t1 = knots[rec.first_knot + piece + 1u];
            positions[first] = point_at(REAL(0.0), t0);
            for (uint k = 1u; k < walked; k++) {
                REAL s = segment_ends[ends + k - 1u];
                positions[first + k] = point_at(s, piece_param(t0, t1, s));
            }
        } else {
            // More segments than the room the host gave the piece: walk again (the same
            // steps: see `precise` above).
            walk_piece(rec, piece, tol, true, first, limit, false, 0u, 0u, capped, incomplete);
        }
        if (writes_end) {
            positions[first + count - 1u] = point_at(REAL(1.0), knots[rec.first_knot + piece + 1u]);
        }
        if (last_piece) {
            uint curve_first = firsts[rec.sample_offset];
            draws[rec.curve] = uvec4(first + count - curve_first, 1u, curve_first, rec.curve);
        }
    }
    if (incomplete) {
        atomicMax(clamped[rec.curve], CLAMP_LOOP_LIMIT);
    } else if (capped) {
        atomicMax(clamped[rec.curve], CLAMP_SEGMENT_CAP);
    }
}
