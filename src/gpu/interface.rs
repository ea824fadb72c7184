//! Structs shared with the shaders, defined once here and mirrored in
//! `shaders/include/interface.glsl`. `tests/shader_reflection.rs` checks size and field
//! offsets of each against naga's reflection of the compiled SPIR-V.

use bytemuck::{Pod, Zeroable};

/// One curve of a dispatch (see the shader file for the meaning per kernel family).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct CurveRecord {
    /// Index of the first control point in the control-point buffer.
    pub first_control: u32,
    /// Index of the first knot (B-spline) or break (piecewise Bézier) in the knot buffer.
    pub first_knot: u32,
    /// Bézier pieces, or B-spline control points.
    pub span_count: u32,
    /// Uniform samples of this curve (≥ 2).
    pub samples: u32,
    /// Index of the curve's first output vertex in the whole batch.
    pub first_vertex: u32,
    /// Samples of the records before this one in its group (per-sample mapping).
    pub sample_offset: u32,
    /// Per-curve flags (reserved, 0).
    pub flags: u32,
    /// Index of the curve in the caller's input order.
    pub curve: u32,
}

/// Push constants of every compute kernel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct DispatchParams {
    /// First record of this dispatch in the record buffer.
    pub first_record: u32,
    /// Records (curves) in this dispatch.
    pub record_count: u32,
    /// [`FLAG_WRITE_D1`] | [`FLAG_WRITE_D2`].
    pub flags: u32,
    /// Batch vertex index of element 0 of the bound output ranges.
    pub vertex_base: u32,
    /// Record index of element 0 of the bound record range.
    pub record_base: u32,
    /// Control-point index of element 0 of the bound control range.
    pub control_base: u32,
    /// Knot index of element 0 of the bound knot range.
    pub knot_base: u32,
    /// Adaptive kernels: the most vertices a curve may get (0: no limit).
    pub max_vertices: u32,
}

/// Write first derivatives.
pub const FLAG_WRITE_D1: u32 = 1;
/// Write second derivatives.
pub const FLAG_WRITE_D2: u32 = 2;

/// Specialisation constant ids shared by all kernels.
pub mod spec {
    /// Polynomial degree of the curves of one dispatch.
    pub const DEGREE: u32 = 0;
    /// Work-to-invocation mapping, see [`super::Mapping`].
    pub const MAPPING: u32 = 1;
    /// Pass of a multi-pass kernel (adaptive: count or emit; scan: block scan or add).
    pub const PASS: u32 = 2;
    /// Samples one invocation of a uniform kernel evaluates, [`super::samples_per_item`].
    pub const SAMPLES_PER_ITEM: u32 = 3;
}

/// Samples one invocation evaluates: 1 for [`Mapping::PerSample`]; for
/// [`Mapping::PerCurve`] as many as keep the invocation well inside lavapipe's budget of
/// 65535 loop iterations per invocation (which it enforces by silently ending loops):
/// about `16384 / (degree + 1)²`, at most 1024.
pub fn samples_per_item(degree: u32, mapping: Mapping) -> u32 {
    match mapping {
        Mapping::PerSample => 1,
        Mapping::PerCurve => (16384 / ((degree + 1) * (degree + 1))).clamp(1, 1024),
    }
}

/// How work maps to invocations; the fastest choice depends on the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Mapping {
    /// One invocation per curve, looping over its samples (lavapipe: 40× faster).
    PerCurve = 0,
    /// One invocation per sample, adjacent lanes writing adjacent vertices.
    PerSample = 1,
}
