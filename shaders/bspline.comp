#version 460
// (Rational) B-splines of degree DEGREE by de Boor's algorithm in homogeneous coordinates,
// derivatives read off the last levels of the scheme. CPU counterpart:
// src/counterparts/bspline.rs (bspline_sample: the arithmetic of one sample;
// last_nonempty_span and bindings::gallop: the span search). Built for up to MAX_POINTS
// points (shaders/modules.txt: 16, degree 15, and 8 for the small module).
#extension GL_GOOGLE_include_directive : require
#include "bindings.glsl"

// STORE_FLOOR=1 (the bench's store-floor modules): the same mapping, loops, parameters
// and span searches, every vertex stored as (t, t, t, t) with no evaluation.
#ifndef STORE_FLOOR
#define STORE_FLOOR 0
#endif
#include "point_lists.glsl"

// Knot k of the record.
#define KNOT(k) KNOT_AT(rec.first_knot + (k))

// Span l's de Boor points P[l-p+j] (bp), the scheme's current level (bd), and per step j
// the knots t_{l-p+1+j} (kn) and t_{l+1+j} (hi) in named variables, for degrees up to 15
// (lavapipe turns private arrays indexed by loop counters into per-lane memory accesses).
// The loops are written out by macros, each level a chain of the one before plus a step,
// guarded by DEGREE: level k of the scheme has p − k + 1 steps, so the levels run from
// p steps down to one. sk holds the left knots t_{l-p+j+k} of the current level k and
// slides by one per level.
VEC4 POINT_VARIABLES(bp);
VEC4 POINT_VARIABLES(bd);
REAL POINT_VARIABLES(kn);
REAL POINT_VARIABLES(hi);
REAL POINT_VARIABLES(sk);

#define WINDOW_POINT(j) \
    if (DEGREE >= uint(j)) { bp##j = CONTROL(rec.first_control + l - DEGREE + uint(j)); }
#define WINDOW_KNOTS(j) \
    if (DEGREE > uint(j)) { \
        kn##j = KNOT(l - DEGREE + 1u + uint(j)); \
        hi##j = KNOT(l + 1u + uint(j)); \
    }
#define BOOR_START(j) if (DEGREE >= uint(j)) { bd##j = bp##j; }
#define KNOT_START(j) if (DEGREE > uint(j)) { sk##j = kn##j; }
// Step j of a level: alpha = (t − t_{idx+k}) / (t_{idx+p+1} − t_{idx+k}), idx = l − p + j.
#define BOOR_STEP(j, jn) \
    { REAL alpha = (t - sk##j) / (hi##j - sk##j); bd##j = mix(bd##j, bd##jn, alpha); }
// The knot of step j + 1 moved to step j: t_{idx+k} slid to the next level's.
#define SLIDE_STEP(j, jn) sk##j = sk##jn;
// The level of n steps (j = 0 … n − 1), then its left knots slid for the next level
// (FIRST_PAIRS_n: point_lists.glsl).
#define BOOR_LEVEL(n, n_less) FIRST_PAIRS_##n(BOOR_STEP) FIRST_PAIRS_##n_less(SLIDE_STEP)
// The levels of DEGREE … 3 steps, from the pairs (MAX_POINTS − 2, MAX_POINTS − 1) down;
// the last two levels are written out below.
#define BOOR_LEVEL_DOWN(n_less, n) \
    if (DEGREE >= uint(n) && uint(n) >= 3u) { BOOR_LEVEL(n, n_less) }

// Loads span l's points and knots.
void load_window(CurveRecord rec, uint l) {
    EACH_POINT(WINDOW_POINT)
    EACH_POINT(WINDOW_KNOTS)
}

// de Boor's scheme at t on the loaded window: the point d0, the last level's two points
// (f0, f1, the first derivative's) and the level before's three (e0, e1, e2, the second
// derivative's), in the order of the loops `for k = 1 … p: for j = 0 … p − k`.
void de_boor_window(REAL t, out VEC4 d0, out VEC4 f0, out VEC4 f1, out VEC4 e0, out VEC4 e1,
                    out VEC4 e2) {
    EACH_POINT(BOOR_START)
    EACH_POINT(KNOT_START)
    e0 = VEC4(0.0);
    e1 = VEC4(0.0);
    e2 = VEC4(0.0);
    EACH_PAIR_DOWN(BOOR_LEVEL_DOWN)
    if (DEGREE >= 2u) {
        e0 = bd0; e1 = bd1; e2 = bd2;
        BOOR_LEVEL(2, 1)
    }
    f0 = bd0;
    f1 = bd1;
    FIRST_PAIRS_1(BOOR_STEP)
    d0 = bd0;
}

// The last non-empty span of the record: the largest l in [DEGREE, m] with t_l < t_{m+1}
// (the domain [t_p, t_{m+1}] is not empty), by bisection: at most ceil(log2(m − p + 1))
// iterations.
uint last_nonempty_span(CurveRecord rec) {
    REAL b = KNOT(rec.span_count);
    uint lo = DEGREE;
    uint hi = rec.span_count - 1u;
    while (lo < hi) {
        uint mid = hi - (hi - lo) / 2u;
        if (KNOT(mid) < b) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// The span l, DEGREE <= l <= m, with t_l <= t < t_{l+1} and t_l < t_{l+1}; at the end of the
// domain the last non-empty span. `l` is a search hint no greater than the answer.
uint find_span(CurveRecord rec, REAL t, uint l) {
    return gallop(rec.first_knot, t, l, last_nonempty_span(rec));
}

uint eval_sample(CurveRecord rec, uint i, uint hint) {
    REAL a = KNOT(DEGREE);
    REAL b = KNOT(rec.span_count);
    REAL t = uniform_param(a, b, i, rec.samples);
    uint l = find_span(rec, t, hint);
#if STORE_FLOOR
    store_position(rec.first_vertex + i - params.vertex_base, VEC4(t));
    return l;
#endif
    load_window(rec, l);
    VEC4 d0, f0, f1, e0, e1, e2;
    de_boor_window(t, d0, f0, f1, e0, e1, e2);
    REAL p = REAL(DEGREE);
    REAL span = KNOT(l + 1u) - KNOT(l);
    VEC4 dp = (f1 - f0) * (p / span);
    VEC4 ddp = VEC4(0.0);
    if (DEGREE >= 2u) {
        ddp = ((e2 - e1) / (KNOT(l + 2u) - KNOT(l)) - (e1 - e0) / (KNOT(l + 1u) - KNOT(l - 1u))) * (p * (p - 1.0) / span);
    }
    project_and_store(rec.first_vertex + i, t, d0, dp, ddp, REAL(1.0));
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
// executes every branch under a mask). The span of a sample is found by `gallop` from the
// span after the last one, capped at the record's last non-empty span `l_last` instead of
// stepping back at the end: for t < b both searches stop at the first span with
// t < t_{l+1}, and for t = b both give l_last, so the span is find_span's. Each span's
// window is loaded where the span begins; for DEGREE ≤ 3 its de Boor points
// P[l-p .. l] and knots t_{l-p+1} .. t_{l+p} sit in named variables c0..c3, k0..k5, and
// the scheme below performs eval_sample's operations in the same order. The host sizes
// SAMPLES_PER_ITEM from the loops' bound (packing::interface::per_curve_loop_bound).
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
        uint l_last = last_nonempty_span(rec);
        // A lower bound of the next sample's span: DEGREE, or one past the span the last
        // sample left.
        uint l = DEGREE;
        VEC4 c0 = VEC4(0.0), c1 = VEC4(0.0), c2 = VEC4(0.0), c3 = VEC4(0.0);
        REAL k0 = 0.0, k1 = 0.0, k2 = 0.0, k3 = 0.0, k4 = 0.0, k5 = 0.0;
        while (i < i_end) {
            REAL t = uniform_param(a, b, i, rec.samples);
            l = gallop(rec.first_knot, t, l, l_last);
            REAL t_next;
            REAL t_l = REAL(0.0), t_l2 = REAL(0.0), t_lm1 = REAL(0.0);
            if (DEGREE <= 3u) {
                // The window of span l: points l-p .. l, knots l-p+1 .. l+p.
                uint cp = rec.first_control + l - DEGREE;
                uint kk = l - DEGREE + 1u;
                c0 = CONTROL(cp);
                c1 = CONTROL(cp + 1u);
                k0 = KNOT(kk);
                k1 = KNOT(kk + 1u);
                if (DEGREE >= 2u) {
                    c2 = CONTROL(cp + 2u);
                    k2 = KNOT(kk + 2u);
                    k3 = KNOT(kk + 3u);
                }
                if (DEGREE >= 3u) {
                    c3 = CONTROL(cp + 3u);
                    k4 = KNOT(kk + 4u);
                    k5 = KNOT(kk + 5u);
                }
                // t_{l+1} is window knot p.
                t_next = pick(DEGREE, k0, k1, k2, k3, k4, k5);
            } else {
                load_window(rec, l);
                t_next = KNOT(l + 1u);
                t_l = KNOT(l);
                t_l2 = KNOT(l + 2u);
                t_lm1 = KNOT(l - 1u);
            }
            bool last_span = l == l_last;
            // The samples of span l: from i until the run ends or t leaves the span.
            do {
#if STORE_FLOOR
                store_position(rec.first_vertex + i - params.vertex_base, VEC4(t));
#else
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
                    de_boor_window(t, d0, f0, f1, e0, e1, e2);
                    span = t_next - t_l;
                    left = t_l2 - t_l;
                    right = t_next - t_lm1;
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
                    store_position(v - params.vertex_base, VEC4(d0.xyz / d0.w, t));
                }
#endif
                i++;
                t = uniform_param(a, b, i, rec.samples);
            } while (all(bvec2(i < i_end, any(bvec2(last_span, t < t_next)))));
            // Either the run ended (and so does this loop) or t >= t_{l+1} left a span below
            // l_last: the next sample's span is a later one.
            l++;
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
