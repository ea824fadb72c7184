#version 460
// Piecewise (rational) Bézier curves of degree DEGREE by de Casteljau, in homogeneous
// coordinates. Plain Bézier and rational Bézier curves are one piece; Hermite,
// Catmull–Rom, polynomial and Lagrange curves arrive converted to pieces on the CPU.
// CPU counterpart: src/gpu/kernels.rs (bezier_kernel).
#extension GL_GOOGLE_include_directive : require
#include "bindings.glsl"

// Largest degree + 1 a dispatch may use. Loops run to the specialisation constant DEGREE,
// so after specialisation every index is a constant (dynamically indexed arrays are slow).
const uint MAX_POINTS = 32u;

// p(s), dp/ds, d²p/ds² of one piece, its control points from `first`.
void de_casteljau(uint first, REAL s, out VEC4 p, out VEC4 dp, out VEC4 ddp) {
    VEC4 b[MAX_POINTS];
    for (uint k = 0u; k <= DEGREE; k++) {
        b[k] = CONTROL(first + k);
    }
    // Reduce to the last three levels; they give the point and both derivatives.
    for (uint level = DEGREE; level > 2u; level--) {
        for (uint k = 0u; k < level; k++) {
            b[k] = mix(b[k], b[k + 1u], s);
        }
    }
    REAL n = REAL(DEGREE);
    if (DEGREE == 1u) {
        p = mix(b[0], b[1], s);
        dp = (b[1] - b[0]) * n;
        ddp = VEC4(0.0);
    } else {
        VEC4 ab = mix(b[0], b[1], s);
        VEC4 bc = mix(b[1], b[2], s);
        p = mix(ab, bc, s);
        dp = (bc - ab) * n;
        ddp = (b[2] - b[1] * 2.0 + b[0]) * (n * (n - 1.0));
    }
}

// Sample i of record r; `piece` is a search hint (the piece of the previous sample).
uint eval_sample(CurveRecord rec, uint i, uint piece) {
    REAL a = KNOT_AT(rec.first_knot);
    REAL b = KNOT_AT(rec.first_knot + rec.span_count);
    REAL t = uniform_param(a, b, i, rec.samples);
    // Piece j covers [breaks[j], breaks[j+1]); the last piece also takes t = b.
    while (piece + 1u < rec.span_count && t >= KNOT_AT(rec.first_knot + piece + 1u)) {
        piece++;
    }
    REAL t0 = KNOT_AT(rec.first_knot + piece);
    REAL h = KNOT_AT(rec.first_knot + piece + 1u) - t0;
    VEC4 p, dp, ddp;
    de_casteljau(rec.first_control + piece * (DEGREE + 1u), (t - t0) / h, p, dp, ddp);
    project_and_store(rec.first_vertex + i, t, p, dp, ddp, REAL(1.0) / h);
    return piece;
}

// The per-invocation loop of run_kernel with the record's and the piece's data held in
// locals across samples: loading them from the buffers for every sample cost more than the
// evaluation on lavapipe.
void run_bezier() {
    uint item = work_item();
    CurveRecord first = RECORD(params.first_record);
    CurveRecord last = RECORD(params.first_record + params.record_count - 1u);
    uint begin = first.sample_offset + item * SAMPLES_PER_ITEM;
    uint end = min(begin + SAMPLES_PER_ITEM, last.sample_offset + last.samples);
    if (begin >= end) {
        return;
    }
    uint r = record_of_sample(begin);
    CurveRecord rec = RECORD(r);
    REAL a = KNOT_AT(rec.first_knot);
    REAL b = KNOT_AT(rec.first_knot + rec.span_count);
    uint piece = 0xffffffffu;
    REAL t0 = REAL(0.0), t1 = REAL(0.0), inv_h = REAL(0.0);
    VEC4 pts[MAX_POINTS];
    for (uint s = begin; s < end; s++) {
        if (s >= rec.sample_offset + rec.samples) {
            r++;
            rec = RECORD(r);
            a = KNOT_AT(rec.first_knot);
            b = KNOT_AT(rec.first_knot + rec.span_count);
            piece = 0xffffffffu;
        }
        uint i = s - rec.sample_offset;
        REAL t = uniform_param(a, b, i, rec.samples);
        uint want = piece == 0xffffffffu ? 0u : piece;
        while (want + 1u < rec.span_count && t >= KNOT_AT(rec.first_knot + want + 1u)) {
            want++;
        }
        if (want != piece) {
            piece = want;
            t0 = KNOT_AT(rec.first_knot + piece);
            t1 = KNOT_AT(rec.first_knot + piece + 1u);
            inv_h = REAL(1.0) / (t1 - t0);
            for (uint k = 0u; k <= DEGREE; k++) {
                pts[k] = CONTROL(rec.first_control + piece * (DEGREE + 1u) + k);
            }
        }
        REAL u = (t - t0) / (t1 - t0);
        VEC4 bb[MAX_POINTS];
        for (uint k = 0u; k <= DEGREE; k++) {
            bb[k] = pts[k];
        }
        for (uint level = DEGREE; level > 2u; level--) {
            for (uint k = 0u; k < level; k++) {
                bb[k] = mix(bb[k], bb[k + 1u], u);
            }
        }
        REAL n = REAL(DEGREE);
        VEC4 p, dp, ddp;
        if (DEGREE == 1u) {
            p = mix(bb[0], bb[1], u);
            dp = (bb[1] - bb[0]) * n;
            ddp = VEC4(0.0);
        } else {
            VEC4 ab = mix(bb[0], bb[1], u);
            VEC4 bc = mix(bb[1], bb[2], u);
            p = mix(ab, bc, u);
            dp = (bc - ab) * n;
            ddp = (bb[2] - bb[1] * 2.0 + bb[0]) * (n * (n - 1.0));
        }
        project_and_store(rec.first_vertex + i, t, p, dp, ddp, inv_h);
    }
}

void main() {
    if (MAPPING == 0u) {
        run_bezier();
    } else {
        run_kernel(0u);
    }
}
