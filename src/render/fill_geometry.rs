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
//! let pipes = unsafe { FillPipelines::new(&ctx, my_pass, 0, samples, vk::Format::R8G8B8A8_UNORM)? };
//! let mut tess = Tessellator::new(ctx.clone())?;
//! // Each frame: tessellate (submits and waits), then record into the renderer's pass.
//! let options = FillOptions { width: 800, height: 600, ..Default::default() };
//! let geometry = FillGeometry::prepare(&mut tess, &pipes, shapes, &options)?;
//! // Before the pass: the barrier `curvetess::gpu::tessellator::VERTEX_INPUT_BARRIER`,
//! // then the layers of groups with an opacity or a mask, in render passes of their own:
//! unsafe { geometry.record_groups(&pipes, cmd) };
//! // In the pass (stencil cleared to 0, viewport and scissor 800 × 600):
//! unsafe { geometry.record(&pipes, cmd) };
//! // Submit; keep `geometry` (it borrows `tess`) and `pipes` until the commands finish.
//! # Ok(()) }
//! ```

pub use super::fill_draws::{
    ATLAS_SIDE, AtlasDraw, DrawPlan, GroupDraw, LayerDraw, StrokeDraws, plan_draws,
};
pub use super::stroke_dispatch::STROKE_VERTEX_BYTES;

use super::fill::{FillOptions, FillPipelines, VERTEX_STRIDE};
use super::group_layers::GroupLayers;
use super::interface::DrawVertex;
use super::options::RenderError;
use super::resources::upload;
use super::shape_strokes::{ShapeStrokePlan, plan_shape_strokes};
use super::stroke_dispatch::{ExpandedStrokes, check_stroke_reach, expand_strokes};
use crate::adaptive::AdaptiveError;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use crate::gpu::{GpuContext, Tessellator};
use crate::packing::adaptive::{AdaptiveOptions, Tolerance};
use crate::packing::fill::{FillPlan, LayerPart, StrokeExpansion, fan_draws, plan_fills_with};
use crate::path::Shape;
use crate::real::Precision;
use ash::vk;
use std::marker::PhantomData;
use std::sync::Arc;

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
    /// The layer images of [`DrawPlan::groups`] (none without groups).
    groups: Option<GroupLayers>,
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
        let groups = if draws.atlases.is_empty() {
            None
        } else {
            match GroupLayers::new(&ctx, pipes, &draws.atlases) {
                Ok(groups) => Some(groups),
                Err(e) => {
                    // SAFETY: nothing used the pool yet.
                    unsafe { ctx.device().destroy_descriptor_pool(pool, None) };
                    return Err(e);
                }
            }
        };
        Ok(FillGeometry {
            plan: draws,
            positions,
            draws: draw_buffer,
            strokes: expanded,
            stops,
            pool,
            set,
            groups,
            vertices,
            clamped,
            ctx,
            tessellator: PhantomData,
        })
    }

    /// Records the layers, in order, into `cmd`: per layer, its fans into the stencil
    /// (`vkCmdDrawIndirect`, in runs as the device allows) and its cover, which paints
    /// where the stencil is set and resets it to 0; a device stroke's triangles
    /// (`vkCmdDrawIndexed`) into the stencil, then the same triangles as its cover; a
    /// group's composite of its layer image, which [`FillGeometry::record_groups`] drew.
    ///
    /// It binds the fill pipelines, vertex buffer 0, descriptor sets 0 (and 1, for
    /// composites) and the push constants, and leaves them bound: a caller that draws more
    /// in the pass binds its own again. The stencil is 0 again wherever it drew. A frame
    /// with clips sets the scissor to each clip's region while it makes it
    /// ([`LayerDraw::scissor`]) and leaves it at the whole `width` × `height` afterwards.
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
    ///   [`crate::gpu::tessellator::VERTEX_INPUT_BARRIER`] and then
    ///   [`FillGeometry::record_groups`] (where the plan has groups);
    /// - the geometry and `pipes` are kept until the commands have finished.
    pub unsafe fn record(&self, pipes: &FillPipelines, cmd: vk::CommandBuffer) {
        let [width, height] = self.plan.size;
        let picture = LayerFrame {
            shift: [0, 0],
            bounds: [0, 0, width, height],
        };
        // SAFETY: as the caller guarantees.
        unsafe { self.record_layers(pipes, cmd, &self.plan.layers, picture) };
    }

    /// Records the layer images of the groups ([`DrawPlan::atlases`], inner groups
    /// first), each in a render pass of its own (the fill pipelines' layer pass, colour
    /// cleared to transparency, stencil to 0): in each group's slot, with the viewport
    /// putting its region there and the scissor within the slot, its layers. The pass
    /// leaves the image for the composites' fragment reads. Nothing is recorded for a
    /// plan without groups.
    ///
    /// # Safety
    /// - `cmd` is recording outside any render pass, and `pipes` are the pipelines this
    ///   geometry was prepared with;
    /// - `cmd` is submitted to the context's queue, after
    ///   [`crate::gpu::tessellator::VERTEX_INPUT_BARRIER`] (recorded in it or in a command
    ///   buffer submitted before it, after `prepare` returned), and before the commands of
    ///   [`FillGeometry::record`] (in it, or in a command buffer submitted after it);
    /// - the geometry and `pipes` are kept until the commands have finished.
    pub unsafe fn record_groups(&self, pipes: &FillPipelines, cmd: vk::CommandBuffer) {
        let (Some(groups), Some(layers)) = (&self.groups, pipes.layers_made()) else {
            return;
        };
        let device = self.ctx.device();
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 0.0,
                    stencil: 0,
                },
            },
        ];
        let [width, height] = self.plan.size;
        for (atlas, image) in self.plan.atlases.iter().zip(&groups.images) {
            let extent = vk::Extent2D {
                width: atlas.size[0],
                height: atlas.size[1],
            };
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(layers.pass)
                .framebuffer(image.framebuffer)
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent,
                })
                .clear_values(&clears);
            // SAFETY: as the caller guarantees; the framebuffer was made for the layer
            // pass, with the image's extent.
            unsafe { device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE) };
            for &index in &atlas.groups {
                let group = &self.plan.groups[index as usize];
                let [x0, y0, x1, y1] = group.region;
                let [sx, sy] = group.slot;
                let frame = LayerFrame {
                    shift: [x0 as i64 - sx as i64, y0 as i64 - sy as i64],
                    bounds: [sx, sy, sx + (x1 - x0), sy + (y1 - y0)],
                };
                // The picture's pixels land on the slot's, less the shift.
                let viewport = vk::Viewport {
                    x: -(frame.shift[0] as f32),
                    y: -(frame.shift[1] as f32),
                    width: width as f32,
                    height: height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                };
                // SAFETY: as above; the slot lies inside the image.
                unsafe {
                    device.cmd_set_viewport(cmd, 0, &[viewport]);
                    device.cmd_set_scissor(cmd, 0, &[frame.scissor(None)]);
                    self.record_layers(&layers.pipes, cmd, &group.layers, frame);
                }
            }
            // SAFETY: the pass begun above.
            unsafe { device.cmd_end_render_pass(cmd) };
        }
    }

    /// Records `layers` into the pass of `frame`, drawn with `pipes`.
    ///
    /// # Safety
    /// As [`FillGeometry::record`], in the pass and subpass `pipes` were made for, with
    /// the viewport and scissor of `frame` set.
    unsafe fn record_layers(
        &self,
        pipes: &FillPipelines,
        cmd: vk::CommandBuffer,
        layers: &[LayerDraw],
        frame: LayerFrame,
    ) {
        if layers.is_empty() {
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
        // tessellator wrote (`fan_draws` of its own counts) and within `draws`, and every
        // composite's layer image within `groups`.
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
            // The scissor set now: the whole frame, as the caller set it, or a part's.
            let mut scissor = None;
            for layer in layers {
                if layer.scissor != scissor {
                    scissor = layer.scissor;
                    device.cmd_set_scissor(cmd, 0, &[frame.scissor(scissor)]);
                }
                // A composite, or a mask's step: the layer image of the group it reads.
                if let Some(read) = layer.composite.or(layer.mask) {
                    let image = self
                        .plan
                        .groups
                        .get(read as usize)
                        .and_then(|g| self.groups.as_ref()?.images.get(g.atlas as usize));
                    // The mask step exists in the layer pipelines alone, where the plan
                    // puts it.
                    let pipeline = match layer.mask {
                        Some(_) => pipes.mask(),
                        None => pipes.composite(),
                    };
                    let Some(image) = image.filter(|_| pipeline != vk::Pipeline::null()) else {
                        continue;
                    };
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        pipes.composite_layout(),
                        1,
                        &[image.set],
                        &[],
                    );
                    device.cmd_push_constants(
                        cmd,
                        pipes.layout(),
                        stages,
                        0,
                        bytemuck::bytes_of(&layer.params),
                    );
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                    device.cmd_draw(cmd, 4, 1, 0, 0);
                    continue;
                }
                match (&layer.stroke, &self.strokes, &self.draws) {
                    (Some(stroke), Some(strokes), _) => {
                        device.cmd_bind_vertex_buffers(cmd, 0, &[strokes.vertices.buffer()], &[0]);
                        fans_bound = false;
                        let batches = stroke.batches.start as usize..stroke.batches.end as usize;
                        // Into the stencil, then the same triangles again as the cover.
                        for (pipeline, constants) in [
                            (
                                pipes.stencil_stroke(layer.clipped),
                                bytemuck::bytes_of(&stroke.params),
                            ),
                            (
                                pipes.cover_stroke(layer.opaque),
                                bytemuck::bytes_of(&stroke.cover),
                            ),
                        ] {
                            device.cmd_bind_pipeline(
                                cmd,
                                vk::PipelineBindPoint::GRAPHICS,
                                pipeline,
                            );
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
                                pipes.stencil(layer.rule, layer.clipped),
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
                        let cover = match layer.clip_step {
                            Some(step) => pipes.clip(step),
                            None => pipes.cover(layer.opaque),
                        };
                        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, cover);
                        device.cmd_draw(cmd, 4, 1, 0, 0);
                    }
                    // `plan_draws` gives a layer fans or a stroke's draws, and `prepare`
                    // their buffers.
                    _ => {}
                }
            }
            if scissor.is_some() {
                device.cmd_set_scissor(cmd, 0, &[frame.scissor(None)]);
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

/// The pixels a pass draws into: the picture's own, or a group's slot of a layer image.
#[derive(Clone, Copy, Debug)]
struct LayerFrame {
    /// The picture's pixel less the pass's: 0 for the picture, a group's region's first
    /// pixel less its slot's.
    shift: [i64; 2],
    /// The pixels it may draw, `x0, y0, x1, y1` in the pass's.
    bounds: [u32; 4],
}

impl LayerFrame {
    /// The scissor of `rect` (`x0, y0, x1, y1` in the picture's whole pixels) inside the
    /// frame's bounds, or of the whole bounds for `None`.
    fn scissor(&self, rect: Option<[f32; 4]>) -> vk::Rect2D {
        let [bx0, by0, bx1, by1] = self.bounds.map(|v| v as f32);
        let [dx, dy] = self.shift.map(|v| v as f32);
        let [x0, y0, x1, y1] = rect.map_or([bx0, by0, bx1, by1], |[x0, y0, x1, y1]| {
            [
                (x0 - dx).clamp(bx0, bx1),
                (y0 - dy).clamp(by0, by1),
                (x1 - dx).clamp(bx0, bx1),
                (y1 - dy).clamp(by0, by1),
            ]
        });
        vk::Rect2D {
            offset: vk::Offset2D {
                x: x0 as i32,
                y: y0 as i32,
            },
            extent: vk::Extent2D {
                width: (x1 - x0).max(0.0) as u32,
                height: (y1 - y0).max(0.0) as u32,
            },
        }
    }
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
        // Composites are draws, not layers of the plan, and hold no curves.
        LayerPart::Group => "group",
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
