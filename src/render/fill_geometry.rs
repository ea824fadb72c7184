//! The geometry of filled and stroked shapes on the device, for a renderer to draw in its
//! own render pass: the fans' vertices (the adaptive tessellation's output, in device
//! pixels), one `VkDrawIndirectCommand` per fan, the strokes' triangles (expanded on the
//! device from the same output, `super::shape_strokes`) with their index patterns and
//! indexed draws, the layers' push constants and the gradient stops.
//! [`Renderer::render_shapes`](super::Renderer::render_shapes) draws through exactly this.
//!
//! Plan, then allocate, then record: [`plan_draws`] decides every draw on the host from
//! the fill plan and the tessellator's vertex counts (unit-tested without a device, as is
//! [`super::shape_strokes::plan_shape_strokes`]); [`FillGeometry::prepare`] tessellates,
//! expands the strokes and uploads; [`FillGeometry::record`] records.
//!
//! ```no_run
//! use curvetess::gpu::{GpuContext, Tessellator};
//! use curvetess::render::fill::{FillPipelines, stencil_format};
//! use curvetess::render::fill_geometry::FillGeometry;
//! use curvetess::render::FillOptions;
//! # fn frame(ctx: std::sync::Arc<GpuContext>, my_pass: curvetess::ash::vk::RenderPass,
//! #          cmd: curvetess::ash::vk::CommandBuffer, shapes: &[curvetess::path::Shape])
//! #          -> Result<(), Box<dyn std::error::Error>> {
//! use curvetess::ash::vk;
//! // Once: pipelines for subpass 0 of the renderer's pass, whose subpass has one colour
//! // attachment and a stencil attachment of `stencil_format(&ctx, samples)`.
//! let samples = vk::SampleCountFlags::TYPE_4;
//! let pipes = unsafe { FillPipelines::new(&ctx, my_pass, 0, samples)? };
//! let mut tess = Tessellator::new(ctx.clone())?;
//! // Each frame: tessellate (submits and waits), then record into the renderer's pass.
//! let options = FillOptions { width: 800, height: 600, ..Default::default() };
//! let geometry = FillGeometry::prepare(&mut tess, &pipes, shapes, &options)?;
//! // Before the pass: the barrier `curvetess::gpu::tessellator::VERTEX_INPUT_BARRIER`.
//! // In the pass (stencil cleared to 0, viewport and scissor 800 × 600):
//! unsafe { geometry.record(&pipes, cmd) };
//! // Submit; keep `geometry` (it borrows `tess`) and `pipes` until the commands finish.
//! # Ok(()) }
//! ```

use super::fill::{ClipStep, FillOptions, FillPipelines, STENCIL_CLIP, VERTEX_STRIDE};
use super::fill_paint::{layer_params, rect_params, stop_records};
use super::interface::{DrawVertex, FillParams, GradientStopRecord, ShapeStrokeParams};
use super::options::RenderError;
use super::resources::upload;
use super::shape_strokes::{ShapeStrokePlan, StrokeDrawBatch, StrokeLayerPlan, plan_shape_strokes};
use crate::adaptive::AdaptiveError;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::{GpuBuffer, memory_barrier};
use crate::gpu::{GpuContext, Tessellator};
use crate::packing::adaptive::{AdaptiveOptions, DrawIndirect, Tolerance};
use crate::packing::fill::{
    ClipRun, FanDraw, FillPlan, LayerPaint, LayerPart, StrokeExpansion, fan_draws, plan_fills_with,
};
use crate::path::{FillRule, Shape};
use crate::real::Precision;
use ash::vk;
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::Arc;

/// One layer of the frame, in painting order: a shape's fill or its stroke (its fans
/// into the stencil, then its cover), or a step that makes a clip in the stencil (a
/// clip's part, drawn as a fill is but marking the stencil instead of painting, or a step
/// over a rectangle alone).
#[derive(Clone, Debug, PartialEq)]
pub struct LayerDraw {
    /// The shape it belongs to (its index in the `shapes` given; for a clip's steps, the
    /// first shape the clip is made for).
    pub shape: usize,
    /// Whether it is the shape's fill, its stroke, or a step of a clip.
    pub part: LayerPart,
    /// The stencil pipeline it takes ([`FillPipelines::stencil`]).
    pub rule: FillRule,
    /// Its push constants, for the stencil and the cover draws.
    pub params: FillParams,
    /// Its fans: indices of draws in [`FillGeometry::draws`] (none for a stroke expanded
    /// on the device).
    pub fans: Range<u32>,
    /// For a stroke expanded on the device, its triangles' draws instead of fans.
    pub stroke: Option<StrokeDraws>,
    /// An opaque solid paint, drawn without blending ([`FillPipelines::cover`]).
    pub opaque: bool,
    /// Painted only inside the clip: its cover's stencil reference is
    /// [`STENCIL_CLIP`] (else 0).
    pub clipped: bool,
    /// For a step of a clip ([`LayerPart::Clip`]): which, drawn over `params.rect` with
    /// [`FillPipelines::clip`] instead of a cover, after the fans (a part's) or alone
    /// (`fans` empty).
    pub clip_step: Option<ClipStep>,
}

/// The stencil draws of a stroke expanded on the device, with
/// [`FillPipelines::stencil_stroke`]: indexed triangles of [`FillGeometry::stroke_vertices`]
/// by [`FillGeometry::stroke_indices`].
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeDraws {
    /// Push constants of the draws into the stencil.
    pub params: ShapeStrokeParams,
    /// Push constants of its cover ([`FillPipelines::cover_stroke`]), which draws the same
    /// triangles again: the layer's [`FillParams`] with its first 32 bytes (`to_clip` and
    /// `rect`, which only the vertex stage of a rectangle's cover reads) holding `params`,
    /// as the stroke's vertex stage reads them.
    pub cover: FillParams,
    /// Its draws in [`DrawPlan::strokes`].
    pub batches: Range<u32>,
}

/// Every draw of a frame, decided on the host.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DrawPlan {
    /// The layers that draw anything, in painting order.
    pub layers: Vec<LayerDraw>,
    /// One draw per fan of at least 3 vertices, layer after layer.
    pub draws: Vec<DrawIndirect>,
    /// The indexed draws of every stroke expanded on the device.
    pub strokes: Vec<StrokeDrawBatch>,
    /// The gradient stops, for set 0 (one unused record when there are none, since a
    /// storage buffer cannot be empty).
    pub stops: Vec<GradientStopRecord>,
}

/// The draws of `plan` at `width` × `height` pixels, its subpaths' fans given by
/// [`fan_draws`] and its device strokes by `strokes`: layers whose cover rectangle is
/// empty, that have no fan of 3 vertices or more, or strokes without triangles are left
/// out, since they would draw nothing.
///
/// ```
/// use curvetess::packing::fill::{fan_draws, plan_fills};
/// use curvetess::path::{Fill, Path, Segment, Shape, Subpath, Transform};
/// use curvetess::render::fill_geometry::plan_draws;
/// let tri = Subpath {
///     start: [0.0, 0.0],
///     segments: vec![Segment::Line { to: [4.0, 0.0] }, Segment::Line { to: [0.0, 4.0] }],
///     closed: true,
/// };
/// let shapes = [Shape::filled(Path { subpaths: vec![tri] }, Fill::default())];
/// let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
/// let fans = fan_draws(&plan, &[0, 2], &[2, 2]);
/// let draws = plan_draws(&plan, &fans, &Default::default(), 16, 16);
/// assert_eq!(draws.layers[0].fans, 0..1);
/// assert_eq!((draws.draws[0].first_vertex, draws.draws[0].vertex_count), (0, 4));
/// ```
pub fn plan_draws(
    plan: &FillPlan,
    fans: &[FanDraw],
    strokes: &ShapeStrokePlan,
    width: u32,
    height: u32,
) -> DrawPlan {
    let mut out = DrawPlan {
        stops: stop_records(&plan.stops),
        strokes: strokes.draws.clone(),
        ..Default::default()
    };
    if out.stops.is_empty() {
        out.stops.push(GradientStopRecord::default());
    }
    let mut layers = LayerDraws {
        plan,
        fans,
        expanded: strokes.layers.iter().peekable(),
        width,
        height,
    };
    let mut runs = plan.clips.iter().peekable();
    let mut index = 0;
    while index < plan.layers.len() {
        if let Some(run) = runs.next_if(|run| run.levels[0].start == index) {
            layers.clip_run(run, &mut out);
            index = run.layers.end;
            continue;
        }
        if let Some(draw) = layers.layer(index, &mut out.draws) {
            out.layers.push(draw);
        }
        index += 1;
    }
    out
}

/// What [`plan_draws`] draws layers from.
struct LayerDraws<'p> {
    plan: &'p FillPlan,
    fans: &'p [FanDraw],
    /// The expanded strokes not yet drawn, in the layers' order.
    expanded: std::iter::Peekable<std::slice::Iter<'p, StrokeLayerPlan>>,
    width: u32,
    height: u32,
}

impl LayerDraws<'_> {
    /// The draw of layer `index`, its fans appended to `draws`; `None` when it would draw
    /// nothing.
    fn layer(&mut self, index: usize, draws: &mut Vec<DrawIndirect>) -> Option<LayerDraw> {
        let layer = &self.plan.layers[index];
        // Strokes of layers left out (a clip's row that paints nothing) are passed by.
        while self.expanded.next_if(|s| s.layer < index).is_some() {}
        let params = layer_params(layer, self.width, self.height);
        let opaque = matches!(layer.paint, LayerPaint::Solid(c) if c[3] >= 1.0);
        let first = draws.len() as u32;
        let draw = |fans: Range<u32>, params, stroke| LayerDraw {
            shape: layer.shape,
            part: layer.part,
            rule: layer.rule,
            params,
            fans,
            stroke,
            opaque,
            clipped: false,
            clip_step: (layer.part == LayerPart::Clip).then_some(ClipStep::Part),
        };
        if layer.stroke.is_some() {
            let stroke = self.expanded.next_if(|s| s.layer == index)?;
            let params = params?;
            return Some(draw(
                first..first,
                params,
                Some(StrokeDraws {
                    params: stroke.draw,
                    cover: FillParams {
                        to_clip: stroke.draw.linear,
                        rect: stroke.draw.offset,
                        ..params
                    },
                    batches: stroke.draws.start as u32..stroke.draws.end as u32,
                }),
            ));
        }
        let params = params?;
        draws.extend(
            self.fans[layer.subpaths.clone()]
                .iter()
                .filter(|fan| fan.vertex_count >= 3)
                .map(|fan| DrawIndirect {
                    vertex_count: fan.vertex_count,
                    instance_count: 1,
                    first_vertex: fan.first_vertex,
                    first_instance: 0,
                }),
        );
        let end = draws.len() as u32;
        (end > first).then(|| draw(first..end, params, None))
    }

    /// The draws of a clipped row: each level's parts and the step that intersects it
    /// with the levels before, the clipped layers, the step that clears the clip. None
    /// when the clip or the row draws nothing.
    fn clip_run(&mut self, run: &ClipRun, out: &mut DrawPlan) {
        let mark = out.draws.len();
        let mut draws = Vec::new();
        // The bounds of the clip so far, in pixels.
        let mut clip: Option<[f32; 4]> = None;
        for level in &run.levels {
            let mut bounds: Option<[f32; 4]> = None;
            for index in level.clone() {
                if let Some(part) = self.layer(index, &mut out.draws) {
                    bounds =
                        Some(bounds.map_or(part.params.rect, |b| rect_union(b, part.params.rect)));
                    draws.push(part);
                }
            }
            let step = match (clip, bounds) {
                (None, Some(level)) => Some((ClipStep::First, level, level)),
                (Some(before), Some(level)) => Some((
                    ClipStep::Within,
                    rect_union(before, level),
                    rect_intersection(before, level),
                )),
                (_, None) => None,
            };
            let Some((step, over, within)) = step.filter(|(_, _, c)| c[0] < c[2] && c[1] < c[3])
            else {
                out.draws.truncate(mark);
                return;
            };
            draws.push(self.step(step, run_shape(self.plan, run), over, out.draws.len()));
            clip = Some(within);
        }
        let before = draws.len();
        for index in run.layers.clone() {
            if let Some(mut layer) = self.layer(index, &mut out.draws) {
                layer.clipped = true;
                draws.push(layer);
            }
        }
        let (Some(clip), true) = (clip, draws.len() > before) else {
            out.draws.truncate(mark);
            return;
        };
        draws.push(self.step(
            ClipStep::Clear,
            run_shape(self.plan, run),
            clip,
            out.draws.len(),
        ));
        out.layers.extend(draws);
    }

    /// A step of a clip alone, over `rect`.
    fn step(&self, step: ClipStep, shape: usize, rect: [f32; 4], draws: usize) -> LayerDraw {
        let at = draws as u32;
        LayerDraw {
            shape,
            part: LayerPart::Clip,
            rule: FillRule::NonZero,
            params: FillParams {
                rect,
                ..rect_params(self.width, self.height)
            },
            fans: at..at,
            stroke: None,
            opaque: false,
            clipped: false,
            clip_step: Some(step),
        }
    }
}

/// Sets the stencil reference of `layer`'s cover, just bound: [`STENCIL_CLIP`] for a
/// clipped layer (painted where `STENCIL_CLIP < stencil`: inside the clip with a count),
/// else 0.
///
/// # Safety
/// `cmd` is recording, inside a render pass, with a cover pipeline bound.
unsafe fn set_cover_reference(device: &ash::Device, cmd: vk::CommandBuffer, layer: &LayerDraw) {
    let reference = if layer.clipped { STENCIL_CLIP } else { 0 };
    // SAFETY: as the caller guarantees; the cover pipelines' reference is dynamic.
    unsafe {
        device.cmd_set_stencil_reference(cmd, vk::StencilFaceFlags::FRONT_AND_BACK, reference)
    };
}

/// The first shape a clipped row's clip is made for.
fn run_shape(plan: &FillPlan, run: &ClipRun) -> usize {
    plan.layers[run.levels[0].start].shape
}

fn rect_union(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
}

fn rect_intersection(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ]
}

/// The fills and strokes of shapes, tessellated on the device and ready to record: the
/// vertex buffer (the tessellator's adaptive output, which this borrows), the draws and
/// the stops (owned), and a descriptor set for the stops.
pub struct FillGeometry<'t> {
    plan: DrawPlan,
    /// The fans' vertices, [`VERTEX_STRIDE`] bytes each (null without vertices).
    positions: vk::Buffer,
    /// [`DrawPlan::draws`] (`INDIRECT_BUFFER` usage; none without draws).
    draws: Option<GpuBuffer>,
    /// The device strokes' triangles and their index patterns (none without them).
    strokes: Option<ExpandedStrokes>,
    /// [`DrawPlan::stops`], bound to `set`.
    stops: GpuBuffer,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    vertices: u64,
    clamped: Vec<usize>,
    ctx: Arc<GpuContext>,
    /// The positions belong to the Tessellator: no other call on it while this lives.
    tessellator: PhantomData<&'t mut Tessellator>,
}

impl Drop for FillGeometry<'_> {
    fn drop(&mut self) {
        // SAFETY: the caller of `record` keeps the geometry until its commands have run,
        // so nothing uses the pool; the set goes with it.
        unsafe { self.ctx.device().destroy_descriptor_pool(self.pool, None) };
    }
}

impl<'t> FillGeometry<'t> {
    /// Plans `shapes` at `options`' size and view (its background is the render pass's
    /// business and is not used), tessellates their segments adaptively on the device in
    /// pixels within `options.tolerance_px` (submitting and waiting, as
    /// [`Tessellator::tessellate_adaptive_on_device`] does), and uploads the draws and
    /// stops for `pipes`.
    pub fn prepare(
        tess: &'t mut Tessellator,
        pipes: &FillPipelines,
        shapes: &[Shape],
        options: &FillOptions,
    ) -> Result<FillGeometry<'t>, RenderError> {
        if options.width == 0 || options.height == 0 {
            return Err(RenderError::Input(format!(
                "the picture is {}×{} pixels; it needs at least 1×1",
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
        let ctx = pipes.context().clone();
        if !Arc::ptr_eq(&ctx, tess.context()) {
            return Err(RenderError::Input(
                "the fill pipelines and the tessellator belong to different contexts".into(),
            ));
        }
        let picture = [0.0, 0.0, options.width as f64, options.height as f64];
        let budget = options
            .stroke_vertex_bytes
            .min(ctx.info().max_storage_buffer_range);
        let mut mode = StrokeExpansion::Device;
        let (plan, positions, fans, strokes, clamped, vertices) = loop {
            let plan = plan_fills_with(shapes, &options.view, picture, mode)?;
            check_stroke_reach(&plan, shapes, options.tolerance_px)?;
            if plan.curves.is_empty() {
                let strokes = ShapeStrokePlan::default();
                break (plan, vk::Buffer::null(), Vec::new(), strokes, Vec::new(), 0);
            }
            let adaptive = AdaptiveOptions {
                precision: Precision::F32,
                tolerance: Tolerance::Uniform(options.tolerance_px),
            };
            let run = tess
                .tessellate_adaptive_on_device(&plan.curves, &adaptive)
                .map_err(|e| adaptive_error(e, &plan, shapes, options.tolerance_px))?;
            if run.device.vertex_stride != VERTEX_STRIDE {
                return Err(RenderError::Input(format!(
                    "the adaptive output has {} bytes per vertex; fills read {VERTEX_STRIDE}",
                    run.device.vertex_stride
                )));
            }
            let (w, h) = (options.width, options.height);
            let strokes = plan_shape_strokes(&plan, &run.curve_first, &run.curve_count, w, h);
            let bytes = strokes.vertices * std::mem::size_of::<DrawVertex>() as u64;
            if bytes > budget && mode == StrokeExpansion::Device {
                // More triangles than one binding holds: the strokes' outlines instead,
                // which are filled like any path.
                mode = StrokeExpansion::HostOutline;
                continue;
            }
            let fans = fan_draws(&plan, &run.curve_first, &run.curve_count);
            let clamped = run.clamped.iter().map(|&(c, _)| c).collect();
            let (positions, vertices) = (run.device.positions, run.device.vertices);
            break (plan, positions, fans, strokes, clamped, vertices);
        };
        let expanded = if strokes.records.is_empty() {
            None
        } else {
            Some(expand_strokes(
                &ctx,
                pipes,
                (positions, vertices),
                &strokes,
                gpu_allocator::MemoryLocation::GpuOnly,
            )?)
        };
        let draws = plan_draws(&plan, &fans, &strokes, options.width, options.height);
        let draw_buffer = if draws.draws.is_empty() {
            None
        } else {
            Some(upload(
                &ctx,
                "fill fan draws",
                bytemuck::cast_slice(&draws.draws),
                vk::BufferUsageFlags::INDIRECT_BUFFER,
            )?)
        };
        let stops = upload(
            &ctx,
            "fill gradient stops",
            bytemuck::cast_slice(&draws.stops),
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;
        let (pool, set) = stops_set(&ctx, pipes.set_layout(), stops.buffer())?;
        Ok(FillGeometry {
            plan: draws,
            positions,
            draws: draw_buffer,
            strokes: expanded,
            stops,
            pool,
            set,
            vertices,
            clamped,
            ctx,
            tessellator: PhantomData,
        })
    }

    /// Records the layers, in order, into `cmd`: per layer, its fans into the stencil
    /// (`vkCmdDrawIndirect`, in runs as the device allows) and its cover, which paints
    /// where the stencil is set and resets it to 0; a device stroke's triangles
    /// (`vkCmdDrawIndexed`) into the stencil, then the same triangles as its cover.
    ///
    /// It binds the fill pipelines, vertex buffer 0, descriptor set 0 and the push
    /// constants, and leaves them bound: a caller that draws more in the pass binds its
    /// own again. The stencil is 0 again wherever it drew.
    ///
    /// # Safety
    /// - `cmd` is recording inside an instance of the render pass (or one compatible with
    ///   it) and the subpass `pipes` were made for, and `pipes` are the pipelines this
    ///   geometry was prepared with;
    /// - the stencil is 0 wherever the shapes reach, the viewport and scissor are set, and
    ///   the viewport is the geometry's `width` × `height` pixels;
    /// - `cmd` is submitted to the context's queue (the one the tessellation ran on: its
    ///   buffers are not shared with other queue families), and before the pass it or a
    ///   command buffer submitted before it, after `prepare` returned, recorded
    ///   [`crate::gpu::tessellator::VERTEX_INPUT_BARRIER`];
    /// - the geometry and `pipes` are kept until the commands have finished.
    pub unsafe fn record(&self, pipes: &FillPipelines, cmd: vk::CommandBuffer) {
        if self.plan.layers.is_empty() {
            return;
        }
        let device = self.ctx.device();
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let indirect = crate::gpu::IndirectDrawFeatures {
            count: false,
            ..self.ctx.indirect_draws()
        };
        let max_draws = pipes.max_draw_indirect_count();
        // SAFETY: as the caller guarantees; every draw lies within the positions the
        // tessellator wrote (`fan_draws` of its own counts) and within `draws`.
        unsafe {
            if let Some(strokes) = &self.strokes {
                device.cmd_bind_index_buffer(
                    cmd,
                    strokes.indices.buffer(),
                    0,
                    vk::IndexType::UINT32,
                );
            }
            // Which vertex buffer is bound: the fans' positions, or the strokes' triangles.
            let mut fans_bound = false;
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipes.layout(),
                0,
                &[self.set],
                &[],
            );
            for layer in &self.plan.layers {
                match (&layer.stroke, &self.strokes, &self.draws) {
                    (Some(stroke), Some(strokes), _) => {
                        device.cmd_bind_vertex_buffers(cmd, 0, &[strokes.vertices.buffer()], &[0]);
                        fans_bound = false;
                        let batches = stroke.batches.start as usize..stroke.batches.end as usize;
                        // Into the stencil, then the same triangles again as the cover.
                        for (pipeline, constants, cover) in [
                            (
                                pipes.stencil_stroke(),
                                bytemuck::bytes_of(&stroke.params),
                                false,
                            ),
                            (
                                pipes.cover_stroke(layer.opaque),
                                bytemuck::bytes_of(&stroke.cover),
                                true,
                            ),
                        ] {
                            device.cmd_bind_pipeline(
                                cmd,
                                vk::PipelineBindPoint::GRAPHICS,
                                pipeline,
                            );
                            if cover {
                                set_cover_reference(device, cmd, layer);
                            }
                            device.cmd_push_constants(cmd, pipes.layout(), stages, 0, constants);
                            for batch in &self.plan.strokes[batches.clone()] {
                                device.cmd_draw_indexed(
                                    cmd,
                                    batch.index_count,
                                    1,
                                    batch.first_index,
                                    batch.vertex_offset as i32,
                                    0,
                                );
                            }
                        }
                    }
                    (None, _, Some(draws)) => {
                        device.cmd_push_constants(
                            cmd,
                            pipes.layout(),
                            stages,
                            0,
                            bytemuck::bytes_of(&layer.params),
                        );
                        // A clip's steps over a rectangle alone have no fans.
                        if !layer.fans.is_empty() {
                            device.cmd_bind_pipeline(
                                cmd,
                                vk::PipelineBindPoint::GRAPHICS,
                                pipes.stencil(layer.rule),
                            );
                            if !fans_bound {
                                device.cmd_bind_vertex_buffers(cmd, 0, &[self.positions], &[0]);
                                fans_bound = true;
                            }
                            super::record::record_indirect_draws(
                                device,
                                cmd,
                                (draws.buffer(), 0),
                                layer.fans.start as usize..layer.fans.end as usize,
                                self.plan.draws.len(),
                                indirect,
                                max_draws,
                            );
                        }
                        match layer.clip_step {
                            Some(step) => device.cmd_bind_pipeline(
                                cmd,
                                vk::PipelineBindPoint::GRAPHICS,
                                pipes.clip(step),
                            ),
                            None => {
                                device.cmd_bind_pipeline(
                                    cmd,
                                    vk::PipelineBindPoint::GRAPHICS,
                                    pipes.cover(layer.opaque),
                                );
                                set_cover_reference(device, cmd, layer);
                            }
                        }
                        device.cmd_draw(cmd, 4, 1, 0, 0);
                    }
                    // `plan_draws` gives a layer fans or a stroke's draws, and `prepare`
                    // their buffers.
                    _ => {}
                }
            }
        }
    }

    /// The layers and draws as planned.
    pub fn plan(&self) -> &DrawPlan {
        &self.plan
    }

    /// The vertex buffer: binding 0, `VERTEX_STRIDE` (16) bytes per vertex, the
    /// position as two f32 in pixels at offset 0 (null when nothing is drawn).
    pub fn positions(&self) -> vk::Buffer {
        self.positions
    }

    /// The buffer of [`DrawPlan::draws`], 16 bytes each (`INDIRECT_BUFFER` usage; null
    /// when nothing is drawn).
    pub fn draws(&self) -> vk::Buffer {
        self.draws
            .as_ref()
            .map_or(vk::Buffer::null(), GpuBuffer::buffer)
    }

    /// The descriptor set of the stops, set 0 of [`FillPipelines::layout`].
    pub fn stops_set(&self) -> vk::DescriptorSet {
        self.set
    }

    /// The stops buffer ([`DrawPlan::stops`]).
    pub fn stops_buffer(&self) -> vk::Buffer {
        self.stops.buffer()
    }

    /// The device strokes' triangles: [`DrawVertex`] (16 bytes, the position as two f32
    /// at offset 0, mapped to clip space by [`StrokeDraws::params`]); null without them.
    pub fn stroke_vertices(&self) -> vk::Buffer {
        self.strokes
            .as_ref()
            .map_or(vk::Buffer::null(), |s| s.vertices.buffer())
    }

    /// The index patterns of the device strokes' draws (`UINT32`; null without them).
    pub fn stroke_indices(&self) -> vk::Buffer {
        self.strokes
            .as_ref()
            .map_or(vk::Buffer::null(), |s| s.indices.buffer())
    }

    /// Vertices the tessellation wrote.
    pub fn vertices(&self) -> u64 {
        self.vertices
    }

    /// Triangles drawn into the stencil: the fans' and the device strokes'.
    pub fn triangles(&self) -> u64 {
        let fans: u64 = self
            .plan
            .draws
            .iter()
            .map(|d| d.vertex_count.saturating_sub(2) as u64)
            .sum();
        let strokes: u64 = self
            .plan
            .strokes
            .iter()
            .map(|d| d.index_count as u64 / 3)
            .sum();
        fans + strokes
    }

    /// Indices of the plan's curves (segments in pixels) whose tolerance the tessellation
    /// could not guarantee (the segment cap).
    pub fn clamped(&self) -> &[usize] {
        &self.clamped
    }
}

/// The most bytes of device strokes' triangles a frame expands by default (16 M
/// vertices, [`FillOptions::stroke_vertex_bytes`]); a frame that needs more outlines its
/// strokes on the host instead.
pub const STROKE_VERTEX_BYTES: u64 = 256 << 20;

/// The device strokes' triangles, written by the expansion, and their index patterns.
struct ExpandedStrokes {
    vertices: GpuBuffer,
    indices: GpuBuffer,
}

/// Expands `strokes` from the tessellator's `positions` (its first `source` vertices) on
/// the device, in one dispatch (every layer's records, each with its layer's style),
/// submitted and waited for; the triangles in memory for `location`.
fn expand_strokes(
    ctx: &Arc<GpuContext>,
    pipes: &FillPipelines,
    (positions, source): (vk::Buffer, u64),
    strokes: &ShapeStrokePlan,
    location: gpu_allocator::MemoryLocation,
) -> Result<ExpandedStrokes, RenderError> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let records = upload(
        ctx,
        "stroke records",
        bytemuck::cast_slice(&strokes.records),
        storage,
    )?;
    let corners = upload(
        ctx,
        "stroke corners",
        bytemuck::cast_slice(&strokes.corners),
        storage,
    )?;
    let styles = upload(
        ctx,
        "stroke styles",
        bytemuck::cast_slice(&strokes.styles()),
        storage,
    )?;
    let indices = upload(
        ctx,
        "stroke index patterns",
        bytemuck::cast_slice(&strokes.indices),
        vk::BufferUsageFlags::INDEX_BUFFER,
    )?;
    let bytes = strokes.vertices * std::mem::size_of::<DrawVertex>() as u64;
    let vertices = GpuBuffer::new(
        ctx,
        "stroke triangles",
        bytes,
        storage | vk::BufferUsageFlags::VERTEX_BUFFER,
        location,
    )?;
    let expand = pipes.expand()?;
    let commands = OneTimeCommands::new(ctx)?;
    let set = commands.storage_set(expand.set_layout)?;
    let bound = [
        (positions, source * VERTEX_STRIDE),
        (records.buffer(), vk::WHOLE_SIZE),
        (vertices.buffer(), vk::WHOLE_SIZE),
        (corners.buffer(), vk::WHOLE_SIZE),
        (styles.buffer(), vk::WHOLE_SIZE),
    ]
    .map(|(buffer, range)| vk::DescriptorBufferInfo {
        buffer,
        offset: 0,
        range,
    });
    let writes: Vec<vk::WriteDescriptorSet> = bound
        .iter()
        .enumerate()
        .map(|(binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(std::slice::from_ref(info))
        })
        .collect();
    let device = ctx.device();
    let local = expand.info.workgroup_size[0].max(1);
    let groups = strokes.dispatch.curve_count.div_ceil(local);
    let gx = groups.min(ctx.info().max_compute_work_group_count[0].max(1));
    let cmd = commands.cmd;
    // SAFETY: the set is new and unused, its buffers alive; the command buffer is new, and
    // everything it records lives until the wait below (or, on an error, until the device
    // is idle). The dispatch reads vertices below `source` of the positions the
    // tessellation wrote (the records come from its counts), the records, corners and
    // styles, and writes each record's slots, which `plan_shape_strokes` placed inside
    // `vertices`.
    let run = unsafe {
        device.update_descriptor_sets(&writes, &[]);
        (|| -> GpuResult<()> {
            ctx.begin_one_time(cmd)?;
            // The tessellation's writes (an earlier submission) before the reads.
            memory_barrier(
                device,
                cmd,
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::SHADER_WRITE,
                ),
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::SHADER_READ,
                ),
            );
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, expand.pipeline);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                expand.layout,
                0,
                &[set],
                &[],
            );
            device.cmd_push_constants(
                cmd,
                expand.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::bytes_of(&strokes.dispatch),
            );
            device.cmd_dispatch(cmd, gx, groups.div_ceil(gx), 1);
            // For the draws, and for a host that reads the triangles back (tests).
            let (src_stage, src_access, dst_stage, dst_access) =
                crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
            memory_barrier(
                device,
                cmd,
                (src_stage, src_access),
                (
                    dst_stage | vk::PipelineStageFlags::HOST,
                    dst_access | vk::AccessFlags::HOST_READ,
                ),
            );
            ctx.end_submit_and_wait(cmd, commands.fence)
        })()
    };
    if run.is_err() {
        ctx.wait_idle();
    }
    run?;
    Ok(ExpandedStrokes { vertices, indices })
}

/// The device's stroke triangles of `strokes` from `positions` (uploaded), read back:
/// the check of the shapes' expansion kernel against its CPU counterpart
/// (`super::shape_strokes`' tests).
#[cfg(test)]
pub(crate) fn expand_strokes_on_device(
    pipes: &FillPipelines,
    positions: &[[f32; 4]],
    strokes: &ShapeStrokePlan,
) -> Result<Vec<DrawVertex>, RenderError> {
    let ctx = pipes.context().clone();
    let source = upload(
        &ctx,
        "test positions",
        bytemuck::cast_slice(positions),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let expanded = expand_strokes(
        &ctx,
        pipes,
        (source.buffer(), positions.len() as u64),
        strokes,
        gpu_allocator::MemoryLocation::GpuToCpu,
    )?;
    let bytes = strokes.vertices as usize * std::mem::size_of::<DrawVertex>();
    Ok(expanded
        .vertices
        .mapped()
        .map(|m| bytemuck::pod_collect_to_vec(&m[..bytes]))
        .unwrap_or_default())
}

/// A command pool with one command buffer, a fence and a descriptor pool for one set of
/// five storage buffers, destroyed on drop (after the submission was waited for, or the
/// device went idle).
struct OneTimeCommands {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    descriptors: vk::DescriptorPool,
    ctx: Arc<GpuContext>,
}

impl OneTimeCommands {
    fn new(ctx: &Arc<GpuContext>) -> GpuResult<OneTimeCommands> {
        let device = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue().1)
            .flags(
                vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER
                    | vk::CommandPoolCreateFlags::TRANSIENT,
            );
        // Each object is owned by `made` as soon as it exists, so an error drops the rest.
        let mut made = OneTimeCommands {
            pool: vk::CommandPool::null(),
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            descriptors: vk::DescriptorPool::null(),
            ctx: ctx.clone(),
        };
        // SAFETY: valid create infos on this device; destroyed in Drop.
        unsafe {
            made.pool = device
                .create_command_pool(&info, None)
                .map_err(vk_error("vkCreateCommandPool"))?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(made.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            made.cmd = device
                .allocate_command_buffers(&alloc)
                .map_err(vk_error("vkAllocateCommandBuffers"))?[0];
            made.fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .map_err(vk_error("vkCreateFence"))?;
        }
        made.descriptors = ctx.storage_descriptor_pool(1, 5)?;
        Ok(made)
    }

    /// The pool's one set, of `layout`.
    fn storage_set(&self, layout: vk::DescriptorSetLayout) -> GpuResult<vk::DescriptorSet> {
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.descriptors)
            .set_layouts(&layouts);
        // SAFETY: the pool holds one set of five storage buffers, as the layout asks.
        unsafe { self.ctx.device().allocate_descriptor_sets(&alloc) }
            .map(|sets| sets[0])
            .map_err(vk_error("vkAllocateDescriptorSets"))
    }
}

impl Drop for OneTimeCommands {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: no submission of the command buffer is pending (its owner waited for it,
        // or for the device), so nothing uses these objects; null handles are ignored.
        unsafe {
            device.destroy_descriptor_pool(self.descriptors, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Refuses a device stroke so wide that f32, which the expansion computes in, rounds its
/// outline by more than the tolerance: its offsets reach `reach_px` pixels from the path,
/// where f32 steps by `reach_px · 2⁻²³`.
fn check_stroke_reach(
    plan: &FillPlan,
    shapes: &[Shape],
    tolerance_px: f64,
) -> Result<(), RenderError> {
    for layer in &plan.layers {
        let Some(how) = &layer.stroke else {
            continue;
        };
        let step = how.reach_px * f32::EPSILON as f64;
        if step > tolerance_px {
            let site = crate::path::ShapeSite {
                shape: layer.shape,
                id: shapes.get(layer.shape).and_then(|s| s.id.clone()),
                subpath: None,
                segment: None,
            };
            return Err(RenderError::Input(format!(
                "{site}: stroke: it reaches {:.3e} px from its path, where f32 rounds by \
                 {step:.3e} px, more than the tolerance of {tolerance_px} px; use a \
                 narrower stroke or a larger tolerance",
                how.reach_px
            )));
        }
    }
    Ok(())
}

/// A tessellation error in the caller's terms: an error about one of the plan's curves
/// (segments in pixels) names the shape, and whether its fill or its stroke.
fn adaptive_error(
    e: crate::gpu::Error,
    plan: &FillPlan,
    shapes: &[Shape],
    tolerance_px: f64,
) -> RenderError {
    let crate::gpu::Error::Adaptive(adaptive) = &e else {
        return e.into();
    };
    let Some(layer) = adaptive.curve().and_then(|c| plan.layer_of_curve(c)) else {
        return e.into();
    };
    let site = crate::path::ShapeSite {
        shape: layer.shape,
        id: shapes.get(layer.shape).and_then(|s| s.id.clone()),
        subpath: None,
        segment: None,
    };
    let part = match layer.part {
        LayerPart::Fill => "fill",
        LayerPart::Stroke => "stroke",
        LayerPart::Clip => "clip",
    };
    let problem = match adaptive {
        AdaptiveError::BelowPrecision { margin, .. } => format!(
            "a tolerance of {tolerance_px} px is below the f32 rounding margin at these \
             pixel coordinates ({margin:.3e} px); use a larger tolerance"
        ),
        AdaptiveError::OutOfRange { .. } => adaptive.message_without_curve(),
        _ => return e.into(),
    };
    RenderError::Input(format!("{site}: {part}: {problem}"))
}

/// A descriptor pool of one set of `layout`, the set, and `stops` bound to it.
fn stops_set(
    ctx: &GpuContext,
    layout: vk::DescriptorSetLayout,
    stops: vk::Buffer,
) -> GpuResult<(vk::DescriptorPool, vk::DescriptorSet)> {
    let device = ctx.device();
    let sizes = [vk::DescriptorPoolSize {
        ty: vk::DescriptorType::STORAGE_BUFFER,
        descriptor_count: 1,
    }];
    let pool_info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(1)
        .pool_sizes(&sizes);
    // SAFETY: a valid create info.
    let pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
        .map_err(vk_error("vkCreateDescriptorPool"))?;
    let layouts = [layout];
    let alloc = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(pool)
        .set_layouts(&layouts);
    // SAFETY: the pool was sized for this one set.
    let set = match unsafe { device.allocate_descriptor_sets(&alloc) } {
        Ok(sets) => sets[0],
        Err(e) => {
            // SAFETY: nothing uses the new pool.
            unsafe { device.destroy_descriptor_pool(pool, None) };
            return Err(vk_error("vkAllocateDescriptorSets")(e));
        }
    };
    let info = [vk::DescriptorBufferInfo {
        buffer: stops,
        offset: 0,
        range: vk::WHOLE_SIZE,
    }];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(0)
        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
        .buffer_info(&info);
    // SAFETY: the set is new and unused; the buffer outlives it (both go with the
    // geometry, the pool first).
    unsafe { device.update_descriptor_sets(&[write], &[]) };
    Ok((pool, set))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packing::fill::plan_fills;
    use crate::path::{Color, Fill, Path, Segment, Subpath, Transform};

    fn square(at: [f64; 2], size: f64) -> Subpath {
        let [x, y] = at;
        Subpath {
            start: at,
            segments: [[x + size, y], [x + size, y + size], [x, y + size]]
                .map(|to| Segment::Line { to })
                .to_vec(),
            closed: true,
        }
    }

    #[test]
    fn a_clip_is_made_before_its_row_intersected_level_by_level_and_cleared_after() {
        use crate::path::{Clip, ClipPart};
        use std::sync::Arc;
        let part = |at, size| ClipPart {
            path: Path {
                subpaths: vec![square(at, size)],
            },
            ..Default::default()
        };
        let shape = |at, size, clip: Option<&Arc<Clip>>| Shape {
            clip: clip.cloned(),
            ..Shape::filled(
                Path {
                    subpaths: vec![square(at, size)],
                },
                Fill::default(),
            )
        };
        let clip = Arc::new(Clip {
            parts: vec![part([0.0, 0.0], 16.0), part([20.0, 20.0], 10.0)],
            within: Some(Arc::new(Clip {
                parts: vec![part([4.0, 4.0], 36.0)],
                within: None,
            })),
        });
        // Beyond the picture: its shape is left out.
        let far = Arc::new(Clip {
            parts: vec![part([100.0, 100.0], 4.0)],
            within: None,
        });
        let shapes = [
            shape([0.0, 0.0], 8.0, None),
            shape([0.0, 0.0], 48.0, Some(&clip)),
            shape([10.0, 10.0], 8.0, Some(&clip)),
            shape([0.0, 0.0], 48.0, Some(&far)),
            shape([2.0, 2.0], 8.0, None),
        ];
        let plan = crate::packing::fill::plan_fills_within(
            &shapes,
            &Transform::IDENTITY,
            [0.0, 0.0, 64.0, 64.0],
        )
        .unwrap();
        let curves = plan.curves.len();
        let first: Vec<u32> = (0..curves as u32).map(|i| i * 2).collect();
        let fans = fan_draws(&plan, &first, &vec![2; curves]);
        let draws = plan_draws(&plan, &fans, &Default::default(), 64, 64);
        let steps: Vec<_> = draws
            .layers
            .iter()
            .map(|l| (l.shape, l.clip_step, l.clipped, l.params.rect, l.fans.len()))
            .collect();
        use ClipStep::*;
        assert_eq!(
            steps,
            [
                (0, None, false, [0.0, 0.0, 8.0, 8.0], 1),
                (1, Some(Part), false, [0.0, 0.0, 16.0, 16.0], 1),
                (1, Some(Part), false, [20.0, 20.0, 30.0, 30.0], 1),
                // The first level's bounds.
                (1, Some(First), false, [0.0, 0.0, 30.0, 30.0], 0),
                (1, Some(Part), false, [4.0, 4.0, 40.0, 40.0], 1),
                // The bounds of this level and of the clip so far.
                (1, Some(Within), false, [0.0, 0.0, 40.0, 40.0], 0),
                (1, None, true, [0.0, 0.0, 48.0, 48.0], 1),
                (2, None, true, [10.0, 10.0, 18.0, 18.0], 1),
                // Where the clip's bit can be: inside both levels' bounds.
                (1, Some(Clear), false, [4.0, 4.0, 30.0, 30.0], 0),
                (4, None, false, [2.0, 2.0, 10.0, 10.0], 1),
            ]
        );
        assert!(
            draws.layers[1..9]
                .iter()
                .all(|l| (l.part == LayerPart::Clip) == l.clip_step.is_some())
        );
        // Fans of fewer than 3 vertices in a level: the clip covers nothing, and the row
        // is left out.
        let mut thin = fans.clone();
        let level = plan.clips[0].levels[1].start;
        for fan in &mut thin[plan.layers[level].subpaths.clone()] {
            fan.vertex_count = 2;
        }
        let draws = plan_draws(&plan, &thin, &Default::default(), 64, 64);
        assert_eq!(
            draws.layers.iter().map(|l| l.shape).collect::<Vec<_>>(),
            [0, 4]
        );
        assert_eq!(draws.draws.len(), 2);
    }

    #[test]
    fn layers_that_draw_nothing_are_left_out_and_fans_follow_each_other() {
        let fill = |rgba: [f64; 4]| Fill {
            paint: Color(rgba).into(),
            ..Fill::default()
        };
        let shapes = [
            // Two subpaths: two fans.
            Shape::filled(
                Path {
                    subpaths: vec![square([1.0, 1.0], 4.0), square([8.0, 8.0], 2.0)],
                },
                fill([1.0, 0.0, 0.0, 1.0]),
            ),
            // Outside the picture: no cover rectangle.
            Shape::filled(
                Path {
                    subpaths: vec![square([100.0, 100.0], 4.0)],
                },
                fill([0.0, 1.0, 0.0, 1.0]),
            ),
            // Half transparent: blended.
            Shape::filled(
                Path {
                    subpaths: vec![square([2.0, 2.0], 4.0)],
                },
                fill([0.0, 0.0, 1.0, 0.5]),
            ),
        ];
        let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
        // Each square is 4 lines (the closing one included), 2 vertices each here.
        let curves = plan.curves.len();
        let first: Vec<u32> = (0..curves as u32).map(|i| i * 2).collect();
        let count = vec![2; curves];
        let fans = fan_draws(&plan, &first, &count);
        let draws = plan_draws(&plan, &fans, &Default::default(), 32, 32);
        assert_eq!(draws.layers.len(), 2);
        assert_eq!(
            draws.layers.iter().map(|l| l.shape).collect::<Vec<_>>(),
            [0, 2]
        );
        assert_eq!(draws.layers[0].fans, 0..2);
        assert_eq!(draws.layers[1].fans, 2..3);
        assert!(draws.layers[0].opaque && !draws.layers[1].opaque);
        assert_eq!(draws.draws.len(), 3);
        for (draw, fan) in draws.draws.iter().zip([&fans[0], &fans[1], &fans[3]]) {
            assert_eq!(
                (draw.first_vertex, draw.vertex_count, draw.instance_count),
                (fan.first_vertex, fan.vertex_count, 1)
            );
        }
        // A storage buffer cannot be empty: one unused stop.
        assert_eq!(draws.stops, [GradientStopRecord::default()]);
        // Fans of fewer than 3 vertices draw nothing: their layer goes.
        let thin: Vec<FanDraw> = fans
            .iter()
            .map(|f| FanDraw {
                vertex_count: 2,
                ..*f
            })
            .collect();
        assert!(
            plan_draws(&plan, &thin, &Default::default(), 32, 32)
                .layers
                .is_empty()
        );
    }
}
