//! Compute pipelines built from the reflected shader table: descriptor set layout and
//! push-constant range come from [`ShaderModuleInfo`], never restated by hand; pipelines
//! are specialised per (degree, mapping, passes, output layout) and cached.

use super::context::GpuContext;
use super::error::{GpuResult, vk_error};
use super::shaders::{BindingKind, ShaderModuleInfo};
use crate::packing::interface::{Mapping, spec};
use crate::packing::layout::VertexLayout;
use ash::vk;
use std::collections::HashMap;
use std::ffi::CString;

/// The specialisation constants of one pipeline (the ids of [`spec`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Specialization {
    /// Polynomial degree of the dispatch's curves.
    pub degree: u32,
    /// Work-to-invocation mapping.
    pub mapping: Mapping,
    /// Pass of a multi-pass kernel (0 otherwise).
    pub pass: u32,
    /// Samples per invocation of a uniform kernel
    /// ([`crate::packing::interface::samples_per_item`]; 1 where the kernel has no such runs).
    pub samples_per_item: u32,
    /// Uniform kernels writing the caller's vertex layout; `None`: their own outputs.
    pub layout: Option<VertexLayout>,
}

impl Specialization {
    /// Pass `pass` of a kernel that has no uniform sample runs (adaptive, scan).
    pub fn for_pass(degree: u32, pass: u32) -> Self {
        Specialization {
            degree,
            mapping: Mapping::PerCurve,
            pass,
            samples_per_item: 1,
            layout: None,
        }
    }
}

/// The kernels of one device, each created on first use and kept with its pipelines.
#[derive(Default)]
pub(crate) struct KernelCache {
    kernels: HashMap<&'static str, Kernel>,
}

impl KernelCache {
    /// The kernel of `info`, created now if this is its first use.
    pub(crate) fn get(
        &mut self,
        ctx: &GpuContext,
        info: &'static ShaderModuleInfo,
    ) -> GpuResult<&mut Kernel> {
        use std::collections::hash_map::Entry;
        match self.kernels.entry(info.name) {
            Entry::Occupied(e) => Ok(e.into_mut()),
            Entry::Vacant(e) => Ok(e.insert(Kernel::new(ctx, info)?)),
        }
    }

    /// Destroys every kernel.
    ///
    /// # Safety
    /// No command buffer that uses one of their pipelines may be pending.
    pub(crate) unsafe fn destroy(&mut self, ctx: &GpuContext) {
        for (_, mut k) in self.kernels.drain() {
            // SAFETY: guaranteed by the caller.
            unsafe { k.destroy(ctx) };
        }
    }
}

/// One compute shader with its layouts and its specialised pipelines.
pub struct Kernel {
    /// The reflected module.
    pub info: &'static ShaderModuleInfo,
    module: vk::ShaderModule,
    /// Layout of descriptor set 0.
    pub set_layout: vk::DescriptorSetLayout,
    /// Pipeline layout (set 0 + push constants).
    pub layout: vk::PipelineLayout,
    pipelines: HashMap<Specialization, vk::Pipeline>,
    entry: CString,
}

impl Kernel {
    /// Creates the module and layouts of `info`.
    pub fn new(ctx: &GpuContext, info: &'static ShaderModuleInfo) -> GpuResult<Kernel> {
        let device = ctx.device();
        let code = vk::ShaderModuleCreateInfo::default().code(info.spirv);
        // SAFETY: the SPIR-V was produced by glslang and validated by naga at build time.
        let module = unsafe { device.create_shader_module(&code, None) }
            .map_err(vk_error("vkCreateShaderModule"))?;
        let (set_layout, layout) =
            match reflected_layouts(device, info, vk::ShaderStageFlags::COMPUTE) {
                Ok(l) => l,
                Err(e) => {
                    // SAFETY: the module is not used by anything yet.
                    unsafe { device.destroy_shader_module(module, None) };
                    return Err(e);
                }
            };
        let entry = CString::new(info.entry_point).unwrap_or_else(|_| c"main".to_owned());
        Ok(Kernel {
            info,
            module,
            set_layout,
            layout,
            pipelines: HashMap::new(),
            entry,
        })
    }

    /// The pipeline specialised by `spec`, created on first use. Only the specialisation
    /// constants the module declares are passed.
    pub fn pipeline(&mut self, ctx: &GpuContext, spec: Specialization) -> GpuResult<vk::Pipeline> {
        if let Some(&p) = self.pipelines.get(&spec) {
            return Ok(p);
        }
        let mut constants = vec![
            (spec::DEGREE, spec.degree),
            (spec::MAPPING, spec.mapping as u32),
            (spec::PASS, spec.pass),
            (spec::SAMPLES_PER_ITEM, spec.samples_per_item),
        ];
        if let Some(layout) = spec.layout {
            constants.extend(layout.spec_constants());
        }
        constants.retain(|(id, _)| self.info.spec_constants.iter().any(|c| c.id == *id));
        let data: Vec<u32> = constants.iter().map(|&(_, v)| v).collect();
        let entries: Vec<vk::SpecializationMapEntry> = constants
            .iter()
            .enumerate()
            .map(|(i, &(id, _))| vk::SpecializationMapEntry {
                constant_id: id,
                offset: 4 * i as u32,
                size: 4,
            })
            .collect();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(bytemuck::cast_slice(&data));
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(self.module)
            .name(&self.entry)
            .specialization_info(&spec_info);
        let create = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(self.layout);
        // SAFETY: module, layout and specialisation data are valid for the call.
        let pipeline = unsafe {
            ctx.device()
                .create_compute_pipelines(ctx.pipeline_cache(), &[create], None)
        }
        .map_err(|(_, e)| vk_error("vkCreateComputePipelines")(e))?[0];
        self.pipelines.insert(spec, pipeline);
        Ok(pipeline)
    }

    /// Allocates a descriptor set of this kernel's layout from `pool` and points binding `b`
    /// at `ranges[b] = (buffer, offset, range)` (storage buffers).
    pub fn storage_set(
        &self,
        ctx: &GpuContext,
        pool: vk::DescriptorPool,
        ranges: &[(vk::Buffer, u64, u64)],
    ) -> GpuResult<vk::DescriptorSet> {
        let layouts = [self.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the caller sized the pool for the sets it allocates.
        let set = unsafe { ctx.device().allocate_descriptor_sets(&alloc) }
            .map_err(vk_error("vkAllocateDescriptorSets"))?[0];
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = ranges
            .iter()
            .map(|&(buffer, offset, range)| {
                [vk::DescriptorBufferInfo {
                    buffer,
                    offset,
                    range: range.max(4),
                }]
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = infos
            .iter()
            .enumerate()
            .map(|(b, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(b as u32)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: the set and buffers are valid; the caller keeps every range inside its buffer.
        unsafe { ctx.device().update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }

    /// Destroys the pipelines, layouts and module.
    ///
    /// # Safety
    /// No command buffer using them may still be pending.
    pub unsafe fn destroy(&mut self, ctx: &GpuContext) {
        let device = ctx.device();
        // SAFETY: the caller guarantees the GPU no longer uses these objects.
        unsafe {
            for (_, p) in self.pipelines.drain() {
                device.destroy_pipeline(p, None);
            }
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
            device.destroy_shader_module(self.module, None);
        }
    }
}

/// The descriptor set layout of set 0 and the pipeline layout (set 0 + the push-constant
/// range) of a module, both from its reflected bindings and push-constant size, for the
/// shader stages `stage`. The caller destroys both.
pub fn reflected_layouts(
    device: &ash::Device,
    info: &ShaderModuleInfo,
    stage: vk::ShaderStageFlags,
) -> GpuResult<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let bindings: Vec<vk::DescriptorSetLayoutBinding> = info
        .bindings
        .iter()
        .filter(|b| b.set == 0)
        .map(|b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b.binding)
                .descriptor_type(descriptor_type(b.kind))
                .descriptor_count(1)
                .stage_flags(stage)
        })
        .collect();
    let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: valid create info; the caller destroys the layout.
    let set_layout = unsafe { device.create_descriptor_set_layout(&set_info, None) }
        .map_err(vk_error("vkCreateDescriptorSetLayout"))?;
    let ranges = [vk::PushConstantRange {
        stage_flags: stage,
        offset: 0,
        size: info.push_constant_size,
    }];
    let layouts = [set_layout];
    let layout_info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&layouts)
        .push_constant_ranges(if info.push_constant_size > 0 {
            &ranges
        } else {
            &[]
        });
    // SAFETY: valid create info; the caller destroys the layout.
    match unsafe { device.create_pipeline_layout(&layout_info, None) } {
        Ok(layout) => Ok((set_layout, layout)),
        Err(e) => {
            // SAFETY: the set layout is not used by anything yet.
            unsafe { device.destroy_descriptor_set_layout(set_layout, None) };
            Err(vk_error("vkCreatePipelineLayout")(e))
        }
    }
}

/// The descriptor type of a reflected binding.
pub fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::Uniform => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::StorageReadOnly | BindingKind::StorageReadWrite => {
            vk::DescriptorType::STORAGE_BUFFER
        }
        BindingKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
    }
}
