//! Embedding curvetess in a renderer that owns its Vulkan device.
//!
//! The "renderer" here creates its own instance, device, queue and command buffer, lends
//! them to curvetess through [`GpuContext::from_external`], and
//! - has the uniform tessellation write into its own vertex buffer, in its own vertex
//!   format (position, t, tangent; 24 bytes, after 100 bytes of other data it checks are
//!   left alone), recorded into its own command buffer with the barrier a vertex-input
//!   stage needs, and checks every vertex against the f64 reference;
//! - draws those vertices from its buffer with its own graphics pipeline (WGSL compiled by
//!   naga; line strips in its vertex format) into a 64 × 64 image, and checks that the
//!   picture has ink wherever the f64 curves are and nowhere else;
//! - tessellates adaptively, once read back and once left on the device
//!   (`Tessellator::tessellate_adaptive_on_device`), records `INDIRECT_DRAW_BARRIER`'s
//!   source scope and copies the vertices, indirect draws and draw count from where the
//!   device output says they are (what it would bind for `vkCmdDrawIndirectCount`), and
//!   checks them bit for bit against what curvetess read back;
//! - records adaptive tessellation into its own command buffer with too little room, reads
//!   the status, and records again with what it says is needed;
//! - fills shapes in its own render pass (BGRA colour, a stencil image of its own, one
//!   sample) with curvetess's fill pipelines made for that pass and a `FillGeometry`
//!   recorded into its command buffer — an even-odd star and a half-transparent square
//!   over it — and checks every pixel whose centre is not within half a pixel of an edge.
//!
//! It uses only curvetess's public embedding API; CI runs it under the validation layer
//! with synchronization validation. Run:
//! `cargo run --example embed`.

use ash::vk;
use curvetess::Curve;
use curvetess::gpu::context::ExternalHandles;
use curvetess::gpu::tessellator::{CallerBuffer, VERTEX_INPUT_BARRIER};
use curvetess::gpu::{GpuContext, TessellateOptions, Tessellator};
use curvetess::packing::layout::{Position, VertexLayout};
use curvetess::path::{Color, Fill, FillRule, Path, Segment, Shape, Subpath};
use curvetess::render::FillOptions;
use curvetess::render::fill::{FillPipelines, stencil_format};
use curvetess::render::fill_geometry::FillGeometry;
use std::error::Error;
use std::sync::Arc;

/// The renderer's own Vulkan objects.
struct Renderer {
    entry: ash::Entry,
    instance: ash::Instance,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    family: u32,
    queue: vk::Queue,
    pool: vk::CommandPool,
}

impl Renderer {
    fn new() -> Result<Renderer, Box<dyn Error>> {
        // SAFETY: loading the system loader; every object below is destroyed in Drop.
        unsafe {
            let entry = ash::Entry::load()?;
            let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_2);
            let instance = entry.create_instance(
                &vk::InstanceCreateInfo::default().application_info(&app),
                None,
            )?;
            let physical = *instance
                .enumerate_physical_devices()?
                .first()
                .ok_or("no Vulkan device")?;
            let family = instance
                .get_physical_device_queue_family_properties(physical)
                .iter()
                .position(|f| {
                    f.queue_flags
                        .contains(vk::QueueFlags::COMPUTE | vk::QueueFlags::GRAPHICS)
                })
                .ok_or("no graphics+compute queue")? as u32;
            let priorities = [1.0];
            let queues = [vk::DeviceQueueCreateInfo::default()
                .queue_family_index(family)
                .queue_priorities(&priorities)];
            let device = instance.create_device(
                physical,
                &vk::DeviceCreateInfo::default().queue_create_infos(&queues),
                None,
            )?;
            let queue = device.get_device_queue(family, 0);
            let pool = device.create_command_pool(
                &vk::CommandPoolCreateInfo::default().queue_family_index(family),
                None,
            )?;
            Ok(Renderer {
                entry,
                instance,
                physical,
                device,
                family,
                queue,
                pool,
            })
        }
    }

    /// A host-visible buffer (the renderer's own allocation, without gpu-allocator).
    fn host_buffer(&self, size: u64) -> Result<(vk::Buffer, vk::DeviceMemory), Box<dyn Error>> {
        self.host_buffer_for(size, vk::BufferUsageFlags::TRANSFER_DST)
    }

    /// Memory for `req` of a type with the properties `wanted`; the caller frees it.
    fn allocate(
        &self,
        req: vk::MemoryRequirements,
        wanted: vk::MemoryPropertyFlags,
    ) -> Result<vk::DeviceMemory, Box<dyn Error>> {
        // SAFETY: queries and an allocation on the renderer's own instance and device.
        unsafe {
            let props = self
                .instance
                .get_physical_device_memory_properties(self.physical);
            let index = (0..props.memory_type_count)
                .find(|&i| {
                    req.memory_type_bits & (1 << i) != 0
                        && props.memory_types[i as usize]
                            .property_flags
                            .contains(wanted)
                })
                .ok_or("no memory of the wanted type")?;
            Ok(self.device.allocate_memory(
                &vk::MemoryAllocateInfo::default()
                    .allocation_size(req.size)
                    .memory_type_index(index),
                None,
            )?)
        }
    }

    /// A host-visible buffer of `usage`.
    fn host_buffer_for(
        &self,
        size: u64,
        usage: vk::BufferUsageFlags,
    ) -> Result<(vk::Buffer, vk::DeviceMemory), Box<dyn Error>> {
        // SAFETY: plain creation and binding on the renderer's device; freed by the caller.
        unsafe {
            let buffer = self.device.create_buffer(
                &vk::BufferCreateInfo::default().size(size).usage(usage),
                None,
            )?;
            let req = self.device.get_buffer_memory_requirements(buffer);
            let wanted =
                vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
            let memory = self.allocate(req, wanted)?;
            self.device.bind_buffer_memory(buffer, memory, 0)?;
            Ok((buffer, memory))
        }
    }
}

/// An image of the renderer's, its memory and a view of it.
struct Image {
    image: vk::Image,
    memory: vk::DeviceMemory,
    view: vk::ImageView,
}

impl Renderer {
    /// A `size` × `size` 2D image of `format` with `samples` samples, bound to memory of
    /// its own, and a view of its `aspect`.
    ///
    /// # Safety
    /// The caller destroys it with [`Renderer::destroy_image`] once nothing uses it.
    unsafe fn image(
        &self,
        format: vk::Format,
        size: u32,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<Image, Box<dyn Error>> {
        let device = &self.device;
        // SAFETY: creation and binding on the renderer's device; destroyed by the caller.
        unsafe {
            let image = device.create_image(
                &vk::ImageCreateInfo::default()
                    .image_type(vk::ImageType::TYPE_2D)
                    .format(format)
                    .extent(vk::Extent3D {
                        width: size,
                        height: size,
                        depth: 1,
                    })
                    .mip_levels(1)
                    .array_layers(1)
                    .samples(samples)
                    .usage(usage),
                None,
            )?;
            let req = device.get_image_memory_requirements(image);
            let memory = self.allocate(req, vk::MemoryPropertyFlags::empty())?;
            device.bind_image_memory(image, memory, 0)?;
            let view = device.create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(vk::ImageSubresourceRange {
                        aspect_mask: aspect,
                        ..COLOUR
                    }),
                None,
            )?;
            Ok(Image {
                image,
                memory,
                view,
            })
        }
    }

    /// # Safety
    /// Nothing uses `image` any more.
    unsafe fn destroy_image(&self, image: Image) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.device.destroy_image_view(image.view, None);
            self.device.destroy_image(image.image, None);
            self.device.free_memory(image.memory, None);
        }
    }

    /// Records the copy of the colour of the `size` × `size` `image` (in
    /// `TRANSFER_SRC_OPTIMAL`) into `buffer`, rows packed.
    ///
    /// # Safety
    /// `cmd` is recording outside a render pass; `buffer` holds `size²` texels.
    unsafe fn record_copy_to_buffer(
        &self,
        cmd: vk::CommandBuffer,
        image: vk::Image,
        buffer: vk::Buffer,
        size: u32,
    ) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.device.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &[vk::BufferImageCopy::default()
                    .image_subresource(vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: 0,
                        layer_count: 1,
                    })
                    .image_extent(vk::Extent3D {
                        width: size,
                        height: size,
                        depth: 1,
                    })],
            );
        }
    }

    /// A command buffer from the renderer's pool, recording.
    fn begin_commands(&self) -> Result<vk::CommandBuffer, Box<dyn Error>> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: a valid pool; the buffer is freed with it.
        unsafe {
            let cmd = self.device.allocate_command_buffers(&alloc)?[0];
            self.device
                .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())?;
            Ok(cmd)
        }
    }

    /// Ends `cmd` with a barrier making its copies visible to the host, submits it to the
    /// renderer's queue and waits for it.
    ///
    /// # Safety
    /// `cmd` must come from [`Renderer::begin_commands`], and everything it uses must be
    /// alive.
    unsafe fn finish_copies_and_wait(&self, cmd: vk::CommandBuffer) -> Result<(), Box<dyn Error>> {
        // SAFETY: guaranteed by the caller; the fence is waited for before it is destroyed.
        unsafe {
            let to_host = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            self.device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[to_host],
                &[],
                &[],
            );
            self.device.end_command_buffer(cmd)?;
            let fence = self
                .device
                .create_fence(&vk::FenceCreateInfo::default(), None)?;
            let cmds = [cmd];
            let submitted = self.device.queue_submit(
                self.queue,
                &[vk::SubmitInfo::default().command_buffers(&cmds)],
                fence,
            );
            let waited =
                submitted.and_then(|_| self.device.wait_for_fences(&[fence], true, u64::MAX));
            self.device.destroy_fence(fence, None);
            waited?;
        }
        Ok(())
    }
}

/// Adaptive tessellation, then the renderer's copy of the output from the device buffers
/// curvetess reports (instead of binding them for an indirect draw): the same vertices,
/// draws and count as curvetess read back.
fn adaptive_from_the_device(
    renderer: &Renderer,
    tess: &mut Tessellator,
    curves: &[Curve],
) -> Result<(), Box<dyn Error>> {
    use curvetess::gpu::adaptive::INDIRECT_DRAW_BARRIER;
    use curvetess::packing::adaptive::{AdaptiveOptions, Tolerance};
    let options = AdaptiveOptions {
        tolerance: Tolerance::Uniform(1e-3),
        ..Default::default()
    };
    // Once read back, as the reference; then again leaving the output on the device only.
    let out = tess.tessellate_adaptive(curves, &options)?;
    // `run` borrows `tess`: its buffers stay valid, and `tess` cannot be called, while the
    // copies below read them.
    let run = tess.tessellate_adaptive_on_device(curves, &options)?;
    let dev = run.device;
    let t = &out.tessellation;
    let as_u32 = |v: &[usize]| v.iter().map(|&x| x as u32).collect::<Vec<u32>>();
    assert_eq!(run.curve_first, as_u32(&t.first));
    assert_eq!(run.curve_count, as_u32(&t.count));
    let vertex_bytes = dev.vertices * dev.vertex_stride;
    let draw_bytes = dev.draw_count_offset + 4;
    let (staging, memory) = renderer.host_buffer(vertex_bytes + draw_bytes)?;
    // SAFETY: the copies read buffers curvetess keeps until its next adaptive call and write
    // the renderer's staging buffer; the submission is waited for before anything is read
    // or destroyed.
    unsafe {
        let device = &renderer.device;
        let cmd = renderer.begin_commands()?;
        // The barrier a renderer records before its indirect draws, with transfer reads
        // (these copies) in its second scope.
        let (src_stage, src_access, _, _) = INDIRECT_DRAW_BARRIER;
        device.cmd_pipeline_barrier(
            cmd,
            src_stage,
            vk::PipelineStageFlags::TRANSFER,
            vk::DependencyFlags::empty(),
            &[vk::MemoryBarrier::default()
                .src_access_mask(src_access)
                .dst_access_mask(vk::AccessFlags::TRANSFER_READ)],
            &[],
            &[],
        );
        device.cmd_copy_buffer(
            cmd,
            dev.positions,
            staging,
            &[vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: vertex_bytes,
            }],
        );
        device.cmd_copy_buffer(
            cmd,
            dev.draws,
            staging,
            &[vk::BufferCopy {
                src_offset: 0,
                dst_offset: vertex_bytes,
                size: draw_bytes,
            }],
        );
        renderer.finish_copies_and_wait(cmd)?;
        let size = vertex_bytes + draw_bytes;
        let mapped = device.map_memory(memory, 0, size, vk::MemoryMapFlags::empty())? as *const u8;
        let bytes = std::slice::from_raw_parts(mapped, size as usize);
        let vertices: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes[..vertex_bytes as usize]);
        let draws: Vec<curvetess::packing::adaptive::DrawIndirect> = bytemuck::pod_collect_to_vec(
            &bytes[vertex_bytes as usize..(vertex_bytes + dev.draw_count_offset) as usize],
        );
        let count = bytemuck::pod_read_unaligned::<u32>(&bytes[(size - 4) as usize..]);
        device.unmap_memory(memory);
        device.destroy_buffer(staging, None);
        device.free_memory(memory, None);
        assert_eq!(vertices.len(), t.points.len());
        for (v, (p, &param)) in vertices.iter().zip(t.points.iter().zip(&t.params)) {
            let read_back = [p.x as f32, p.y as f32, p.z as f32, param as f32];
            assert_eq!(*v, read_back);
        }
        assert_eq!(draws, out.draws);
        assert_eq!(count, out.draw_count);
        assert_eq!(count as usize, curves.len());
        println!(
            "adaptive: {} vertices and {count} indirect draws on the device, as read back",
            vertices.len()
        );
    }
    Ok(())
}

/// The renderer's picture of the curves: its own graphics pipeline reads the vertex
/// buffer curvetess wrote, in the renderer's 24-byte layout (position at 0, bound at
/// `offset`), and draws each curve as a line strip into a 64×64 image, copied to the host
/// as one byte per pixel (lit or not).
///
/// # Safety
/// `vertex_buffer` holds the tessellation from `offset` on, made visible to vertex input
/// by a barrier on the renderer's queue that has run.
unsafe fn draw_line_strips(
    renderer: &Renderer,
    vertex_buffer: vk::Buffer,
    offset: u64,
    stride: u32,
    strips: &[(u32, u32)],
    world_to_clip: [f32; 4],
) -> Result<Vec<bool>, Box<dyn Error>> {
    const SIZE: u32 = 64;
    let format = vk::Format::R8G8B8A8_UNORM;
    // The renderer's own shaders, WGSL compiled by naga: the position scaled and moved
    // into clip space, every fragment white.
    let [sx, sy, ox, oy] = world_to_clip;
    let source = format!(
        "@vertex fn vs(@location(0) p: vec2<f32>) -> @builtin(position) vec4<f32> {{
             return vec4<f32>(p.x * {sx:?} + {ox:?}, p.y * {sy:?} + {oy:?}, 0.0, 1.0);
         }}
         @fragment fn fs() -> @location(0) vec4<f32> {{ return vec4<f32>(1.0); }}"
    );
    let module = naga::front::wgsl::parse_str(&source)?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)?;
    let spirv = naga::back::spv::write_vec(&module, &info, &Default::default(), None)?;
    let device = &renderer.device;
    // SAFETY: every object is created on the renderer's device and destroyed at the end
    // of this block, after the submission using them has been waited for.
    unsafe {
        let shader = device
            .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&spirv), None)?;
        let target = renderer.image(
            format,
            SIZE,
            vk::SampleCountFlags::TYPE_1,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        )?;
        let attachment = [vk::AttachmentDescription::default()
            .format(format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)];
        let colour_ref = [vk::AttachmentReference::default()
            .attachment(0)
            .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)];
        let subpass = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&colour_ref)];
        // The pass's writes before the copy that follows it.
        let dependency = [vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
        let render_pass = device.create_render_pass(
            &vk::RenderPassCreateInfo::default()
                .attachments(&attachment)
                .subpasses(&subpass)
                .dependencies(&dependency),
            None,
        )?;
        let views = [target.view];
        let framebuffer = device.create_framebuffer(
            &vk::FramebufferCreateInfo::default()
                .render_pass(render_pass)
                .attachments(&views)
                .width(SIZE)
                .height(SIZE)
                .layers(1),
            None,
        )?;
        let layout =
            device.create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default(), None)?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(shader)
                .name(c"vs"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(shader)
                .name(c"fs"),
        ];
        // The renderer's vertex format: curvetess wrote the position at byte 0 of each
        // `stride` bytes.
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32_SFLOAT,
            offset: 0,
        }];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::LINE_STRIP);
        let viewports = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: SIZE as f32,
            height: SIZE as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        let scissors = [vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D {
                width: SIZE,
                height: SIZE,
            },
        }];
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewports(&viewports)
            .scissors(&scissors);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let create = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .color_blend_state(&blend)
            .layout(layout)
            .render_pass(render_pass)
            .subpass(0)];
        let pipeline = device
            .create_graphics_pipelines(vk::PipelineCache::null(), &create, None)
            .map_err(|(_, e)| e)?[0];
        let pixels = (SIZE * SIZE) as u64 * 4;
        let (staging, staging_memory) = renderer.host_buffer(pixels)?;

        let cmd = renderer.begin_commands()?;
        let clear = [vk::ClearValue {
            color: vk::ClearColorValue { float32: [0.0; 4] },
        }];
        device.cmd_begin_render_pass(
            cmd,
            &vk::RenderPassBeginInfo::default()
                .render_pass(render_pass)
                .framebuffer(framebuffer)
                .render_area(scissors[0])
                .clear_values(&clear),
            vk::SubpassContents::INLINE,
        );
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
        device.cmd_bind_vertex_buffers(cmd, 0, &[vertex_buffer], &[offset]);
        for &(first, count) in strips {
            device.cmd_draw(cmd, count, 1, first, 0);
        }
        device.cmd_end_render_pass(cmd);
        renderer.record_copy_to_buffer(cmd, target.image, staging, SIZE);
        renderer.finish_copies_and_wait(cmd)?;
        let mapped = device.map_memory(staging_memory, 0, pixels, vk::MemoryMapFlags::empty())?
            as *const [u8; 4];
        let lit = std::slice::from_raw_parts(mapped, (SIZE * SIZE) as usize)
            .iter()
            .map(|p| p[0] > 0)
            .collect();
        device.unmap_memory(staging_memory);
        device.destroy_buffer(staging, None);
        device.free_memory(staging_memory, None);
        device.destroy_pipeline(pipeline, None);
        device.destroy_pipeline_layout(layout, None);
        device.destroy_framebuffer(framebuffer, None);
        device.destroy_render_pass(render_pass, None);
        renderer.destroy_image(target);
        device.destroy_shader_module(shader, None);
        Ok(lit)
    }
}

const COLOUR: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

/// Adaptive tessellation recorded into the renderer's own command buffer, first with room
/// for too few vertices: the status says how many the batch needs, and the renderer
/// records again with that much room, as it would on its next frame.
fn adaptive_recorded(
    renderer: &Renderer,
    tess: &mut Tessellator,
    curves: &[Curve],
) -> Result<(), Box<dyn Error>> {
    use curvetess::gpu::adaptive::INDIRECT_DRAW_BARRIER;
    use curvetess::packing::adaptive::{AdaptiveOptions, Tolerance};
    let options = AdaptiveOptions {
        tolerance: Tolerance::Uniform(1e-3),
        ..Default::default()
    };
    let mut capacity = 16;
    for frame in 0..2 {
        // SAFETY: the renderer's command buffer records curvetess's passes and the barrier
        // its indirect draws need; it is submitted and waited for before `recorded` (which
        // holds what the commands use) is dropped.
        let status = unsafe {
            let cmd = renderer.begin_commands()?;
            let recorded = tess.record_adaptive(curves, &options, capacity, cmd)?;
            let (src_stage, src_access, dst_stage, dst_access) = INDIRECT_DRAW_BARRIER;
            renderer.device.cmd_pipeline_barrier(
                cmd,
                src_stage,
                dst_stage,
                vk::DependencyFlags::empty(),
                &[vk::MemoryBarrier::default()
                    .src_access_mask(src_access)
                    .dst_access_mask(dst_access)],
                &[],
                &[],
            );
            // Here the renderer would draw: vkCmdDrawIndirectCount(recorded.device().draws,
            // 0, draws, draw_count_offset, draw_count, 16) from the vertex buffer
            // recorded.device().positions.
            renderer.finish_copies_and_wait(cmd)?;
            recorded.status()
        };
        println!(
            "adaptive, recorded, frame {frame}: room for {capacity} vertices, {} needed, {} of {} curves did not fit",
            status.needed_vertices,
            status.curves_not_fitted,
            curves.len()
        );
        if status.is_complete() {
            assert_eq!(frame, 1, "16 vertices are too few for these curves");
            return Ok(());
        }
        capacity = status.needed_vertices;
    }
    Err("the second frame had room for every vertex and still did not fit".into())
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // SAFETY: the device is idle (waited for below) and nothing else uses these objects.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_command_pool(self.pool, None);
            self.device.destroy_device(None);
            self.instance.destroy_instance(None);
        }
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let renderer = Renderer::new()?;
    // Lend the renderer's handles; curvetess destroys none of them.
    let handles = ExternalHandles {
        entry: renderer.entry.clone(),
        instance: renderer.instance.clone(),
        physical_device: renderer.physical,
        device: renderer.device.clone(),
        queue_family: renderer.family,
        queue: renderer.queue,
        allocator: None,
    };
    // SAFETY: the handles are valid and outlive the context (it is dropped before `renderer`).
    let ctx = Arc::new(unsafe { GpuContext::from_external(handles, false)? });
    let mut tess = Tessellator::new(ctx)?;

    let curves = vec![
        Curve::bezier(vec![
            vec![0.0, 0.0],
            vec![1.0, 2.0],
            vec![3.0, 2.0],
            vec![4.0, 0.0],
        ])?,
        Curve::nurbs(
            2,
            vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            vec![vec![1.0, 0.0], vec![1.0, 1.0], vec![0.0, 1.0]],
            vec![1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0],
        )?,
    ];
    let samples = [33, 65];

    // The renderer's own vertex format: vec2 position, float t, vec3 tangent (dp/dt),
    // 24 bytes, in a buffer of its own that holds other data in its first 100 bytes.
    let layout = VertexLayout {
        stride: 24,
        position: Position {
            offset: 0,
            components: 2,
        },
        param: Some(8),
        first_derivative: Some(12),
        second_derivative: None,
    };
    const OFFSET: u64 = 100;
    let vertices: u64 = samples.iter().map(|&n| n as u64).sum();
    let size = OFFSET + layout.bytes_for(vertices);
    let (vertex_buffer, memory) = renderer.host_buffer_for(
        size,
        vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let options = TessellateOptions {
        derivatives: layout.derivatives(),
        ..Default::default()
    };
    let target = CallerBuffer {
        buffer: vertex_buffer,
        size,
        offset: OFFSET,
        layout,
    };
    // SAFETY: the buffer is the renderer's, on the lent device, with storage usage and
    // `size` bytes; it outlives the job (destroyed after the job is dropped).
    let job = unsafe { tess.prepare_into(&curves, &samples, &options, &target)? };

    // SAFETY: the renderer's command buffer records curvetess's dispatches and the
    // documented barrier; the job and buffer outlive the submission (waited for below).
    unsafe {
        let device = &renderer.device;
        let mapped = device.map_memory(memory, 0, size, vk::MemoryMapFlags::empty())? as *mut u8;
        // The renderer's own bytes before the vertices, which the job must leave.
        std::ptr::write_bytes(mapped, 0x5A, OFFSET as usize);
        let cmd = renderer.begin_commands()?;
        tess.record(&job, cmd);
        // Before drawing from the buffer (bound as a vertex buffer at offset OFFSET,
        // stride 24), a renderer inserts this barrier; here the host reads the vertices
        // too.
        let (src_stage, src_access, dst_stage, dst_access) = VERTEX_INPUT_BARRIER;
        let to_vertex = vk::MemoryBarrier::default()
            .src_access_mask(src_access)
            .dst_access_mask(dst_access | vk::AccessFlags::HOST_READ);
        device.cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage | vk::PipelineStageFlags::HOST,
            vk::DependencyFlags::empty(),
            &[to_vertex],
            &[],
            &[],
        );
        renderer.finish_copies_and_wait(cmd)?;

        let bytes = std::slice::from_raw_parts(mapped as *const u8, size as usize);
        assert!(bytes[..OFFSET as usize].iter().all(|&b| b == 0x5A));
        let f = |at: usize| f32::from_ne_bytes(bytes[at..at + 4].try_into().unwrap()) as f64;
        for (i, curve) in curves.iter().enumerate() {
            let first = job.curve_first()[i] as usize;
            let count = job.curve_count()[i] as usize;
            let (mut worst, mut worst_tangent) = (0.0f64, 0.0f64);
            for v in first..first + count {
                let at = OFFSET as usize + v * layout.stride as usize;
                let t = f(at + 8);
                let d = curve.eval_derivs(t);
                let (p, d1) = (d.point, d.d1);
                worst = worst.max((p.x - f(at)).abs().max((p.y - f(at + 4)).abs()));
                let tangent = (0..3).map(|k| (d1[k] - f(at + 12 + 4 * k)).abs());
                worst_tangent = worst_tangent.max(tangent.fold(0.0, f64::max) / d1.length());
            }
            println!(
                "curve {i} ({}): {count} vertices from {first} in the renderer's layout, largest \
                 difference to the f64 reference {worst:.2e} (tangent, relative: {worst_tangent:.2e})",
                curve.kind()
            );
            assert!(worst < 1e-5 && worst_tangent < 1e-5);
        }
        device.unmap_memory(memory);

        // Draw them: the world box [-0.5, 4.5] × [-0.5, 2.5] onto 64 × 64 pixels.
        let (scale, move_to) = ([2.0 / 5.0, 2.0 / 3.0], [-0.5, -0.5]);
        let world_to_clip = [
            scale[0],
            scale[1],
            -1.0 - move_to[0] * scale[0],
            -1.0 - move_to[1] * scale[1],
        ];
        let strips: Vec<(u32, u32)> = (0..curves.len())
            .map(|i| (job.curve_first()[i], job.curve_count()[i]))
            .collect();
        let lit = draw_line_strips(
            &renderer,
            vertex_buffer,
            OFFSET,
            layout.stride,
            &strips,
            world_to_clip,
        )?;
        // Where the f64 reference says the curves are, a pixel is lit within one of it;
        // no lit pixel is further than two from the curves.
        let pixel_of = |x: f64, y: f64| {
            let cx = x * world_to_clip[0] as f64 + world_to_clip[2] as f64;
            let cy = y * world_to_clip[1] as f64 + world_to_clip[3] as f64;
            // Clip y up (WGSL), rows down.
            ((cx + 1.0) * 32.0, (1.0 - cy) * 32.0)
        };
        let mut on_curve = Vec::new();
        for curve in &curves {
            for k in 0..=400 {
                let p = curve.eval(k as f64 / 400.0);
                on_curve.push(pixel_of(p.x, p.y));
            }
        }
        let near = |px: f64, py: f64, r: f64| {
            on_curve
                .iter()
                .any(|&(x, y)| (x - px).abs() <= r && (y - py).abs() <= r)
        };
        let lit_at = |x: i64, y: i64| {
            (0..64).contains(&x) && (0..64).contains(&y) && lit[(y * 64 + x) as usize]
        };
        for &(x, y) in on_curve.iter().step_by(10) {
            let (x, y) = (x.floor() as i64, y.floor() as i64);
            let found = (-1..=1).any(|dy| (-1..=1).any(|dx| lit_at(x + dx, y + dy)));
            assert!(found, "no stroke drawn near pixel ({x}, {y})");
        }
        let count = lit.iter().filter(|&&l| l).count();
        for (i, _) in lit.iter().enumerate().filter(|(_, l)| **l) {
            let (x, y) = ((i % 64) as f64 + 0.5, (i / 64) as f64 + 0.5);
            assert!(
                near(x, y, 2.0),
                "pixel ({x}, {y}) lit away from every curve"
            );
        }
        println!("drawn from the renderer's buffer: {count} of 4096 pixels lit, all on the curves");
    }
    drop(job);
    // SAFETY: the job that referred to the buffer is dropped and its submission finished.
    unsafe {
        renderer.device.destroy_buffer(vertex_buffer, None);
        renderer.device.free_memory(memory, None);
    }
    adaptive_from_the_device(&renderer, &mut tess, &curves)?;
    adaptive_recorded(&renderer, &mut tess, &curves)?;
    fills_in_the_renderers_pass(&renderer, &mut tess)?;
    // curvetess's objects go first; the renderer's device after.
    drop(tess);
    Ok(())
}

/// Shapes filled in the renderer's own render pass: curvetess's fill pipelines made for it,
/// the geometry recorded into the renderer's command buffer, the picture checked pixel by
/// pixel (with one sample, a pixel is covered exactly when its centre is inside).
fn fills_in_the_renderers_pass(
    renderer: &Renderer,
    tess: &mut Tessellator,
) -> Result<(), Box<dyn Error>> {
    const SIZE: u32 = 48;
    let ctx = tess.context().clone();
    let samples = vk::SampleCountFlags::TYPE_1;
    let colour_format = vk::Format::B8G8R8A8_UNORM;
    let stencil = stencil_format(&ctx, samples).ok_or("no stencil format")?;
    // An even-odd star, its centre a hole, and a half-transparent blue square over it.
    let star = Subpath {
        start: [24.0, 2.0],
        segments: [[38.0, 44.0], [2.0, 16.0], [46.0, 16.0], [10.0, 44.0]]
            .map(|to| Segment::Line { to })
            .to_vec(),
        closed: true,
    };
    let square = Subpath {
        start: [30.0, 30.0],
        segments: [[46.0, 30.0], [46.0, 46.0], [30.0, 46.0]]
            .map(|to| Segment::Line { to })
            .to_vec(),
        closed: true,
    };
    let shapes = [
        Shape::filled(
            Path {
                subpaths: vec![star.clone()],
            },
            Fill {
                paint: Color::rgb8(200, 30, 30).into(),
                opacity: 1.0,
                rule: FillRule::EvenOdd,
            },
        ),
        Shape::filled(
            Path {
                subpaths: vec![square],
            },
            Fill {
                paint: Color::rgb8(0, 0, 255).into(),
                opacity: 0.5,
                rule: FillRule::NonZero,
            },
        ),
    ];
    let device = &renderer.device;
    // SAFETY: every object is the renderer's, created on its device and destroyed at the
    // end of this block, after the submission using them has been waited for; the
    // pipelines are made for the pass's subpass 0 (one blendable UNORM colour attachment
    // and a stencil attachment, one sample) and the geometry is recorded inside it.
    unsafe {
        let colour = renderer.image(
            colour_format,
            SIZE,
            samples,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        )?;
        let stencil_aspect = if stencil == vk::Format::S8_UINT {
            vk::ImageAspectFlags::STENCIL
        } else {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        };
        let stencil_image = renderer.image(
            stencil,
            SIZE,
            samples,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            stencil_aspect,
        )?;
        let views = [colour.view, stencil_image.view];
        let attachments = [
            vk::AttachmentDescription::default()
                .format(colour_format)
                .samples(samples)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            vk::AttachmentDescription::default()
                .format(stencil)
                .samples(samples)
                .load_op(vk::AttachmentLoadOp::DONT_CARE)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .stencil_load_op(vk::AttachmentLoadOp::CLEAR)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
        ];
        let colour_ref = [vk::AttachmentReference::default()
            .attachment(0)
            .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)];
        let stencil_ref = vk::AttachmentReference::default()
            .attachment(1)
            .layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
        let subpass = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&colour_ref)
            .depth_stencil_attachment(&stencil_ref)];
        let dependency = [vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
        let render_pass = device.create_render_pass(
            &vk::RenderPassCreateInfo::default()
                .attachments(&attachments)
                .subpasses(&subpass)
                .dependencies(&dependency),
            None,
        )?;
        let framebuffer = device.create_framebuffer(
            &vk::FramebufferCreateInfo::default()
                .render_pass(render_pass)
                .attachments(&views)
                .width(SIZE)
                .height(SIZE)
                .layers(1),
            None,
        )?;
        let pipes = FillPipelines::new(&ctx, render_pass, 0, samples, colour_format)?;
        let options = FillOptions {
            width: SIZE,
            height: SIZE,
            ..Default::default()
        };
        let geometry = FillGeometry::prepare(tess, &pipes, &shapes, &options)?;
        let (readback, readback_memory) = renderer.host_buffer((SIZE * SIZE * 4) as u64)?;

        let cmd = renderer.begin_commands()?;
        // The tessellation ran in curvetess's own submission: its writes reach the
        // renderer's vertex input through this barrier, before the pass.
        let (src_stage, src_access, dst_stage, dst_access) = VERTEX_INPUT_BARRIER;
        device.cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            vk::DependencyFlags::empty(),
            &[vk::MemoryBarrier::default()
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)],
            &[],
            &[],
        );
        // Groups with an opacity draw their layers first, outside the pass.
        geometry.record_groups(&pipes, cmd);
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
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D {
                width: SIZE,
                height: SIZE,
            },
        };
        device.cmd_begin_render_pass(
            cmd,
            &vk::RenderPassBeginInfo::default()
                .render_pass(render_pass)
                .framebuffer(framebuffer)
                .render_area(area)
                .clear_values(&clears),
            vk::SubpassContents::INLINE,
        );
        device.cmd_set_viewport(
            cmd,
            0,
            &[vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: SIZE as f32,
                height: SIZE as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }],
        );
        device.cmd_set_scissor(cmd, 0, &[area]);
        geometry.record(&pipes, cmd);
        device.cmd_end_render_pass(cmd);
        renderer.record_copy_to_buffer(cmd, colour.image, readback, SIZE);
        renderer.finish_copies_and_wait(cmd)?;
        let bytes = (SIZE * SIZE * 4) as usize;
        let mapped = device.map_memory(
            readback_memory,
            0,
            bytes as u64,
            vk::MemoryMapFlags::empty(),
        )?;
        let pixels = std::slice::from_raw_parts(mapped as *const u8, bytes).to_vec();
        device.unmap_memory(readback_memory);
        let fans = geometry.plan().draws.len();
        drop(geometry);
        drop(pipes);
        device.destroy_buffer(readback, None);
        device.free_memory(readback_memory, None);
        device.destroy_framebuffer(framebuffer, None);
        device.destroy_render_pass(render_pass, None);
        renderer.destroy_image(colour);
        renderer.destroy_image(stencil_image);

        // Each pixel against the geometry: the star's winding at the pixel centre (even-odd:
        // odd is inside), the square over it, blended premultiplied in encoded values.
        let winding = |x: f64, y: f64, sub: &Subpath| {
            let mut points = vec![sub.start];
            points.extend(sub.segments.iter().map(|s| s.end()));
            let mut w = 0i32;
            let mut near_edge = false;
            for (i, a) in points.iter().enumerate() {
                let b = points[(i + 1) % points.len()];
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let t = (((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                let (px, py) = (a[0] + t * dx - x, a[1] + t * dy - y);
                near_edge |= px.hypot(py) < 0.5;
                if (a[1] <= y) != (b[1] <= y) {
                    let cross = a[0] + (y - a[1]) / (b[1] - a[1]) * dx;
                    if cross > x {
                        w += if b[1] > a[1] { 1 } else { -1 };
                    }
                }
            }
            (w, near_edge)
        };
        let mut checked = 0;
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let (w, near_star) = winding(cx, cy, &star);
                let in_square = (30.0..46.0).contains(&cx) && (30.0..46.0).contains(&cy);
                let near_square = [30.0, 46.0]
                    .iter()
                    .any(|&e: &f64| (cx - e).abs() < 0.5 || (cy - e).abs() < 0.5);
                if near_star || near_square {
                    continue;
                }
                let i = ((y * SIZE + x) * 4) as usize;
                let got = [pixels[i], pixels[i + 1], pixels[i + 2], pixels[i + 3]];
                // BGRA, premultiplied.
                let star_colour = if w % 2 != 0 {
                    [30.0, 30.0, 200.0, 255.0]
                } else {
                    [0.0; 4]
                };
                let want: [f64; 4] = if in_square {
                    let blue = [255.0 * 0.5, 0.0, 0.0, 255.0 * 0.5];
                    std::array::from_fn(|c| blue[c] + star_colour[c] * 0.5)
                } else {
                    star_colour
                };
                for c in 0..4 {
                    assert!(
                        (got[c] as f64 - want[c]).abs() <= 1.0,
                        "fill pixel ({x}, {y}): {got:?}, not {want:?}"
                    );
                }
                checked += 1;
            }
        }
        println!(
            "filled in the renderer's pass: {fans} fans, {checked} of {} pixels checked exactly",
            SIZE * SIZE
        );
        assert!(checked > (SIZE * SIZE / 2) as usize);
    }
    Ok(())
}
