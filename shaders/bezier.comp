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

void main() {
    run_kernel(0u);
}
