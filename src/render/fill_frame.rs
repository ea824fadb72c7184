//! The renderer's own fill frame ([`Renderer::render_shapes`]): its render pass and fill
//! pipelines (made on the first fill and kept), the target, and the frame recorded
//! through the embedding API alone: the vertex barrier, the groups' layer images, the
//! geometry in the render pass, the resolve and the readback.

use super::fill::{
    FILL_FORMAT, FillOptions, FillPipelines, STENCIL_FORMATS, fill_pass, highest_sample_count,
    stencil_format,
};
use super::fill_geometry::FillGeometry;
use super::frame::Renderer;
use super::image::{FrameStats, FrameTimings, RenderedImage};
use super::options::RenderError;
use super::pipelines::{Partial, Pipe, compute_pipe};
use super::record::record_resolve;
use super::target::{MSAA_USAGE, Target, TargetFormats, image_sample_counts, set_whole_viewport};
use crate::gpu::GpuContext;
use crate::gpu::error::GpuResult;
use crate::gpu::memory::memory_barrier;
use crate::gpu::shaders;
use crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
use crate::path::{Color, Shape};
use ash::vk;
use std::sync::Arc;
use std::time::Instant;

/// The renderer's own fill objects: its render pass (colour [`FILL_FORMAT`] and a
/// stencil), the pipelines made for it, the UNORM resolve. Made on the first fill and kept.
pub(super) struct RendererFill {
    pub(super) pipes: FillPipelines,
    pass: vk::RenderPass,
    resolve: Pipe,
    /// The resolve's shader module.
    modules: Vec<vk::ShaderModule>,
    stencil_format: vk::Format,
}

impl Drop for RendererFill {
    fn drop(&mut self) {
        let device = self.pipes.context().device();
        // SAFETY: the renderer drops these only after waiting for its last frame.
        unsafe {
            device.destroy_pipeline(self.resolve.pipeline, None);
            device.destroy_pipeline_layout(self.resolve.layout, None);
            device.destroy_descriptor_set_layout(self.resolve.set_layout, None);
            for m in self.modules.drain(..) {
                device.destroy_shader_module(m, None);
            }
            device.destroy_render_pass(self.pass, None);
        }
    }
}

impl RendererFill {
    /// The renderer's fill objects at the most samples (up to [`MAX_FILL_SAMPLES`]) that
    /// the device renders and samples RGBA8 UNORM with, and has a stencil format for.
    fn new(ctx: &Arc<GpuContext>) -> Result<RendererFill, RenderError> {
        let unsupported = |feature: &str| RenderError::Unsupported {
            device: ctx.info().name.clone(),
            feature: feature.to_string(),
        };
        // SAFETY: a plain query on the context's physical device.
        let limits = unsafe {
            ctx.instance()
                .get_physical_device_properties(ctx.physical_device())
        }
        .limits;
        let counts = image_sample_counts(ctx, FILL_FORMAT, MSAA_USAGE)
            & limits.framebuffer_color_sample_counts
            & limits.framebuffer_stencil_sample_counts
            & limits.sampled_image_color_sample_counts;
        // The counts some stencil format renders with (`stencil_format` picks one).
        let stencil_counts = STENCIL_FORMATS
            .into_iter()
            .map(|f| image_sample_counts(ctx, f, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT))
            .fold(vk::SampleCountFlags::empty(), |all, c| all | c);
        let samples = highest_sample_count(counts & stencil_counts).ok_or_else(|| {
            unsupported("sampled RGBA8 UNORM colour attachments with a stencil attachment")
        })?;
        let stencil_format = stencil_format(ctx, samples)
            .ok_or_else(|| unsupported("a stencil attachment format"))?;
        let mut partial = Partial::default();
        let made =
            fill_pass(ctx.device(), samples, FILL_FORMAT, stencil_format, false).and_then(|pass| {
                partial.passes.push(pass);
                let resolve = compute_pipe(ctx, &mut partial, &shaders::RENDER_RESOLVE_UNORM)?;
                Ok((pass, resolve))
            });
        let (pass, resolve) = match made {
            Ok(made) => made,
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe { partial.destroy(ctx.device()) };
                return Err(e.into());
            }
        };
        // SAFETY: the pass was made just above with one colour and one stencil attachment
        // of `samples` samples in its subpass 0.
        match unsafe { FillPipelines::new(ctx, pass, 0, samples, FILL_FORMAT) } {
            Ok(pipes) => Ok(RendererFill {
                pipes,
                pass,
                resolve,
                modules: std::mem::take(&mut partial.modules),
                stencil_format,
            }),
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe { partial.destroy(ctx.device()) };
                Err(e)
            }
        }
    }
}

impl Renderer {
    /// Draws `shapes` (fills and strokes, in order) by stencil-then-cover, from the GPU's
    /// adaptive tessellation of their segments in device pixels: a [`FillGeometry`]
    /// recorded into the renderer's own render pass, then resolved and read back.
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
        if options.width > max_w || options.height > max_h {
            return Err(RenderError::Input(format!(
                "the picture is {}×{} pixels; this device draws 1×1 to {max_w}×{max_h}",
                options.width, options.height
            )));
        }
        if self.fill.is_none() {
            self.fill = Some(RendererFill::new(&self.ctx)?);
        }
        if options.width > 0 && options.height > 0 {
            let samples = self.fill.as_ref().expect("made above").pipes.samples();
            super::check::check_target_fits(&self.ctx, options.width, options.height, samples)?;
            self.ensure_fill_target(options.width, options.height)?;
        }
        let mut timings = FrameTimings {
            setup_s: start.elapsed().as_secs_f64(),
            ..Default::default()
        };
        let t = Instant::now();
        let fill = self.fill.as_ref().expect("made above");
        let geometry = FillGeometry::prepare(&mut self.tess, &fill.pipes, shapes, options)?;
        timings.tessellator_prepare_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let target = self.fill_target.as_ref().expect("made above");
        // SAFETY: the renderer's command buffer is not pending (every frame waits for its
        // fence); the geometry lives until the frame has run (below).
        let drawn = unsafe {
            record_frame(
                &self.ctx,
                (self.cmds[0], self.fence),
                fill,
                target,
                &geometry,
                options.background,
            )
        };
        if drawn.is_err() {
            self.ctx.wait_idle();
        }
        drawn?;
        timings.gpu_wall_s = t.elapsed().as_secs_f64();
        let stats = FrameStats {
            curve_vertices: geometry.vertices(),
            primitives: geometry.triangles(),
            samples_per_pixel: fill.pipes.samples().as_raw(),
            ..Default::default()
        };
        let clamped = geometry.clamped().to_vec();
        drop(geometry);
        let t = Instant::now();
        let pixels = target
            .readback
            .mapped()
            .map(<[u8]>::to_vec)
            .ok_or(RenderError::Gpu(crate::gpu::error::GpuError::NotMapped {
                what: "the fill readback buffer",
            }))?;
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

    /// The fill pipelines of the renderer's own fill pass (made on first use): what
    /// [`FillGeometry::prepare`] takes to plan and expand a frame's geometry without
    /// drawing it (the benchmark's tessellation row).
    pub fn fill_pipelines(&mut self) -> Result<&FillPipelines, RenderError> {
        if self.fill.is_none() {
            self.fill = Some(RendererFill::new(&self.ctx)?);
        }
        Ok(&self.fill.as_ref().expect("made above").pipes)
    }

    fn ensure_fill_target(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        let fill = self.fill.as_ref().expect("made before the target");
        Target::ensure(
            &mut self.fill_target,
            &self.ctx,
            vk::Extent2D { width, height },
            fill.pipes.samples(),
            TargetFormats {
                colour: FILL_FORMAT,
                depth_stencil: Some(fill.stencil_format),
            },
            fill.pass,
            fill.resolve.set_layout,
        )
    }
}

/// Records, submits and waits for one frame: the vertex barrier, the groups' layers, the
/// fill pass (colour cleared to `background`, stencil to 0) with `geometry` recorded into
/// it, the resolve.
///
/// # Safety
/// `cmd` is not pending; `geometry` was prepared with `fill.pipes` for `target`'s size.
unsafe fn record_frame(
    ctx: &GpuContext,
    (cmd, fence): (vk::CommandBuffer, vk::Fence),
    fill: &RendererFill,
    target: &Target,
    geometry: &FillGeometry<'_>,
    background: Option<Color>,
) -> GpuResult<()> {
    let device = ctx.device();
    let background = background.map_or([0.0; 4], |c| c.premultiplied(1.0));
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
    // SAFETY: as the caller guarantees; every handle belongs to this device and lives
    // until the submission below has finished.
    unsafe {
        ctx.begin_one_time(cmd)?;
        let (src_stage, src_access, dst_stage, dst_access) = VERTEX_INPUT_BARRIER;
        memory_barrier(
            device,
            cmd,
            (src_stage, src_access),
            (dst_stage, dst_access),
        );
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(fill.pass)
            .framebuffer(target.framebuffer)
            .render_area(area)
            .clear_values(&clears);
        geometry.record_groups(&fill.pipes, cmd);
        device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
        set_whole_viewport(device, cmd, extent);
        geometry.record(&fill.pipes, cmd);
        device.cmd_end_render_pass(cmd);
        record_resolve(device, cmd, target, &fill.resolve);
        ctx.end_submit_and_wait(cmd, fence)?;
    }
    Ok(())
}
