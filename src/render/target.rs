//! The offscreen target: a multisampled RGBA8 sRGB colour image drawn into, the
//! framebuffer, a host-visible buffer the resolve kernel writes the pixels to, and the
//! resolve's descriptor sets. Kept by the renderer and reused while the size stays the
//! same.

use super::resolve::ResolveBand;
use crate::gpu::GpuContext;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::Allocation;
use std::sync::Arc;

/// The colour format of every target.
pub const FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// An image with its memory and, for attachments, a view; destroyed on drop, which must
/// wait until the GPU has finished every use of it.
pub struct GpuImage {
    /// The image.
    pub image: vk::Image,
    /// Its view (null when none was asked for).
    pub view: vk::ImageView,
    allocation: Option<Allocation>,
    ctx: Arc<GpuContext>,
}

/// The create info of a 2D image of `format`.
fn image_info(
    format: vk::Format,
    extent: vk::Extent2D,
    samples: vk::SampleCountFlags,
    usage: vk::ImageUsageFlags,
) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(format)
        .extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        })
        .mip_levels(1)
        .array_layers(1)
        .samples(samples)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}

/// The sample counts the device has for optimal-tiling 2D images of `format` with
/// `usage` (empty when it has no such images).
pub fn image_sample_counts(
    ctx: &GpuContext,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
) -> vk::SampleCountFlags {
    // SAFETY: a plain query on the context's physical device.
    unsafe {
        ctx.instance().get_physical_device_image_format_properties(
            ctx.physical_device(),
            format,
            vk::ImageType::TYPE_2D,
            vk::ImageTiling::OPTIMAL,
            usage,
            vk::ImageCreateFlags::empty(),
        )
    }
    .map_or(vk::SampleCountFlags::empty(), |p| p.sample_counts)
}

/// Sets the viewport and scissor of a render pass over all of `extent`.
///
/// # Safety
/// `cmd` is recording, and the bound pipeline takes both as dynamic state.
pub unsafe fn set_whole_viewport(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    extent: vk::Extent2D,
) {
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let whole = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent,
    };
    // SAFETY: as the caller guarantees.
    unsafe {
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[whole]);
    }
}

/// The usage of the multisampled target image: drawn into, then read by the resolve.
pub const MSAA_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw() | vk::ImageUsageFlags::SAMPLED.as_raw(),
);

/// The bytes of memory the device asks for a multisampled target of `extent` (its
/// largest allocation; padding for the device's tiling included), found by creating the
/// image without memory.
pub fn msaa_bytes(
    ctx: &GpuContext,
    extent: vk::Extent2D,
    samples: vk::SampleCountFlags,
) -> GpuResult<u64> {
    let device = ctx.device();
    let info = image_info(FORMAT, extent, samples, MSAA_USAGE);
    // SAFETY: valid create info; the image is destroyed before returning and never bound.
    let image = unsafe { device.create_image(&info, None) }.map_err(vk_error("vkCreateImage"))?;
    // SAFETY: the image was just created on this device and nothing else uses it.
    let size = unsafe {
        let size = device.get_image_memory_requirements(image).size;
        device.destroy_image(image, None);
        size
    };
    Ok(size)
}

impl GpuImage {
    /// A 2D image of `format` (colour, or stencil with or without depth).
    pub fn new(
        ctx: &Arc<GpuContext>,
        name: &'static str,
        format: vk::Format,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        with_view: bool,
    ) -> GpuResult<GpuImage> {
        let device = ctx.device();
        let info = image_info(format, extent, samples, usage);
        // SAFETY: valid create info; destroyed on drop (also when binding fails below).
        let image =
            unsafe { device.create_image(&info, None) }.map_err(vk_error("vkCreateImage"))?;
        let mut img = GpuImage {
            image,
            view: vk::ImageView::null(),
            allocation: None,
            ctx: ctx.clone(),
        };
        img.bind(name, format, with_view)?;
        Ok(img)
    }

    fn bind(&mut self, name: &'static str, format: vk::Format, with_view: bool) -> GpuResult<()> {
        let device = self.ctx.device();
        // SAFETY: the image was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(self.image) };
        let allocation = self
            .ctx
            .allocate(name, requirements, MemoryLocation::GpuOnly, false)?;
        // SAFETY: memory and offset come from an allocation made for these requirements.
        let bound = unsafe {
            device.bind_image_memory(self.image, allocation.memory(), allocation.offset())
        };
        self.allocation = Some(allocation);
        bound.map_err(vk_error("vkBindImageMemory"))?;
        if with_view {
            let view = vk::ImageViewCreateInfo::default()
                .image(self.image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: aspects(format),
                    ..COLOR_RANGE
                });
            // SAFETY: the image is bound to memory; the view is destroyed on drop.
            self.view = unsafe { device.create_image_view(&view, None) }
                .map_err(vk_error("vkCreateImageView"))?;
        }
        Ok(())
    }
}

impl Drop for GpuImage {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: the owner drops the image only once the GPU has finished with it (the
        // renderer waits for every frame's fence).
        unsafe {
            if self.view != vk::ImageView::null() {
                device.destroy_image_view(self.view, None);
            }
            device.destroy_image(self.image, None);
        }
        if let Some(a) = self.allocation.take() {
            self.ctx.free(a);
        }
    }
}

/// The aspects of an image of `format`.
pub fn aspects(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::S8_UINT => vk::ImageAspectFlags::STENCIL,
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT => vk::ImageAspectFlags::DEPTH,
        vk::Format::D16_UNORM_S8_UINT
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// The whole colour subresource of a single-level, single-layer image.
pub const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

/// The formats of a target's attachments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetFormats {
    /// The colour attachment's.
    pub colour: vk::Format,
    /// The depth or stencil attachment's, if the target has one.
    pub depth_stencil: Option<vk::Format>,
}

impl TargetFormats {
    /// The curve renderer's: [`FORMAT`] and a depth attachment of `depth` (which the
    /// blended strokes test, see [`super::interface::StrokeCurve::order`]).
    pub fn curves(depth: vk::Format) -> TargetFormats {
        TargetFormats {
            colour: FORMAT,
            depth_stencil: Some(depth),
        }
    }
}

/// The depth formats the curve renderer draws with, best first: D32_SFLOAT (2²³ exact
/// levels below 1.0 for the strokes' orders), then D16_UNORM (which every device has).
pub const DEPTH_FORMATS: [vk::Format; 2] = [vk::Format::D32_SFLOAT, vk::Format::D16_UNORM];

/// The distinct depths below 1.0 that the strokes' orders take in `format`, at steps of
/// their reciprocal: exact in D32_SFLOAT; in D16_UNORM two of its 65,535 steps apart, since
/// a device may round a depth to either neighbouring value.
pub fn depth_levels(format: vk::Format) -> u32 {
    match format {
        vk::Format::D32_SFLOAT => 1 << 23,
        _ => 32767,
    }
}

/// The first of [`DEPTH_FORMATS`] the device renders with `samples` samples.
pub fn depth_format(ctx: &GpuContext, samples: vk::SampleCountFlags) -> Option<vk::Format> {
    DEPTH_FORMATS.into_iter().find(|&format| {
        image_sample_counts(ctx, format, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT)
            .contains(samples)
    })
}

/// One dispatch of the resolve: its band and the descriptor set binding `msaa` and the
/// band's range of `readback`.
pub struct ResolveDispatch {
    /// What it resolves.
    pub band: ResolveBand,
    /// Its set 0.
    pub set: vk::DescriptorSet,
}

/// Multisampled image, framebuffer, readback buffer and the resolve's descriptor sets of
/// one size; destroyed on drop, which must wait until the GPU has finished every use of it.
pub struct Target {
    /// Size in pixels.
    pub extent: vk::Extent2D,
    /// Framebuffer of `msaa` for the render passes.
    pub framebuffer: vk::Framebuffer,
    /// Drawn into (multisampled).
    pub msaa: GpuImage,
    /// The depth or stencil attachment, for targets that have one: owned here, used
    /// through the framebuffer.
    _depth_stencil: Option<GpuImage>,
    /// The resolved pixels, packed RGBA8 rows, top row first.
    pub readback: GpuBuffer,
    /// The resolve's dispatches.
    pub resolve: Vec<ResolveDispatch>,
    pool: vk::DescriptorPool,
    ctx: Arc<GpuContext>,
}

impl Target {
    /// A target of `extent` for `render_pass` (and the passes compatible with it), resolved
    /// in `bands` through sets of `resolve_layout` (`shaders/resolve.comp`'s set 0). Its
    /// colour is `formats.colour`; with `formats.depth_stencil` it has a depth or stencil
    /// attachment too, the framebuffer's second.
    pub fn new(
        ctx: &Arc<GpuContext>,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        formats: TargetFormats,
        render_pass: vk::RenderPass,
        resolve_layout: vk::DescriptorSetLayout,
        bands: Vec<ResolveBand>,
    ) -> GpuResult<Target> {
        let msaa = GpuImage::new(
            ctx,
            "render target (msaa)",
            formats.colour,
            extent,
            samples,
            MSAA_USAGE,
            true,
        )?;
        let stencil = formats
            .depth_stencil
            .map(|format| {
                GpuImage::new(
                    ctx,
                    "render target (depth/stencil)",
                    format,
                    extent,
                    samples,
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                    true,
                )
            })
            .transpose()?;
        let bytes = extent.width as u64 * extent.height as u64 * 4;
        let readback = GpuBuffer::new(
            ctx,
            "render readback",
            bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuToCpu,
        )?;
        let device = ctx.device();
        let mut attachments = vec![msaa.view];
        attachments.extend(stencil.as_ref().map(|s| s.view));
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(&attachments)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: the view and render pass are valid; the target destroys it on drop.
        let framebuffer = unsafe { device.create_framebuffer(&info, None) }
            .map_err(vk_error("vkCreateFramebuffer"))?;
        let mut target = Target {
            extent,
            framebuffer,
            msaa,
            _depth_stencil: stencil,
            readback,
            resolve: Vec::new(),
            pool: vk::DescriptorPool::null(),
            ctx: ctx.clone(),
        };
        target.bind_resolve(resolve_layout, bands)?;
        Ok(target)
    }

    /// Keeps `slot`'s target when it has `extent`, else replaces it with a new one of
    /// `extent` (its resolve bands planned for the device). The old target must no
    /// longer be in use: every frame waits for its fence.
    #[allow(clippy::too_many_arguments)]
    pub fn ensure(
        slot: &mut Option<Target>,
        ctx: &Arc<GpuContext>,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        formats: TargetFormats,
        render_pass: vk::RenderPass,
        resolve_layout: vk::DescriptorSetLayout,
    ) -> Result<(), super::RenderError> {
        if slot.as_ref().is_some_and(|t| t.extent == extent) {
            return Ok(());
        }
        let bands = super::resolve::device_resolve_bands(ctx, extent, samples)?;
        *slot = None;
        *slot = Some(Target::new(
            ctx,
            extent,
            samples,
            formats,
            render_pass,
            resolve_layout,
            bands,
        )?);
        Ok(())
    }

    /// Allocates and writes one resolve set per band.
    fn bind_resolve(
        &mut self,
        layout: vk::DescriptorSetLayout,
        bands: Vec<ResolveBand>,
    ) -> GpuResult<()> {
        let device = self.ctx.device();
        let n = bands.len() as u32;
        let sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::SAMPLED_IMAGE,
                descriptor_count: n,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: n,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(n)
            .pool_sizes(&sizes);
        // SAFETY: a valid create info; destroyed on drop.
        self.pool = unsafe { device.create_descriptor_pool(&info, None) }
            .map_err(vk_error("vkCreateDescriptorPool"))?;
        let layouts = vec![layout; bands.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for these sets just above.
        let sets = unsafe { device.allocate_descriptor_sets(&alloc) }
            .map_err(vk_error("vkAllocateDescriptorSets"))?;
        let image = [vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: self.msaa.view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        let buffers: Vec<[vk::DescriptorBufferInfo; 1]> = bands
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo {
                    buffer: self.readback.buffer(),
                    offset: b.offset,
                    range: b.bytes,
                }]
            })
            .collect();
        let mut writes = Vec::with_capacity(2 * sets.len());
        for (&set, buffer) in sets.iter().zip(&buffers) {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                    .image_info(&image),
            );
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(buffer),
            );
        }
        // SAFETY: the sets are new and unused; the view and the buffer are alive, and each
        // band lies within the buffer at an aligned offset (`plan_resolve`).
        unsafe { device.update_descriptor_sets(&writes, &[]) };
        self.resolve = bands
            .into_iter()
            .zip(sets)
            .map(|(band, set)| ResolveDispatch { band, set })
            .collect();
        Ok(())
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        // SAFETY: the owner drops the target only once the GPU has finished with it; the
        // framebuffer goes before the view it holds (the fields drop after this), the pool
        // (and its sets) before the view and buffer they name.
        unsafe {
            let device = self.ctx.device();
            device.destroy_framebuffer(self.framebuffer, None);
            if self.pool != vk::DescriptorPool::null() {
                device.destroy_descriptor_pool(self.pool, None);
            }
        }
    }
}
