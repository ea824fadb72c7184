//! Structs shared with the render shaders, defined once here and mirrored in
//! `shaders/include/render_interface.glsl`. A test below checks size and field offsets of
//! each against naga's reflection of the compiled SPIR-V.

use bytemuck::{Pod, Zeroable};

/// A run of one polyline to stroke, with what the polyline alone cannot tell about its
/// curve (see the shader file).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StrokeCurve {
    /// First vertex of the polyline in the source positions buffer.
    pub first_vertex: u32,
    /// Vertices of the polyline (at least 1).
    pub count: u32,
    /// Output slot of the polyline's first vertex (one slot per vertex).
    pub slot: u32,
    /// Index into the paints buffer.
    pub paint: u32,
    /// First local vertex this record expands.
    pub run_begin: u32,
    /// One past the last local vertex this record expands.
    pub run_end: u32,
    /// The curve's place among the frame's strokes: its triangles' depth is
    /// `order · StrokeParams::depth_step`.
    pub order: u32,
    /// [`STROKE_CURVE_CLOSED`] and its kin.
    pub flags: u32,
    /// First of the curve's corner parameters in the corners buffer.
    pub first_corner: u32,
    /// Corner parameters of the curve (ascending).
    pub corner_count: u32,
    /// A vertex is at a corner whose parameter is within this of its own.
    pub corner_eps: f32,
    /// Padding.
    pub reserved: u32,
    /// The curve's tangent direction at its start, in world space (`w` unused).
    pub start_tangent: [f32; 4],
    /// The curve's tangent direction at its end.
    pub end_tangent: [f32; 4],
}

/// Push constants of one stroke-expansion dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StrokeParams {
    /// World to clip space, column-major.
    pub world_to_clip: [[f32; 4]; 4],
    /// Target size in pixels.
    pub viewport: [f32; 2],
    /// Half the stroke width in pixels.
    pub half_width: f32,
    /// Longest miter in half widths before a miter join becomes a bevel.
    pub miter_limit: f32,
    /// [`STROKE_ROUND_JOIN`] | [`STROKE_ROUND_CAP`] or [`STROKE_SQUARE_CAP`].
    pub flags: u32,
    /// Triangles per join or cap fan.
    pub fan: u32,
    /// First curve of the dispatch in the curves buffer.
    pub first_curve: u32,
    /// Curves of the dispatch.
    pub curve_count: u32,
    /// First slot of the chunk (the output range starts there).
    pub slot_begin: u32,
    /// One past the last slot of the chunk.
    pub slot_end: u32,
    /// First vertex of the bound positions range.
    pub vertex_base: u32,
    /// One past the last vertex of the bound positions range.
    pub vertex_end: u32,
    /// Clip w at or below which a point is behind the camera.
    pub near_w: f32,
    /// Depth of a stroke's triangles per unit of [`StrokeCurve::order`].
    pub depth_step: f32,
    /// Padding.
    pub reserved: [u32; 2],
}

pub use crate::shader_constants::{
    STROKE_CURVE_ALL_CORNERS, STROKE_CURVE_CLOSED, STROKE_CURVE_CORNER_VERTICES,
    STROKE_CURVE_END_TANGENT, STROKE_CURVE_START_TANGENT, STROKE_ROUND_CAP, STROKE_ROUND_JOIN,
    STROKE_SQUARE_CAP,
};

/// A run of hairline vertices of one paint.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct PaintRun {
    /// First vertex of the run (absolute, in the source buffer).
    pub first_vertex: u32,
    /// Index into the paints buffer.
    pub paint: u32,
}

/// Push constants of a hairline draw.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HairlineParams {
    /// World to clip space, column-major.
    pub world_to_clip: [[f32; 4]; 4],
    /// Source vertex of index 0.
    pub vertex_base: u32,
    /// Entries of the runs buffer.
    pub run_count: u32,
    /// Padding.
    pub reserved: [u32; 2],
}

/// Push constants of one band of the resolve (see `shaders/resolve.comp`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct ResolveParams {
    /// Target width in pixels.
    pub width: u32,
    /// First pixel of the band (row-major, top row first); the bound output starts there.
    pub first_pixel: u32,
    /// One past the band's last pixel.
    pub pixel_end: u32,
    /// Pixels per invocation, at most [`crate::shader_constants::RESOLVE_MAX_RUN`].
    pub run: u32,
    /// Samples per pixel, at most [`crate::shader_constants::RESOLVE_MAX_SAMPLES`].
    pub samples: u32,
    /// Padding.
    pub reserved: [u32; 3],
}

/// Push constants of the fill passes (`shaders/render_fill.vert`, `render_cover.vert`,
/// `render_fill.frag`): one shape's stencil fans, then its cover rectangle.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FillParams {
    /// Pixel `(x, y)` to clip space: `xy · to_clip[0..2] + to_clip[2..4]`.
    pub to_clip: [f32; 4],
    /// The cover rectangle in pixels: `x0, y0, x1, y1`.
    pub rect: [f32; 4],
    /// A solid paint, premultiplied, sRGB-encoded.
    pub colour: [f32; 4],
    /// Gradients: linear `x1, y1, x2, y2`; radial `cx, cy, r, fr`.
    pub geometry: [f32; 4],
    /// Radial gradients: the focal centre `fx, fy` (then unused).
    pub focus: [f32; 4],
    /// Pixel to gradient coordinates, `a, b, c, d` of [`crate::path::Transform`].
    pub from_pixels: [f32; 4],
    /// Its `e, f` (then unused).
    pub from_pixels_offset: [f32; 4],
    /// [`crate::shader_constants::FILL_PAINT_SOLID`] and its kin, `FILL_SPREAD_*`, first
    /// stop, stop count.
    pub paint: [u32; 4],
}

/// Push constants of a device stroke's draws into the stencil
/// (`shaders/render_shape_stroke.vert`): the stroke expansion's output vertex `q`
/// ([`DrawVertex::ndc`], expansion coordinates less 1; see `render::shape_strokes`) to
/// clip space, `(a q.x + c q.y + e, b q.x + d q.y + f)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ShapeStrokeParams {
    /// `a, b, c, d`.
    pub linear: [f32; 4],
    /// `e, f`, then unused.
    pub offset: [f32; 4],
}

/// One colour of a gradient (`shaders/render_fill.frag`'s stops buffer): sRGB-encoded,
/// straight alpha, at `offset[0]`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GradientStopRecord {
    /// The colour.
    pub colour: [f32; 4],
    /// The offset, then padding.
    pub offset: [f32; 4],
}

/// One vertex of the stroke and fill triangles: normalised device coordinates, a depth
/// and a paint.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct DrawVertex {
    /// x, y in normalised device coordinates.
    pub ndc: [f32; 2],
    /// Depth in `[0, 1]`: a stroke's order (see [`StrokeCurve::order`]); tested only by
    /// the blended strokes' pipeline.
    pub depth: f32,
    /// Index into the paints buffer.
    pub paint: u32,
}

/// Output vertices of one stroke slot for a fan of `fan` triangles.
pub const fn slot_vertices(fan: u32) -> u32 {
    fan + 6
}

/// Triangles of one stroke slot for a fan of `fan` triangles.
pub const fn slot_triangles(fan: u32) -> u32 {
    fan + 2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shaders::{self, ShaderModuleInfo};
    use std::mem::{offset_of, size_of};

    fn check(module: &ShaderModuleInfo, name: &str, size: usize, offsets: &[(&str, usize)]) {
        let s = module
            .struct_info(name)
            .unwrap_or_else(|| panic!("{} reflects no struct {name}", module.name));
        assert_eq!(s.size as usize, size, "{name} size in {}", module.name);
        for (member, offset) in offsets {
            let m = s
                .members
                .iter()
                .find(|m| m.name == *member)
                .unwrap_or_else(|| panic!("{name}.{member} not in {}", module.name));
            assert_eq!(
                m.offset as usize, *offset,
                "{name}.{member} in {}",
                module.name
            );
        }
        assert_eq!(s.members.len(), offsets.len(), "{name} member count");
    }

    #[test]
    fn layouts_match_the_shaders() {
        for module in [
            &shaders::STROKE_EXPAND_F32,
            &shaders::STROKE_EXPAND_SHAPES_F32,
        ] {
            check(
                module,
                "StrokeCurve",
                size_of::<StrokeCurve>(),
                &[
                    ("first_vertex", offset_of!(StrokeCurve, first_vertex)),
                    ("count", offset_of!(StrokeCurve, count)),
                    ("slot", offset_of!(StrokeCurve, slot)),
                    ("paint", offset_of!(StrokeCurve, paint)),
                    ("run_begin", offset_of!(StrokeCurve, run_begin)),
                    ("run_end", offset_of!(StrokeCurve, run_end)),
                    ("order", offset_of!(StrokeCurve, order)),
                    ("flags", offset_of!(StrokeCurve, flags)),
                    ("first_corner", offset_of!(StrokeCurve, first_corner)),
                    ("corner_count", offset_of!(StrokeCurve, corner_count)),
                    ("corner_eps", offset_of!(StrokeCurve, corner_eps)),
                    ("reserved0", offset_of!(StrokeCurve, reserved)),
                    ("start_tangent", offset_of!(StrokeCurve, start_tangent)),
                    ("end_tangent", offset_of!(StrokeCurve, end_tangent)),
                ],
            );
            check(
                module,
                "StrokeParams",
                size_of::<StrokeParams>(),
                &[
                    ("world_to_clip", offset_of!(StrokeParams, world_to_clip)),
                    ("viewport", offset_of!(StrokeParams, viewport)),
                    ("half_width", offset_of!(StrokeParams, half_width)),
                    ("miter_limit", offset_of!(StrokeParams, miter_limit)),
                    ("flags", offset_of!(StrokeParams, flags)),
                    ("fan", offset_of!(StrokeParams, fan)),
                    ("first_curve", offset_of!(StrokeParams, first_curve)),
                    ("curve_count", offset_of!(StrokeParams, curve_count)),
                    ("slot_begin", offset_of!(StrokeParams, slot_begin)),
                    ("slot_end", offset_of!(StrokeParams, slot_end)),
                    ("vertex_base", offset_of!(StrokeParams, vertex_base)),
                    ("vertex_end", offset_of!(StrokeParams, vertex_end)),
                    ("near_w", offset_of!(StrokeParams, near_w)),
                    ("depth_step", offset_of!(StrokeParams, depth_step)),
                    ("reserved0", offset_of!(StrokeParams, reserved)),
                    ("reserved1", offset_of!(StrokeParams, reserved) + 4),
                ],
            );
            assert_eq!(
                module.push_constant_size as usize,
                size_of::<StrokeParams>()
            );
        }
        // The shapes' variant reads each record's style from binding 4, StrokeParams apiece.
        assert_eq!(
            shaders::STROKE_EXPAND_SHAPES_F32
                .binding(0, 4)
                .and_then(|b| b.array)
                .map(|a| a.stride as usize),
            Some(size_of::<StrokeParams>())
        );
        assert!(shaders::STROKE_EXPAND_F32.binding(0, 4).is_none());
        let hair = &shaders::RENDER_HAIRLINE_VERT;
        check(
            hair,
            "PaintRun",
            size_of::<PaintRun>(),
            &[
                ("first_vertex", offset_of!(PaintRun, first_vertex)),
                ("paint", offset_of!(PaintRun, paint)),
            ],
        );
        check(
            hair,
            "HairlineParams",
            size_of::<HairlineParams>(),
            &[
                ("world_to_clip", offset_of!(HairlineParams, world_to_clip)),
                ("vertex_base", offset_of!(HairlineParams, vertex_base)),
                ("run_count", offset_of!(HairlineParams, run_count)),
                ("reserved0", offset_of!(HairlineParams, reserved)),
                ("reserved1", offset_of!(HairlineParams, reserved) + 4),
            ],
        );
        assert_eq!(
            hair.push_constant_size as usize,
            size_of::<HairlineParams>()
        );
        let resolve = &shaders::RENDER_RESOLVE;
        check(
            resolve,
            "ResolveParams",
            size_of::<ResolveParams>(),
            &[
                ("width", offset_of!(ResolveParams, width)),
                ("first_pixel", offset_of!(ResolveParams, first_pixel)),
                ("pixel_end", offset_of!(ResolveParams, pixel_end)),
                ("run", offset_of!(ResolveParams, run)),
                ("samples", offset_of!(ResolveParams, samples)),
                ("reserved0", offset_of!(ResolveParams, reserved)),
                ("reserved1", offset_of!(ResolveParams, reserved) + 4),
                ("reserved2", offset_of!(ResolveParams, reserved) + 8),
            ],
        );
        assert_eq!(
            resolve.push_constant_size as usize,
            size_of::<ResolveParams>()
        );
        for module in [
            &shaders::RENDER_FILL_VERT,
            &shaders::RENDER_COVER_VERT,
            &shaders::RENDER_FILL_FRAG,
        ] {
            check(
                module,
                "FillParams",
                size_of::<FillParams>(),
                &[
                    ("to_clip", offset_of!(FillParams, to_clip)),
                    ("rect", offset_of!(FillParams, rect)),
                    ("colour", offset_of!(FillParams, colour)),
                    ("geometry", offset_of!(FillParams, geometry)),
                    ("focus", offset_of!(FillParams, focus)),
                    ("from_pixels", offset_of!(FillParams, from_pixels)),
                    (
                        "from_pixels_offset",
                        offset_of!(FillParams, from_pixels_offset),
                    ),
                    ("paint", offset_of!(FillParams, paint)),
                ],
            );
            assert_eq!(module.push_constant_size as usize, size_of::<FillParams>());
        }
        let shape_stroke = &shaders::RENDER_SHAPE_STROKE_VERT;
        check(
            shape_stroke,
            "ShapeStrokeParams",
            size_of::<ShapeStrokeParams>(),
            &[
                ("linear", offset_of!(ShapeStrokeParams, linear)),
                ("offset", offset_of!(ShapeStrokeParams, offset)),
            ],
        );
        assert_eq!(
            shape_stroke.push_constant_size as usize,
            size_of::<ShapeStrokeParams>()
        );
        // A stroke's cover pushes both at once: its map where FillParams has the fields
        // only a rectangle's cover vertex stage reads.
        assert_eq!(
            offset_of!(ShapeStrokeParams, linear),
            offset_of!(FillParams, to_clip)
        );
        assert_eq!(
            offset_of!(ShapeStrokeParams, offset),
            offset_of!(FillParams, rect)
        );
        assert_eq!(
            size_of::<ShapeStrokeParams>(),
            offset_of!(FillParams, colour)
        );
        check(
            &shaders::RENDER_FILL_FRAG,
            "GradientStopRecord",
            size_of::<GradientStopRecord>(),
            &[
                ("colour", offset_of!(GradientStopRecord, colour)),
                ("offset", offset_of!(GradientStopRecord, offset)),
            ],
        );
        assert_eq!(
            size_of::<FillParams>(),
            128,
            "the push-constant size every device has"
        );
        use crate::gpu::shaders::BindingKind;
        assert_eq!(
            resolve.binding(0, 0).map(|b| b.kind),
            Some(BindingKind::SampledImage)
        );
        assert_eq!(
            resolve
                .binding(0, 1)
                .and_then(|b| b.array)
                .map(|a| a.stride),
            Some(4),
            "one packed RGBA8 pixel per element"
        );
        assert_eq!(size_of::<DrawVertex>(), 16);
        // The stroke vertex shader reads no push constants; paints are vec4.
        assert_eq!(shaders::RENDER_STROKE_VERT.push_constant_size, 0);
        let paints = shaders::RENDER_STROKE_VERT
            .binding(0, 0)
            .expect("paints binding");
        assert_eq!(paints.array.map(|a| a.stride), Some(16));
    }
}
