//! The renderer: one command buffer per picture that tessellates (the tessellator's
//! dispatches recorded through its public embedding API), expands strokes, draws, and
//! resolves the pixels into a host-visible buffer.
//!
//! ```text
//! Tessellator::record ── VERTEX_INPUT_BARRIER (+ compute read) ──┐
//!   round 0..R:  stroke_expand dispatches (one per chunk)         │ positions read as a
//!                ── compute write → vertex attribute read ──      │ storage buffer (strokes)
//!                render pass (clear in round 0, load after):      │ or bound as the vertex
//!                  fills, hairlines, stroke chunks, in order      │ buffer (hairlines)
//!                ── vertex read → compute write (next round) ──  ─┘
//! ── colour write → compute read ── resolve kernel (4× → 1×, into the host buffer)
//! ── compute write → host read
//! ```
//!
//! With [`Sampling::Adaptive`] the adaptive passes run first, in their own submissions
//! ([`crate::gpu::Tessellator::tessellate_adaptive_on_device`]); the frame then starts with
//! [`INDIRECT_DRAW_BARRIER`] instead of recording a tessellation, expands strokes from the
//! adaptive vertex buffer (the curves' first vertices and counts came back with the total)
//! and draws hairlines with the GPU's indirect draws (`record_indirect_draws`).
//!
//! Stroke geometry: every polyline vertex owns a fixed slot of `fan + 6` vertices and
//! `fan + 2` triangles (the quad to the next vertex and a join or cap fan), drawn through
//! one static index pattern, so no count or scan pass is needed and the output order is
//! deterministic. At smooth vertices the quads meet at the mitre of their offsets and the
//! fan collapses to a point, so a finely tessellated curve costs two real triangles per
//! segment. The expansion runs one invocation per run of at most 1024 vertices of a
//! polyline (`run_slots`): lavapipe silently ends an invocation's loops after 65535
//! iterations in all.
//!
//! The geometry lives in an arena of at most 256 MiB (split into chunks each bindable as
//! one storage range): when a scene needs more, the frame runs in rounds, each expanding
//! what fits and drawing it before the arena is reused. Painter's order is kept: hulls,
//! then control polygons, then the curves in input order, then markers. Opaque paints are
//! drawn without blending (blending a multisampled target costs lavapipe three times as
//! much).

use super::check::check_request;
use super::framing::Projection;
use super::image::{FrameStats, FrameTimings, RenderedImage};
use super::interface::slot_triangles;
use super::options::{RenderError, RenderOptions, ResolvedStyle, Sampling};
use super::outline::{CurveOutline, curve_outlines};
use super::overlay::Overlay;
use super::pipelines::Pipelines;
use super::plan::{FrameLimits, FramePlan, VertexCounts, plan_frame, stroke_indices};
use super::record::{CurveVertices, FrameRecorder, FrameView, RecordLimits, Segments};
use super::resources::{CachedBuffers, FrameResources, bind_frame, upload};
use super::sampling::{samples_for_tolerance, samples_on_corners};
use super::scene::frame_layout;
use super::target::{
    FORMAT, MSAA_USAGE, Target, TargetFormats, depth_format, depth_levels, image_sample_counts,
};
use crate::Curve;
use crate::adaptive::AdaptiveError;
use crate::gpu::GpuError;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use crate::gpu::{GpuContext, TessellateOptions, Tessellator};
use crate::packing::adaptive::{AdaptiveOptions, Tolerance};
use crate::real::Precision;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// Headless renderer on a [`GpuContext`] whose queue family has graphics and compute.
/// Uses the tessellator only through its public embedding API: `prepare`, `record` into
/// the renderer's command buffer, the documented barrier, and the job's buffers.
pub struct Renderer {
    pub(super) ctx: Arc<GpuContext>,
    pub(super) tess: Tessellator,
    pipes: Pipelines,
    pub(super) samples: vk::SampleCountFlags,
    /// The curve target's depth format (the blended strokes' depth test).
    depth_format: vk::Format,
    pub(super) limits: vk::PhysicalDeviceLimits,
    pub(super) command_pool: vk::CommandPool,
    /// Command buffers: the first records every frame; profiling uses one per phase.
    pub(super) cmds: Vec<vk::CommandBuffer>,
    pub(super) fence: vk::Fence,
    queries: vk::QueryPool,
    query_capacity: u32,
    target: Option<Target>,
    arena: Option<GpuBuffer>,
    /// Static stroke index patterns by fan size.
    indices: HashMap<u32, GpuBuffer>,
    /// The fill passes' objects, made by the first [`Renderer::render_shapes`].
    pub(super) fill: Option<super::fill_frame::RendererFill>,
    /// The fill target (UNORM colour and stencil), kept while the size stays the same.
    pub(super) fill_target: Option<Target>,
}

impl Renderer {
    /// A renderer on `ctx` (its own device from [`GpuContext::new`], or a host renderer's
    /// through [`GpuContext::from_external`]). The context's queue family must support
    /// graphics as well as compute.
    pub fn new(ctx: Arc<GpuContext>) -> Result<Renderer, RenderError> {
        let (_, family) = ctx.queue();
        // SAFETY: plain queries on the context's physical device.
        let (families, props) = unsafe {
            (
                ctx.instance()
                    .get_physical_device_queue_family_properties(ctx.physical_device()),
                ctx.instance()
                    .get_physical_device_properties(ctx.physical_device()),
            )
        };
        let unsupported = |feature: &str| RenderError::Unsupported {
            device: ctx.info().name.clone(),
            feature: feature.to_string(),
        };
        if !families
            .get(family as usize)
            .is_some_and(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
        {
            return Err(unsupported(
                "graphics on the tessellator's compute queue family",
            ));
        }
        let format_counts = image_sample_counts(&ctx, FORMAT, MSAA_USAGE);
        if format_counts.is_empty() {
            return Err(unsupported("sampled RGBA8 sRGB colour attachments"));
        }
        // Drawn into multisampled, then read sample by sample by the resolve kernel.
        let counts = format_counts
            & props.limits.framebuffer_color_sample_counts
            & props.limits.sampled_image_color_sample_counts;
        if !counts.contains(vk::SampleCountFlags::TYPE_4) {
            return Err(unsupported("4× multisampling of sampled RGBA8 sRGB"));
        }
        let samples = vk::SampleCountFlags::TYPE_4;
        let depth_format = depth_format(&ctx, samples)
            .filter(|_| {
                props
                    .limits
                    .framebuffer_depth_sample_counts
                    .contains(samples)
            })
            .ok_or_else(|| unsupported("4× multisampled depth attachments"))?;
        let tess = Tessellator::new(ctx.clone())?;
        let pipes = Pipelines::new(&ctx, samples, depth_format)?;
        let device = ctx.device();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let objects = (|| -> GpuResult<_> {
            // SAFETY: a valid create info; destroyed in Drop, or below when a later
            // creation fails.
            let pool = unsafe { device.create_command_pool(&pool_info, None) }
                .map_err(vk_error("vkCreateCommandPool"))?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            // SAFETY: the pool was just created on this device; freed with it.
            let fence = unsafe { device.allocate_command_buffers(&alloc) }
                .map_err(vk_error("vkAllocateCommandBuffers"))
                .and_then(|cmds| {
                    // SAFETY: a valid create info; destroyed in Drop or below.
                    unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }
                        .map(|f| (cmds[0], f))
                        .map_err(vk_error("vkCreateFence"))
                });
            match fence {
                Ok((cmd, fence)) => Ok((pool, cmd, fence)),
                Err(e) => {
                    // SAFETY: nothing was recorded.
                    unsafe { device.destroy_command_pool(pool, None) };
                    Err(e)
                }
            }
        })();
        // The pipelines drop (and go) with an error here.
        let (command_pool, cmd, fence) = objects?;
        Ok(Renderer {
            ctx,
            tess,
            pipes,
            samples,
            depth_format,
            limits: props.limits,
            command_pool,
            cmds: vec![cmd],
            fence,
            queries: vk::QueryPool::null(),
            query_capacity: 0,
            target: None,
            arena: None,
            indices: HashMap::new(),
            fill: None,
            fill_target: None,
        })
    }

    /// The context.
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }

    /// Largest image side this device renders.
    pub fn max_size(&self) -> (u32, u32) {
        let l = &self.limits;
        (
            l.max_image_dimension2_d.min(l.max_framebuffer_width),
            l.max_image_dimension2_d.min(l.max_framebuffer_height),
        )
    }

    /// With validation on: the messages reported since the last check, as an error.
    pub fn check_validation(&self) -> Result<(), RenderError> {
        self.tess.check_validation().map_err(RenderError::from)
    }

    /// Renders `curves` with `options`.
    pub fn render(
        &mut self,
        curves: &[Curve],
        options: &RenderOptions,
    ) -> Result<RenderedImage, RenderError> {
        let start = Instant::now();
        check_request(&self.ctx, self.samples, self.max_size(), curves, options)?;
        let (styles, overlay, proj) = frame_layout(curves, options);
        let outlines = curve_outlines(curves, &styles);
        if let Sampling::Adaptive(tol_px) = options.sampling {
            return self.render_adaptive(
                curves, &outlines, options, &styles, &overlay, &proj, tol_px, start,
            );
        }
        let samples = match &options.sampling {
            Sampling::Counts(c) => c.clone(),
            Sampling::Tolerance(tol) => {
                use rayon::prelude::*;
                // Strokes get samples on every corner, so that its join is drawn there;
                // where the corners lie on no grid of uniform samples, the adaptive
                // tessellation (which samples every break) draws the frame, within the
                // same tolerance. Hairlines have no joins (their outlines no corners).
                // Per curve: its count for the tolerance, and the count with samples on
                // its corners where a grid of uniform samples holds them.
                let counts: Vec<(u32, Option<u32>)> = curves
                    .par_iter()
                    .zip(&outlines)
                    .map(|(c, o)| {
                        let n = samples_for_tolerance(c, &proj, *tol);
                        (n, samples_on_corners(n, &o.corners, c.domain()))
                    })
                    .collect();
                // Where the adaptive path refuses the frame (a view it cannot give model
                // tolerances for, coordinates beyond its precision or range, more
                // vertices than it indexes), the uniform samples draw it, with round
                // joins at the corners they miss; a failing device fails both.
                if let Some(off_grid) = counts.iter().position(|(_, on)| on.is_none())
                    && self.ctx.indirect_draws().first_instance
                {
                    match self.render_adaptive(
                        curves, &outlines, options, &styles, &overlay, &proj, *tol, start,
                    ) {
                        Err(RenderError::Gpu(e)) => return Err(RenderError::Gpu(e)),
                        Err(_) => {}
                        drawn => {
                            return drawn.map(|image| RenderedImage {
                                adaptive_for_corners: Some(off_grid),
                                ..image
                            });
                        }
                    }
                }
                counts.into_iter().map(|(n, on)| on.unwrap_or(n)).collect()
            }
            Sampling::Adaptive(_) => unreachable!("drawn by render_adaptive"),
        };
        let mut timings = FrameTimings {
            setup_s: start.elapsed().as_secs_f64(),
            ..Default::default()
        };
        let t = Instant::now();
        let job = self
            .tess
            .prepare(curves, &samples, &TessellateOptions::default())?;
        timings.tessellator_prepare_s = t.elapsed().as_secs_f64();
        let verts = CurveVertices {
            positions: job.positions(),
            first: job.curve_first(),
            count: job.curve_count(),
            total: job.total_vertices(),
            outlines: &outlines,
            job: Some(&job),
            indirect: None,
        };
        let stats = self.draw_frame(&verts, &overlay, &styles, &proj, options, &mut timings);
        drop(job);
        self.finish(stats?, timings, options, Vec::new())
    }

    /// [`Renderer::draw`] with the frame's resources, freed once its submission finished.
    fn draw_frame(
        &mut self,
        verts: &CurveVertices,
        overlay: &Overlay,
        styles: &[ResolvedStyle],
        proj: &Projection,
        options: &RenderOptions,
        timings: &mut FrameTimings,
    ) -> Result<FrameStats, RenderError> {
        let mut frame = FrameResources::default();
        let result = self.draw(verts, overlay, styles, proj, options, &mut frame, timings);
        if result.is_err() {
            // SAFETY: waiting for the device makes any partial submission finish before
            // the frame's resources go.
            self.ctx.wait_idle();
        }
        // SAFETY: the frame's submission finished (draw waited for its fence) or never
        // happened, or the device is idle (above).
        unsafe { frame.destroy(&self.ctx) };
        result
    }

    /// [`Renderer::render`] with [`Sampling::Adaptive`]: the adaptive passes run first
    /// (their own submissions), then the frame draws their output in place.
    #[allow(clippy::too_many_arguments)]
    fn render_adaptive(
        &mut self,
        curves: &[Curve],
        outlines: &[CurveOutline],
        options: &RenderOptions,
        styles: &[ResolvedStyle],
        overlay: &Overlay,
        proj: &Projection,
        tol_px: f64,
        start: Instant,
    ) -> Result<RenderedImage, RenderError> {
        if !self.ctx.indirect_draws().first_instance {
            return Err(RenderError::Unsupported {
                device: self.ctx.info().name.clone(),
                feature:
                    "drawIndirectFirstInstance (adaptive sampling draws each curve as an instance)"
                        .into(),
            });
        }
        let tolerances = super::sampling::model_tolerances(curves, proj, tol_px)
            .map_err(|e| RenderError::Input(format!("adaptive sampling: {e}")))?;
        let mut timings = FrameTimings {
            setup_s: start.elapsed().as_secs_f64(),
            ..Default::default()
        };
        let t = Instant::now();
        let adaptive = AdaptiveOptions {
            precision: Precision::F32,
            tolerance: Tolerance::PerCurve(tolerances),
        };
        let run = self
            .tess
            .tessellate_adaptive_on_device(curves, &adaptive)
            .map_err(|e| match e {
                // The renderer draws f32 vertices: only a larger tolerance helps.
                crate::gpu::Error::Adaptive(AdaptiveError::BelowPrecision {
                    curve,
                    margin,
                    ..
                }) => RenderError::Input(format!(
                    "curves[{curve}]: a tolerance of {tol_px} px is below the f32 rounding \
                         margin at these coordinates ({margin:.3e} model units); use a \
                         larger tolerance"
                )),
                e => e.into(),
            })?;
        timings.tessellator_prepare_s = t.elapsed().as_secs_f64();
        // The handles leave the borrow of `self.tess` here so that the frame can be drawn
        // with `&mut self`; they stay valid because drawing never calls the Tessellator's
        // adaptive path, the only thing that changes or frees them.
        let crate::gpu::adaptive::AdaptiveDeviceRun {
            device,
            curve_first,
            curve_count,
            clamped,
            ..
        } = run;
        let verts = CurveVertices {
            positions: device.positions,
            first: &curve_first,
            count: &curve_count,
            total: device.vertices,
            outlines,
            job: None,
            indirect: Some((device.draws, device.draw_count_offset)),
        };
        let stats = self.draw_frame(&verts, overlay, styles, proj, options, &mut timings)?;
        // The passes ran within `tessellator_prepare_s`. Their timestamps are not reported:
        // after a graphics frame, lavapipe's compute timestamps come out 10–1000× below the
        // passes' host-clocked time.
        timings.tessellate_s = None;
        let clamped = clamped.iter().map(|&(curve, _)| curve).collect();
        self.finish(stats, timings, options, clamped)
    }

    /// The picture of a drawn frame, from the readback buffer.
    fn finish(
        &self,
        stats: FrameStats,
        mut timings: FrameTimings,
        options: &RenderOptions,
        clamped: Vec<usize>,
    ) -> Result<RenderedImage, RenderError> {
        let t = Instant::now();
        let target = self.target.as_ref().expect("draw made the target");
        let pixels = target.readback.mapped().map(|m| m.to_vec()).ok_or({
            RenderError::Gpu(GpuError::NotMapped {
                what: "the readback buffer",
            })
        })?;
        timings.readback_s = t.elapsed().as_secs_f64();
        Ok(RenderedImage {
            width: options.width,
            height: options.height,
            pixels,
            timings,
            stats,
            clamped,
            adaptive_for_corners: None,
        })
    }

    fn ensure_target(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        Target::ensure(
            &mut self.target,
            &self.ctx,
            vk::Extent2D { width, height },
            self.samples,
            TargetFormats::curves(self.depth_format),
            self.pipes.clear_pass,
            self.pipes.resolve.set_layout,
        )
    }

    fn ensure_arena(&mut self, bytes: u64) -> GpuResult<()> {
        if bytes == 0 || self.arena.as_ref().is_some_and(|a| a.size() >= bytes) {
            return Ok(());
        }
        // Dropped: every frame waits for its fence, so the GPU is done with the arena.
        self.arena = None;
        self.arena = Some(GpuBuffer::new(
            &self.ctx,
            "stroke arena",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::GpuOnly,
        )?);
        Ok(())
    }

    /// The static index pattern of `slots` slots of fan `fan`.
    fn ensure_indices(&mut self, fan: u32, slots: u32) -> GpuResult<vk::Buffer> {
        let per_slot = 3 * slot_triangles(fan) as u64 * 4;
        if let Some(b) = self.indices.get(&fan)
            && b.size() >= slots as u64 * per_slot
        {
            return Ok(b.buffer());
        }
        // Dropped: every frame waits for its fence, so the GPU is done with it.
        self.indices.remove(&fan);
        let indices = stroke_indices(fan, slots);
        let b = upload(
            &self.ctx,
            "stroke indices",
            bytemuck::cast_slice(&indices),
            vk::BufferUsageFlags::INDEX_BUFFER,
        )?;
        let handle = b.buffer();
        self.indices.insert(fan, b);
        Ok(handle)
    }

    fn ensure_queries(&mut self, count: u32) -> GpuResult<()> {
        if self.query_capacity >= count {
            return Ok(());
        }
        let device = self.ctx.device();
        if self.queries != vk::QueryPool::null() {
            // SAFETY: every frame waits for its fence, so no submission uses the pool.
            unsafe { device.destroy_query_pool(self.queries, None) };
            self.queries = vk::QueryPool::null();
            self.query_capacity = 0;
        }
        let capacity = count.next_power_of_two().max(16);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        // SAFETY: valid create info; destroyed in Drop or when it grows.
        self.queries = unsafe { device.create_query_pool(&info, None) }
            .map_err(vk_error("vkCreateQueryPool"))?;
        self.query_capacity = capacity;
        Ok(())
    }

    /// Plans the frame, sizes the cached objects for it, binds its per-frame resources
    /// (held by `frame`), records it, submits it and waits for it.
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        verts: &CurveVertices,
        overlay: &Overlay,
        styles: &[ResolvedStyle],
        proj: &Projection,
        options: &RenderOptions,
        frame: &mut FrameResources,
        timings: &mut FrameTimings,
    ) -> Result<FrameStats, RenderError> {
        let t_record = Instant::now();
        let ctx = self.ctx.clone();
        let info = ctx.info();
        let plan = plan_frame(
            &VertexCounts {
                first: verts.first,
                count: verts.count,
                total: verts.total,
                outlines: verts.outlines,
            },
            overlay,
            styles,
            proj,
            options,
            &FrameLimits {
                max_storage_buffer_range: info.max_storage_buffer_range,
                min_storage_buffer_offset_alignment: info.min_storage_buffer_offset_alignment,
                depth_levels: depth_levels(self.depth_format),
            },
        )?;
        let cached = self.ensure_cached(&plan, options)?;
        let bindings = bind_frame(&ctx, &self.pipes, &plan, overlay, verts, cached, frame)?;
        let recorder = FrameRecorder {
            device: ctx.device(),
            pipes: &self.pipes,
            plan: &plan,
            blending: plan.blending(),
            bindings: &bindings,
            verts,
            target: self.target.as_ref().expect("ensure_cached made the target"),
            view: FrameView {
                world_to_clip: proj.matrix_f32(),
                viewport: [options.width as f32, options.height as f32],
                near_w: proj.near_w as f32,
                miter_limit: options.miter_limit,
                background: options.background.to_linear(),
            },
            queries: self.queries,
            limits: RecordLimits {
                max_workgroups_x: info.max_compute_work_group_count[0],
                indirect: ctx.indirect_draws(),
                max_draw_indirect_count: self.limits.max_draw_indirect_count,
            },
        };
        let mut seg = Segments {
            ctx: &ctx,
            fence: self.fence,
            pool: self.command_pool,
            buffers: &mut self.cmds,
            used: 0,
            profile: options.profile,
            phases: Vec::new(),
        };
        // SAFETY: the command buffers are this renderer's, none pending (every frame and
        // every profiled phase waits for its fence); every handle recorded belongs to this
        // device and lives until the fence signalled: the job and the frame's resources are
        // freed by the caller after this returns, the cached objects when the renderer
        // drops, and the tessellator is the one that made the job.
        let cmd = unsafe { recorder.record(&mut seg, &self.tess)? };
        // Host time spent recording, not waiting for profiled phases.
        timings.record_s = t_record.elapsed().as_secs_f64() - seg.phases.iter().sum::<f64>();
        let t = Instant::now();
        // SAFETY: `cmd` is recording, outside a render pass, its handles alive (above).
        unsafe { seg.finish(cmd)? };
        timings.gpu_wall_s = t.elapsed().as_secs_f64();
        let rounds = plan.rounds.len();
        if info.timestamp_valid_bits > 0 {
            let mut stamps = vec![0u64; plan.query_count() as usize];
            // SAFETY: every query was written by the finished submission.
            unsafe {
                ctx.device().get_query_pool_results(
                    self.queries,
                    0,
                    &mut stamps,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            }
            .map_err(vk_error("vkGetQueryPoolResults"))?;
            timings.set_from_timestamps(&stamps, rounds, info.timestamp_period);
        }
        if options.profile {
            timings.set_from_phases(&seg.phases, rounds);
        }
        Ok(FrameStats {
            curve_vertices: verts.total,
            stroke_slots: plan.strokes.iter().map(|l| l.slots).sum(),
            primitives: plan.primitives(),
            chunks: plan.chunks.len() as u32,
            rounds: rounds as u32,
            samples_per_pixel: self.samples.as_raw(),
        })
    }

    /// Sizes the renderer's cached objects for `plan`: the target, the stroke arena, the
    /// index pattern of each stroke fan and the timestamp queries.
    fn ensure_cached(
        &mut self,
        plan: &FramePlan,
        options: &RenderOptions,
    ) -> Result<CachedBuffers, RenderError> {
        self.ensure_target(options.width, options.height)?;
        self.ensure_arena(plan.arena_size)?;
        let mut stroke_indices = HashMap::new();
        for (fan, slots) in plan.slots_per_fan() {
            stroke_indices.insert(fan, self.ensure_indices(fan, slots)?);
        }
        self.ensure_queries(plan.query_count())?;
        Ok(CachedBuffers {
            arena: self
                .arena
                .as_ref()
                .map_or(vk::Buffer::null(), |a| a.buffer()),
            stroke_indices,
        })
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let device = self.ctx.device();
        self.ctx.wait_idle();
        // SAFETY: after waiting for the device (or, on a borrowed one, for every frame's
        // fence) nothing uses the renderer's objects. The fields (target, arena, index
        // patterns, pipelines, and the tessellator with its own) drop after this.
        unsafe {
            if self.queries != vk::QueryPool::null() {
                device.destroy_query_pool(self.queries, None);
            }
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.command_pool, None);
        }
    }
}

/// A device harness for the stroke-expansion kernel, for its check against the CPU
/// counterpart (`super::stroke_expand`'s tests).
#[cfg(test)]
mod expansion {
    use super::*;
    use crate::gpu::memory::memory_barrier;
    use crate::render::interface::{DrawVertex, StrokeCurve, StrokeParams, slot_vertices};
    use crate::render::plan::run_slots;

    impl Renderer {
        /// Runs the stroke-expansion kernel alone: one dispatch of `params` over `curves`,
        /// reading `positions` as the bound window (element 0 is vertex `params.vertex_base`),
        /// and returns the chunk's slots (zero where no record writes). The kernel's check
        /// against its CPU counterpart ([`super::stroke_expand::expand_dispatch`]) runs
        /// through it. Refuses a dispatch that would read or write out of bounds.
        pub(crate) fn expand_strokes(
            &mut self,
            params: &StrokeParams,
            positions: &[[f32; 4]],
            curves: &[StrokeCurve],
            corners: &[f32],
        ) -> Result<Vec<DrawVertex>, RenderError> {
            check_expansion(params, positions, curves, corners).map_err(RenderError::Input)?;
            let ctx = self.ctx.clone();
            let vertices =
                (params.slot_end - params.slot_begin) as u64 * slot_vertices(params.fan) as u64;
            let mut frame = FrameResources::default();
            let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
            let source =
                frame.upload(&ctx, "positions", bytemuck::cast_slice(positions), storage)?;
            let records =
                frame.upload(&ctx, "stroke curves", bytemuck::cast_slice(curves), storage)?;
            let corners = frame.upload(
                &ctx,
                "stroke corners",
                bytemuck::cast_slice(corners),
                storage,
            )?;
            let bytes = vertices * std::mem::size_of::<DrawVertex>() as u64;
            let zeros = vec![0u8; bytes as usize];
            let mut output = upload(&ctx, "stroke geometry", &zeros, storage)?;
            frame.pool = ctx.storage_descriptor_pool(1, 4)?;
            let expand = &self.pipes.expand;
            let set = frame.allocate_sets(&ctx, expand.set_layout, 1)?[0];
            let infos = [source, records, output.buffer(), corners].map(|buffer| {
                vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }
            });
            let writes: Vec<vk::WriteDescriptorSet> = (0..4)
                .map(|binding| {
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(binding as u32)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(std::slice::from_ref(&infos[binding]))
                })
                .collect();
            let device = ctx.device();
            let cmd = self.cmds[0];
            let local = expand.info.workgroup_size[0].max(1);
            let groups = params.curve_count.div_ceil(local).max(1);
            let submitted = (|| -> GpuResult<()> {
                // SAFETY: the set is new and unused; the buffers are alive. The command
                // buffer is the renderer's, none of its submissions pending (each waits for
                // its fence); every handle recorded lives until the wait below; the checks
                // above keep the dispatch's reads and writes within the bound buffers.
                unsafe {
                    device.update_descriptor_sets(&writes, &[]);
                    ctx.begin_one_time(cmd)?;
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, expand.pipeline);
                    let constants = bytemuck::bytes_of(params);
                    expand.record_dispatch(device, cmd, set, constants, [groups, 1, 1]);
                    memory_barrier(
                        device,
                        cmd,
                        (
                            vk::PipelineStageFlags::COMPUTE_SHADER,
                            vk::AccessFlags::SHADER_WRITE,
                        ),
                        (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                    );
                    ctx.end_submit_and_wait(cmd, self.fence)
                }
            })();
            if submitted.is_err() {
                self.ctx.wait_idle();
            }
            let out = submitted.map(|()| {
                output
                    .mapped_mut()
                    .map(|m| bytemuck::pod_collect_to_vec(&m[..bytes as usize]))
                    .unwrap_or_default()
            });
            // SAFETY: the submission finished (waited for), never happened, or the device is
            // idle (above).
            unsafe { frame.destroy(&self.ctx) };
            Ok(out?)
        }
    }
    /// Why a stroke-expansion dispatch of `params` over `curves` with the window `positions`
    /// would read or write out of bounds or past lavapipe's loop budget, if it would.
    fn check_expansion(
        params: &StrokeParams,
        positions: &[[f32; 4]],
        curves: &[StrokeCurve],
        corners: &[f32],
    ) -> Result<(), String> {
        if !(1..=64).contains(&params.fan) {
            return Err(format!("fan {}: must be from 1 to 64", params.fan));
        }
        let window = params.vertex_base as u64..params.vertex_end as u64;
        if window.is_empty() || window.end - window.start > positions.len() as u64 {
            return Err(format!(
                "vertex window {window:?} for {} positions",
                positions.len()
            ));
        }
        let dispatch =
            params.first_curve as u64..params.first_curve as u64 + params.curve_count as u64;
        if dispatch.end > curves.len() as u64 || params.slot_end < params.slot_begin {
            return Err(format!(
                "records {dispatch:?} of {}, slots {}..{}",
                curves.len(),
                params.slot_begin,
                params.slot_end
            ));
        }
        for (i, c) in curves[dispatch.start as usize..dispatch.end as usize]
            .iter()
            .enumerate()
        {
            let slots = (c.slot as u64 + c.run_begin as u64).max(params.slot_begin as u64)
                ..(c.slot as u64 + c.run_end as u64).min(params.slot_end as u64);
            if slots.is_empty() {
                continue;
            }
            let first = c.first_vertex as u64 + slots.start - c.slot as u64;
            let fits = c.run_begin <= c.run_end
                && c.run_end <= c.count
                && (c.first_vertex as u64 + c.count as u64) <= u32::MAX as u64
                && window.contains(&first)
                && slots.end - slots.start <= run_slots(params.fan) as u64
                && c.first_corner as u64 + c.corner_count as u64 * corner_words(c)
                    <= corners.len() as u64;
            if !fits {
                return Err(format!(
                    "stroke record {}: {c:?} does not fit the dispatch",
                    dispatch.start as usize + i
                ));
            }
        }
        Ok(())
    }

    /// Words of the corners buffer per corner of `c`: a parameter, or a vertex index and
    /// its joint's two tangents.
    fn corner_words(c: &StrokeCurve) -> u64 {
        use crate::render::interface::STROKE_CURVE_CORNER_VERTICES;
        if c.flags & STROKE_CURVE_CORNER_VERTICES != 0 {
            5
        } else {
            1
        }
    }
}
