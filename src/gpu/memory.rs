//! Buffers with their memory from gpu-allocator. A [`GpuBuffer`] holds its context and
//! frees itself on drop, so that every early return frees what was created before it. Its
//! owner drops it only once the GPU is done with it: after the fence of the last
//! submission that used it (a `Job` waits in its own drop), or, for work recorded into a
//! caller's command buffer, under the contract of `Tessellator::record`.

use super::context::GpuContext;
use super::error::{GpuResult, vk_error};
use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::Allocation;
use std::sync::Arc;

/// A buffer and its memory, freed on drop.
pub struct GpuBuffer {
    buffer: vk::Buffer,
    size: u64,
    allocation: Option<Allocation>,
    ctx: Arc<GpuContext>,
}

impl std::fmt::Debug for GpuBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuBuffer")
            .field("buffer", &self.buffer)
            .field("size", &self.size)
            .finish_non_exhaustive()
    }
}

impl GpuBuffer {
    /// Creates a buffer of `size` bytes (at least 4) in memory for `location`.
    pub fn new(
        ctx: &Arc<GpuContext>,
        name: &'static str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> GpuResult<GpuBuffer> {
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed on drop, or below on error.
        let buffer =
            unsafe { device.create_buffer(&info, None) }.map_err(vk_error("vkCreateBuffer"))?;
        // SAFETY: the buffer was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(buffer) };
        let allocation = match ctx.allocate(name, requirements, location, true) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer has no memory bound and is not in use.
                unsafe { device.destroy_buffer(buffer, None) };
                return Err(e);
            }
        };
        let bound =
            // SAFETY: memory and offset come from an allocation made for these requirements.
            unsafe { device.bind_buffer_memory(buffer, allocation.memory(), allocation.offset()) };
        if let Err(e) = bound {
            ctx.free(allocation);
            // SAFETY: as above.
            unsafe { device.destroy_buffer(buffer, None) };
            return Err(vk_error("vkBindBufferMemory")(e));
        }
        Ok(GpuBuffer {
            buffer,
            size,
            allocation: Some(allocation),
            ctx: ctx.clone(),
        })
    }

    /// The Vulkan buffer.
    pub fn buffer(&self) -> vk::Buffer {
        self.buffer
    }

    /// Its size in bytes, as asked for (the buffer has at least 4).
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The host-visible bytes of a mapped buffer (upload and readback buffers).
    pub fn mapped(&self) -> Option<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
    }

    /// The host-visible bytes of a mapped buffer, writable.
    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        let size = self.size as usize;
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
    }
}

impl Drop for GpuBuffer {
    fn drop(&mut self) {
        if let Some(a) = self.allocation.take() {
            self.ctx.free(a);
        }
        // SAFETY: created on this device; its owner drops it only once the GPU finished
        // every use of it (see the module documentation).
        unsafe { self.ctx.device().destroy_buffer(self.buffer, None) };
    }
}

/// Records a global memory barrier: writes of `src` (stage, access) made visible to `dst`.
///
/// # Safety
/// `cmd` must be in the recording state on `device`.
pub unsafe fn memory_barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let barrier = vk::MemoryBarrier::default()
        .src_access_mask(src.1)
        .dst_access_mask(dst.1);
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            src.0,
            dst.0,
            vk::DependencyFlags::empty(),
            &[barrier],
            &[],
            &[],
        )
    };
}
