//! The layer images of a frame's groups ([`super::fill_draws::AtlasDraw`]): multisampled
//! colour images of the caller's format with their stencils, framebuffers of the fill
//! pipelines' layer pass, and the descriptor sets the composites and mask steps read them
//! through. Owned by the frame's [`super::fill_geometry::FillGeometry`].

use super::fill::FillPipelines;
use super::fill_draws::AtlasDraw;
use super::options::RenderError;
use super::target::{GpuImage, MSAA_USAGE};
use crate::gpu::GpuContext;
use crate::gpu::error::vk_error;
use ash::vk;
use std::sync::Arc;

/// The layer images of a frame's groups ([`DrawPlan::atlases`], in its order), each with
/// its stencil, its framebuffer of the layer pass and the composites' set.
pub(super) struct GroupLayers {
    pub(super) images: Vec<GroupImage>,
    pool: vk::DescriptorPool,
    ctx: Arc<GpuContext>,
}

/// One layer image.
pub(super) struct GroupImage {
    /// Multisampled, of the caller's colour format: drawn, then sampled by the composite
    /// (through its view in `set`).
    _colour: GpuImage,
    /// Owned here, used through the framebuffer.
    _stencil: GpuImage,
    pub(super) framebuffer: vk::Framebuffer,
    /// Set 1 of the composite: `colour`.
    pub(super) set: vk::DescriptorSet,
}

impl Drop for GroupLayers {
    fn drop(&mut self) {
        // SAFETY: the geometry's owner keeps it until its commands have finished; the
        // images go after their framebuffers, the sets with the pool.
        unsafe {
            let device = self.ctx.device();
            for image in &self.images {
                device.destroy_framebuffer(image.framebuffer, None);
            }
            device.destroy_descriptor_pool(self.pool, None);
        }
    }
}

impl GroupLayers {
    /// The layer images `atlases`, for the layer pipelines of `pipes` (made here if they
    /// were not yet).
    pub(super) fn new(
        ctx: &Arc<GpuContext>,
        pipes: &FillPipelines,
        atlases: &[AtlasDraw],
    ) -> Result<GroupLayers, RenderError> {
        let layers = pipes.layers()?;
        let device = ctx.device();
        let count = atlases.len() as u32;
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::SAMPLED_IMAGE,
            descriptor_count: count,
        }];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(count)
            .pool_sizes(&sizes);
        // SAFETY: a valid create info.
        let pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
            .map_err(vk_error("vkCreateDescriptorPool"))?;
        // From here on, drop cleans up whatever was made.
        let mut made = GroupLayers {
            images: Vec::with_capacity(atlases.len()),
            pool,
            ctx: ctx.clone(),
        };
        let set_layouts = vec![pipes.layer_set_layout(); atlases.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&set_layouts);
        // SAFETY: the pool was sized for these sets.
        let sets = unsafe { device.allocate_descriptor_sets(&alloc) }
            .map_err(vk_error("vkAllocateDescriptorSets"))?;
        let samples = pipes.samples();
        let stencil_format = layers.stencil_format;
        for (atlas, set) in atlases.iter().zip(sets) {
            let extent = vk::Extent2D {
                width: atlas.size[0],
                height: atlas.size[1],
            };
            let colour = GpuImage::new(
                ctx,
                "group layer",
                pipes.colour_format(),
                extent,
                samples,
                MSAA_USAGE,
                true,
            )?;
            let stencil = GpuImage::new(
                ctx,
                "group layer stencil",
                stencil_format,
                extent,
                samples,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                true,
            )?;
            let attachments = [colour.view, stencil.view];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(layers.pass)
                .attachments(&attachments)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: the views and the render pass are valid; destroyed on drop.
            let framebuffer = unsafe { device.create_framebuffer(&info, None) }
                .map_err(vk_error("vkCreateFramebuffer"))?;
            let image_info = [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: colour.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::SAMPLED_IMAGE)
                .image_info(&image_info);
            // SAFETY: the set is new and unused; the view lives as long as the set.
            unsafe { device.update_descriptor_sets(&[write], &[]) };
            made.images.push(GroupImage {
                _colour: colour,
                _stencil: stencil,
                framebuffer,
                set,
            });
        }
        Ok(made)
    }
}
