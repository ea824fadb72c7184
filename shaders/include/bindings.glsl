// Buffers and push constants shared by the tessellation kernels (binding numbers are
// reflected by build.rs; host code never restates them).
#include "interface.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, std430) readonly buffer Records { CurveRecord records[]; };
// Homogeneous control points (w·x, w·y, w·z, w); w = 1 for polynomial curves.
layout(set = 0, binding = 1, std430) readonly buffer Controls { VEC4 controls[]; };
// Breaks of piecewise Bézier curves, knot vectors of B-splines.
layout(set = 0, binding = 2, std430) readonly buffer Knots { REAL knots[]; };
// Outputs, indexed by batch vertex − params.vertex_base. positions[v] = (x, y, z, t).
layout(set = 0, binding = 3, std430) buffer Positions { VEC4 positions[]; };
layout(set = 0, binding = 4, std430) buffer FirstDerivatives { VEC4 first_derivatives[]; };
layout(set = 0, binding = 5, std430) buffer SecondDerivatives { VEC4 second_derivatives[]; };

layout(push_constant) uniform Push { DispatchParams params; };

// The caller's vertex layout (OUTPUT_LAYOUT 1; packing::layout::VertexLayout): vertex
// v - vertex_base at word layout_word_base + (v - vertex_base) · LAYOUT_STRIDE of the bound
// range, each attribute f32 at its word offset (LAYOUT_ABSENT: not written). The
// canonical outputs above get placeholders then, and this binding one with layout 0.
layout(constant_id = 4) const uint OUTPUT_LAYOUT = 0;
layout(constant_id = 5) const uint LAYOUT_STRIDE = 4;
layout(constant_id = 6) const uint LAYOUT_POSITION = 0;
layout(constant_id = 7) const uint LAYOUT_POSITION_COMPONENTS = 3;
layout(constant_id = 8) const uint LAYOUT_PARAM = 3;
layout(constant_id = 9) const uint LAYOUT_D1 = 4294967295;
layout(constant_id = 10) const uint LAYOUT_D2 = 4294967295;
const uint LAYOUT_ABSENT = 4294967295u;
layout(set = 0, binding = 6, std430) buffer CallerVertices { uint caller_words[]; };

// The three f32 of v at word w of the caller's buffer.
void store_words3(uint w, VEC4 v) {
    caller_words[w] = floatBitsToUint(float(v.x));
    caller_words[w + 1u] = floatBitsToUint(float(v.y));
    caller_words[w + 2u] = floatBitsToUint(float(v.z));
}

// Output slot `slot` (batch vertex − vertex_base): p = (x, y, z, t).
void store_position(uint slot, VEC4 p) {
    if (OUTPUT_LAYOUT == 0u) {
        positions[slot] = p;
        return;
    }
    uint w = params.layout_word_base + slot * LAYOUT_STRIDE;
    if (LAYOUT_POSITION_COMPONENTS == 2u) {
        caller_words[w + LAYOUT_POSITION] = floatBitsToUint(float(p.x));
        caller_words[w + LAYOUT_POSITION + 1u] = floatBitsToUint(float(p.y));
    } else {
        store_words3(w + LAYOUT_POSITION, p);
        if (LAYOUT_POSITION_COMPONENTS == 4u) {
            caller_words[w + LAYOUT_POSITION + 3u] = floatBitsToUint(1.0);
        }
    }
    if (LAYOUT_PARAM != LAYOUT_ABSENT) {
        caller_words[w + LAYOUT_PARAM] = floatBitsToUint(float(p.w));
    }
}

// The first (order 1) or second (order 2) derivative of output slot `slot`.
void store_derivative(uint slot, uint order, VEC4 d) {
    if (OUTPUT_LAYOUT == 0u) {
        if (order == 1u) {
            first_derivatives[slot] = d;
        } else {
            second_derivatives[slot] = d;
        }
        return;
    }
    uint at = order == 1u ? LAYOUT_D1 : LAYOUT_D2;
    if (at != LAYOUT_ABSENT) {
        store_words3(params.layout_word_base + slot * LAYOUT_STRIDE + at, d);
    }
}

// Elements by absolute index (the bound ranges start at the dispatch's bases).
#define RECORD(i) records[(i) - params.record_base]
#define CONTROL(i) controls[(i) - params.control_base]
#define KNOT_AT(i) knots[(i) - params.knot_base]

// The uniform parameter of sample i of n on [a, b], the last exactly b (as on the CPU).
REAL uniform_param(REAL a, REAL b, uint i, uint n) {
    return i + 1u == n ? b : a + (b - a) * (REAL(i) / REAL(n - 1u));
}

// Point and derivatives of the projected curve from homogeneous ones (divide last).
void project_and_store(uint v, REAL t, VEC4 h, VEC4 dh, VEC4 ddh, REAL scale) {
    uint slot = v - params.vertex_base;
    REAL w = h.w;
    VEC4 p = VEC4(h.xyz / w, t);
    store_position(slot, p);
    if ((params.flags & (FLAG_WRITE_D1 | FLAG_WRITE_D2)) != 0u) {
        // Quotient rule on A = w·R; scale converts d/ds of a piece to d/dt.
        VEC4 d1 = VEC4((dh.xyz - p.xyz * dh.w) / w, 0.0);
        if ((params.flags & FLAG_WRITE_D1) != 0u) {
            store_derivative(slot, 1u, d1 * scale);
        }
        if ((params.flags & FLAG_WRITE_D2) != 0u) {
            VEC4 d2 = VEC4((ddh.xyz - d1.xyz * (2.0 * dh.w) - p.xyz * ddh.w) / w, 0.0);
            // Scaled twice rather than by scale²: for pieces shorter than 1e-19 (f32)
            // scale² would overflow where the second derivative itself fits.
            store_derivative(slot, 2u, (d2 * scale) * scale);
        }
    }
}

// Index of the dispatch-local work item, over a 2D grid of workgroups (1D grids are
// limited to maxComputeWorkGroupCount[0] groups).
uint work_item() {
    return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
}

// The record of this dispatch that holds the group's sample `s` (binary search over the
// records' sample_offset, which increases within a group).
uint record_of_sample(uint s) {
    uint lo = params.first_record;
    uint hi = params.first_record + params.record_count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) / 2u;
        if (RECORD(mid).sample_offset <= s) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// The smallest j in [lo, hi] with t < KNOT_AT(base + j + 1), or hi where there is none:
// the piece of a sample (base: the record's first break) or its span (base: the record's
// first knot, hi: its last non-empty span), for breaks and knots that never decrease.
// A galloping search from `lo`: probes at lo, lo + 2, lo + 6, lo + 14, … until one holds,
// then bisection of the last gap, so the next piece costs one iteration and any other at
// most 2·floor(log2(hi − lo + 1)) + 1 (packing::interface::search_iterations; the kernels'
// CPU counterpart is counterparts::bindings::gallop). The bound is what keeps the kernels inside
// lavapipe's loop budget however many pieces a curve has (a walk one piece at a time
// could need hundreds of thousands of iterations).
uint gallop(uint base, REAL t, uint lo, uint hi) {
    uint width = 1u;
    while (lo < hi) {
        // lo <= mid < hi, written so that no sum can wrap.
        uint mid = lo + (width != 0u ? min(width - 1u, hi - 1u - lo) : (hi - lo) / 2u);
        if (t < KNOT_AT(base + mid + 1u)) {
            hi = mid;
            width = 0u;
        } else {
            lo = mid + 1u;
            width = width * 2u;
        }
    }
    return lo;
}

// Each kernel defines how to evaluate sample i of a record; `hint` is the search start
// (the previous sample's piece or span) and the result the next sample's hint.
uint eval_sample(CurveRecord rec, uint i, uint hint);

// The work-to-invocation mapping: each invocation evaluates SAMPLES_PER_ITEM consecutive
// samples of the dispatch (crossing from one curve to the next where they end). Many per
// invocation (MAPPING 0) is fast on lavapipe; one (MAPPING 1) makes adjacent invocations
// write adjacent vertices. The count is bounded because lavapipe (gallivm) gives each
// invocation a budget of 65535 loop iterations in all and silently ends loops beyond it.
void run_kernel(uint first_hint) {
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
    uint hint = first_hint;
    for (uint s = begin; s < end; s++) {
        if (s >= rec.sample_offset + rec.samples) {
            // Every curve has at least two samples, so the next record holds s.
            r++;
            rec = RECORD(r);
            hint = first_hint;
        }
        hint = eval_sample(rec, s - rec.sample_offset, hint);
    }
}
