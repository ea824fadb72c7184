#version 460
// (Rational) B-splines of degree DEGREE by de Boor's algorithm in homogeneous coordinates,
// derivatives read off the last levels of the scheme. CPU counterpart: src/gpu/kernels.rs
// (bspline_kernel).
#extension GL_GOOGLE_include_directive : require
#include "bindings.glsl"

// Largest degree + 1 a dispatch may use (see bezier.comp).
const uint MAX_POINTS = 16u;

// Knot k of the record.
#define KNOT(k) KNOT_AT(rec.first_knot + (k))

// The span l, DEGREE <= l <= m, with t_l <= t < t_{l+1} and t_l < t_{l+1}; at the end of the
// domain the last non-empty span. `l` is a search hint no greater than the answer.
uint find_span(CurveRecord rec, REAL t, uint l) {
    uint m = rec.span_count - 1u;
    while (l < m && t >= KNOT(l + 1u)) {
        l++;
    }
    while (l > DEGREE && KNOT(l) == KNOT(l + 1u)) {
        l--;
    }
    return l;
}

uint eval_sample(CurveRecord rec, uint i, uint hint) {
    REAL a = KNOT(DEGREE);
    REAL b = KNOT(rec.span_count);
    REAL t = uniform_param(a, b, i, rec.samples);
    uint l = find_span(rec, t, hint);
    VEC4 d[MAX_POINTS];
    for (uint j = 0u; j <= DEGREE; j++) {
        d[j] = CONTROL(rec.first_control + l - DEGREE + j);
    }
    VEC4 e0 = VEC4(0.0), e1 = VEC4(0.0), e2 = VEC4(0.0), f0 = d[0], f1 = d[1];
    for (uint k = 1u; k <= DEGREE; k++) {
        if (k + 2u == DEGREE + 1u) {
            // Level DEGREE - 2: three points, the second derivative's inputs.
            e0 = d[0]; e1 = d[1]; e2 = d[2];
        }
        if (k == DEGREE) {
            f0 = d[0]; f1 = d[1];
        }
        for (uint j = 0u; j <= DEGREE - k; j++) {
            uint idx = l - DEGREE + j;
            REAL alpha = (t - KNOT(idx + k)) / (KNOT(idx + DEGREE + 1u) - KNOT(idx + k));
            d[j] = mix(d[j], d[j + 1u], alpha);
        }
    }
    REAL p = REAL(DEGREE);
    REAL span = KNOT(l + 1u) - KNOT(l);
    VEC4 dp = (f1 - f0) * (p / span);
    VEC4 ddp = VEC4(0.0);
    if (DEGREE >= 2u) {
        ddp = ((e2 - e1) / (KNOT(l + 2u) - KNOT(l)) - (e1 - e0) / (KNOT(l + 1u) - KNOT(l - 1u))) * (p * (p - 1.0) / span);
    }
    project_and_store(rec.first_vertex + i, t, d[0], dp, ddp, REAL(1.0));
    return l;
}

void main() {
    run_kernel(DEGREE);
}
