//! The device half of the shapes' strokes: one dispatch of the expansion kernel
//! (`stroke_expand_shapes_f32`) over every stroke of a frame, planned on the host by
//! [`super::shape_strokes::plan_shape_strokes`], and the check that refuses strokes too
//! wide for its f32.

use super::fill::{FillPipelines, VERTEX_STRIDE};
use super::interface::DrawVertex;
use super::options::RenderError;
use super::resources::upload;
use super::shape_strokes::ShapeStrokePlan;
use crate::gpu::GpuContext;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::{GpuBuffer, memory_barrier};
use crate::packing::fill::FillPlan;
use crate::path::Shape;
use ash::vk;
use std::sync::Arc;

/// The most bytes of device strokes' triangles a frame expands by default (16 M
/// vertices, [`FillOptions::stroke_vertex_bytes`](super::FillOptions::stroke_vertex_bytes)); a frame that needs more outlines its
/// strokes on the host instead.
pub const STROKE_VERTEX_BYTES: u64 = 256 << 20;

/// The device strokes' triangles, written by the expansion, and their index patterns.
pub(super) struct ExpandedStrokes {
    pub(super) vertices: GpuBuffer,
    pub(super) indices: GpuBuffer,
}

/// Expands `strokes` from the tessellator's `positions` (its first `source` vertices) on
/// the device, in one dispatch (every layer's records, each with its layer's style),
/// submitted and waited for; the triangles in memory for `location`.
pub(super) fn expand_strokes(
    ctx: &Arc<GpuContext>,
    pipes: &FillPipelines,
    (positions, source): (vk::Buffer, u64),
    strokes: &ShapeStrokePlan,
    location: gpu_allocator::MemoryLocation,
) -> Result<ExpandedStrokes, RenderError> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let records = upload(
        ctx,
        "stroke records",
        bytemuck::cast_slice(&strokes.records),
        storage,
    )?;
    let corners = upload(
        ctx,
        "stroke corners",
        bytemuck::cast_slice(&strokes.corners),
        storage,
    )?;
    let styles = upload(
        ctx,
        "stroke styles",
        bytemuck::cast_slice(&strokes.styles()),
        storage,
    )?;
    let indices = upload(
        ctx,
        "stroke index patterns",
        bytemuck::cast_slice(&strokes.indices),
        vk::BufferUsageFlags::INDEX_BUFFER,
    )?;
    let bytes = strokes.vertices * std::mem::size_of::<DrawVertex>() as u64;
    let vertices = GpuBuffer::new(
        ctx,
        "stroke triangles",
        bytes,
        storage | vk::BufferUsageFlags::VERTEX_BUFFER,
        location,
    )?;
    let expand = pipes.expand()?;
    let commands = OneTimeCommands::new(ctx)?;
    let set = commands.storage_set(expand.set_layout)?;
    let bound = [
        (positions, source * VERTEX_STRIDE),
        (records.buffer(), vk::WHOLE_SIZE),
        (vertices.buffer(), vk::WHOLE_SIZE),
        (corners.buffer(), vk::WHOLE_SIZE),
        (styles.buffer(), vk::WHOLE_SIZE),
    ]
    .map(|(buffer, range)| vk::DescriptorBufferInfo {
        buffer,
        offset: 0,
        range,
    });
    let writes: Vec<vk::WriteDescriptorSet> = bound
        .iter()
        .enumerate()
        .map(|(binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(std::slice::from_ref(info))
        })
        .collect();
    let device = ctx.device();
    let local = expand.info.workgroup_size[0].max(1);
    let groups = strokes.dispatch.curve_count.div_ceil(local);
    let gx = groups.min(ctx.info().max_compute_work_group_count[0].max(1));
    let cmd = commands.cmd;
    // SAFETY: the set is new and unused, its buffers alive; the command buffer is new, and
    // everything it records lives until the wait below (or, on an error, until the device
    // is idle). The dispatch reads vertices below `source` of the positions the
    // tessellation wrote (the records come from its counts), the records, corners and
    // styles, and writes each record's slots, which `plan_shape_strokes` placed inside
    // `vertices`.
    let run = unsafe {
        device.update_descriptor_sets(&writes, &[]);
        (|| -> GpuResult<()> {
            ctx.begin_one_time(cmd)?;
            // The tessellation's writes (an earlier submission) before the reads.
            memory_barrier(
                device,
                cmd,
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::SHADER_WRITE,
                ),
                (
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::AccessFlags::SHADER_READ,
                ),
            );
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, expand.pipeline);
            let constants = bytemuck::bytes_of(&strokes.dispatch);
            expand.record_dispatch(device, cmd, set, constants, [gx, groups.div_ceil(gx), 1]);
            // For the draws, and for a host that reads the triangles back (tests).
            let (src_stage, src_access, dst_stage, dst_access) =
                crate::gpu::tessellator::VERTEX_INPUT_BARRIER;
            memory_barrier(
                device,
                cmd,
                (src_stage, src_access),
                (
                    dst_stage | vk::PipelineStageFlags::HOST,
                    dst_access | vk::AccessFlags::HOST_READ,
                ),
            );
            ctx.end_submit_and_wait(cmd, commands.fence)
        })()
    };
    if run.is_err() {
        ctx.wait_idle();
    }
    run?;
    Ok(ExpandedStrokes { vertices, indices })
}

/// The device's stroke triangles of `strokes` from `positions` (uploaded), read back:
/// the check of the shapes' expansion kernel against its CPU counterpart
/// (`super::shape_strokes`' tests).
#[cfg(test)]
pub(crate) fn expand_strokes_on_device(
    pipes: &FillPipelines,
    positions: &[[f32; 4]],
    strokes: &ShapeStrokePlan,
) -> Result<Vec<DrawVertex>, RenderError> {
    let ctx = pipes.context().clone();
    let source = upload(
        &ctx,
        "test positions",
        bytemuck::cast_slice(positions),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let expanded = expand_strokes(
        &ctx,
        pipes,
        (source.buffer(), positions.len() as u64),
        strokes,
        gpu_allocator::MemoryLocation::GpuToCpu,
    )?;
    let bytes = strokes.vertices as usize * std::mem::size_of::<DrawVertex>();
    Ok(expanded
        .vertices
        .mapped()
        .map(|m| bytemuck::pod_collect_to_vec(&m[..bytes]))
        .unwrap_or_default())
}

/// A command pool with one command buffer, a fence and a descriptor pool for one set of
/// five storage buffers, destroyed on drop (after the submission was waited for, or the
/// device went idle).
struct OneTimeCommands {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    descriptors: vk::DescriptorPool,
    ctx: Arc<GpuContext>,
}

impl OneTimeCommands {
    fn new(ctx: &Arc<GpuContext>) -> GpuResult<OneTimeCommands> {
        let device = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue().1)
            .flags(
                vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER
                    | vk::CommandPoolCreateFlags::TRANSIENT,
            );
        // Each object is owned by `made` as soon as it exists, so an error drops the rest.
        let mut made = OneTimeCommands {
            pool: vk::CommandPool::null(),
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            descriptors: vk::DescriptorPool::null(),
            ctx: ctx.clone(),
        };
        // SAFETY: valid create infos on this device; destroyed in Drop.
        unsafe {
            made.pool = device
                .create_command_pool(&info, None)
                .map_err(vk_error("vkCreateCommandPool"))?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(made.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            made.cmd = device
                .allocate_command_buffers(&alloc)
                .map_err(vk_error("vkAllocateCommandBuffers"))?[0];
            made.fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .map_err(vk_error("vkCreateFence"))?;
        }
        made.descriptors = ctx.storage_descriptor_pool(1, 5)?;
        Ok(made)
    }

    /// The pool's one set, of `layout`.
    fn storage_set(&self, layout: vk::DescriptorSetLayout) -> GpuResult<vk::DescriptorSet> {
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.descriptors)
            .set_layouts(&layouts);
        // SAFETY: the pool holds one set of five storage buffers, as the layout asks.
        unsafe { self.ctx.device().allocate_descriptor_sets(&alloc) }
            .map(|sets| sets[0])
            .map_err(vk_error("vkAllocateDescriptorSets"))
    }
}

impl Drop for OneTimeCommands {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: no submission of the command buffer is pending (its owner waited for it,
        // or for the device), so nothing uses these objects; null handles are ignored.
        unsafe {
            device.destroy_descriptor_pool(self.descriptors, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Refuses a device stroke so wide that f32, which the expansion computes in, rounds its
/// outline by more than the tolerance: its offsets reach `reach_px` pixels from the path,
/// where f32 steps by `reach_px · 2⁻²³`.
pub(super) fn check_stroke_reach(
    plan: &FillPlan,
    shapes: &[Shape],
    tolerance_px: f64,
) -> Result<(), RenderError> {
    for layer in &plan.layers {
        let Some(how) = &layer.stroke else {
            continue;
        };
        let step = how.reach_px * f32::EPSILON as f64;
        if step > tolerance_px {
            let site = crate::path::ShapeSite {
                shape: layer.shape,
                id: shapes.get(layer.shape).and_then(|s| s.id.clone()),
                subpath: None,
                segment: None,
            };
            return Err(RenderError::Input(format!(
                "{site}: stroke: it reaches {:.3e} px from its path, where f32 rounds by \
                 {step:.3e} px, more than the tolerance of {tolerance_px} px; use a \
                 narrower stroke or a larger tolerance",
                how.reach_px
            )));
        }
    }
    Ok(())
}
