#version 460
// Loops run `for (len = DEGREE; len > 0; len--)`: the form `k + level <= DEGREE` was
// miscompiled by lavapipe (LLVM 15) here and left the arrays unchanged.
//
// Adaptive tessellation of (rational) Bézier pieces to a guaranteed tolerance. Each piece
// is walked with the longest steps whose sub-curve passes a proven deviation test, never
// shorter than the uniform step Wang's formula guarantees for the piece (see
// src/adaptive.rs for the bounds). PASS 0 counts the vertices of every piece; after an
// exclusive scan of the counts (in curve order), PASS 1 walks again and writes exactly
// those vertices, and the last piece of each curve its end point and its indirect draw.
// One invocation per piece; the host splits pieces so that no walk needs more than a few
// hundred steps, which keeps every invocation inside lavapipe's budget of 65535 loop
// iterations (it silently ends loops beyond it); a walk that still ends early is flagged.
// CPU counterpart: src/adaptive.rs (walk_piece, deviation_bound) and
// src/gpu/adaptive.rs (emit_cpu).
#extension GL_GOOGLE_include_directive : require
#include "interface.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) readonly buffer Records { CurveRecord records[]; };
layout(set = 0, binding = 1, std430) readonly buffer Controls { VEC4 controls[]; };
layout(set = 0, binding = 2, std430) readonly buffer Knots { REAL knots[]; };
// Tolerance of each curve (input order), less the rounding margin.
layout(set = 0, binding = 3, std430) readonly buffer Tolerances { REAL tolerances[]; };
// Vertex count of each piece slot (curves in input order, their pieces in order; the last
// piece counts the curve's end point); PASS 0 writes it. Records hold their first slot in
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
// The dispatch's work items: (record, piece) per invocation.
layout(set = 0, binding = 9, std430) readonly buffer Pieces { uvec2 pieces[]; };

layout(push_constant) uniform Push { DispatchParams params; };

const uint MAX_POINTS = 32u;
const uint MAX_SEGMENTS_PER_PIECE = 1048576u;
const uint MAX_SHRINKS = 8u;

// The counting and the emitting pass are separate pipelines and must take the same steps:
// everything the walk decides on is `precise` (no fused multiply-adds the compiler might
// use in one pipeline and not the other), which also makes it match the CPU counterpart.
VEC4 q[MAX_POINTS];
VEC4 sub[MAX_POINTS];
VEC4 work[MAX_POINTS];

REAL norm3(VEC4 v) {
    precise REAL sq = v.x * v.x + v.y * v.y + v.z * v.z;
    return sqrt(sq);
}

// sub = q restricted to [s0, s1] (two de Casteljau subdivisions), as adaptive::restrict.
void restrict_piece(REAL s0, REAL s1) {
    for (uint k = 0u; k <= DEGREE; k++) {
        sub[k] = q[k];
    }
    if (s1 < REAL(1.0)) {
        for (uint k = 0u; k <= DEGREE; k++) {
            work[k] = sub[k];
        }
        for (uint len = DEGREE; len > 0u; len--) {
            for (uint k = 0u; k < len; k++) {
                precise VEC4 m = mix(work[k], work[k + 1u], s1);
                work[k] = m;
            }
            sub[DEGREE + 1u - len] = work[0];
        }
    }
    if (s0 > REAL(0.0)) {
        precise REAL u = s0 / s1;
        for (uint k = 0u; k <= DEGREE; k++) {
            work[k] = sub[k];
        }
        VEC4 last = work[DEGREE];
        for (uint len = DEGREE; len > 0u; len--) {
            for (uint k = 0u; k < len; k++) {
                precise VEC4 m = mix(work[k], work[k + 1u], u);
                work[k] = m;
            }
            sub[len - 1u] = work[len - 1u];
        }
        sub[DEGREE] = last;
    }
}

// adaptive::deviation_bound of sub[0..=DEGREE] (sharp) or q (not sharp).
REAL deviation_bound(bool use_sub, bool sharp) {
    if (DEGREE < 2u) {
        return REAL(0.0);
    }
    for (uint k = 0u; k <= DEGREE; k++) {
        work[k] = use_sub ? sub[k] : q[k];
    }
    precise REAL factor = REAL(DEGREE * (DEGREE - 1u)) / REAL(8.0);
    bool polynomial = true;
    for (uint k = 0u; k <= DEGREE; k++) {
        polynomial = polynomial && work[k].w == REAL(1.0);
    }
    if (polynomial) {
        VEC4 chord = work[DEGREE] - work[0];
        chord.w = REAL(0.0);
        precise REAL len = norm3(chord);
        bool advancing = sharp && len > REAL(0.0);
        for (uint k = 0u; k < DEGREE; k++) {
            VEC4 d = work[k + 1u] - work[k];
            precise REAL dot_c = d.x * chord.x + d.y * chord.y + d.z * chord.z;
            advancing = advancing && dot_c >= REAL(0.0);
        }
        precise REAL m = REAL(0.0);
        for (uint k = 0u; k < DEGREE - 1u; k++) {
            precise VEC4 d = work[k + 2u] - work[k + 1u] * REAL(2.0) + work[k];
            precise REAL v;
            if (advancing) {
                precise REAL along = (d.x * chord.x + d.y * chord.y + d.z * chord.z) / (len * len);
                v = norm3(d - chord * along);
            } else {
                v = norm3(d);
            }
            m = max(m, v);
        }
        precise REAL polynomial_bound = factor * m;
        return polynomial_bound;
    }
    precise VEC4 c = VEC4(work[0].xyz / work[0].w, REAL(0.0));
    for (uint k = 0u; k <= DEGREE; k++) {
        precise VEC4 centred = VEC4(work[k].xyz - c.xyz * work[k].w, work[k].w);
        work[k] = centred;
    }
    precise REAL mp = REAL(0.0), mw = REAL(0.0), r = REAL(0.0), wmin = work[0].w;
    for (uint k = 0u; k < DEGREE - 1u; k++) {
        precise VEC4 d = work[k + 2u] - work[k + 1u] * REAL(2.0) + work[k];
        mp = max(mp, norm3(d));
        mw = max(mw, abs(d.w));
    }
    for (uint k = 0u; k <= DEGREE; k++) {
        r = max(r, norm3(VEC4(work[k].xyz / work[k].w, REAL(0.0))));
        wmin = min(wmin, work[k].w);
    }
    precise REAL rational_bound = factor * (mp + r * mw) / wmin;
    return rational_bound;
}

// The global parameter of local s in piece `piece` of `rec`.
REAL global_param(CurveRecord rec, uint piece, REAL s) {
    REAL t0 = knots[rec.first_knot + piece];
    REAL t1 = knots[rec.first_knot + piece + 1u];
    return s == REAL(0.0) ? t0 : t0 + (t1 - t0) * s;
}

// de Casteljau of q at s, projected.
VEC4 point_at(REAL s, REAL t) {
    precise VEC4 b[MAX_POINTS];
    for (uint k = 0u; k <= DEGREE; k++) {
        b[k] = q[k];
    }
    for (uint len = DEGREE; len > 0u; len--) {
        for (uint k = 0u; k < len; k++) {
            precise VEC4 m = mix(b[k], b[k + 1u], s);
            b[k] = m;
        }
    }
    return VEC4(b[0].xyz / b[0].w, t);
}

void load_piece(CurveRecord rec, uint piece) {
    for (uint k = 0u; k <= DEGREE; k++) {
        q[k] = controls[rec.first_control + piece * (DEGREE + 1u) + k];
    }
}

// adaptive::walk_piece: counts the segments of the loaded piece and, when `emit`, writes
// the start of every segment from vertex `v`. Returns the count; sets `capped`.
uint walk_piece(CurveRecord rec, uint piece, REAL tol, bool emit, uint v, uint limit, inout bool capped, inout bool incomplete) {
    precise REAL bound = deviation_bound(false, false);
    precise REAL n = ceil(sqrt(bound / tol));
    uint uniform_count;
    if (!(n <= REAL(MAX_SEGMENTS_PER_PIECE))) {
        uniform_count = MAX_SEGMENTS_PER_PIECE;
        capped = true;
    } else {
        uniform_count = max(uint(n), 1u);
    }
    precise REAL hw = REAL(1.0) / REAL(uniform_count);
    precise REAL s = REAL(0.0), h = REAL(1.0);
    uint count = 0u;
    while (s < REAL(1.0)) {
        // `limit` keeps the writes inside the curve's counted range even if the passes ever
        // disagreed (they take the same steps: see `precise` above).
        if (emit && v + count < limit) {
            positions[v + count] = point_at(s, global_param(rec, piece, s));
        }
        count++;
        precise REAL rest = REAL(1.0) - s;
        precise REAL step = min(h + h, rest);
        uint shrinks = 0u;
        while (true) {
            if (step <= hw || shrinks == MAX_SHRINKS) {
                step = min(hw, rest);
                break;
            }
            restrict_piece(s, s + step);
            if (deviation_bound(true, true) <= tol) {
                break;
            }
            step = step * REAL(0.75);
            shrinks++;
        }
        s = step == rest ? REAL(1.0) : s + step;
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
    uvec2 work_item = pieces[params.first_record + item];
    CurveRecord rec = records[work_item.x];
    uint piece = work_item.y;
    uint slot = rec.sample_offset + piece;
    bool last_piece = piece + 1u == rec.span_count;
    REAL tol = tolerances[rec.curve];
    bool capped = false;
    bool incomplete = false;
    load_piece(rec, piece);
    if (PASS == 0u) {
        uint count = walk_piece(rec, piece, tol, false, 0u, 0u, capped, incomplete);
        counts[slot] = count + (last_piece ? 1u : 0u);
    } else {
        uint first = firsts[slot];
        uint count = counts[slot];
        uint limit = first + count - (last_piece ? 1u : 0u);
        walk_piece(rec, piece, tol, true, first, limit, capped, incomplete);
        if (last_piece) {
            positions[first + count - 1u] = point_at(REAL(1.0), knots[rec.first_knot + rec.span_count]);
            uint curve_first = firsts[rec.sample_offset];
            draws[rec.curve] = uvec4(first + count - curve_first, 1u, curve_first, rec.curve);
        }
    }
    if (incomplete) {
        atomicMax(clamped[rec.curve], 3u);
    } else if (capped) {
        atomicMax(clamped[rec.curve], 2u);
    }
}
