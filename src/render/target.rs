//! The offscreen target: a multisampled RGBA8 sRGB colour image drawn into, a
//! single-sample image it is resolved to, the framebuffer, and a host buffer the resolved
//! pixels are copied to. Kept by the renderer and reused while the size stays the same.

use crate::gpu::GpuContext;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::Allocation;
use std::sync::Arc;

/// The colour format of every target.
pub const FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// An image with its memory and, for attachments, a view.
pub struct GpuImage {
    /// The image.
    pub image: vk::Image,
    /// Its view (null when none was asked for).
    pub view: vk::ImageView,
    allocation: Option<Allocation>,
}

/// The create info of a 2D colour image of [`FORMAT`].
fn image_info(
    extent: vk::Extent2D,
    samples: vk::SampleCountFlags,
    usage: vk::ImageUsageFlags,
) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(FORMAT)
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

/// The usage of the multisampled target image.
const MSAA_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw() | vk::ImageUsageFlags::TRANSFER_SRC.as_raw(),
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
    let info = image_info(extent, samples, MSAA_USAGE);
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
    /// A 2D colour image of [`FORMAT`].
    pub fn new(
        ctx: &GpuContext,
        name: &'static str,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        with_view: bool,
    ) -> GpuResult<GpuImage> {
        let device = ctx.device();
        let info = image_info(extent, samples, usage);
        // SAFETY: valid create info; destroyed in `destroy` or below on error.
        let image =
            unsafe { device.create_image(&info, None) }.map_err(vk_error("vkCreateImage"))?;
        let mut img = GpuImage {
            image,
            view: vk::ImageView::null(),
            allocation: None,
        };
        if let Err(e) = img.bind(ctx, name, with_view) {
            // SAFETY: nothing uses the image yet.
            unsafe { img.destroy(ctx) };
            return Err(e);
        }
        Ok(img)
    }

    fn bind(&mut self, ctx: &GpuContext, name: &'static str, with_view: bool) -> GpuResult<()> {
        let device = ctx.device();
        // SAFETY: the image was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(self.image) };
        let allocation = ctx.allocate(name, requirements, MemoryLocation::GpuOnly, false)?;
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
                .format(FORMAT)
                .subresource_range(COLOR_RANGE);
            // SAFETY: the image is bound to memory; the view is destroyed in `destroy`.
            self.view = unsafe { device.create_image_view(&view, None) }
                .map_err(vk_error("vkCreateImageView"))?;
        }
        Ok(())
    }

    /// Destroys the view and image and frees the memory.
    ///
    /// # Safety
    /// The GPU must have finished every use of the image.
    pub unsafe fn destroy(&mut self, ctx: &GpuContext) {
        let device = ctx.device();
        // SAFETY: the caller guarantees the image and view are no longer in use.
        unsafe {
            if self.view != vk::ImageView::null() {
                device.destroy_image_view(self.view, None);
                self.view = vk::ImageView::null();
            }
            device.destroy_image(self.image, None);
        }
        self.image = vk::Image::null();
        if let Some(a) = self.allocation.take() {
            ctx.free(a);
        }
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

/// Multisampled image, resolved image, framebuffer and readback buffer of one size.
pub struct Target {
    /// Size in pixels.
    pub extent: vk::Extent2D,
    /// Drawn into (multisampled).
    pub msaa: GpuImage,
    /// Resolved into (one sample).
    pub resolved: GpuImage,
    /// Framebuffer of `msaa` for the render passes.
    pub framebuffer: vk::Framebuffer,
    /// The resolved pixels, tightly packed RGBA8 rows, top row first.
    pub readback: Option<GpuBuffer>,
}

impl Target {
    /// A target of `extent` for `render_pass` (and the passes compatible with it).
    pub fn new(
        ctx: &Arc<GpuContext>,
        extent: vk::Extent2D,
        samples: vk::SampleCountFlags,
        render_pass: vk::RenderPass,
    ) -> GpuResult<Target> {
        let msaa = GpuImage::new(
            ctx,
            "render target (msaa)",
            extent,
            samples,
            MSAA_USAGE,
            true,
        )?;
        let mut target = Target {
            extent,
            msaa,
            resolved: GpuImage {
                image: vk::Image::null(),
                view: vk::ImageView::null(),
                allocation: None,
            },
            framebuffer: vk::Framebuffer::null(),
            readback: None,
        };
        if let Err(e) = target.finish(ctx, render_pass) {
            // SAFETY: nothing uses the target yet.
            unsafe { target.destroy(ctx) };
            return Err(e);
        }
        Ok(target)
    }

    fn finish(&mut self, ctx: &Arc<GpuContext>, render_pass: vk::RenderPass) -> GpuResult<()> {
        self.resolved = GpuImage::new(
            ctx,
            "render target (resolved)",
            self.extent,
            vk::SampleCountFlags::TYPE_1,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
            false,
        )?;
        let attachments = [self.msaa.view];
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(&attachments)
            .width(self.extent.width)
            .height(self.extent.height)
            .layers(1);
        // SAFETY: the view and render pass are valid; destroyed in `destroy`.
        self.framebuffer = unsafe { ctx.device().create_framebuffer(&info, None) }
            .map_err(vk_error("vkCreateFramebuffer"))?;
        let bytes = self.extent.width as u64 * self.extent.height as u64 * 4;
        self.readback = Some(GpuBuffer::new(
            ctx,
            "render readback",
            bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?);
        Ok(())
    }

    /// Destroys everything.
    ///
    /// # Safety
    /// The GPU must have finished every use of the target.
    pub unsafe fn destroy(&mut self, ctx: &GpuContext) {
        // SAFETY: the caller guarantees the GPU is done with all of it.
        unsafe {
            if self.framebuffer != vk::Framebuffer::null() {
                ctx.device().destroy_framebuffer(self.framebuffer, None);
                self.framebuffer = vk::Framebuffer::null();
            }
            self.readback = None;
            if self.resolved.image != vk::Image::null() {
                self.resolved.destroy(ctx);
            }
            if self.msaa.image != vk::Image::null() {
                self.msaa.destroy(ctx);
            }
        }
    }
}
