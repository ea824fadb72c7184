#version 460
// (Rational) B-splines of degree DEGREE by de Boor's algorithm in homogeneous coordinates,
// derivatives read off the last levels of the scheme. CPU counterpart: src/gpu/kernels.rs
// (bspline_sample: the arithmetic of one sample; capped_span: the per-curve loop's span
// search).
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

// Element i (a constant after specialisation and inlining) of a window held in named
// variables.
REAL pick(uint i, REAL k0, REAL k1, REAL k2, REAL k3, REAL k4, REAL k5) {
    return i == 0u ? k0 : i == 1u ? k1 : i == 2u ? k2 : i == 3u ? k3 : i == 4u ? k4 : k5;
}

// One de Boor step on named variables: d = mix(d, d_next, (t - lo) / (hi - lo)).
VEC4 boor(VEC4 d, VEC4 d_next, REAL t, REAL lo, REAL hi) {
    return mix(d, d_next, (t - lo) / (hi - lo));
}

// The per-curve mapping (MAPPING 0), as for the Bézier kernel: the invocation's run of
// samples as loops over records, over the spans that get samples, and over the samples of
// one span, with nothing but arithmetic and the store in the sample loop (lavapipe
// executes every branch under a mask). For DEGREE ≤ 3 the span's de Boor points
// P[l-p .. l] and knots t_{l-p+1} .. t_{l+p} sit in named variables c0..c3, k0..k5 and
// slide by one point and one knot per span; the scheme below performs eval_sample's
// operations in the same order. Higher degrees load the span's points into a private
// array. The span search is find_span's, capped at the record's last non-empty span
// `l_last` instead of stepping back at the end: for t < b both stop at the first span with
// t < t_{l+1}, and for t = b both give l_last, so the span is the same. Loop iterations per
// invocation: the samples (times the scheme's loops above degree 3, which the run length
// samples_per_item accounts for), plus one per record and per span visited.
void run_bspline(bool derivatives) {
    uint item = work_item();
    CurveRecord first = RECORD(params.first_record);
    CurveRecord last = RECORD(params.first_record + params.record_count - 1u);
    uint begin = first.sample_offset + item * SAMPLES_PER_ITEM;
    uint end = min(begin + SAMPLES_PER_ITEM, last.sample_offset + last.samples);
    uint r = begin < end ? record_of_sample(begin) : 0u;
    uint s = begin;
    REAL p = REAL(DEGREE);
    while (s < end) {
        CurveRecord rec = RECORD(r);
        uint i = s - rec.sample_offset;
        uint i_end = min(end, rec.sample_offset + rec.samples) - rec.sample_offset;
        REAL a = KNOT(DEGREE);
        REAL b = KNOT(rec.span_count);
        uint l_last = rec.span_count - 1u;
        while (all(bvec2(l_last > DEGREE, KNOT(l_last) == KNOT(l_last + 1u)))) {
            l_last--;
        }
        uint l = DEGREE;
        VEC4 c0 = VEC4(0.0), c1 = VEC4(0.0), c2 = VEC4(0.0), c3 = VEC4(0.0);
        REAL k0 = 0.0, k1 = 0.0, k2 = 0.0, k3 = 0.0, k4 = 0.0, k5 = 0.0;
        if (DEGREE <= 3u) {
            // The window of span DEGREE: points 0..p, knots 1..2p.
            c0 = CONTROL(rec.first_control);
            c1 = CONTROL(rec.first_control + 1u);
            k0 = KNOT(1u);
            k1 = KNOT(2u);
            if (DEGREE >= 2u) {
                c2 = CONTROL(rec.first_control + 2u);
                k2 = KNOT(3u);
                k3 = KNOT(4u);
            }
            if (DEGREE >= 3u) {
                c3 = CONTROL(rec.first_control + 3u);
                k4 = KNOT(5u);
                k5 = KNOT(6u);
            }
        }
        while (i < i_end) {
            REAL t = uniform_param(a, b, i, rec.samples);
            VEC4 pts[MAX_POINTS];
            REAL t_next;
            if (DEGREE <= 3u) {
                // t_{l+1} is window knot p - 1 + 1 = p.
                while (all(bvec2(l < l_last, t >= pick(DEGREE, k0, k1, k2, k3, k4, k5)))) {
                    l++;
                    uint np = rec.first_control + l;
                    uint nk = l + DEGREE;
                    if (DEGREE == 1u) {
                        c0 = c1; c1 = CONTROL(np);
                        k0 = k1; k1 = KNOT(nk);
                    } else if (DEGREE == 2u) {
                        c0 = c1; c1 = c2; c2 = CONTROL(np);
                        k0 = k1; k1 = k2; k2 = k3; k3 = KNOT(nk);
                    } else {
                        c0 = c1; c1 = c2; c2 = c3; c3 = CONTROL(np);
                        k0 = k1; k1 = k2; k2 = k3; k3 = k4; k4 = k5; k5 = KNOT(nk);
                    }
                }
                t_next = pick(DEGREE, k0, k1, k2, k3, k4, k5);
            } else {
                while (all(bvec2(l < l_last, t >= KNOT(l + 1u)))) {
                    l++;
                }
                for (uint j = 0u; j <= DEGREE; j++) {
                    pts[j] = CONTROL(rec.first_control + l - DEGREE + j);
                }
                t_next = KNOT(l + 1u);
            }
            bool last_span = l == l_last;
            // The samples of span l: from i until the run ends or t leaves the span.
            do {
                VEC4 e0 = VEC4(0.0), e1 = VEC4(0.0), e2 = VEC4(0.0), f0, f1, d0;
                REAL span, left, right;
                if (DEGREE == 1u) {
                    // Window knots: k0 = t_l, k1 = t_{l+1}.
                    f0 = c0; f1 = c1;
                    d0 = boor(c0, c1, t, k0, k1);
                    span = k1 - k0;
                    left = 1.0; right = 1.0;
                } else if (DEGREE == 2u) {
                    // k0..k3 = t_{l-1} .. t_{l+2}.
                    e0 = c0; e1 = c1; e2 = c2;
                    VEC4 d1;
                    d0 = boor(c0, c1, t, k0, k2);
                    d1 = boor(c1, c2, t, k1, k3);
                    f0 = d0; f1 = d1;
                    d0 = boor(d0, d1, t, k1, k2);
                    span = k2 - k1;
                    left = k3 - k1;
                    right = k2 - k0;
                } else if (DEGREE == 3u) {
                    // k0..k5 = t_{l-2} .. t_{l+3}.
                    VEC4 d1, d2;
                    d0 = boor(c0, c1, t, k0, k3);
                    d1 = boor(c1, c2, t, k1, k4);
                    d2 = boor(c2, c3, t, k2, k5);
                    e0 = d0; e1 = d1; e2 = d2;
                    d0 = boor(d0, d1, t, k1, k3);
                    d1 = boor(d1, d2, t, k2, k4);
                    f0 = d0; f1 = d1;
                    d0 = boor(d0, d1, t, k2, k3);
                    span = k3 - k2;
                    left = k4 - k2;
                    right = k3 - k1;
                } else {
                    VEC4 d[MAX_POINTS];
                    for (uint j = 0u; j <= DEGREE; j++) {
                        d[j] = pts[j];
                    }
                    f0 = d[0]; f1 = d[1];
                    for (uint k = 1u; k <= DEGREE; k++) {
                        if (k + 2u == DEGREE + 1u) {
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
                    d0 = d[0];
                    span = t_next - KNOT(l);
                    left = KNOT(l + 2u) - KNOT(l);
                    right = KNOT(l + 1u) - KNOT(l - 1u);
                }
                uint v = rec.first_vertex + i;
                if (derivatives) {
                    VEC4 dp = (f1 - f0) * (p / span);
                    VEC4 ddp = VEC4(0.0);
                    if (DEGREE >= 2u) {
                        ddp = ((e2 - e1) / left - (e1 - e0) / right) * (p * (p - 1.0) / span);
                    }
                    project_and_store(v, t, d0, dp, ddp, REAL(1.0));
                } else {
                    positions[v - params.vertex_base] = VEC4(d0.xyz / d0.w, t);
                }
                i++;
                t = uniform_param(a, b, i, rec.samples);
            } while (all(bvec2(i < i_end, any(bvec2(last_span, t < t_next)))));
        }
        s = rec.sample_offset + i_end;
        r++;
    }
}

void main() {
    if (MAPPING == 0u) {
        // Uniform in the dispatch: lavapipe runs the other call with no lane active, once.
        if ((params.flags & (FLAG_WRITE_D1 | FLAG_WRITE_D2)) == 0u) {
            run_bspline(false);
        } else {
            run_bspline(true);
        }
    } else {
        run_kernel(DEGREE);
    }
}
