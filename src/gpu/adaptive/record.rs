//! Recording and submitting the adaptive passes: descriptor sets, dispatches and barriers,
//! the command buffer, fence and timestamps of the two submissions ([`Submitter`]), and the
//! buffers kept from one call to the next ([`Kept`]).

use super::super::context::GpuContext;
use super::super::error::{GpuResult, vk_error};
use super::super::memory::GpuBuffer;
use super::super::pipelines::Kernel;
use crate::packing::adaptive::grid;
use crate::packing::interface::DispatchParams;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// A descriptor set binding whole buffers `(buffer, size)` in order.
pub(super) fn descriptor_set(
    ctx: &GpuContext,
    pool: vk::DescriptorPool,
    kernel: &Kernel,
    buffers: &[(vk::Buffer, u64)],
) -> GpuResult<vk::DescriptorSet> {
    let ranges: Vec<(vk::Buffer, u64, u64)> =
        buffers.iter().map(|&(b, size)| (b, 0, size)).collect();
    kernel.storage_set(ctx, pool, &ranges)
}

/// One group's dispatch of one pass.
pub(super) struct GroupDispatch {
    /// The group's records.
    pub(super) params: DispatchParams,
    /// Its kernel's pipeline, specialised for the group's degree and the pass.
    pub(super) pipeline: vk::Pipeline,
    pub(super) layout: vk::PipelineLayout,
    /// Its kernel's set of the pass.
    pub(super) set: vk::DescriptorSet,
    /// Invocations per workgroup.
    pub(super) workgroup_size: u64,
}

/// Records one dispatch per group, each with its kernel's pipeline of the pass.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
pub(super) unsafe fn record_groups(
    ctx: &GpuContext,
    cmd: vk::CommandBuffer,
    groups: &[GroupDispatch],
    max_x: u64,
) {
    for g in groups {
        let grid = grid(g.params.record_count as u64, g.workgroup_size, max_x);
        // SAFETY: guaranteed by the caller.
        unsafe { record_dispatch(ctx, cmd, g.pipeline, g.layout, g.set, &g.params, grid) };
    }
}

/// Records one dispatch: pipeline, descriptor set, push constants, workgroup grid.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
pub(super) unsafe fn record_dispatch(
    ctx: &GpuContext,
    cmd: vk::CommandBuffer,
    pipe: vk::Pipeline,
    layout: vk::PipelineLayout,
    set: vk::DescriptorSet,
    params: &DispatchParams,
    groups: [u32; 2],
) {
    let device = ctx.device();
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipe);
        device.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::COMPUTE,
            layout,
            0,
            &[set],
            &[],
        );
        device.cmd_push_constants(
            cmd,
            layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bytemuck::bytes_of(params),
        );
        device.cmd_dispatch(cmd, groups[0], groups[1], 1);
    }
}

/// Command buffer, fence and timestamps for the two submissions: start, a mark the body
/// sets ([`Submitter::mark`]), end.
pub(super) struct Submitter {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
}

impl Submitter {
    pub(super) fn new(ctx: &GpuContext) -> GpuResult<Submitter> {
        let device = ctx.device();
        let (_, family) = ctx.queue();
        // SAFETY: (the whole block) valid create infos; `destroy` frees everything.
        unsafe {
            let pool = device
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(family)
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                    None,
                )
                .map_err(vk_error("vkCreateCommandPool"))?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let cmd = device
                .allocate_command_buffers(&alloc)
                .map_err(vk_error("vkAllocateCommandBuffers"))?[0];
            let fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .map_err(vk_error("vkCreateFence"))?;
            let queries = device
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default()
                        .query_type(vk::QueryType::TIMESTAMP)
                        .query_count(3),
                    None,
                )
                .map_err(vk_error("vkCreateQueryPool"))?;
            Ok(Submitter {
                pool,
                cmd,
                fence,
                queries,
            })
        }
    }

    /// Writes the middle timestamp; `body` of [`Submitter::run`] calls it once.
    pub(super) fn mark(&self, ctx: &GpuContext, cmd: vk::CommandBuffer) {
        if ctx.info().timestamp_valid_bits > 0 {
            // SAFETY: `cmd` is recording (inside `run`), and the query was reset there.
            unsafe {
                ctx.device().cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    self.queries,
                    1,
                )
            };
        }
    }

    /// Records `body` between timestamps, submits, waits; returns the GPU seconds from the
    /// start to the mark and from the mark to the end.
    pub(super) fn run(
        &self,
        ctx: &GpuContext,
        body: impl FnOnce(vk::CommandBuffer),
    ) -> GpuResult<Option<(f64, f64)>> {
        let device = ctx.device();
        let stamps = ctx.info().timestamp_valid_bits > 0;
        // SAFETY: the previous submission (if any) was waited for, so the command buffer
        // and fence can be reset; `body` records only commands on objects that outlive
        // the wait below.
        unsafe {
            ctx.begin_one_time(self.cmd)?;
            if stamps {
                device.cmd_reset_query_pool(self.cmd, self.queries, 0, 3);
                device.cmd_write_timestamp(
                    self.cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    self.queries,
                    0,
                );
            }
            body(self.cmd);
            if stamps {
                device.cmd_write_timestamp(
                    self.cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    self.queries,
                    2,
                );
            }
            ctx.end_submit_and_wait(self.cmd, self.fence)?;
            if !stamps {
                return Ok(None);
            }
            let mut t = [0u64; 3];
            device
                .get_query_pool_results(
                    self.queries,
                    0,
                    &mut t,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .map_err(vk_error("vkGetQueryPoolResults"))?;
            let seconds = |a: u64, b: u64| {
                b.wrapping_sub(a) as f64 * ctx.info().timestamp_period as f64 * 1e-9
            };
            Ok(Some((seconds(t[0], t[1]), seconds(t[1], t[2]))))
        }
    }

    /// # Safety
    /// No submission may be pending.
    pub(super) unsafe fn destroy(self, ctx: &GpuContext) {
        let device = ctx.device();
        // SAFETY: the caller guarantees the last submission finished.
        unsafe {
            device.destroy_query_pool(self.queries, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// A barrier making compute and transfer writes visible to the next compute and transfer
/// work.
pub(super) fn barrier(ctx: &GpuContext, cmd: vk::CommandBuffer) {
    let stages = vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER;
    let writes = vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE;
    let all = writes | vk::AccessFlags::SHADER_READ | vk::AccessFlags::TRANSFER_READ;
    // SAFETY: `cmd` is recording (called from inside Submitter::run).
    unsafe {
        super::super::memory::memory_barrier(ctx.device(), cmd, (stages, writes), (stages, all))
    };
}

/// A buffer the adaptive path keeps between calls, grown when a batch needs more.
#[derive(Debug, Default)]
pub(super) struct Kept(Option<GpuBuffer>);

impl Kept {
    /// The buffer with at least `size` bytes: the kept one when it is large enough, else a
    /// new one with a quarter more (the kept one is destroyed). No submission may be
    /// pending (every call waits for its submissions).
    pub(super) fn ensure(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> GpuResult<&mut GpuBuffer> {
        let size = size.max(4);
        if self.0.as_ref().is_some_and(|b| b.size() < size) {
            // Dropped: no submission is pending (see above).
            self.0 = None;
        }
        if self.0.is_none() {
            self.0 = Some(GpuBuffer::new(ctx, name, size + size / 4, usage, location)?);
        }
        Ok(self.0.as_mut().expect("ensured above"))
    }

    /// A host-visible buffer holding `bytes` at its start.
    pub(super) fn upload(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<&mut GpuBuffer> {
        let b = self.ensure(
            ctx,
            name,
            bytes.len() as u64,
            usage | vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        if let Some(dst) = b.mapped_mut() {
            dst[..bytes.len()].copy_from_slice(bytes);
        }
        Ok(b)
    }

    pub(super) fn get(&self) -> &GpuBuffer {
        self.0.as_ref().expect("ensured before use")
    }

    pub(super) fn bytes(&self) -> u64 {
        self.0.as_ref().map_or(0, |b| b.size())
    }

    /// Drops the buffer; the GPU must have finished every use of it.
    pub(super) fn release(&mut self) {
        self.0 = None;
    }
}

impl std::fmt::Debug for Submitter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Submitter").finish_non_exhaustive()
    }
}
