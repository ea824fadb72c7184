//! Recording a planned, bound frame (see [`super::frame`] for the order of its commands):
//! the tessellation or the adaptive output's barrier, then per round the stroke expansion
//! and a render pass of fills, stroke chunks and hairlines, then the resolve into the
//! host buffer. Every step is a small `unsafe fn` of [`FrameRecorder`]; they share
//! one contract, stated on the type.

use super::interface::{HairlineParams, StrokeParams, slot_triangles};
use super::pipelines::{Pipe, Pipelines};
use super::plan::{Blending, FramePlan, Item, Round, Source};
use super::resources::{FrameBindings, HairDraw};
use super::target::{COLOR_RANGE, Target, set_whole_viewport};
use crate::gpu::adaptive::INDIRECT_DRAW_BARRIER;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::memory_barrier;
use crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
use crate::gpu::{GpuContext, IndirectDrawFeatures, Job, Tessellator};
use ash::vk;
use std::ops::Range;
use std::time::Instant;

/// The curves' polylines in a frame: a uniform job the frame records, or the adaptive
/// output already on the device with its GPU-written indirect draws.
pub(super) struct CurveVertices<'a> {
    pub(super) positions: vk::Buffer,
    pub(super) first: &'a [u32],
    pub(super) count: &'a [u32],
    pub(super) total: u64,
    /// Each curve's outline, for its stroke.
    pub(super) outlines: &'a [super::outline::CurveOutline],
    /// The uniform tessellation, recorded at the start of the frame.
    pub(super) job: Option<&'a Job>,
    /// The adaptive draws: one `VkDrawIndirectCommand` per curve, then the draw count at
    /// this byte offset.
    pub(super) indirect: Option<(vk::Buffer, u64)>,
}

/// The view a frame is drawn with, as the shaders take it.
pub(super) struct FrameView {
    /// World to clip space, column-major.
    pub(super) world_to_clip: [[f32; 4]; 4],
    /// Image size in pixels.
    pub(super) viewport: [f32; 2],
    /// Clip `w` of the near plane (strokes are clipped there).
    pub(super) near_w: f32,
    /// Miter joins longer than this many half widths become bevels.
    pub(super) miter_limit: f32,
    /// The clear colour, linear.
    pub(super) background: [f32; 4],
}

/// The device limits and features the recording depends on.
#[derive(Clone, Copy)]
pub(super) struct RecordLimits {
    /// `maxComputeWorkGroupCount[0]`.
    pub(super) max_workgroups_x: u32,
    /// Which indirect draws the device has.
    pub(super) indirect: IndirectDrawFeatures,
    /// `maxDrawIndirectCount`.
    pub(super) max_draw_indirect_count: u32,
}

/// Everything a frame's commands refer to: the plan, the handles bound for it, the target
/// and the timestamp queries.
///
/// # Safety
/// Every `unsafe fn` of this type requires that `cmd` is a primary command buffer of
/// `device` in the recording state, outside a render pass unless the function says
/// otherwise, and that every handle the recorder refers to (bindings, pipelines, target,
/// queries, the curve vertices and the job) stays alive until the submission holding
/// `cmd` has finished.
pub(super) struct FrameRecorder<'a> {
    pub(super) device: &'a ash::Device,
    pub(super) pipes: &'a Pipelines,
    pub(super) plan: &'a FramePlan,
    pub(super) blending: Blending,
    pub(super) bindings: &'a FrameBindings,
    pub(super) verts: &'a CurveVertices<'a>,
    pub(super) target: &'a Target,
    pub(super) view: FrameView,
    pub(super) queries: vk::QueryPool,
    pub(super) limits: RecordLimits,
}

impl FrameRecorder<'_> {
    /// Records the whole frame, through `seg` (which submits phases when profiling), and
    /// returns the last command buffer, still recording, for the caller to submit.
    ///
    /// # Safety
    /// As the type says, for every command buffer of `seg`; none of them is pending, and
    /// `tess` made the job of `verts` and outlives the submission.
    pub(super) unsafe fn record(
        &self,
        seg: &mut Segments,
        tess: &Tessellator,
    ) -> GpuResult<vk::CommandBuffer> {
        let device = self.device;
        // SAFETY: the caller guarantees no command buffer of `seg` is pending.
        let mut cmd = unsafe { seg.begin()? };
        // SAFETY: `cmd` is recording (just begun); the queries and the job live as the
        // caller guarantees; phases are cut only outside render passes.
        unsafe {
            device.cmd_reset_query_pool(cmd, self.queries, 0, self.plan.query_count());
            device.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, self.queries, 0);
            if let Some(job) = self.verts.job {
                tess.record(job, cmd);
            }
            self.timestamp(cmd, 1);
            seg.cut(&mut cmd)?;
            self.tessellation_barrier(cmd);
        }
        let mut query = 2;
        for (r, round) in self.plan.rounds.iter().enumerate() {
            // SAFETY: `cmd` is recording, outside a render pass between rounds; the pass
            // begun here ends before the next cut.
            unsafe {
                self.expand(cmd, round);
                self.timestamp(cmd, query);
                seg.cut(&mut cmd)?;
                self.begin_pass(cmd, r == 0);
                self.draw_items(cmd, &round.items);
                device.cmd_end_render_pass(cmd);
                self.timestamp(cmd, query + 1);
                seg.cut(&mut cmd)?;
            }
            query += 2;
        }
        // SAFETY: `cmd` is recording, outside a render pass.
        unsafe {
            self.resolve(cmd);
            self.timestamp(cmd, query);
        }
        Ok(cmd)
    }

    /// Writes timestamp `query` once everything before it finished.
    ///
    /// # Safety
    /// As the type says.
    unsafe fn timestamp(&self, cmd: vk::CommandBuffer, query: u32) {
        debug_assert!(query < self.plan.query_count());
        // SAFETY: as the caller guarantees; the query was reset at the frame's start.
        unsafe {
            self.device.cmd_write_timestamp(
                cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.queries,
                query,
            )
        };
    }

    /// A global memory barrier ([`memory_barrier`]).
    ///
    /// # Safety
    /// As the type says.
    unsafe fn barrier(
        &self,
        cmd: vk::CommandBuffer,
        src: (vk::PipelineStageFlags, vk::AccessFlags),
        dst: (vk::PipelineStageFlags, vk::AccessFlags),
    ) {
        // SAFETY: as the caller guarantees.
        unsafe { memory_barrier(self.device, cmd, src, dst) };
    }

    /// The documented barrier for drawing the positions as vertices (hairlines), or for
    /// the adaptive output with its indirect draws, plus compute reads: the stroke
    /// expansion reads the positions as a storage buffer.
    ///
    /// # Safety
    /// As the type says.
    unsafe fn tessellation_barrier(&self, cmd: vk::CommandBuffer) {
        let (src_stage, src_access, dst_stage, dst_access) = if self.verts.indirect.is_some() {
            INDIRECT_DRAW_BARRIER
        } else {
            VERTEX_INPUT_BARRIER
        };
        // SAFETY: as the caller guarantees.
        unsafe {
            self.barrier(
                cmd,
                (src_stage, src_access),
                (
                    dst_stage | vk::PipelineStageFlags::COMPUTE_SHADER,
                    dst_access | vk::AccessFlags::SHADER_READ,
                ),
            )
        };
    }

    /// The stroke expansion of `round`'s chunks into the arena, between the barriers that
    /// order it after the arena's previous readers and before the draws that read it.
    ///
    /// # Safety
    /// As the type says.
    unsafe fn expand(&self, cmd: vk::CommandBuffer, round: &Round) {
        if round.chunks.is_empty() {
            return;
        }
        let (device, expand) = (self.device, &self.pipes.expand);
        // SAFETY: as the caller guarantees.
        unsafe {
            // The arena's previous readers (the last round, or the last frame) finish
            // before it is written again.
            self.barrier(
                cmd,
                (
                    vk::PipelineStageFlags::VERTEX_INPUT,
                    vk::AccessFlags::empty(),
                ),
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::empty(),
                ),
            );
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, expand.pipeline);
            for &id in &round.chunks {
                self.dispatch_chunk(cmd, id);
            }
            self.barrier(
                cmd,
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::SHADER_WRITE,
                ),
                (
                    vk::PipelineStageFlags::VERTEX_INPUT,
                    vk::AccessFlags::VERTEX_ATTRIBUTE_READ,
                ),
            );
        }
    }

    /// One dispatch of the expansion pipeline (bound) over stroke chunk `id`'s records.
    ///
    /// # Safety
    /// As the type says, with the expansion pipeline bound.
    unsafe fn dispatch_chunk(&self, cmd: vk::CommandBuffer, id: usize) {
        let (device, expand) = (self.device, &self.pipes.expand);
        let params = stroke_params(self.plan, id, &self.view);
        let local = expand.info.workgroup_size[0].max(1);
        let groups = params.curve_count.div_ceil(local);
        let gx = groups.min(self.limits.max_workgroups_x.max(1));
        // SAFETY: as the caller guarantees; the chunk's set was written for this
        // pipeline's layout and the parameters are its push constants.
        unsafe {
            expand.record_dispatch(
                device,
                cmd,
                self.bindings.chunk_sets[id],
                bytemuck::bytes_of(&params),
                [gx, groups.div_ceil(gx), 1],
            );
        }
    }

    /// Begins a render pass over the whole target (clearing it when `clear`, else loading
    /// what it holds) and sets the viewport and scissor.
    ///
    /// # Safety
    /// As the type says.
    unsafe fn begin_pass(&self, cmd: vk::CommandBuffer, clear: bool) {
        let extent = self.target.extent;
        let whole = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        // The depth clears to 1.0, above every stroke's (see StrokeCurve::order).
        let clear_values = [
            vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: self.view.background,
                },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            },
        ];
        let pass = vk::RenderPassBeginInfo::default()
            .render_pass(if clear {
                self.pipes.clear_pass
            } else {
                self.pipes.load_pass
            })
            .framebuffer(self.target.framebuffer)
            .render_area(whole)
            .clear_values(&clear_values);
        // SAFETY: as the caller guarantees; the framebuffer is the target's, made for
        // passes compatible with both.
        unsafe {
            self.device
                .cmd_begin_render_pass(cmd, &pass, vk::SubpassContents::INLINE);
            set_whole_viewport(self.device, cmd, extent);
        }
    }

    /// Draws a round's items in order.
    ///
    /// # Safety
    /// As the type says, inside a render pass begun by [`FrameRecorder::begin_pass`].
    unsafe fn draw_items(&self, cmd: vk::CommandBuffer, items: &[Item]) {
        let mut bound = Bound {
            cmd,
            pipeline: vk::Pipeline::null(),
        };
        for item in items {
            // SAFETY: as the caller guarantees.
            unsafe {
                match item {
                    Item::Fill(range) => self.draw_fill(&mut bound, range),
                    Item::Chunk(id) => self.draw_chunk(&mut bound, *id),
                    Item::Hair(h) => self.draw_hair(&mut bound, *h),
                }
            }
        }
    }

    /// Binds `pipeline` (unless bound already) and its `set`.
    ///
    /// # Safety
    /// As the type says, inside a render pass.
    unsafe fn bind(
        &self,
        bound: &mut Bound,
        pipeline: vk::Pipeline,
        layout: vk::PipelineLayout,
        set: vk::DescriptorSet,
    ) {
        let (device, cmd) = (self.device, bound.cmd);
        // SAFETY: as the caller guarantees; `set` was allocated for `layout`'s set 0.
        unsafe {
            if bound.pipeline != pipeline {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                bound.pipeline = pipeline;
            }
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                0,
                &[set],
                &[],
            );
        }
    }

    /// The fill triangles `range`.
    ///
    /// # Safety
    /// As the type says, inside a render pass.
    unsafe fn draw_fill(&self, bound: &mut Bound, range: &Range<u32>) {
        let tri = &self.pipes.triangles;
        let pipeline = if self.plan.fill_blends(range) {
            tri.blended
        } else {
            tri.pipeline
        };
        // SAFETY: as the caller guarantees; the range lies within the fill buffer.
        unsafe {
            self.bind(bound, pipeline, tri.layout, self.bindings.triangle_set);
            let cmd = bound.cmd;
            self.device
                .cmd_bind_vertex_buffers(cmd, 0, &[self.bindings.fill], &[0]);
            self.device
                .cmd_draw(cmd, range.end - range.start, 1, range.start, 0);
        }
    }

    /// Stroke chunk `id`'s triangles, from its range of the arena.
    ///
    /// # Safety
    /// As the type says, inside a render pass, after the chunk's expansion.
    unsafe fn draw_chunk(&self, bound: &mut Bound, id: usize) {
        let c = &self.plan.chunks[id];
        let fan = self.plan.strokes[c.layer].fan;
        let tri = &self.pipes.triangles;
        // Blended strokes paint each sample once per curve (the depth test, see
        // `Pipelines::strokes_once`); opaque ones may paint it again with the same colour.
        let pipeline = if self.blending.strokes[c.layer] {
            self.pipes.strokes_once
        } else {
            tri.pipeline
        };
        let triangles = (c.slot_end - c.slot_begin) * slot_triangles(fan);
        let b = self.bindings;
        // SAFETY: as the caller guarantees; the fan's index pattern covers the chunk's
        // slots (`FramePlan::slots_per_fan`).
        unsafe {
            self.bind(bound, pipeline, tri.layout, b.triangle_set);
            let cmd = bound.cmd;
            self.device
                .cmd_bind_vertex_buffers(cmd, 0, &[b.arena], &[c.offset]);
            self.device.cmd_bind_index_buffer(
                cmd,
                b.stroke_indices[&fan],
                0,
                vk::IndexType::UINT32,
            );
            self.device.cmd_draw_indexed(cmd, 3 * triangles, 1, 0, 0, 0);
        }
    }

    /// Hairline layer `h`: indirectly from the adaptive output's draws, or by its index
    /// batches.
    ///
    /// # Safety
    /// As the type says, inside a render pass.
    unsafe fn draw_hair(&self, bound: &mut Bound, h: usize) {
        let layer = &self.plan.hairs[h];
        let HairDraw {
            indices,
            run_count,
            batches,
            set,
            ..
        } = &self.bindings.hairs[h];
        let hair = &self.pipes.hairlines;
        let pipeline = if self.blending.hairs[h] {
            hair.blended
        } else {
            hair.pipeline
        };
        let (device, cmd) = (self.device, bound.cmd);
        let push_params = |vertex_base: u32| {
            let params = HairlineParams {
                world_to_clip: self.view.world_to_clip,
                vertex_base,
                run_count: *run_count,
                reserved: [0; 2],
            };
            // SAFETY: as the caller guarantees; the range is the layout's push constants.
            unsafe {
                device.cmd_push_constants(
                    cmd,
                    hair.layout,
                    vk::ShaderStageFlags::VERTEX,
                    0,
                    bytemuck::bytes_of(&params),
                )
            };
        };
        // SAFETY: as the caller guarantees.
        unsafe { self.bind(bound, pipeline, hair.layout, *set) };
        let indirect = self.verts.indirect.filter(|_| layer.source == Source::Job);
        if let Some(draws) = indirect {
            push_params(0);
            let curves = layer.first_curve..layer.first_curve + layer.lines.len();
            // SAFETY: as the caller guarantees; the pipeline, set, push constants and (here)
            // the positions are bound; the adaptive output holds a draw per curve.
            unsafe {
                device.cmd_bind_vertex_buffers(cmd, 0, &[self.verts.positions], &[0]);
                record_indirect_draws(
                    device,
                    cmd,
                    draws,
                    curves,
                    self.verts.count.len(),
                    self.limits.indirect,
                    self.limits.max_draw_indirect_count,
                );
            }
        }
        let source = self.bindings.source(layer.source, self.verts);
        if !batches.is_empty() {
            // SAFETY: as the caller guarantees; the index buffer holds every batch.
            unsafe { device.cmd_bind_index_buffer(cmd, *indices, 0, vk::IndexType::UINT32) };
        }
        for b in batches {
            push_params(b.base);
            // SAFETY: as the caller guarantees; the batch's indices and vertices lie within
            // the bound buffers.
            unsafe {
                device.cmd_bind_vertex_buffers(cmd, 0, &[source], &[b.base as u64 * 16]);
                device.cmd_draw_indexed(cmd, b.count, 1, b.first, 0, 0);
            }
        }
    }

    /// Resolves the multisampled target into the readback buffer (`shaders/resolve.comp`,
    /// one dispatch per band) and makes the pixels visible to the host.
    ///
    /// # Safety
    /// As the type says, after the last render pass.
    unsafe fn resolve(&self, cmd: vk::CommandBuffer) {
        // SAFETY: as the caller guarantees.
        unsafe { record_resolve(self.device, cmd, self.target, &self.pipes.resolve) }
    }
}

/// Resolves `target`'s multisampled image into its readback buffer with `pipe`
/// (`shaders/resolve.comp`, one dispatch per band) and makes the pixels visible to the
/// host.
///
/// # Safety
/// `cmd` is recording, outside a render pass, after the last pass that draws into
/// `target` (its image in `COLOR_ATTACHMENT_OPTIMAL`); `pipe` is a resolve pipeline whose
/// set layout made `target`'s sets.
pub(super) unsafe fn record_resolve(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    target: &Target,
    pipe: &Pipe,
) {
    // The last pass's colour writes, to the layout the kernel reads.
    let to_read = layout_barrier(
        target.msaa.image,
        (
            vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        ),
        (
            vk::AccessFlags::SHADER_READ,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        ),
    );
    // SAFETY: as the caller guarantees; each set binds the target's image and its band of
    // the readback buffer, and the band's push constants match the layout.
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
            vk::PipelineStageFlags::COMPUTE_SHADER,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[to_read],
        );
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipe.pipeline);
        for dispatch in &target.resolve {
            let constants = bytemuck::bytes_of(&dispatch.band.params);
            pipe.record_dispatch(
                device,
                cmd,
                dispatch.set,
                constants,
                [dispatch.band.workgroups, 1, 1],
            );
        }
        memory_barrier(
            device,
            cmd,
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
    }
}

/// The push constants of stroke chunk `id`.
pub(super) fn stroke_params(plan: &FramePlan, id: usize, view: &FrameView) -> StrokeParams {
    let c = &plan.chunks[id];
    let layer = &plan.strokes[c.layer];
    StrokeParams {
        world_to_clip: view.world_to_clip,
        viewport: view.viewport,
        half_width: layer.half_width,
        miter_limit: view.miter_limit,
        flags: layer.flags,
        fan: layer.fan,
        first_curve: c.first_record,
        curve_count: c.record_count,
        slot_begin: c.slot_begin,
        slot_end: c.slot_end,
        vertex_base: c.vertex_base,
        vertex_end: c.vertex_end,
        near_w: view.near_w,
        depth_step: plan.depth_step,
        reserved: [0; 2],
    }
}

/// The command buffer of a render pass being recorded and the graphics pipeline bound in
/// it, so that consecutive draws with one pipeline bind it once.
struct Bound {
    cmd: vk::CommandBuffer,
    pipeline: vk::Pipeline,
}

/// A layout transition of the colour `image` on this queue, from (access, layout) to
/// (access, layout).
fn layout_barrier(
    image: vk::Image,
    (src_access, old_layout): (vk::AccessFlags, vk::ImageLayout),
    (dst_access, new_layout): (vk::AccessFlags, vk::ImageLayout),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .old_layout(old_layout)
        .new_layout(new_layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(COLOR_RANGE)
}

/// Draws `curves` of the adaptive output with the GPU's indirect draws (16 bytes each, the
/// draw count at `count_offset`): with `vkCmdDrawIndirectCount` when they are all `total`
/// curves and the device has it, else `vkCmdDrawIndirect` in runs of at most
/// `max_draws` (`maxDrawIndirectCount`, 1 without `multiDrawIndirect`).
///
/// # Safety
/// `cmd` is recording inside a render pass with a pipeline that draws from the bound
/// positions (the hairline or a fill's stencil pipeline), its set and push constants
/// bound; `draws` holds at least `total` draws, and the count at `count_offset` when
/// `features.count` is set.
pub(super) unsafe fn record_indirect_draws(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    (draws, count_offset): (vk::Buffer, u64),
    curves: Range<usize>,
    total: usize,
    features: crate::gpu::IndirectDrawFeatures,
    max_draws: u32,
) {
    const STRIDE: u32 = std::mem::size_of::<crate::packing::adaptive::DrawIndirect>() as u32;
    // SAFETY: guaranteed by the caller.
    unsafe {
        if features.count
            && curves.start == 0
            && curves.end == total
            && total as u64 <= max_draws as u64
        {
            device.cmd_draw_indirect_count(
                cmd,
                draws,
                0,
                draws,
                count_offset,
                total as u32,
                STRIDE,
            );
            return;
        }
        let run = if features.multi_draw {
            max_draws.max(1) as usize
        } else {
            1
        };
        let mut first = curves.start;
        while first < curves.end {
            let n = run.min(curves.end - first);
            device.cmd_draw_indirect(cmd, draws, first as u64 * STRIDE as u64, n as u32, STRIDE);
            first += n;
        }
    }
}

/// Records a frame into one command buffer, or, when profiling, into one per phase, each
/// submitted and waited for before the next so that the host clock times the phases.
pub(super) struct Segments<'a> {
    /// The device, and submissions (the context serialises access to the queue).
    pub(super) ctx: &'a GpuContext,
    pub(super) fence: vk::Fence,
    pub(super) pool: vk::CommandPool,
    pub(super) buffers: &'a mut Vec<vk::CommandBuffer>,
    pub(super) used: usize,
    pub(super) profile: bool,
    /// Seconds of each submitted phase (profiling).
    pub(super) phases: Vec<f64>,
}

impl Segments<'_> {
    /// Begins the next command buffer (allocated when there is none yet).
    ///
    /// # Safety
    /// No earlier submission of the renderer's command buffers may be pending.
    pub(super) unsafe fn begin(&mut self) -> GpuResult<vk::CommandBuffer> {
        if self.used == self.buffers.len() {
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(self.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            // SAFETY: the pool belongs to this device; buffers go with it.
            let more = unsafe { self.ctx.device().allocate_command_buffers(&alloc) }
                .map_err(vk_error("vkAllocateCommandBuffers"))?;
            self.buffers.extend(more);
        }
        let cmd = self.buffers[self.used];
        self.used += 1;
        // SAFETY: the caller guarantees the buffer is not pending; the pool resets buffers.
        unsafe { self.ctx.begin_one_time(cmd)? };
        Ok(cmd)
    }

    /// Ends `cmd`, submits it and waits for it.
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass, and everything it uses stays alive.
    unsafe fn submit(&mut self, cmd: vk::CommandBuffer) -> GpuResult<()> {
        let t = Instant::now();
        // SAFETY: as the caller guarantees; the fence is not in use (waited for here).
        unsafe { self.ctx.end_submit_and_wait(cmd, self.fence)? };
        self.phases.push(t.elapsed().as_secs_f64());
        Ok(())
    }

    /// When profiling: submits the phase recorded so far and begins the next.
    ///
    /// # Safety
    /// As [`Segments::submit`].
    pub(super) unsafe fn cut(&mut self, cmd: &mut vk::CommandBuffer) -> GpuResult<()> {
        if self.profile {
            // SAFETY: as the caller guarantees.
            unsafe {
                self.submit(*cmd)?;
                *cmd = self.begin()?;
            }
        }
        Ok(())
    }

    /// Submits the last (or only) command buffer and waits for it.
    ///
    /// # Safety
    /// As [`Segments::submit`].
    pub(super) unsafe fn finish(&mut self, cmd: vk::CommandBuffer) -> GpuResult<()> {
        // SAFETY: as the caller guarantees.
        unsafe { self.submit(cmd) }
    }
}
