//! The renderer's Vulkan objects that live as long as it does: two compatible render
//! passes (one clears the target, one keeps what earlier passes drew), the stroke
//! expansion and resolve compute pipelines, and the graphics pipelines (triangles with a paint per
//! vertex: strokes and fills; line strips straight from a positions buffer: hairlines),
//! each twice: opaque (no blending) and blended (straight alpha). Opaque paints use the
//! first: blending multisampled targets costs lavapipe three times the time. Blended
//! strokes have a third, [`Pipelines::strokes_once`], which paints each sample once per
//! curve.
//! Descriptor set layouts and push-constant ranges come from the reflected shader table,
//! never restated by hand.

use super::interface::DrawVertex;
use super::target::FORMAT;
use crate::gpu::GpuContext;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::pipelines::reflected_layouts;
use crate::gpu::shaders::{self, ShaderModuleInfo};
use ash::vk;
use std::ffi::CString;
use std::sync::Arc;

/// A pipeline with its layouts.
pub struct Pipe {
    /// The pipeline (graphics: without blending).
    pub pipeline: vk::Pipeline,
    /// Graphics: the same with straight-alpha blending (null for compute).
    pub blended: vk::Pipeline,
    /// Its layout (set 0 + push constants).
    pub layout: vk::PipelineLayout,
    /// Layout of set 0.
    pub set_layout: vk::DescriptorSetLayout,
    /// The reflected module whose bindings set 0 has.
    pub info: &'static ShaderModuleInfo,
}

impl Pipe {
    /// Records one dispatch of this compute pipeline, already bound: `set` as set 0,
    /// `constants` as its push constants, `groups` workgroups.
    ///
    /// # Safety
    /// `cmd` is recording outside a render pass with this pipeline bound; `set` was written
    /// for its set layout, every buffer in it stays alive until the commands finish, and
    /// the kernel's reads and writes with `constants` and `groups` lie within them.
    pub(super) unsafe fn record_dispatch(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        set: vk::DescriptorSet,
        constants: &[u8],
        groups: [u32; 3],
    ) {
        let compute = vk::PipelineBindPoint::COMPUTE;
        // SAFETY: as the caller guarantees.
        unsafe {
            device.cmd_bind_descriptor_sets(cmd, compute, self.layout, 0, &[set], &[]);
            let stage = vk::ShaderStageFlags::COMPUTE;
            device.cmd_push_constants(cmd, self.layout, stage, 0, constants);
            device.cmd_dispatch(cmd, groups[0], groups[1], groups[2]);
        }
    }
}

/// Everything [`super::Renderer`] creates once; destroyed on drop, which must wait until
/// no command buffer using it is pending.
pub struct Pipelines {
    /// Clears the target, then draws.
    pub clear_pass: vk::RenderPass,
    /// Draws over what the target holds.
    pub load_pass: vk::RenderPass,
    /// Stroke expansion (f32 positions).
    pub expand: Pipe,
    /// The resolve of the target into the readback buffer.
    pub resolve: Pipe,
    /// Triangles of [`DrawVertex`].
    pub triangles: Pipe,
    /// Triangles of [`DrawVertex`], blended where the depth differs from the vertex's, then
    /// writing it: one curve's triangles all have its depth (its order), so where they
    /// overlap (a seam, the round joins of a tight turn, a curve crossing itself) the
    /// sample is painted once, as SVG paints one stroke; the next curve's depth differs.
    /// With the layout and set of `triangles`.
    pub strokes_once: vk::Pipeline,
    /// Line strips of `(x, y, z, t)` vertices.
    pub hairlines: Pipe,
    modules: Vec<vk::ShaderModule>,
    ctx: Arc<GpuContext>,
}

/// Objects created so far, destroyed if a later step fails.
#[derive(Default)]
pub(super) struct Partial {
    pub(super) passes: Vec<vk::RenderPass>,
    pub(super) modules: Vec<vk::ShaderModule>,
    pub(super) set_layouts: Vec<vk::DescriptorSetLayout>,
    pub(super) layouts: Vec<vk::PipelineLayout>,
    pub(super) pipelines: Vec<vk::Pipeline>,
}

impl Partial {
    /// A shader module of `info`'s SPIR-V, destroyed with the rest on failure.
    pub(super) fn module(
        &mut self,
        device: &ash::Device,
        info: &ShaderModuleInfo,
    ) -> GpuResult<vk::ShaderModule> {
        let code = vk::ShaderModuleCreateInfo::default().code(info.spirv);
        // SAFETY: the SPIR-V was produced by glslang and validated by naga at build time.
        let m = unsafe { device.create_shader_module(&code, None) }
            .map_err(vk_error("vkCreateShaderModule"))?;
        self.modules.push(m);
        Ok(m)
    }
}

impl Partial {
    /// # Safety
    /// None of the objects may be in use.
    pub(super) unsafe fn destroy(self, device: &ash::Device) {
        // SAFETY: the caller guarantees nothing uses these objects.
        unsafe {
            for p in self.pipelines {
                device.destroy_pipeline(p, None);
            }
            for l in self.layouts {
                device.destroy_pipeline_layout(l, None);
            }
            for l in self.set_layouts {
                device.destroy_descriptor_set_layout(l, None);
            }
            for m in self.modules {
                device.destroy_shader_module(m, None);
            }
            for p in self.passes {
                device.destroy_render_pass(p, None);
            }
        }
    }
}

impl Pipelines {
    /// Creates the render passes and pipelines for `samples` samples per pixel and a
    /// depth attachment of `depth`.
    pub fn new(
        ctx: &Arc<GpuContext>,
        samples: vk::SampleCountFlags,
        depth: vk::Format,
    ) -> GpuResult<Pipelines> {
        let mut partial = Partial::default();
        match build(ctx, samples, depth, &mut partial) {
            Ok(p) => Ok(p),
            Err(e) => {
                // SAFETY: nothing was recorded with these objects.
                unsafe { partial.destroy(ctx.device()) };
                Err(e)
            }
        }
    }
}

impl Drop for Pipelines {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: the owner (the renderer) drops the pipelines only after waiting for its
        // last frame, so no command buffer using them is pending.
        unsafe {
            device.destroy_pipeline(self.strokes_once, None);
            for pipe in [
                &self.expand,
                &self.resolve,
                &self.triangles,
                &self.hairlines,
            ] {
                device.destroy_pipeline(pipe.pipeline, None);
                if pipe.blended != vk::Pipeline::null() {
                    device.destroy_pipeline(pipe.blended, None);
                }
                device.destroy_pipeline_layout(pipe.layout, None);
                device.destroy_descriptor_set_layout(pipe.set_layout, None);
            }
            for m in self.modules.drain(..) {
                device.destroy_shader_module(m, None);
            }
            device.destroy_render_pass(self.clear_pass, None);
            device.destroy_render_pass(self.load_pass, None);
        }
    }
}

fn build(
    ctx: &Arc<GpuContext>,
    samples: vk::SampleCountFlags,
    depth: vk::Format,
    partial: &mut Partial,
) -> GpuResult<Pipelines> {
    let device = ctx.device();
    let clear_pass = render_pass(device, true, samples, depth)?;
    partial.passes.push(clear_pass);
    let load_pass = render_pass(device, false, samples, depth)?;
    partial.passes.push(load_pass);

    let module = |partial: &mut Partial, info: &ShaderModuleInfo| partial.module(device, info);
    let expand = compute_pipe(ctx, partial, &shaders::STROKE_EXPAND_F32)?;
    let resolve = compute_pipe(ctx, partial, &shaders::RENDER_RESOLVE)?;

    // Graphics.
    let frag_info = &shaders::RENDER_CURVE_FRAG;
    let frag = module(partial, frag_info)?;
    let tri_info = &shaders::RENDER_STROKE_VERT;
    let tri_vert = module(partial, tri_info)?;
    let (tri_set, tri_layout) = layouts(device, partial, tri_info, vk::ShaderStageFlags::VERTEX)?;
    let hair_info = &shaders::RENDER_HAIRLINE_VERT;
    let hair_vert = module(partial, hair_info)?;
    let (hair_set, hair_layout) =
        layouts(device, partial, hair_info, vk::ShaderStageFlags::VERTEX)?;

    let tri_bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<DrawVertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let tri_attributes = [
        vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: std::mem::offset_of!(DrawVertex, ndc) as u32,
        },
        vk::VertexInputAttributeDescription {
            location: 1,
            binding: 0,
            format: vk::Format::R32_UINT,
            offset: std::mem::offset_of!(DrawVertex, paint) as u32,
        },
    ];
    let hair_bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: 16,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let hair_attributes = [vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 0,
    }];
    // Every pipeline but `strokes_once` leaves the depth alone.
    let no_depth = vk::PipelineDepthStencilStateCreateInfo::default();
    let once = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::NOT_EQUAL);
    let tri_desc = |blend, depth| GraphicsDesc {
        vertex: tri_vert,
        vertex_entry: tri_info.entry_point,
        fragment: frag,
        fragment_entry: frag_info.entry_point,
        layout: tri_layout,
        bindings: &tri_bindings,
        attributes: &tri_attributes,
        topology: vk::PrimitiveTopology::TRIANGLE_LIST,
        restart: false,
        blend,
        stencil: Some(depth),
    };
    let hair_desc = |blend| GraphicsDesc {
        vertex: hair_vert,
        vertex_entry: hair_info.entry_point,
        fragment: frag,
        fragment_entry: frag_info.entry_point,
        layout: hair_layout,
        bindings: &hair_bindings,
        attributes: &hair_attributes,
        topology: vk::PrimitiveTopology::LINE_STRIP,
        restart: true,
        blend,
        stencil: Some(no_depth),
    };
    let mut make = |desc: GraphicsDesc| -> GpuResult<vk::Pipeline> {
        let p = graphics(device, ctx.pipeline_cache(), clear_pass, samples, desc)?;
        partial.pipelines.push(p);
        Ok(p)
    };
    let triangles = make(tri_desc(Blend::Opaque, no_depth))?;
    let triangles_blended = make(tri_desc(Blend::Straight, no_depth))?;
    let strokes_once = make(tri_desc(Blend::Straight, once))?;
    let hairlines = make(hair_desc(Blend::Opaque))?;
    let hairlines_blended = make(hair_desc(Blend::Straight))?;
    Ok(Pipelines {
        ctx: ctx.clone(),
        clear_pass,
        load_pass,
        expand,
        resolve,
        strokes_once,
        triangles: Pipe {
            pipeline: triangles,
            blended: triangles_blended,
            layout: tri_layout,
            set_layout: tri_set,
            info: tri_info,
        },
        hairlines: Pipe {
            pipeline: hairlines,
            blended: hairlines_blended,
            layout: hair_layout,
            set_layout: hair_set,
            info: hair_info,
        },
        modules: std::mem::take(&mut partial.modules),
    })
}

/// A compute pipeline of `info` with its reflected layouts.
pub(super) fn compute_pipe(
    ctx: &Arc<GpuContext>,
    partial: &mut Partial,
    info: &'static ShaderModuleInfo,
) -> GpuResult<Pipe> {
    let device = ctx.device();
    let module = partial.module(device, info)?;
    let (set_layout, layout) = layouts(device, partial, info, vk::ShaderStageFlags::COMPUTE)?;
    let entry = CString::new(info.entry_point).unwrap_or_else(|_| c"main".to_owned());
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(&entry);
    let create = vk::ComputePipelineCreateInfo::default()
        .stage(stage)
        .layout(layout);
    // SAFETY: module and layout are valid for the call.
    let pipeline =
        unsafe { device.create_compute_pipelines(ctx.pipeline_cache(), &[create], None) }
            .map_err(|(_, e)| vk_error("vkCreateComputePipelines")(e))?[0];
    partial.pipelines.push(pipeline);
    Ok(Pipe {
        pipeline,
        blended: vk::Pipeline::null(),
        layout,
        set_layout,
        info,
    })
}

/// Set 0 and pipeline layout of a module, from its reflected bindings and push constants.
pub(super) fn layouts(
    device: &ash::Device,
    partial: &mut Partial,
    info: &ShaderModuleInfo,
    stage: vk::ShaderStageFlags,
) -> GpuResult<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let (set_layout, layout) = reflected_layouts(device, info, stage)?;
    partial.set_layouts.push(set_layout);
    partial.layouts.push(layout);
    Ok((set_layout, layout))
}

/// One colour attachment of [`FORMAT`] and one depth attachment of `depth`: cleared
/// (`clear`; the depth to 1.0) or loaded, stored, left in their attachment layouts for the
/// next pass (the colour also for the resolve).
fn render_pass(
    device: &ash::Device,
    clear: bool,
    samples: vk::SampleCountFlags,
    depth: vk::Format,
) -> GpuResult<vk::RenderPass> {
    let load = if clear {
        vk::AttachmentLoadOp::CLEAR
    } else {
        vk::AttachmentLoadOp::LOAD
    };
    let depth_layout = vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    let depth_attachment = vk::AttachmentDescription::default()
        .format(depth)
        .samples(samples)
        .load_op(load)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(if clear {
            vk::ImageLayout::UNDEFINED
        } else {
            depth_layout
        })
        .final_layout(depth_layout);
    let attachments = [
        vk::AttachmentDescription::default()
            .format(FORMAT)
            .samples(samples)
            .load_op(if clear {
                vk::AttachmentLoadOp::CLEAR
            } else {
                vk::AttachmentLoadOp::LOAD
            })
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(if clear {
                vk::ImageLayout::UNDEFINED
            } else {
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
            })
            .final_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
        depth_attachment,
    ];
    let colour = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: depth_layout,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour)
        .depth_stencil_attachment(&depth_ref)];
    // Earlier passes' colour and depth writes and the previous frame's resolve (a compute
    // read) come before this pass's loads, clears and writes.
    let tests =
        vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [vk::SubpassDependency {
        src_subpass: vk::SUBPASS_EXTERNAL,
        dst_subpass: 0,
        src_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::COMPUTE_SHADER
            | tests,
        dst_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT | tests,
        src_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_READ
            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dependency_flags: vk::DependencyFlags::empty(),
    }];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: valid create info; destroyed with the pipelines.
    unsafe { device.create_render_pass(&info, None) }.map_err(vk_error("vkCreateRenderPass"))
}

/// How a pipeline's fragments meet the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Blend {
    /// Written as they are.
    Opaque,
    /// Straight alpha over what is there.
    Straight,
    /// Premultiplied alpha over what is there.
    Premultiplied,
    /// No colour written (stencil passes).
    NoColour,
    /// What is there multiplied by the source's alpha, colour and alpha alike (a mask's
    /// step).
    Mask,
}

pub(super) struct GraphicsDesc<'a> {
    pub(super) vertex: vk::ShaderModule,
    pub(super) vertex_entry: &'static str,
    /// The fragment shader; null for a pipeline without one (no colour written).
    pub(super) fragment: vk::ShaderModule,
    pub(super) fragment_entry: &'static str,
    pub(super) layout: vk::PipelineLayout,
    pub(super) bindings: &'a [vk::VertexInputBindingDescription],
    pub(super) attributes: &'a [vk::VertexInputAttributeDescription],
    pub(super) topology: vk::PrimitiveTopology,
    pub(super) restart: bool,
    pub(super) blend: Blend,
    /// The depth and stencil tests and operations, for passes with a depth or stencil
    /// attachment.
    pub(super) stencil: Option<vk::PipelineDepthStencilStateCreateInfo<'a>>,
}

/// A graphics pipeline: no culling, `d.blend`, `d.stencil`, dynamic viewport and scissor,
/// `samples` samples.
pub(super) fn graphics(
    device: &ash::Device,
    cache: vk::PipelineCache,
    render_pass: vk::RenderPass,
    samples: vk::SampleCountFlags,
    d: GraphicsDesc,
) -> GpuResult<vk::Pipeline> {
    graphics_in(device, cache, render_pass, 0, samples, d)
}

/// [`graphics`] for subpass `subpass` of `render_pass`.
pub(super) fn graphics_in(
    device: &ash::Device,
    cache: vk::PipelineCache,
    render_pass: vk::RenderPass,
    subpass: u32,
    samples: vk::SampleCountFlags,
    d: GraphicsDesc,
) -> GpuResult<vk::Pipeline> {
    let vertex_entry = CString::new(d.vertex_entry).unwrap_or_else(|_| c"main".to_owned());
    let fragment_entry = CString::new(d.fragment_entry).unwrap_or_else(|_| c"main".to_owned());
    let all_stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(d.vertex)
            .name(&vertex_entry),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(d.fragment)
            .name(&fragment_entry),
    ];
    // A pipeline that writes no colour (the stencil passes) needs no fragment shader.
    let stages = if d.fragment == vk::ShaderModule::null() {
        &all_stages[..1]
    } else {
        &all_stages[..]
    };
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(d.bindings)
        .vertex_attribute_descriptions(d.attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(d.topology)
        .primitive_restart_enable(d.restart);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
    let src_colour = match d.blend {
        Blend::Premultiplied => vk::BlendFactor::ONE,
        Blend::Mask => vk::BlendFactor::ZERO,
        _ => vk::BlendFactor::SRC_ALPHA,
    };
    let (src_alpha, dst) = match d.blend {
        Blend::Mask => (vk::BlendFactor::ZERO, vk::BlendFactor::SRC_ALPHA),
        _ => (vk::BlendFactor::ONE, vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
    };
    let writes = match d.blend {
        Blend::NoColour => vk::ColorComponentFlags::empty(),
        _ => vk::ColorComponentFlags::RGBA,
    };
    let blend = [vk::PipelineColorBlendAttachmentState::default()
        .blend_enable(matches!(
            d.blend,
            Blend::Straight | Blend::Premultiplied | Blend::Mask
        ))
        .src_color_blend_factor(src_colour)
        .dst_color_blend_factor(dst)
        .color_blend_op(vk::BlendOp::ADD)
        .src_alpha_blend_factor(src_alpha)
        .dst_alpha_blend_factor(dst)
        .alpha_blend_op(vk::BlendOp::ADD)
        .color_write_mask(writes)];
    let blend_state = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
    let dynamic = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic_state = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
    let mut create = vk::GraphicsPipelineCreateInfo::default()
        .stages(stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .color_blend_state(&blend_state)
        .dynamic_state(&dynamic_state)
        .layout(d.layout)
        .render_pass(render_pass)
        .subpass(subpass);
    if let Some(stencil) = d.stencil.as_ref() {
        create = create.depth_stencil_state(stencil);
    }
    // SAFETY: every handle and pointer in the create info is valid for the call.
    unsafe { device.create_graphics_pipelines(cache, &[create], None) }
        .map(|p| p[0])
        .map_err(|(_, e)| vk_error("vkCreateGraphicsPipelines")(e))
}
