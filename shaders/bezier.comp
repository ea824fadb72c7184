#version 460
// Piecewise (rational) Bézier curves of degree DEGREE by de Casteljau, in homogeneous
// coordinates. Plain Bézier and rational Bézier curves are one piece; Hermite,
// Catmull–Rom, polynomial and Lagrange curves arrive converted to pieces on the CPU.
// CPU counterpart: src/counterparts/bezier.rs (bezier_sample: the arithmetic of one sample, which
// every mapping and loop structure below performs in the same order).
#extension GL_GOOGLE_include_directive : require
#include "bindings.glsl"
#include "named_points.glsl"

// STORE_FLOOR=1 (the bench's store-floor modules): the same mapping, loops, parameters
// and piece searches, every vertex stored as (t, t, t, t) with no evaluation: what the
// device takes to write this output at all.
#ifndef STORE_FLOOR
#define STORE_FLOOR 0
#endif

// p(s), dp/ds, d²p/ds² of one piece, its control points from `first`.
void de_casteljau(uint first, REAL s, out VEC4 p, out VEC4 dp, out VEC4 ddp) {
    load_named(first);
    de_casteljau_named(s, p, dp, ddp);
}

// Sample i of record r; `piece` is a search hint (the piece of the previous sample).
uint eval_sample(CurveRecord rec, uint i, uint piece) {
    REAL a = KNOT_AT(rec.first_knot);
    REAL b = KNOT_AT(rec.first_knot + rec.span_count);
    REAL t = uniform_param(a, b, i, rec.samples);
    // Piece j covers [breaks[j], breaks[j+1]); the last piece also takes t = b.
    piece = gallop(rec.first_knot, t, piece, rec.span_count - 1u);
#if STORE_FLOOR
    store_position(rec.first_vertex + i - params.vertex_base, VEC4(t));
    return piece;
#endif
    REAL t0 = KNOT_AT(rec.first_knot + piece);
    REAL h = KNOT_AT(rec.first_knot + piece + 1u) - t0;
    VEC4 p, dp, ddp;
    de_casteljau(rec.first_control + piece * (DEGREE + 1u), (t - t0) / h, p, dp, ddp);
    project_and_store(rec.first_vertex + i, t, p, dp, ddp, REAL(1.0) / h);
    return piece;
}

// The per-curve mapping (MAPPING 0): the invocation's run of SAMPLES_PER_ITEM consecutive
// samples of the dispatch, as three loops: over the records the run touches, over the
// pieces of a record that get samples, and over the samples of one piece. The record, its
// domain and the piece's breaks and control points are loaded where their loop begins and
// held in named variables, so the sample loop holds no branch and reads no buffer. That
// matters on lavapipe, which runs both sides of every branch under an execution mask,
// loads and stores included. `derivatives` is a constant at each call (main), so with
// none requested the sample loop has no derivative code at all. The piece of a sample is
// found by `gallop` from the piece after the last one, so a piece costs one search
// iteration however many pieces the sampling skips; the host sizes SAMPLES_PER_ITEM from
// the loops' bound (packing::interface::per_curve_loop_bound).
void run_bezier(bool derivatives) {
    uint item = work_item();
    CurveRecord first = RECORD(params.first_record);
    CurveRecord last = RECORD(params.first_record + params.record_count - 1u);
    uint begin = first.sample_offset + item * SAMPLES_PER_ITEM;
    uint end = min(begin + SAMPLES_PER_ITEM, last.sample_offset + last.samples);
    uint r = begin < end ? record_of_sample(begin) : 0u;
    uint s = begin;
    while (s < end) {
        CurveRecord rec = RECORD(r);
        uint i = s - rec.sample_offset;
        uint i_end = min(end, rec.sample_offset + rec.samples) - rec.sample_offset;
        REAL a = KNOT_AT(rec.first_knot);
        REAL b = KNOT_AT(rec.first_knot + rec.span_count);
        uint piece = 0u;
        while (i < i_end) {
            REAL t = uniform_param(a, b, i, rec.samples);
            // Piece j covers [breaks[j], breaks[j+1]); the last piece also takes t = b.
            // `piece` is a lower bound: 0, or one past the piece the last sample left.
            piece = gallop(rec.first_knot, t, piece, rec.span_count - 1u);
            REAL t0 = KNOT_AT(rec.first_knot + piece);
            REAL t1 = KNOT_AT(rec.first_knot + piece + 1u);
            REAL h = t1 - t0;
            bool last_piece = piece + 1u == rec.span_count;
            uint base = rec.first_control + piece * (DEGREE + 1u);
            load_named(base);
            // A polynomial piece on [0, 1] (every single-piece Bézier curve): u = (t - 0) / 1
            // is t, and every de Casteljau level of weights 1 is exactly 1 (fl(fl(1 - u) + u)
            // = 1 in round-to-nearest), so w = 1 and the projection's divisions return
            // their dividends. This loop skips the four divisions and gives the same bits;
            // the general loop below then runs one pass with no lane active.
            bool plain = false;
#if STORE_FLOOR
            plain = true;
            do {
                store_position(rec.first_vertex + i - params.vertex_base, VEC4(t));
                i++;
                t = uniform_param(a, b, i, rec.samples);
            } while (all(bvec2(i < i_end, any(bvec2(last_piece, t < t1)))));
#endif
            if (STORE_FLOOR == 0 && !derivatives && DEGREE <= 3u) {
                plain = all(bvec4(t0 == REAL(0.0), t1 == REAL(1.0), pt0.w == REAL(1.0),
                                  pt1.w == REAL(1.0)))
                        && (DEGREE < 2u || pt2.w == REAL(1.0))
                        && (DEGREE < 3u || pt3.w == REAL(1.0));
                if (plain) {
                    do {
                        VEC4 p, dp, ddp;
                        de_casteljau_named(t, p, dp, ddp);
                        store_position(rec.first_vertex + i - params.vertex_base, VEC4(p.xyz, t));
                        i++;
                        t = uniform_param(a, b, i, rec.samples);
                    } while (all(bvec2(i < i_end, any(bvec2(last_piece, t < t1)))));
                }
            }
            // The samples of this piece: from i until the run ends or t leaves the piece.
            if (!plain) do {
                REAL u = (t - t0) / h;
                VEC4 p, dp, ddp;
                de_casteljau_named(u, p, dp, ddp);
                uint v = rec.first_vertex + i;
                if (derivatives) {
                    project_and_store(v, t, p, dp, ddp, REAL(1.0) / h);
                } else {
                    store_position(v - params.vertex_base, VEC4(p.xyz / p.w, t));
                }
                i++;
                t = uniform_param(a, b, i, rec.samples);
            } while (all(bvec2(i < i_end, any(bvec2(last_piece, t < t1)))));
            // Either the run ended (and so does this loop) or t >= t1 left a piece that is
            // not the last: the next sample's piece is a later one.
            piece++;
        }
        s = rec.sample_offset + i_end;
        r++;
    }
}

void main() {
    if (MAPPING == 0u) {
        // Uniform in the dispatch: lavapipe runs the other call with no lane active, once.
        if ((params.flags & (FLAG_WRITE_D1 | FLAG_WRITE_D2)) == 0u) {
            run_bezier(false);
        } else {
            run_bezier(true);
        }
    } else {
        run_kernel(0u);
    }
}
