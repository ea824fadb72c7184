//! Filled and stroked shapes ([`crate::path::Shape`]) by stencil-then-cover, which needs
//! no triangulation and so cannot fail on self-intersections, coincident or zero-length
//! segments, or any number of them.
//!
//! ```text
//! plan_fills (host) ── adaptive tessellation (its own submissions, device pixels) ──┐
//! ── compute write → vertex read ──                                                  │
//! render pass (colour cleared to the background, stencil to 0), per layer:         │
//!   stencil: one triangle fan per subpath from the positions buffer ◀──────────────┘
//!            nonzero: front faces increment, back faces decrement (wrapping);
//!            even-odd: invert the low bit; no colour written
//!   cover:   the layer's bounding rectangle where stencil ≠ 0, premultiplied paint,
//!            stencil reset to 0 where it drew
//! ── colour write → compute read ── resolve (mean of the samples, UNORM) → host
//! ```
//!
//! A fan from a subpath's first vertex covers each point as many times, with sign, as
//! the closed polygon of the subpath's vertices winds around it, so the stencil holds the
//! winding number modulo 256 (even-odd: its parity), whatever the polygon looks like.
//! A stroke is filled the same way (its outline, nonzero), so the parts where one stroke
//! overlaps itself are painted once. Winding numbers that are multiples of 256 read as
//! outside: SVG content never comes near that.
//!
//! Colours: the target is RGBA8 UNORM and the paints are sRGB-encoded and premultiplied,
//! so blending and the resolve's averaging of the samples work on encoded values, as SVG
//! renderers and browsers composite (resvg among them). Anti-aliasing is multisampling
//! at the renderer's sample count (4 on lavapipe, the most it has), chosen over analytic
//! coverage because the stencil's winding count is exact per sample, which analytic
//! coverage of overlapping fans is not.

use super::frame::Renderer;
use super::image::{FrameStats, FrameTimings, RenderedImage};
use super::interface::FillParams;
use super::interface::GradientStopRecord;
use super::options::RenderError;
use super::pipelines::{Blend, GraphicsDesc, Partial, Pipe, compute_pipe, graphics, layouts};
use super::record::record_resolve;
use super::target::{MSAA_USAGE, Target, TargetFormats, image_sample_counts, set_whole_viewport};
use crate::adaptive::AdaptiveError;
use crate::gpu::GpuContext;
use crate::gpu::error::{GpuError, GpuResult, vk_error};
use crate::gpu::memory::{GpuBuffer, memory_barrier};
use crate::gpu::shaders;
use crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
use crate::packing::adaptive::{AdaptiveOptions, Tolerance};
use crate::packing::fill::{
    FanDraw, FillLayer, FillPlan, LayerPaint, PlannedStop, fan_draws, plan_fills,
};
use crate::path::{Color, FillRule, GradientKind, Shape, Spread, Transform};
use crate::real::Precision;
use crate::shader_constants::{
    FILL_PAINT_LINEAR, FILL_PAINT_RADIAL, FILL_PAINT_SOLID, FILL_SPREAD_PAD, FILL_SPREAD_REFLECT,
    FILL_SPREAD_REPEAT, RADIAL_FLAT,
};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use std::time::Instant;

/// The colour format of fill targets: encoded values blended as they are.
pub const FILL_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// Stencil formats a fill target may use, in order of preference.
const STENCIL_FORMATS: [vk::Format; 3] = [
    vk::Format::S8_UINT,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D32_SFLOAT_S8_UINT,
];

/// Bytes per vertex of the adaptive output the stencil pipelines read.
const VERTEX_STRIDE: u64 = 16;

/// How to draw shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct FillOptions {
    /// Width of the picture in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Maps the shapes' coordinates (after each shape's own transform) to pixels, y down
    /// (an SVG's viewBox fitted to the picture, for example).
    pub view: Transform,
    /// Painted under everything; transparent when `None`.
    pub background: Option<Color>,
    /// The largest distance, in pixels, of a drawn edge from the true curve (guaranteed
    /// by the adaptive tessellation). Default 0.1.
    pub tolerance_px: f64,
}

impl Default for FillOptions {
    fn default() -> Self {
        FillOptions {
            width: 256,
            height: 256,
            view: Transform::IDENTITY,
            background: None,
            tolerance_px: 0.1,
        }
    }
}

/// The fill passes' objects: one render pass (colour and stencil), the stencil pipelines
/// of both rules, the cover pipeline, the UNORM resolve. Made on the first fill and kept.
pub struct FillPipelines {
    pass: vk::RenderPass,
    stencil_nonzero: vk::Pipeline,
    stencil_even_odd: vk::Pipeline,
    /// Covers with premultiplied blending.
    cover: vk::Pipeline,
    /// Covers of opaque solid paints, without blending (blending a multisampled target
    /// costs lavapipe several times the time).
    cover_opaque: vk::Pipeline,
    layout: vk::PipelineLayout,
    /// Set 0 of the fill passes: the gradient stops (`shaders/render_fill.frag`).
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    /// The stops of the frame's gradients (host-visible; grown as needed).
    stops: Option<GpuBuffer>,
    resolve: Pipe,
    stencil_format: vk::Format,
    modules: Vec<vk::ShaderModule>,
    ctx: Arc<GpuContext>,
}

impl Drop for FillPipelines {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: the renderer drops these only after waiting for its last frame, so no
        // command buffer using them is pending.
        unsafe {
            for p in [
                self.stencil_nonzero,
                self.stencil_even_odd,
                self.cover,
                self.cover_opaque,
                self.resolve.pipeline,
            ] {
                device.destroy_pipeline(p, None);
            }
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_descriptor_pool(self.pool, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
            device.destroy_pipeline_layout(self.resolve.layout, None);
            device.destroy_descriptor_set_layout(self.resolve.set_layout, None);
            for m in self.modules.drain(..) {
                device.destroy_shader_module(m, None);
            }
            device.destroy_render_pass(self.pass, None);
        }
    }
}

impl FillPipelines {
    /// Writes `stops` (one unused record when there are none) into the stops buffer,
    /// grown and bound to the set when it is too small.
    ///
    /// # Safety
    /// No submission using the set may be pending.
    unsafe fn upload_stops(&mut self, stops: &[GradientStopRecord]) -> GpuResult<()> {
        let records = stops.len().max(1);
        let bytes = (records * size_of::<GradientStopRecord>()) as u64;
        if self.stops.as_ref().is_none_or(|b| b.size() < bytes) {
            let buffer = GpuBuffer::new(
                &self.ctx,
                "fill gradient stops",
                bytes.next_power_of_two(),
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            let info = [vk::DescriptorBufferInfo {
                buffer: buffer.buffer(),
                offset: 0,
                range: vk::WHOLE_SIZE,
            }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(self.set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&info);
            // SAFETY: the caller guarantees the set is not in use; the buffer is alive
            // and kept with the set (the old one goes only after this update).
            unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
            self.stops = Some(buffer);
        }
        let buffer = self.stops.as_mut().expect("made above");
        let mapped = buffer.mapped_mut().ok_or(GpuError::NotMapped {
            what: "the gradient stops buffer",
        })?;
        let data: &[u8] = bytemuck::cast_slice(stops);
        mapped[..data.len()].copy_from_slice(data);
        Ok(())
    }
}

/// The first stencil format the device renders with `samples` samples.
fn stencil_format(ctx: &GpuContext, samples: vk::SampleCountFlags) -> Option<vk::Format> {
    STENCIL_FORMATS.into_iter().find(|&format| {
        image_sample_counts(ctx, format, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)
            .contains(samples)
    })
}

impl FillPipelines {
    fn new(
        ctx: &Arc<GpuContext>,
        samples: vk::SampleCountFlags,
    ) -> Result<FillPipelines, RenderError> {
        let unsupported = |feature: &str| RenderError::Unsupported {
            device: ctx.info().name.clone(),
            feature: feature.to_string(),
        };
        if !image_sample_counts(ctx, FILL_FORMAT, MSAA_USAGE).contains(samples) {
            return Err(unsupported(
                "multisampled, sampled RGBA8 UNORM colour attachments",
            ));
        }
        let stencil_format = stencil_format(ctx, samples)
            .ok_or_else(|| unsupported("a multisampled stencil attachment format"))?;
        let mut partial = Partial::default();
        match build(ctx, samples, stencil_format, &mut partial) {
            Ok(p) => Ok(p),
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe { partial.destroy(ctx.device()) };
                Err(e.into())
            }
        }
    }
}

fn build(
    ctx: &Arc<GpuContext>,
    samples: vk::SampleCountFlags,
    stencil_format: vk::Format,
    partial: &mut Partial,
) -> GpuResult<FillPipelines> {
    let device = ctx.device();
    let pass = fill_pass(device, samples, stencil_format)?;
    partial.passes.push(pass);
    // The fragment shader's bindings and push constants, reflected; the push constants
    // reach the vertex shaders too.
    let (set_layout, layout) = layouts(
        device,
        partial,
        &shaders::RENDER_FILL_FRAG,
        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
    )?;
    let fill_vert = partial.module(device, &shaders::RENDER_FILL_VERT)?;
    let cover_vert = partial.module(device, &shaders::RENDER_COVER_VERT)?;
    let frag = partial.module(device, &shaders::RENDER_FILL_FRAG)?;
    let resolve = compute_pipe(ctx, partial, &shaders::RENDER_RESOLVE_UNORM)?;

    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: VERTEX_STRIDE as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = [vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32_SFLOAT,
        offset: 0,
    }];
    let op = |pass_op: vk::StencilOp, compare: vk::CompareOp, write_mask: u32| vk::StencilOpState {
        fail_op: vk::StencilOp::KEEP,
        pass_op,
        depth_fail_op: vk::StencilOp::KEEP,
        compare_op: compare,
        compare_mask: 0xff,
        write_mask,
        reference: 0,
    };
    let stencil_state = |front: vk::StencilOpState, back: vk::StencilOpState| {
        vk::PipelineDepthStencilStateCreateInfo::default()
            .stencil_test_enable(true)
            .front(front)
            .back(back)
    };
    let always = vk::CompareOp::ALWAYS;
    let nonzero = stencil_state(
        op(vk::StencilOp::INCREMENT_AND_WRAP, always, 0xff),
        op(vk::StencilOp::DECREMENT_AND_WRAP, always, 0xff),
    );
    let invert = op(vk::StencilOp::INVERT, always, 0x01);
    let even_odd = stencil_state(invert, invert);
    // Where the stencil is not 0 (an even-odd stencil only ever holds 0 or 1): paint, and
    // reset to 0 for the next layer.
    let keep = op(vk::StencilOp::ZERO, vk::CompareOp::NOT_EQUAL, 0xff);
    let cover_state = stencil_state(keep, keep);
    let stencil_desc = |stencil| GraphicsDesc {
        vertex: fill_vert,
        vertex_entry: shaders::RENDER_FILL_VERT.entry_point,
        fragment: frag,
        fragment_entry: shaders::RENDER_FILL_FRAG.entry_point,
        layout,
        bindings: &bindings,
        attributes: &attributes,
        topology: vk::PrimitiveTopology::TRIANGLE_FAN,
        restart: false,
        blend: Blend::NoColour,
        stencil: Some(stencil),
    };
    let mut make = |desc: GraphicsDesc| -> GpuResult<vk::Pipeline> {
        let p = graphics(device, ctx.pipeline_cache(), pass, samples, desc)?;
        partial.pipelines.push(p);
        Ok(p)
    };
    let stencil_nonzero = make(stencil_desc(nonzero))?;
    let stencil_even_odd = make(stencil_desc(even_odd))?;
    let cover_desc = |blend| GraphicsDesc {
        vertex: cover_vert,
        vertex_entry: shaders::RENDER_COVER_VERT.entry_point,
        fragment: frag,
        fragment_entry: shaders::RENDER_FILL_FRAG.entry_point,
        layout,
        bindings: &[],
        attributes: &[],
        topology: vk::PrimitiveTopology::TRIANGLE_STRIP,
        restart: false,
        blend,
        stencil: Some(cover_state),
    };
    let cover = make(cover_desc(Blend::Premultiplied))?;
    let cover_opaque = make(cover_desc(Blend::Opaque))?;
    let sizes = [vk::DescriptorPoolSize {
        ty: vk::DescriptorType::STORAGE_BUFFER,
        descriptor_count: 1,
    }];
    let pool_info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(1)
        .pool_sizes(&sizes);
    // Made last, so that no later failure has to free it: destroyed with the pipelines
    // (or below, when its set cannot be allocated).
    // SAFETY: a valid create info.
    let pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
        .map_err(vk_error("vkCreateDescriptorPool"))?;
    let set_layouts = [set_layout];
    let alloc = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(pool)
        .set_layouts(&set_layouts);
    // SAFETY: the pool was sized for this one set.
    let set = match unsafe { device.allocate_descriptor_sets(&alloc) } {
        Ok(sets) => sets[0],
        Err(e) => {
            // SAFETY: nothing uses the new pool.
            unsafe { device.destroy_descriptor_pool(pool, None) };
            return Err(vk_error("vkAllocateDescriptorSets")(e));
        }
    };
    Ok(FillPipelines {
        pass,
        stencil_nonzero,
        stencil_even_odd,
        cover,
        cover_opaque,
        layout,
        set_layout,
        pool,
        set,
        stops: None,
        resolve,
        stencil_format,
        modules: std::mem::take(&mut partial.modules),
        ctx: ctx.clone(),
    })
}

/// The fill pass: colour ([`FILL_FORMAT`]) cleared and stored, left in
/// `COLOR_ATTACHMENT_OPTIMAL` for the resolve; stencil cleared, not stored.
fn fill_pass(
    device: &ash::Device,
    samples: vk::SampleCountFlags,
    stencil_format: vk::Format,
) -> GpuResult<vk::RenderPass> {
    let attachments = [
        vk::AttachmentDescription::default()
            .format(FILL_FORMAT)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
        vk::AttachmentDescription::default()
            .format(stencil_format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::DONT_CARE)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .stencil_load_op(vk::AttachmentLoadOp::CLEAR)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
    ];
    let colour = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let stencil = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour)
        .depth_stencil_attachment(&stencil)];
    // The previous frame's resolve (a compute read of the colour) and its stencil tests
    // come before this pass's clears and writes.
    let dependencies = [vk::SubpassDependency {
        src_subpass: vk::SUBPASS_EXTERNAL,
        dst_subpass: 0,
        src_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::COMPUTE_SHADER
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
        dst_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS,
        src_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_READ
            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dependency_flags: vk::DependencyFlags::empty(),
    }];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: valid create info; destroyed with the pipelines.
    unsafe { device.create_render_pass(&info, None) }.map_err(vk_error("vkCreateRenderPass"))
}

/// The push constants of one layer: its cover rectangle (its bounds rounded out to whole
/// pixels and cut to the picture) and paint; `None` when the rectangle is empty.
pub fn layer_params(layer: &FillLayer, width: u32, height: u32) -> Option<FillParams> {
    let (w, h) = (width as f64, height as f64);
    let bounds = layer.bounds;
    let rect = [
        bounds[0].floor().clamp(0.0, w),
        bounds[1].floor().clamp(0.0, h),
        bounds[2].ceil().clamp(0.0, w),
        bounds[3].ceil().clamp(0.0, h),
    ];
    if !(rect[0] < rect[2] && rect[1] < rect[3]) {
        return None;
    }
    let mut params = FillParams {
        to_clip: to_clip(width, height),
        rect: rect.map(|v| v as f32),
        ..Default::default()
    };
    match &layer.paint {
        LayerPaint::Solid(colour) => {
            params.colour = *colour;
            params.paint[0] = FILL_PAINT_SOLID;
        }
        LayerPaint::Gradient(g) => {
            let [a, b, c, d, e, f] = g.from_pixels.0.map(|v| v as f32);
            params.from_pixels = [a, b, c, d];
            params.from_pixels_offset = [e, f, 0.0, 0.0];
            let kind = match g.kind {
                GradientKind::Linear { start, end } => {
                    params.geometry = [start[0], start[1], end[0], end[1]].map(|v| v as f32);
                    FILL_PAINT_LINEAR
                }
                GradientKind::Radial {
                    centre,
                    radius,
                    focus,
                    focus_radius,
                } => {
                    params.geometry =
                        [centre[0], centre[1], radius, focus_radius].map(|v| v as f32);
                    params.focus = [focus[0] as f32, focus[1] as f32, 0.0, 0.0];
                    FILL_PAINT_RADIAL
                }
            };
            let spread = match g.spread {
                Spread::Pad => FILL_SPREAD_PAD,
                Spread::Reflect => FILL_SPREAD_REFLECT,
                Spread::Repeat => FILL_SPREAD_REPEAT,
            };
            params.paint = [kind, spread, g.stops.start as u32, g.stops.len() as u32];
        }
    }
    Some(params)
}

/// The stops buffer's records of a plan's stops.
pub fn stop_records(stops: &[PlannedStop]) -> Vec<GradientStopRecord> {
    stops
        .iter()
        .map(|s| GradientStopRecord {
            colour: s.colour.map(|v| v as f32),
            offset: [s.offset as f32, 0.0, 0.0, 0.0],
        })
        .collect()
}

/// The CPU counterpart of `shaders/render_fill.frag`: the premultiplied paint of the
/// pixel whose centre is `centre`, from the layer's push constants and the stops buffer.
pub fn paint_at(params: &FillParams, stops: &[GradientStopRecord], centre: [f32; 2]) -> [f32; 4] {
    let [kind, spread, first, count] = params.paint.map(|v| v as usize);
    if kind == FILL_PAINT_SOLID as usize {
        return params.colour;
    }
    let [ma, mb, mc, md] = params.from_pixels;
    let [p, q] = centre;
    let g = [
        ma * p + mc * q + params.from_pixels_offset[0],
        mb * p + md * q + params.from_pixels_offset[1],
    ];
    let dot = |u: [f32; 2], v: [f32; 2]| u[0] * v[0] + u[1] * v[1];
    let geo = params.geometry;
    let stops = &stops[first..first + count];
    let premultiply = |[r, g, b, a]: [f32; 4]| [r * a, g * a, b * a, a];
    let t = if kind == FILL_PAINT_LINEAR as usize {
        let d = [geo[2] - geo[0], geo[3] - geo[1]];
        let len2 = dot(d, d);
        if len2 <= 0.0 {
            // A gradient of zero length paints its last stop, whatever the spread.
            return premultiply(stops[count - 1].colour);
        }
        dot([g[0] - geo[0], g[1] - geo[1]], d) / len2
    } else {
        let f = [params.focus[0], params.focus[1]];
        let cd = [geo[0] - f[0], geo[1] - f[1]];
        let (fr, dr) = (geo[3], geo[2] - geo[3]);
        let pd = [g[0] - f[0], g[1] - f[1]];
        let a = dot(cd, cd) - dr * dr;
        let b = dot(pd, cd) + fr * dr;
        let c = dot(pd, pd) - fr * fr;
        // a is a difference of squares: below f32's rounding of them it is 0 (the focal
        // circle touches the end circle), and the one finite root is c / 2b.
        let t = if a.abs() <= RADIAL_FLAT as f32 * dot(cd, cd).max(dr * dr) {
            if b == 0.0 {
                return [0.0; 4];
            }
            c / (2.0 * b)
        } else {
            let disc = b * b - a * c;
            if disc < 0.0 {
                return [0.0; 4];
            }
            // The roots without cancellation: q / a and c / q.
            let q = b + disc.sqrt().copysign(b);
            let (t1, t2) = (q / a, if q != 0.0 { c / q } else { q / a });
            let t = t1.max(t2);
            if fr + t * dr < 0.0 { t1.min(t2) } else { t }
        };
        if fr + t * dr < 0.0 {
            return [0.0; 4];
        }
        t
    };
    let t = match spread as u32 {
        FILL_SPREAD_REFLECT => {
            let m = t.rem_euclid(2.0);
            if m > 1.0 { 2.0 - m } else { m }
        }
        FILL_SPREAD_REPEAT => t - t.floor(),
        _ => t.clamp(0.0, 1.0),
    };
    let colour = if t <= stops[0].offset[0] {
        stops[0].colour
    } else {
        stops
            .windows(2)
            .find(|w| t <= w[1].offset[0])
            .map(|w| {
                let span = w[1].offset[0] - w[0].offset[0];
                let u = if span > 0.0 {
                    (t - w[0].offset[0]) / span
                } else {
                    1.0
                };
                std::array::from_fn(|i| w[0].colour[i] + (w[1].colour[i] - w[0].colour[i]) * u)
            })
            .unwrap_or(stops[count - 1].colour)
    };
    premultiply(colour)
}

/// Pixel coordinates (y down) to clip space.
fn to_clip(width: u32, height: u32) -> [f32; 4] {
    [2.0 / width as f32, 2.0 / height as f32, -1.0, -1.0]
}

impl Renderer {
    /// Draws `shapes` (fills and strokes, in order) by stencil-then-cover, from the GPU's
    /// adaptive tessellation of their segments in device pixels.
    ///
    /// ```
    /// use curvetess::path::{Color, Fill, FillRule, Path, Segment, Shape, Subpath};
    /// use curvetess::render::{FillOptions, Renderer};
    /// # let ctx = std::sync::Arc::new(curvetess::gpu::GpuContext::new(&Default::default())?);
    /// let mut renderer = Renderer::new(ctx)?;
    /// let star = Subpath {
    ///     start: [32.0, 4.0],
    ///     segments: [[50.0, 60.0], [4.0, 24.0], [60.0, 24.0], [14.0, 60.0]]
    ///         .map(|to| Segment::Line { to })
    ///         .to_vec(),
    ///     closed: true,
    /// };
    /// let fill = Fill { paint: Color::rgb8(200, 30, 30).into(), opacity: 1.0, rule: FillRule::EvenOdd };
    /// let shapes = [Shape::filled(Path { subpaths: vec![star] }, fill)];
    /// let image = renderer.render_shapes(&shapes, &FillOptions { width: 64, height: 64, ..Default::default() })?;
    /// assert_eq!(image.pixel(32, 38)[3], 0, "the even-odd star's centre is a hole");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn render_shapes(
        &mut self,
        shapes: &[Shape],
        options: &FillOptions,
    ) -> Result<RenderedImage, RenderError> {
        let start = Instant::now();
        let (max_w, max_h) = self.max_size();
        if options.width == 0
            || options.height == 0
            || options.width > max_w
            || options.height > max_h
        {
            return Err(RenderError::Input(format!(
                "the picture is {}×{} pixels; this device draws 1×1 to {max_w}×{max_h}",
                options.width, options.height
            )));
        }
        if !(options.tolerance_px.is_finite() && options.tolerance_px > 0.0) {
            return Err(RenderError::Input(format!(
                "the tolerance is {} px; it must be a positive number",
                options.tolerance_px
            )));
        }
        if let Some(problem) = options.view.0.iter().find(|v| !v.is_finite()) {
            return Err(RenderError::Input(format!(
                "the view transform holds {problem}"
            )));
        }
        let plan = plan_fills(shapes, &options.view)?;
        if self.fill.is_none() {
            self.fill = Some(FillPipelines::new(&self.ctx, self.samples)?);
        }
        self.ensure_fill_target(options.width, options.height)?;
        let mut timings = FrameTimings {
            setup_s: start.elapsed().as_secs_f64(),
            ..Default::default()
        };
        let t = Instant::now();
        let (positions, fans, clamped, vertices) = if plan.curves.is_empty() {
            (vk::Buffer::null(), Vec::new(), Vec::new(), 0)
        } else {
            let adaptive = AdaptiveOptions {
                precision: Precision::F32,
                tolerance: Tolerance::Uniform(options.tolerance_px),
            };
            let run = self
                .tess
                .tessellate_adaptive_on_device(&plan.curves, &adaptive)
                .map_err(|e| match e {
                    crate::gpu::Error::Adaptive(AdaptiveError::BelowPrecision {
                        margin, ..
                    }) => RenderError::Input(format!(
                        "a tolerance of {} px is below the f32 rounding margin at these \
                             pixel coordinates ({margin:.3e} px); use a larger tolerance",
                        options.tolerance_px
                    )),
                    e => e.into(),
                })?;
            if run.device.vertex_stride != VERTEX_STRIDE {
                return Err(RenderError::Input(format!(
                    "the adaptive output has {} bytes per vertex; fills read {VERTEX_STRIDE}",
                    run.device.vertex_stride
                )));
            }
            let fans = fan_draws(&plan, &run.curve_first, &run.curve_count);
            let clamped: Vec<usize> = run.clamped.iter().map(|&(c, _)| c).collect();
            // The handle leaves the borrow of `self.tess` so the frame can be recorded
            // with `&mut self`; it stays valid because nothing below calls the
            // Tessellator's adaptive path, the only thing that changes or frees it.
            (run.device.positions, fans, clamped, run.device.vertices)
        };
        timings.tessellator_prepare_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        // SAFETY: the renderer's command buffer is not pending (every frame waits for its
        // fence); the positions buffer holds the fans' vertices and stays alive (above).
        let drawn = unsafe { self.record_fills(&plan, &fans, positions, options) };
        if drawn.is_err() {
            self.ctx.wait_idle();
        }
        drawn?;
        timings.gpu_wall_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let target = self.fill_target.as_ref().expect("made above");
        let pixels = target
            .readback
            .mapped()
            .map(<[u8]>::to_vec)
            .ok_or(RenderError::Gpu(GpuError::NotMapped {
                what: "the fill readback buffer",
            }))?;
        timings.readback_s = t.elapsed().as_secs_f64();
        Ok(RenderedImage {
            width: options.width,
            height: options.height,
            pixels,
            timings,
            stats: FrameStats {
                curve_vertices: vertices,
                primitives: fans
                    .iter()
                    .map(|f| f.vertex_count.saturating_sub(2) as u64)
                    .sum(),
                samples_per_pixel: self.samples.as_raw(),
                ..Default::default()
            },
            clamped,
        })
    }

    fn ensure_fill_target(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        let pipes = self.fill.as_ref().expect("made before the target");
        Target::ensure(
            &mut self.fill_target,
            &self.ctx,
            vk::Extent2D { width, height },
            self.samples,
            TargetFormats {
                colour: FILL_FORMAT,
                stencil: Some(pipes.stencil_format),
            },
            pipes.pass,
            pipes.resolve.set_layout,
        )
    }

    /// Records, submits and waits for one frame of `plan`'s layers.
    ///
    /// # Safety
    /// The renderer's command buffer is not pending; `positions` (null only when `plan`
    /// has no curves) holds every fan's vertices and stays alive until this returns.
    unsafe fn record_fills(
        &mut self,
        plan: &FillPlan,
        fans: &[FanDraw],
        positions: vk::Buffer,
        options: &FillOptions,
    ) -> GpuResult<()> {
        let records = stop_records(&plan.stops);
        // SAFETY: the caller guarantees no submission of the renderer is pending.
        unsafe {
            self.fill
                .as_mut()
                .expect("made before recording")
                .upload_stops(&records)?
        };
        let device = self.ctx.device();
        let pipes = self.fill.as_ref().expect("made before recording");
        let target = self.fill_target.as_ref().expect("made before recording");
        let cmd = self.cmds[0];
        let background = options
            .background
            .map_or([0.0; 4], |c| c.premultiplied(1.0));
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: background,
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 0.0,
                    stencil: 0,
                },
            },
        ];
        let extent = target.extent;
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        // SAFETY: as the caller guarantees; every handle belongs to this renderer and
        // lives until the submission below has finished; each fan lies within the
        // positions the tessellator wrote (`fan_draws` of its own counts).
        unsafe {
            self.ctx.begin_one_time(cmd)?;
            let (src_stage, src_access, dst_stage, dst_access) = VERTEX_INPUT_BARRIER;
            memory_barrier(
                device,
                cmd,
                (src_stage, src_access),
                (dst_stage, dst_access),
            );
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(pipes.pass)
                .framebuffer(target.framebuffer)
                .render_area(area)
                .clear_values(&clears);
            device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
            set_whole_viewport(device, cmd, extent);
            if positions != vk::Buffer::null() {
                device.cmd_bind_vertex_buffers(cmd, 0, &[positions], &[0]);
            }
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipes.layout,
                0,
                &[pipes.set],
                &[],
            );
            for layer in &plan.layers {
                let Some(params) = layer_params(layer, options.width, options.height) else {
                    continue;
                };
                let stencil = match layer.rule {
                    FillRule::NonZero => pipes.stencil_nonzero,
                    FillRule::EvenOdd => pipes.stencil_even_odd,
                };
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, stencil);
                device.cmd_push_constants(
                    cmd,
                    pipes.layout,
                    stages,
                    0,
                    bytemuck::bytes_of(&params),
                );
                for fan in &fans[layer.subpaths.clone()] {
                    if fan.vertex_count >= 3 {
                        device.cmd_draw(cmd, fan.vertex_count, 1, fan.first_vertex, 0);
                    }
                }
                let opaque = matches!(layer.paint, LayerPaint::Solid(c) if c[3] >= 1.0);
                let cover = if opaque {
                    pipes.cover_opaque
                } else {
                    pipes.cover
                };
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, cover);
                device.cmd_draw(cmd, 4, 1, 0, 0);
            }
            device.cmd_end_render_pass(cmd);
            record_resolve(device, cmd, target, &pipes.resolve);
            self.ctx.end_submit_and_wait(cmd, self.fence)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(bounds: [f64; 4], paint: LayerPaint) -> FillLayer {
        FillLayer {
            shape: 0,
            part: crate::packing::fill::LayerPart::Fill,
            rule: FillRule::NonZero,
            paint,
            subpaths: 0..1,
            bounds,
        }
    }

    #[test]
    fn cover_rectangles_round_out_and_stay_in_the_picture() {
        let colour = [0.5, 0.0, 0.0, 0.5];
        let solid = |bounds| layer(bounds, LayerPaint::Solid(colour));
        let p = layer_params(&solid([-3.5, 2.2, 10.1, 70.0]), 64, 48).unwrap();
        assert_eq!(p.rect, [0.0, 2.0, 11.0, 48.0]);
        assert_eq!(p.colour, colour);
        assert_eq!(paint_at(&p, &[], [3.0, 3.0]), colour);
        // Pixel (0, 0) is clip (-1, -1), pixel (64, 48) clip (1, 1).
        let clip = |x: f32, y: f32| {
            [
                x * p.to_clip[0] + p.to_clip[2],
                y * p.to_clip[1] + p.to_clip[3],
            ]
        };
        assert_eq!(clip(0.0, 0.0), [-1.0, -1.0]);
        assert_eq!(clip(64.0, 48.0), [1.0, 1.0]);
        assert!(layer_params(&solid([70.0, 0.0, 80.0, 10.0]), 64, 48).is_none());
        assert!(layer_params(&solid([5.0, 5.0, 5.0, 5.0]), 64, 48).is_none());
    }

    fn gradient_layer(kind: GradientKind, spread: Spread) -> (FillParams, Vec<GradientStopRecord>) {
        let stops = [
            PlannedStop {
                offset: 0.0,
                colour: [1.0, 0.0, 0.0, 1.0],
            },
            PlannedStop {
                offset: 0.5,
                colour: [0.0, 0.0, 1.0, 0.5],
            },
            PlannedStop {
                offset: 1.0,
                colour: [0.0, 1.0, 0.0, 1.0],
            },
        ];
        let paint = LayerPaint::Gradient(crate::packing::fill::LayerGradient {
            kind,
            spread,
            // Pixels are gradient units scaled by 2.
            from_pixels: Transform::scale_translate(0.5, 0.5, 0.0, 0.0),
            stops: 0..3,
        });
        (
            layer_params(&layer([0.0, 0.0, 64.0, 64.0], paint), 64, 64).unwrap(),
            stop_records(&stops),
        )
    }

    #[test]
    fn gradients_interpolate_unpremultiplied_and_spread_as_svg_says() {
        let close = |a: [f32; 4], b: [f32; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
        let linear = GradientKind::Linear {
            start: [0.0, 0.0],
            end: [10.0, 0.0],
        };
        let (p, stops) = gradient_layer(linear, Spread::Pad);
        // Pixel x = 10 is gradient x = 5: the middle stop, premultiplied.
        assert!(close(
            paint_at(&p, &stops, [10.0, 7.0]),
            [0.0, 0.0, 0.5, 0.5]
        ));
        // A quarter: halfway from red to half-transparent blue, then premultiplied.
        assert!(close(
            paint_at(&p, &stops, [5.0, 0.0]),
            [0.375, 0.0, 0.375, 0.75]
        ));
        // Past the end: padded, reflected, repeated.
        assert!(close(
            paint_at(&p, &stops, [30.0, 0.0]),
            [0.0, 1.0, 0.0, 1.0]
        ));
        let (p, stops) = gradient_layer(linear, Spread::Reflect);
        assert!(close(
            paint_at(&p, &stops, [30.0, 0.0]),
            [0.0, 0.0, 0.5, 0.5]
        ));
        let (p, stops) = gradient_layer(linear, Spread::Repeat);
        assert!(close(
            paint_at(&p, &stops, [25.0, 0.0]),
            [0.375, 0.0, 0.375, 0.75]
        ));
        // Radial, focus at the centre: t is the distance over the radius.
        let radial = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [10.0, 10.0],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(radial, Spread::Pad);
        assert!(
            close(paint_at(&p, &stops, [20.0, 28.0]), [0.0, 0.0, 0.5, 0.5]),
            "t = 1/2"
        );
        assert!(
            close(paint_at(&p, &stops, [20.0, 20.0]), [1.0, 0.0, 0.0, 1.0]),
            "the centre"
        );
        // A focal point off centre: on the end circle t is 1 whichever way.
        let off = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [13.0, 10.0],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(off, Spread::Pad);
        for angle in [0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0] {
            let at = [
                2.0 * (10.0 + 8.0 * angle.cos()),
                2.0 * (10.0 + 8.0 * angle.sin()),
            ];
            assert!(
                close(paint_at(&p, &stops, at), [0.0, 1.0, 0.0, 1.0]),
                "{angle}"
            );
        }
        assert!(
            close(paint_at(&p, &stops, [26.0, 20.0]), [1.0, 0.0, 0.0, 1.0]),
            "the focus"
        );
        // A focal point on the end circle (as f32 rounds it: a is a few ulps off 0): near
        // the focus t is near 0, not padded to 1 by a root that ran off.
        let (x, y) = (10.0 + 8.0 * 0.7f64.cos(), 10.0 + 8.0 * 0.7f64.sin());
        let edge = GradientKind::Radial {
            centre: [10.0, 10.0],
            radius: 8.0,
            focus: [x, y],
            focus_radius: 0.0,
        };
        let (p, stops) = gradient_layer(edge, Spread::Pad);
        let inside = [
            2.0 * (x as f32 - 0.3 * 0.7f32.cos()),
            2.0 * (y as f32 - 0.3 * 0.7f32.sin()),
        ];
        let colour = paint_at(&p, &stops, inside);
        assert!(colour[0] > 0.8 && colour[1] == 0.0, "{colour:?}");
        // A linear gradient of zero length paints its last stop under every spread.
        for spread in [Spread::Pad, Spread::Reflect, Spread::Repeat] {
            let zero = GradientKind::Linear {
                start: [3.0, 3.0],
                end: [3.0, 3.0],
            };
            let (p, stops) = gradient_layer(zero, spread);
            let c = paint_at(&p, &stops, [1.0, 9.0]);
            assert!(close(c, [0.0, 1.0, 0.0, 1.0]), "{spread:?}");
        }
    }
}
