//! The renderer: one command buffer per picture that tessellates (the tessellator's
//! dispatches recorded through its public embedding API), expands strokes, draws, resolves
//! and copies the pixels to the host.
//!
//! ```text
//! Tessellator::record ── VERTEX_INPUT_BARRIER (+ compute read) ──┐
//!   round 0..R:  stroke_expand dispatches (one per chunk)         │ positions read as a
//!                ── compute write → vertex attribute read ──      │ storage buffer (strokes)
//!                render pass (clear in round 0, load after):      │ or bound as the vertex
//!                  fills, hairlines, stroke chunks, in order      │ buffer (hairlines)
//!                ── vertex read → compute write (next round) ──  ─┘
//! resolve (4× → 1×) ── copy to host buffer ── host read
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

use super::framing::{Aabb, Projection};
use super::interface::{HairlineParams, PaintRun, StrokeParams, slot_triangles};
use super::options::{Join, RenderError, RenderOptions, ResolvedStyle, Sampling};
use super::overlay::{MarkerSizes, Overlay};
use super::pipelines::Pipelines;
use super::plan::{
    FrameLimits, FramePlan, HairBatch, HairLayer, Item, Source, VertexCounts, hairline_batches,
    plan_frame, stroke_indices,
};
use super::sampling::samples_for_tolerance;
use super::target::{COLOR_RANGE, FORMAT, Target};
use crate::Curve;
use crate::adaptive::AdaptiveError;
use crate::gpu::GpuError;
use crate::gpu::adaptive::INDIRECT_DRAW_BARRIER;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
use crate::gpu::{GpuContext, Job, TessellateOptions, Tessellator};
use crate::packing::adaptive::{AdaptiveOptions, Tolerance};
use crate::real::Precision;
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;
use std::time::Instant;

/// Scenes with at most this many curves are framed by sampling them; larger ones by the
/// control points of their Bézier pieces.
const SAMPLED_BOUNDS_MAX_CURVES: usize = 4096;
/// Samples per curve for framing.
const BOUNDS_SAMPLES: usize = 129;
/// The curves' polylines in a frame: a uniform job the frame records, or the adaptive
/// output already on the device with its GPU-written indirect draws.
struct CurveVertices<'a> {
    positions: vk::Buffer,
    first: &'a [u32],
    count: &'a [u32],
    total: u64,
    /// The uniform tessellation, recorded at the start of the frame.
    job: Option<&'a Job>,
    /// The adaptive draws: one `VkDrawIndirectCommand` per curve, then the draw count at
    /// this byte offset.
    indirect: Option<(vk::Buffer, u64)>,
}

/// The buffers of one hairline layer's draws: its index buffer (empty for layers drawn
/// indirectly), its paint runs, its index batches and how many runs there are.
struct HairDraw {
    indices: vk::Buffer,
    runs: vk::Buffer,
    batches: Vec<HairBatch>,
    run_count: u32,
}

/// Seconds spent in each part of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimings {
    /// Host: framing, sample counts, overlay.
    pub setup_s: f64,
    /// Host: [`Tessellator::prepare`] (packing, upload, output buffers, descriptor sets);
    /// with adaptive sampling the whole adaptive tessellation, its GPU passes included.
    pub tessellator_prepare_s: f64,
    /// Host: layers, chunks, uploads, command recording.
    pub record_s: f64,
    /// GPU (timestamps): the tessellation dispatches. `None` with adaptive sampling, whose
    /// passes run in their own submissions, waited for within `tessellator_prepare_s`.
    pub tessellate_s: Option<f64>,
    /// GPU: stroke expansion.
    pub expand_s: Option<f64>,
    /// GPU: the render passes (vertex processing, rasterisation, blending).
    pub raster_s: Option<f64>,
    /// GPU: resolve and copy to the host buffer.
    pub resolve_s: Option<f64>,
    /// Host: submit until the fence signalled.
    pub gpu_wall_s: f64,
    /// Host: copying the pixels out of the mapped buffer.
    pub readback_s: f64,
}

impl FrameTimings {
    /// GPU time of drawing: expansion, render passes, resolve and copy.
    pub fn draw_s(&self) -> Option<f64> {
        Some(self.expand_s? + self.raster_s? + self.resolve_s?)
    }
}

/// Sizes of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Vertices the tessellator produced.
    pub curve_vertices: u64,
    /// Stroke slots (one per stroked polyline vertex).
    pub stroke_slots: u64,
    /// Triangles and line segments submitted.
    pub primitives: u64,
    /// Stroke-expansion dispatches.
    pub chunks: u32,
    /// Render passes.
    pub rounds: u32,
    /// Samples per pixel.
    pub samples_per_pixel: u32,
}

/// A finished picture: RGBA8, sRGB, straight alpha, top row first.
#[derive(Clone, Debug)]
pub struct RenderedImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height · 4` bytes.
    pub pixels: Vec<u8>,
    /// Where the time went.
    pub timings: FrameTimings,
    /// How big the frame was.
    pub stats: FrameStats,
    /// With [`Sampling::Adaptive`]: curves that did not get the tolerance (a piece needed
    /// more than [`crate::adaptive::MAX_SEGMENTS_PER_PIECE`] segments).
    pub clamped: Vec<usize>,
}

impl RenderedImage {
    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y as usize) * self.width as usize + x as usize) * 4;
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }

    /// The picture as a PNG file's bytes.
    #[cfg(feature = "png")]
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        use image::ImageEncoder;
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        let mut out = Vec::new();
        PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive)
            .write_image(
                &self.pixels,
                self.width,
                self.height,
                image::ExtendedColorType::Rgba8,
            )
            .map_err(|e| RenderError::Encode(e.to_string()))?;
        Ok(out)
    }

    /// Writes the PNG atomically (a temporary file renamed into place).
    #[cfg(feature = "png")]
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), RenderError> {
        use std::io::Write;
        let bytes = self.to_png()?;
        crate::output::write_atomically(path, |w| w.write_all(&bytes))?;
        Ok(())
    }
}

/// Headless renderer on a [`GpuContext`] whose queue family has graphics and compute.
/// Uses the tessellator only through its public embedding API: `prepare`, `record` into
/// the renderer's command buffer, the documented barrier, and the job's buffers.
pub struct Renderer {
    ctx: Arc<GpuContext>,
    tess: Tessellator,
    pipes: Pipelines,
    samples: vk::SampleCountFlags,
    limits: vk::PhysicalDeviceLimits,
    command_pool: vk::CommandPool,
    /// Command buffers: the first records every frame; profiling uses one per phase.
    cmds: Vec<vk::CommandBuffer>,
    fence: vk::Fence,
    queries: vk::QueryPool,
    query_capacity: u32,
    target: Option<Target>,
    arena: Option<GpuBuffer>,
    /// Static stroke index patterns by fan size.
    indices: HashMap<u32, GpuBuffer>,
}

/// Buffers and descriptor sets of one frame, freed once its fence signalled.
#[derive(Default)]
struct FrameResources {
    buffers: Vec<GpuBuffer>,
    pool: vk::DescriptorPool,
}

impl FrameResources {
    /// # Safety
    /// The GPU must be done with the frame.
    unsafe fn destroy(&mut self, ctx: &GpuContext) {
        // SAFETY: the caller guarantees the frame's submission finished.
        unsafe {
            self.buffers.clear();
            if self.pool != vk::DescriptorPool::null() {
                ctx.device().destroy_descriptor_pool(self.pool, None);
                self.pool = vk::DescriptorPool::null();
            }
        }
    }

    fn upload(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<vk::Buffer> {
        let b = upload(ctx, name, bytes, usage)?;
        let handle = b.buffer();
        self.buffers.push(b);
        Ok(handle)
    }

    /// [`FrameResources::upload`], or no buffer for no bytes.
    fn upload_any(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<vk::Buffer> {
        if bytes.is_empty() {
            return Ok(vk::Buffer::null());
        }
        self.upload(ctx, name, bytes, usage)
    }
}

/// A host-visible buffer holding `bytes`.
fn upload(
    ctx: &Arc<GpuContext>,
    name: &'static str,
    bytes: &[u8],
    usage: vk::BufferUsageFlags,
) -> GpuResult<GpuBuffer> {
    let mut b = GpuBuffer::new(
        ctx,
        name,
        (bytes.len() as u64).max(16),
        usage,
        MemoryLocation::CpuToGpu,
    )?;
    match b.mapped_mut() {
        Some(m) => {
            m[..bytes.len()].copy_from_slice(bytes);
            Ok(b)
        }
        None => {
            drop(b);
            Err(GpuError::NotMapped {
                what: "an upload buffer",
            })
        }
    }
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
        // SAFETY: plain query on the context's physical device.
        let format = unsafe {
            ctx.instance().get_physical_device_image_format_properties(
                ctx.physical_device(),
                FORMAT,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageCreateFlags::empty(),
            )
        }
        .map_err(|_| unsupported("RGBA8 sRGB colour attachments"))?;
        let counts = format.sample_counts & props.limits.framebuffer_color_sample_counts;
        if !counts.contains(vk::SampleCountFlags::TYPE_4) {
            return Err(unsupported("4× multisampling of RGBA8 sRGB"));
        }
        let samples = vk::SampleCountFlags::TYPE_4;
        let tess = Tessellator::new(ctx.clone())?;
        let mut pipes = Pipelines::new(&ctx, samples)?;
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
        let (command_pool, cmd, fence) = match objects {
            Ok(o) => o,
            Err(e) => {
                // SAFETY: nothing was recorded with the pipelines.
                unsafe { pipes.destroy(&ctx) };
                return Err(e.into());
            }
        };
        Ok(Renderer {
            ctx,
            tess,
            pipes,
            samples,
            limits: props.limits,
            command_pool,
            cmds: vec![cmd],
            fence,
            queries: vk::QueryPool::null(),
            query_capacity: 0,
            target: None,
            arena: None,
            indices: HashMap::new(),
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
        self.check(curves, options)?;
        let (styles, overlay, proj) = frame_layout(curves, options);
        if let Sampling::Adaptive(tol_px) = options.sampling {
            return self.render_adaptive(curves, options, &styles, &overlay, &proj, tol_px, start);
        }
        let samples = match &options.sampling {
            Sampling::Counts(c) => c.clone(),
            Sampling::Tolerance(tol) => curves
                .iter()
                .map(|c| samples_for_tolerance(c, &proj, *tol))
                .collect(),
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
        let pixels = target
            .readback
            .as_ref()
            .and_then(|b| b.mapped())
            .map(|m| m.to_vec())
            .ok_or({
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
        })
    }

    fn check(&self, curves: &[Curve], options: &RenderOptions) -> Result<(), RenderError> {
        let input = |m: String| Err(RenderError::Input(m));
        if curves.is_empty() {
            return input("nothing to draw: no curves".into());
        }
        let (max_w, max_h) = self.max_size();
        if options.width == 0 || options.height == 0 {
            return input(format!(
                "image size {}×{}: width and height must be at least 1",
                options.width, options.height
            ));
        }
        if options.width > max_w || options.height > max_h {
            return input(format!(
                "image size {}×{}: this device renders at most {max_w}×{max_h}",
                options.width, options.height
            ));
        }
        // The multisampled target is the largest single allocation: it must fit the
        // device's limit on one allocation, as the device sizes it (tiling padding too).
        let max_alloc = self.ctx.info().max_memory_allocation_size;
        let bytes = |w: u32, h: u32| {
            let extent = vk::Extent2D {
                width: w,
                height: h,
            };
            super::target::msaa_bytes(&self.ctx, extent, self.samples)
        };
        let needed = bytes(options.width, options.height)?;
        if needed > max_alloc {
            // The largest square that fits, for the message.
            let (mut lo, mut hi) = (1u32, options.width.max(options.height));
            while lo < hi {
                let mid = hi - (hi - lo) / 2;
                if bytes(mid, mid)? <= max_alloc {
                    lo = mid;
                } else {
                    hi = mid - 1;
                }
            }
            return input(format!(
                "image size {}×{}: its {}× multisampled target needs {needed} bytes, more than \
                 this device allocates at once ({max_alloc}); {lo}×{lo} fits",
                options.width,
                options.height,
                self.samples.as_raw(),
            ));
        }
        if !(options.stroke.is_finite() && (0.0..=4096.0).contains(&options.stroke)) {
            return input(format!(
                "stroke width {}: must be from 0 (hairline) to 4096 pixels",
                options.stroke
            ));
        }
        if let Some((i, w)) = options
            .styles
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.width.map(|w| (i, w)))
            .find(|(_, w)| !(w.is_finite() && (0.0..=4096.0).contains(w)))
        {
            return input(format!(
                "styles[{i}]: stroke width {w}: must be from 0 (hairline) to 4096 pixels"
            ));
        }
        if !(options.miter_limit.is_finite() && options.miter_limit >= 1.0) {
            return input(format!(
                "miter limit {}: must be at least 1",
                options.miter_limit
            ));
        }
        if let Some(v) = &options.view {
            v.check().map_err(RenderError::Input)?;
        }
        let cam = &options.camera;
        if ![cam.azimuth_deg, cam.elevation_deg, cam.fov_y_deg]
            .iter()
            .all(|v| v.is_finite())
        {
            return input("camera angles must be finite".into());
        }
        match &options.sampling {
            Sampling::Counts(c) => {
                if c.len() != curves.len() {
                    return input(format!(
                        "{} sample counts for {} curves",
                        c.len(),
                        curves.len()
                    ));
                }
                if let Some(i) = c.iter().position(|&n| n < 2) {
                    return input(format!(
                        "curves[{i}]: {} samples; at least 2 are needed",
                        c[i]
                    ));
                }
            }
            Sampling::Tolerance(t) | Sampling::Adaptive(t) => {
                if !(t.is_finite() && *t >= 1e-3) {
                    return input(format!("tolerance {t}: must be at least 0.001 pixels"));
                }
            }
        }
        Ok(())
    }

    fn ensure_target(&mut self, width: u32, height: u32) -> GpuResult<()> {
        let extent = vk::Extent2D { width, height };
        if self.target.as_ref().is_some_and(|t| t.extent == extent) {
            return Ok(());
        }
        if let Some(mut old) = self.target.take() {
            // SAFETY: every frame waits for its fence, so the GPU is done with the target.
            unsafe { old.destroy(&self.ctx) };
        }
        self.target = Some(Target::new(
            &self.ctx,
            extent,
            self.samples,
            self.pipes.clear_pass,
        )?);
        Ok(())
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
        let info = ctx.info().clone();
        let FramePlan {
            paints,
            records,
            strokes,
            hairs,
            fill,
            chunks,
            rounds,
            arena_size,
        } = plan_frame(
            &VertexCounts {
                first: verts.first,
                count: verts.count,
                total: verts.total,
            },
            overlay,
            styles,
            proj,
            options,
            &FrameLimits {
                max_storage_buffer_range: info.max_storage_buffer_range,
                min_storage_buffer_offset_alignment: info.min_storage_buffer_offset_alignment,
            },
        )?;

        // Cached objects.
        self.ensure_target(options.width, options.height)?;
        self.ensure_arena(arena_size)?;
        let mut index_buffers: HashMap<u32, vk::Buffer> = HashMap::new();
        for layer in &strokes {
            let most = chunks
                .iter()
                .filter(|c| strokes[c.layer].fan == layer.fan)
                .map(|c| c.slot_end - c.slot_begin)
                .max()
                .unwrap_or(0);
            if most > 0 {
                let b = self.ensure_indices(layer.fan, most)?;
                index_buffers.insert(layer.fan, b);
            }
        }
        let query_count = 3 + 2 * rounds.len() as u32;
        self.ensure_queries(query_count)?;

        // Per-frame uploads.
        let linear: Vec<[f32; 4]> = paints.list.iter().map(|c| c.to_linear()).collect();
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let vertex = vk::BufferUsageFlags::VERTEX_BUFFER;
        let paints_buffer = frame.upload(&ctx, "paints", bytemuck::cast_slice(&linear), storage)?;
        let records_buffer = frame.upload_any(
            &ctx,
            "stroke curves",
            bytemuck::cast_slice(&records),
            storage,
        )?;
        let pts: Vec<[f32; 4]> = overlay
            .points
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32, 0.0])
            .collect();
        let overlay_buffer = frame.upload_any(
            &ctx,
            "overlay points",
            bytemuck::cast_slice(&pts),
            storage | vertex,
        )?;
        let fill_buffer = frame.upload_any(&ctx, "fills", bytemuck::cast_slice(&fill), vertex)?;
        let source_buffer = |s: Source| match s {
            Source::Job => verts.positions,
            Source::Overlay => overlay_buffer,
        };
        let mut hair_draws: Vec<HairDraw> = Vec::new();
        let drawn_indirect =
            |layer: &HairLayer| layer.source == Source::Job && verts.indirect.is_some();
        for layer in &hairs {
            // Indirect layers draw straight from the GPU's draws, without indices.
            let (indices, batches) = if drawn_indirect(layer) {
                (Vec::new(), Vec::new())
            } else {
                hairline_batches(&layer.lines)
            };
            let mut runs: Vec<PaintRun> = layer
                .lines
                .iter()
                .map(|&(first, _, paint)| PaintRun {
                    first_vertex: first,
                    paint,
                })
                .collect();
            runs.sort_by_key(|r| r.first_vertex);
            let ib = frame.upload_any(
                &ctx,
                "hairline indices",
                bytemuck::cast_slice(&indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
            )?;
            let rb = frame.upload(&ctx, "paint runs", bytemuck::cast_slice(&runs), storage)?;
            hair_draws.push(HairDraw {
                indices: ib,
                runs: rb,
                batches,
                run_count: runs.len() as u32,
            });
        }

        // Descriptor sets.
        let device = ctx.device();
        let sets = chunks.len() as u32 + 1 + hairs.len() as u32;
        let sizes_pool = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_BUFFER,
            descriptor_count: 3 * chunks.len() as u32 + 1 + 2 * hairs.len() as u32,
        }];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(sets)
            .pool_sizes(&sizes_pool);
        // SAFETY: valid create info; destroyed with the frame.
        frame.pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_error("vkCreateDescriptorPool"))?;
        let allocate =
            |layout: vk::DescriptorSetLayout, n: usize| -> GpuResult<Vec<vk::DescriptorSet>> {
                if n == 0 {
                    return Ok(Vec::new());
                }
                let layouts = vec![layout; n];
                let alloc = vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(frame.pool)
                    .set_layouts(&layouts);
                // SAFETY: the pool was sized for every set of the frame.
                unsafe { device.allocate_descriptor_sets(&alloc) }
                    .map_err(vk_error("vkAllocateDescriptorSets"))
            };
        let tri_set = allocate(self.pipes.triangles.set_layout, 1)?[0];
        let hair_sets = allocate(self.pipes.hairlines.set_layout, hairs.len())?;
        let chunk_sets = allocate(self.pipes.expand.set_layout, chunks.len())?;
        let arena = self
            .arena
            .as_ref()
            .map_or(vk::Buffer::null(), |a| a.buffer());
        let mut infos: Vec<[vk::DescriptorBufferInfo; 1]> = Vec::new();
        let mut targets: Vec<(vk::DescriptorSet, u32)> = Vec::new();
        let whole = |buffer| {
            [vk::DescriptorBufferInfo {
                buffer,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }]
        };
        infos.push(whole(paints_buffer));
        targets.push((tri_set, 0));
        for (i, HairDraw { runs, .. }) in hair_draws.iter().enumerate() {
            infos.push(whole(paints_buffer));
            targets.push((hair_sets[i], 0));
            infos.push(whole(*runs));
            targets.push((hair_sets[i], 1));
        }
        for (i, c) in chunks.iter().enumerate() {
            let source = source_buffer(strokes[c.layer].source);
            infos.push([vk::DescriptorBufferInfo {
                buffer: source,
                offset: c.vertex_base as u64 * 16,
                range: ((c.vertex_end - c.vertex_base) as u64 * 16).max(16),
            }]);
            targets.push((chunk_sets[i], 0));
            infos.push(whole(records_buffer));
            targets.push((chunk_sets[i], 1));
            infos.push([vk::DescriptorBufferInfo {
                buffer: arena,
                offset: c.offset,
                range: c.bytes,
            }]);
            targets.push((chunk_sets[i], 2));
        }
        let writes: Vec<vk::WriteDescriptorSet> = infos
            .iter()
            .zip(&targets)
            .map(|(info, &(set, binding))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: every set and buffer is valid; ranges lie within their buffers.
        unsafe { device.update_descriptor_sets(&writes, &[]) };

        // Opaque paints draw without blending (three times faster on lavapipe).
        let translucent = |paint: u32| paints.list[paint as usize].0[3] < 255;
        let stroke_blend: Vec<bool> = strokes
            .iter()
            .map(|l| {
                records[l.records.clone()]
                    .iter()
                    .any(|r| translucent(r.paint))
            })
            .collect();
        let hair_blend: Vec<bool> = hairs
            .iter()
            .map(|l| l.lines.iter().any(|&(_, _, p)| translucent(p)))
            .collect();
        let fill_blend = |r: &Range<u32>| {
            fill[r.start as usize..r.end as usize]
                .iter()
                .any(|v| translucent(v.paint))
        };

        // Record.
        let target = self.target.as_ref().expect("target made above");
        let queries = self.queries;
        let matrix = proj.matrix_f32();
        let viewport = [options.width as f32, options.height as f32];
        let extent = target.extent;
        let bg = options.background.to_linear();
        let mut seg = Segments {
            ctx: &ctx,
            fence: self.fence,
            pool: self.command_pool,
            buffers: &mut self.cmds,
            used: 0,
            profile: options.profile,
            phases: Vec::new(),
        };
        let barrier = |cmd, src_stage, src_access, dst_stage, dst_access| {
            let b = vk::MemoryBarrier::default()
                .src_access_mask(src_access)
                .dst_access_mask(dst_access);
            // SAFETY: `cmd` is recording (every caller passes the current segment's).
            unsafe {
                device.cmd_pipeline_barrier(
                    cmd,
                    src_stage,
                    dst_stage,
                    vk::DependencyFlags::empty(),
                    &[b],
                    &[],
                    &[],
                )
            };
        };
        let mut primitives = 0u64;
        // SAFETY: (the whole block) the command buffers are this renderer's, none pending (every
        // frame and every profiled phase waits for its fence); every handle recorded
        // belongs to this device and lives until the last fence signalled: the job and
        // frame resources are freed by `render` after this returns, the cached objects
        // when the renderer drops. Phases are cut only outside render passes.
        unsafe {
            let mut cmd = seg.begin()?;
            device.cmd_reset_query_pool(cmd, queries, 0, query_count);
            device.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, queries, 0);
            if let Some(job) = verts.job {
                self.tess.record(job, cmd);
            }
            device.cmd_write_timestamp(cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, queries, 1);
            seg.cut(&mut cmd)?;
            // The documented barrier for drawing the positions as vertices (hairlines), or
            // the adaptive output with its indirect draws, plus compute reads (stroke
            // expansion reads the positions as a storage buffer).
            let (src_stage, src_access, dst_stage, dst_access) = if verts.indirect.is_some() {
                INDIRECT_DRAW_BARRIER
            } else {
                VERTEX_INPUT_BARRIER
            };
            barrier(
                cmd,
                src_stage,
                src_access,
                dst_stage | vk::PipelineStageFlags::COMPUTE_SHADER,
                dst_access | vk::AccessFlags::SHADER_READ,
            );
            let mut query = 2;
            for (r, round) in rounds.iter().enumerate() {
                if !round.chunks.is_empty() {
                    // The arena's previous readers (the last round, or the last frame)
                    // finish before it is written again.
                    barrier(
                        cmd,
                        vk::PipelineStageFlags::VERTEX_INPUT,
                        vk::AccessFlags::empty(),
                        vk::PipelineStageFlags::COMPUTE_SHADER,
                        vk::AccessFlags::empty(),
                    );
                    device.cmd_bind_pipeline(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.pipes.expand.pipeline,
                    );
                    for &id in &round.chunks {
                        let c = &chunks[id];
                        let layer = &strokes[c.layer];
                        let params = StrokeParams {
                            world_to_clip: matrix,
                            viewport,
                            half_width: layer.half_width,
                            miter_limit: options.miter_limit,
                            flags: layer.flags,
                            fan: layer.fan,
                            first_curve: c.first_record,
                            curve_count: c.record_count,
                            slot_begin: c.slot_begin,
                            slot_end: c.slot_end,
                            vertex_base: c.vertex_base,
                            vertex_end: c.vertex_end,
                            near_w: proj.near_w as f32,
                            reserved: [0; 3],
                        };
                        device.cmd_bind_descriptor_sets(
                            cmd,
                            vk::PipelineBindPoint::COMPUTE,
                            self.pipes.expand.layout,
                            0,
                            &[chunk_sets[id]],
                            &[],
                        );
                        device.cmd_push_constants(
                            cmd,
                            self.pipes.expand.layout,
                            vk::ShaderStageFlags::COMPUTE,
                            0,
                            bytemuck::bytes_of(&params),
                        );
                        let local = self.pipes.expand.info.workgroup_size[0].max(1);
                        let groups = c.record_count.div_ceil(local);
                        let gx = groups.min(info.max_compute_work_group_count[0].max(1));
                        device.cmd_dispatch(cmd, gx, groups.div_ceil(gx), 1);
                    }
                    barrier(
                        cmd,
                        vk::PipelineStageFlags::COMPUTE_SHADER,
                        vk::AccessFlags::SHADER_WRITE,
                        vk::PipelineStageFlags::VERTEX_INPUT,
                        vk::AccessFlags::VERTEX_ATTRIBUTE_READ,
                    );
                }
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    queries,
                    query,
                );
                query += 1;
                seg.cut(&mut cmd)?;
                let clear = [vk::ClearValue {
                    color: vk::ClearColorValue { float32: bg },
                }];
                let pass = vk::RenderPassBeginInfo::default()
                    .render_pass(if r == 0 {
                        self.pipes.clear_pass
                    } else {
                        self.pipes.load_pass
                    })
                    .framebuffer(target.framebuffer)
                    .render_area(vk::Rect2D {
                        offset: vk::Offset2D { x: 0, y: 0 },
                        extent,
                    })
                    .clear_values(&clear);
                device.cmd_begin_render_pass(cmd, &pass, vk::SubpassContents::INLINE);
                device.cmd_set_viewport(
                    cmd,
                    0,
                    &[vk::Viewport {
                        x: 0.0,
                        y: 0.0,
                        width: extent.width as f32,
                        height: extent.height as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    }],
                );
                device.cmd_set_scissor(
                    cmd,
                    0,
                    &[vk::Rect2D {
                        offset: vk::Offset2D { x: 0, y: 0 },
                        extent,
                    }],
                );
                let mut bound = vk::Pipeline::null();
                let mut bind = |pipeline: vk::Pipeline, layout, set| {
                    if bound != pipeline {
                        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                        bound = pipeline;
                    }
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        layout,
                        0,
                        &[set],
                        &[],
                    );
                };
                for item in &round.items {
                    match item {
                        Item::Fill(range) => {
                            let tri = &self.pipes.triangles;
                            bind(
                                if fill_blend(range) {
                                    tri.blended
                                } else {
                                    tri.pipeline
                                },
                                self.pipes.triangles.layout,
                                tri_set,
                            );
                            device.cmd_bind_vertex_buffers(cmd, 0, &[fill_buffer], &[0]);
                            device.cmd_draw(cmd, range.end - range.start, 1, range.start, 0);
                            primitives += (range.end - range.start) as u64 / 3;
                        }
                        Item::Chunk(id) => {
                            let c = &chunks[*id];
                            let fan = strokes[c.layer].fan;
                            let tri = &self.pipes.triangles;
                            bind(
                                if stroke_blend[c.layer] {
                                    tri.blended
                                } else {
                                    tri.pipeline
                                },
                                self.pipes.triangles.layout,
                                tri_set,
                            );
                            device.cmd_bind_vertex_buffers(cmd, 0, &[arena], &[c.offset]);
                            device.cmd_bind_index_buffer(
                                cmd,
                                index_buffers[&fan],
                                0,
                                vk::IndexType::UINT32,
                            );
                            let triangles = (c.slot_end - c.slot_begin) * slot_triangles(fan);
                            device.cmd_draw_indexed(cmd, 3 * triangles, 1, 0, 0, 0);
                            primitives += triangles as u64;
                        }
                        Item::Hair(h) => {
                            let HairDraw {
                                indices: ib,
                                batches,
                                run_count,
                                ..
                            } = &hair_draws[*h];
                            let source = source_buffer(hairs[*h].source);
                            let hair = &self.pipes.hairlines;
                            bind(
                                if hair_blend[*h] {
                                    hair.blended
                                } else {
                                    hair.pipeline
                                },
                                self.pipes.hairlines.layout,
                                hair_sets[*h],
                            );
                            let push_params = |vertex_base: u32| {
                                let params = HairlineParams {
                                    world_to_clip: matrix,
                                    vertex_base,
                                    run_count: *run_count,
                                    reserved: [0; 2],
                                };
                                device.cmd_push_constants(
                                    cmd,
                                    self.pipes.hairlines.layout,
                                    vk::ShaderStageFlags::VERTEX,
                                    0,
                                    bytemuck::bytes_of(&params),
                                );
                            };
                            if let Some((draws, count_offset)) =
                                verts.indirect.filter(|_| drawn_indirect(&hairs[*h]))
                            {
                                push_params(0);
                                device.cmd_bind_vertex_buffers(cmd, 0, &[verts.positions], &[0]);
                                let layer = &hairs[*h];
                                let curves =
                                    layer.first_curve..layer.first_curve + layer.lines.len();
                                record_indirect_draws(
                                    device,
                                    cmd,
                                    (draws, count_offset),
                                    curves,
                                    verts.count.len(),
                                    self.ctx.indirect_draws(),
                                    self.limits.max_draw_indirect_count,
                                );
                            }
                            if !batches.is_empty() {
                                device.cmd_bind_index_buffer(cmd, *ib, 0, vk::IndexType::UINT32);
                            }
                            for b in batches {
                                push_params(b.base);
                                device.cmd_bind_vertex_buffers(
                                    cmd,
                                    0,
                                    &[source],
                                    &[b.base as u64 * 16],
                                );
                                device.cmd_draw_indexed(cmd, b.count, 1, b.first, 0, 0);
                            }
                            primitives += hairs[*h]
                                .lines
                                .iter()
                                .map(|l| l.1.saturating_sub(1) as u64)
                                .sum::<u64>();
                        }
                    }
                }
                device.cmd_end_render_pass(cmd);
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    queries,
                    query,
                );
                query += 1;
                seg.cut(&mut cmd)?;
            }
            // Resolve and copy out.
            let to_src = layout_barrier(
                target.msaa.image,
                (
                    vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                ),
                (
                    vk::AccessFlags::TRANSFER_READ,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
            );
            // The resolved image's previous readers (last frame's copy) come first.
            let to_dst = layout_barrier(
                target.resolved.image,
                (vk::AccessFlags::empty(), vk::ImageLayout::UNDEFINED),
                (
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
            );
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_src, to_dst],
            );
            let layers = vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            };
            let whole = vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            };
            device.cmd_resolve_image(
                cmd,
                target.msaa.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                target.resolved.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[vk::ImageResolve {
                    src_subresource: layers,
                    src_offset: vk::Offset3D::default(),
                    dst_subresource: layers,
                    dst_offset: vk::Offset3D::default(),
                    extent: whole,
                }],
            );
            let to_copy = layout_barrier(
                target.resolved.image,
                (
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
                (
                    vk::AccessFlags::TRANSFER_READ,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ),
            );
            // The MSAA image goes back to COLOR_ATTACHMENT_OPTIMAL only through the next
            // frame's clear pass (initial layout UNDEFINED).
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_copy],
            );
            let readback = target.readback.as_ref().expect("target has a readback");
            device.cmd_copy_image_to_buffer(
                cmd,
                target.resolved.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.buffer(),
                &[vk::BufferImageCopy {
                    buffer_offset: 0,
                    buffer_row_length: 0,
                    buffer_image_height: 0,
                    image_subresource: layers,
                    image_offset: vk::Offset3D::default(),
                    image_extent: whole,
                }],
            );
            barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
                vk::PipelineStageFlags::HOST,
                vk::AccessFlags::HOST_READ,
            );
            device.cmd_write_timestamp(cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, queries, query);
            // Host time spent recording, not waiting for profiled phases.
            timings.record_s = t_record.elapsed().as_secs_f64() - seg.phases.iter().sum::<f64>();
            let t = Instant::now();
            seg.finish(cmd)?;
            timings.gpu_wall_s = t.elapsed().as_secs_f64();
        }
        if info.timestamp_valid_bits > 0 {
            let mut stamps = vec![0u64; query_count as usize];
            // SAFETY: every query was written by the finished submission.
            unsafe {
                device.get_query_pool_results(
                    queries,
                    0,
                    &mut stamps,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            }
            .map_err(vk_error("vkGetQueryPoolResults"))?;
            let secs =
                |a: u64, b: u64| b.wrapping_sub(a) as f64 * info.timestamp_period as f64 * 1e-9;
            timings.tessellate_s = Some(secs(stamps[0], stamps[1]));
            let (mut expand, mut raster) = (0.0, 0.0);
            let mut prev = stamps[1];
            for r in 0..rounds.len() {
                let (e, d) = (stamps[2 + 2 * r], stamps[3 + 2 * r]);
                expand += secs(prev, e);
                raster += secs(e, d);
                prev = d;
            }
            timings.expand_s = Some(expand);
            timings.raster_s = Some(raster);
            timings.resolve_s = Some(secs(prev, stamps[query_count as usize - 1]));
        }
        if options.profile {
            // Phases: tessellation, then expansion and drawing per round, then resolve.
            let p = &seg.phases;
            timings.tessellate_s = Some(p[0]);
            timings.expand_s = Some((0..rounds.len()).map(|r| p[1 + 2 * r]).sum());
            timings.raster_s = Some((0..rounds.len()).map(|r| p[2 + 2 * r]).sum());
            timings.resolve_s = p.last().copied();
            timings.gpu_wall_s = p.iter().sum();
        }
        Ok(FrameStats {
            curve_vertices: verts.total,
            stroke_slots: strokes.iter().map(|l| l.slots).sum(),
            primitives,
            chunks: chunks.len() as u32,
            rounds: rounds.len() as u32,
            samples_per_pixel: self.samples.as_raw(),
        })
    }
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
/// `cmd` is recording inside a render pass with the hairline pipeline, its set, push
/// constants and the positions bound; `draws` holds at least `total` draws and the count.
unsafe fn record_indirect_draws(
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
struct Segments<'a> {
    /// The device, and submissions (the context serialises access to the queue).
    ctx: &'a GpuContext,
    fence: vk::Fence,
    pool: vk::CommandPool,
    buffers: &'a mut Vec<vk::CommandBuffer>,
    used: usize,
    profile: bool,
    /// Seconds of each submitted phase (profiling).
    phases: Vec<f64>,
}

impl Segments<'_> {
    /// Begins the next command buffer (allocated when there is none yet).
    ///
    /// # Safety
    /// No earlier submission of the renderer's command buffers may be pending.
    unsafe fn begin(&mut self) -> GpuResult<vk::CommandBuffer> {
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
    unsafe fn cut(&mut self, cmd: &mut vk::CommandBuffer) -> GpuResult<()> {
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
    unsafe fn finish(&mut self, cmd: vk::CommandBuffer) -> GpuResult<()> {
        // SAFETY: as the caller guarantees.
        unsafe { self.submit(cmd) }
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let ctx = self.ctx.clone();
        let device = ctx.device();
        ctx.wait_idle();
        // SAFETY: after waiting for the device (or, on a borrowed one, for every frame's
        // fence) nothing uses the renderer's objects; the tessellator (a field) is dropped
        // after this and frees its own.
        unsafe {
            if let Some(mut t) = self.target.take() {
                t.destroy(&ctx);
            }
            self.arena = None;
            self.indices.clear();
            self.pipes.destroy(&ctx);
            if self.queries != vk::QueryPool::null() {
                device.destroy_query_pool(self.queries, None);
            }
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.command_pool, None);
        }
    }
}

/// The perspective camera `render` frames on `curves` (without overlays) for a
/// `width`×`height` image.
pub fn scene_camera(
    curves: &[Curve],
    camera: &super::Camera,
    width: u32,
    height: u32,
) -> Projection {
    Projection::camera_fit(&scene_points(curves), camera, width, height)
}

/// The projection [`Renderer::render`] draws `curves` with under `options` (framed on the
/// curves and the overlay the options show), e.g. for [`super::sampling::model_tolerances`].
pub fn image_projection(curves: &[Curve], options: &RenderOptions) -> Projection {
    frame_layout(curves, options).2
}

/// Each curve's style, the overlay `options` show, and the projection of the picture.
fn frame_layout(
    curves: &[Curve],
    options: &RenderOptions,
) -> (Vec<ResolvedStyle>, Overlay, Projection) {
    let styles: Vec<ResolvedStyle> = (0..curves.len()).map(|i| options.style(i)).collect();
    let overlay = Overlay::build(curves, &styles, options.hull_color);
    let proj = projection(curves, &overlay, options);
    (styles, overlay, proj)
}

/// The projection of a picture: the given view, else a camera for 3D scenes, else the
/// view fitted to the curves and the overlay.
fn projection(curves: &[Curve], overlay: &Overlay, options: &RenderOptions) -> Projection {
    let (w, h) = (options.width, options.height);
    if let Some(v) = &options.view {
        return Projection::view(v, w, h);
    }
    let mut points = scene_points(curves);
    points.extend_from_slice(&overlay.points);
    points.extend(overlay.markers.iter().map(|m| m.at));
    points.extend(overlay.hulls.iter().flat_map(|(p, _)| p.iter().copied()));
    if curves.iter().any(|c| c.dim() == 3) {
        return Projection::camera_fit(&points, &options.camera, w, h);
    }
    let mut bounds = Aabb::EMPTY;
    for &p in &points {
        bounds.extend(p);
    }
    let stroke = options.stroke as f64;
    let sizes = MarkerSizes::for_stroke(stroke.max(1.0));
    let marker = if overlay.markers.is_empty() {
        0.0
    } else {
        sizes.disc.max(sizes.square)
    };
    // Miter tips reach up to miter_limit half widths from the curve.
    let reach = match options.join {
        Join::Round => 1.0,
        Join::Miter => options.miter_limit as f64,
    };
    let pad = 0.05 * w.min(h) as f64 + stroke * 0.5 * reach + marker;
    Projection::fit(&bounds, w, h, pad)
}

/// Points the curves pass near, for framing: samples of each curve (and its breakpoints)
/// for small scenes; for large ones the control points of the (rational) Bézier pieces,
/// whose convex hulls hold the curves.
fn scene_points(curves: &[Curve]) -> Vec<DVec3> {
    let mut points = Vec::new();
    if curves.len() <= SAMPLED_BOUNDS_MAX_CURVES {
        for c in curves {
            let (lo, hi) = c.domain();
            points.extend(c.breakpoints().into_iter().map(|t| c.eval(t)));
            points.extend(
                (0..BOUNDS_SAMPLES)
                    .map(|i| c.eval(lo + (hi - lo) * i as f64 / (BOUNDS_SAMPLES - 1) as f64)),
            );
        }
    } else {
        for c in curves {
            for piece in c.to_bezier_pieces().pieces {
                points.extend(piece.iter().map(|h| DVec3::new(h.x, h.y, h.z) / h.w));
            }
        }
    }
    points.retain(|p| p.is_finite());
    points
}
