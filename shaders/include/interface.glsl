// Shader side of the interface structs. The Rust side is src/packing/interface.rs, which is the
// single definition; a test checks these layouts against naga's reflection of the SPIR-V.
//
// Precision: every kernel is compiled twice, with REAL = float (f32) and with REAL = double
// (f64, define CURVETESS_F64), so buffers of reals use REAL / VEC4.

#ifdef CURVETESS_F64
#extension GL_EXT_shader_explicit_arithmetic_types_float64 : require
#define REAL double
#define VEC4 dvec4
#else
#define REAL float
#define VEC4 vec4
#endif

// One curve of a dispatch. Bézier kernels: `span_count` pieces, each with DEGREE + 1
// homogeneous control points from `first_control`, `span_count + 1` breaks from `first_knot`.
// B-spline kernels: `span_count` de Boor points from `first_control` and
// `span_count + DEGREE + 1` knots from `first_knot`.
// `sample_offset` is the sum of the samples of the records before this one in its group:
// the per-sample mapping finds a work item's record by it.
struct CurveRecord {
    uint first_control;
    uint first_knot;
    uint span_count;
    uint samples;
    uint first_vertex;
    uint sample_offset;
    uint flags;
    uint curve;
};

// Per-dispatch constants. Each buffer is bound as a range starting at element
// `*_base`, so buffers larger than maxStorageBufferRange work: kernels index
// `array[i - base]`. Records, controls and knots are addressed by absolute indices.
struct DispatchParams {
    uint first_record;
    uint record_count;
    uint flags;
    uint vertex_base;
    uint record_base;
    uint control_base;
    uint knot_base;
    uint layout_word_base;
    uint vertex_capacity;
};

// flags bits (DispatchParams.flags)
#define FLAG_WRITE_D1 1u
#define FLAG_WRITE_D2 2u

// Specialisation constants shared by all kernels.
layout(constant_id = 0) const uint DEGREE = 3;
// 0: one invocation per curve, looping over its samples (fast on lavapipe);
// 1: one invocation per sample (adjacent lanes write adjacent vertices; discrete GPUs).
layout(constant_id = 1) const uint MAPPING = 0;
// Samples one invocation evaluates (see run_kernel); set by the host from the degree, the
// mapping, the dispatch's curves and the subgroup size, so that no vector of invocations
// can exhaust lavapipe's loop budget (interface::samples_per_item).
layout(constant_id = 3) const uint SAMPLES_PER_ITEM = 1;

// Multi-pass kernels (adaptive, scan): which pass.
layout(constant_id = 2) const uint PASS = 0;
