//! A prepared batch: its input and output buffers, descriptor sets and dispatches, and the
//! command buffer, fence and timestamps of its own submission. Made by
//! [`super::Tessellator::prepare`]; frees everything on drop, after waiting for its
//! submission.

use super::context::GpuContext;
use super::error::{GpuError, GpuResult, vk_error};
use super::memory::GpuBuffer;
use crate::counterparts::Outputs;
use crate::packing::interface::DispatchParams;
use crate::real::{Precision, Real};
use crate::tessellate::Tessellation;
use ash::vk;
use std::borrow::Cow;
use std::sync::Arc;

/// One dispatch of a job: a run of records of one group whose bound ranges fit the limits.
#[derive(Clone, Debug)]
pub(super) struct Dispatch {
    pub(super) pipeline: vk::Pipeline,
    pub(super) layout: vk::PipelineLayout,
    pub(super) set: vk::DescriptorSet,
    pub(super) params: DispatchParams,
    pub(super) groups: [u32; 2],
}

/// A batch on the GPU: inputs, outputs, descriptor sets, and its own command buffer,
/// fence and timestamp queries for [`super::Tessellator::submit`]. Dropping it waits for its
/// submission and frees everything.
pub struct Job {
    pub(super) ctx: Arc<GpuContext>,
    pub(super) precision: Precision,
    pub(super) derivatives: u8,
    pub(super) inputs: Vec<GpuBuffer>,
    pub(super) outputs: Vec<GpuBuffer>,
    pub(super) readback: Option<GpuBuffer>,
    pub(super) pool: vk::DescriptorPool,
    pub(super) dispatches: Vec<Dispatch>,
    pub(super) command_pool: vk::CommandPool,
    pub(super) command_buffer: vk::CommandBuffer,
    pub(super) fence: vk::Fence,
    pub(super) queries: vk::QueryPool,
    pub(super) submitted: bool,
    pub(super) curve_first: Vec<u32>,
    pub(super) curve_count: Vec<u32>,
    pub(super) dims: Vec<u8>,
    pub(super) total_vertices: u64,
    /// The caller's buffer the kernels write into, for a job of
    /// [`super::Tessellator::prepare_into`].
    pub(super) caller: Option<super::tessellator::CallerBuffer>,
}

impl Job {
    /// First vertex of each input curve.
    pub fn curve_first(&self) -> &[u32] {
        &self.curve_first
    }

    /// Vertex count of each input curve.
    pub fn curve_count(&self) -> &[u32] {
        &self.curve_count
    }

    /// Dimension of each input curve.
    pub fn dims(&self) -> &[u8] {
        &self.dims
    }

    /// Vertices of the batch (of each output buffer).
    pub fn total_vertices(&self) -> u64 {
        self.total_vertices
    }

    /// The positions buffer, `(x, y, z, t)` per vertex; bind it as a vertex buffer. For a
    /// job of [`super::Tessellator::prepare_into`], the caller's buffer, which holds every
    /// attribute.
    pub fn positions(&self) -> vk::Buffer {
        match &self.caller {
            Some(c) => c.buffer,
            None => self.outputs[0].buffer(),
        }
    }

    /// The caller's buffer and layout, for a job of [`super::Tessellator::prepare_into`].
    pub fn caller_buffer(&self) -> Option<&super::tessellator::CallerBuffer> {
        self.caller.as_ref()
    }

    /// The first-derivative buffer, when requested (the caller's for a job of
    /// [`super::Tessellator::prepare_into`]).
    pub fn first_derivatives(&self) -> Option<vk::Buffer> {
        (self.derivatives >= 1).then(|| match &self.caller {
            Some(c) => c.buffer,
            None => self.outputs[1].buffer(),
        })
    }

    /// The second-derivative buffer, when requested (the caller's for a job of
    /// [`super::Tessellator::prepare_into`]).
    pub fn second_derivatives(&self) -> Option<vk::Buffer> {
        (self.derivatives >= 2).then(|| match &self.caller {
            Some(c) => c.buffer,
            None => self.outputs[2].buffer(),
        })
    }

    /// Bytes per output element (16 for f32, 32 for f64).
    pub fn vertex_stride(&self) -> u64 {
        match self.precision {
            Precision::F32 => 16,
            Precision::F64 => 32,
        }
    }

    /// Dispatches the job records (more than one per (kind, degree) group when buffers
    /// exceed a descriptor's range or the grid limit).
    pub fn dispatch_count(&self) -> usize {
        self.dispatches.len()
    }

    /// Waits up to `timeout_ns` for the last [`super::Tessellator::submit`]; true when done (or
    /// never submitted).
    pub fn wait(&self, timeout_ns: u64) -> GpuResult<bool> {
        if !self.submitted {
            return Ok(true);
        }
        // SAFETY: the fence belongs to this job's device.
        match unsafe {
            self.ctx
                .device()
                .wait_for_fences(&[self.fence], true, timeout_ns)
        } {
            Ok(()) => Ok(true),
            Err(vk::Result::TIMEOUT) => Ok(false),
            Err(e) => Err(vk_error("vkWaitForFences")(e)),
        }
    }

    /// Whether the last submission has finished, without blocking.
    pub fn is_done(&self) -> GpuResult<bool> {
        if !self.submitted {
            return Ok(true);
        }
        // SAFETY: the fence belongs to this job's device.
        unsafe { self.ctx.device().get_fence_status(self.fence) }
            .map_err(vk_error("vkGetFenceStatus"))
    }

    /// Seconds between the timestamps around the dispatches of the last finished
    /// submission, if the queue has timestamps.
    pub fn kernel_seconds(&self) -> GpuResult<Option<f64>> {
        if !self.submitted || self.ctx.info().timestamp_valid_bits == 0 {
            return Ok(None);
        }
        let mut stamps = [0u64; 2];
        // SAFETY: both queries were written by the finished submission.
        unsafe {
            self.ctx.device().get_query_pool_results(
                self.queries,
                0,
                &mut stamps,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .map_err(vk_error("vkGetQueryPoolResults"))?;
        let ticks = stamps[1].wrapping_sub(stamps[0]) as f64;
        Ok(Some(ticks * self.ctx.info().timestamp_period as f64 * 1e-9))
    }

    /// The outputs read back by the last `submit(.., true)`, `[positions, first
    /// derivatives, second derivatives]` (empty past the job's order), borrowed from the
    /// mapped readback buffer (copied only if it were misaligned for `R`).
    fn read_back_parts<R: Real>(&self) -> GpuResult<[Cow<'_, [[R; 4]]>; 3]> {
        let expected = if R::NAME == "f64" {
            Precision::F64
        } else {
            Precision::F32
        };
        if expected != self.precision {
            return Err(GpuError::Misuse {
                call: "Job::read_back",
                why: "the precision asked for is not the job's",
            });
        }
        self.wait(u64::MAX)?;
        let staging = self
            .readback
            .as_ref()
            .and_then(|b| b.mapped())
            .ok_or(GpuError::Misuse {
                call: "Job::read_back",
                why: "the job was not submitted with readback",
            })?;
        let n = self.total_vertices as usize;
        let bytes = n * self.vertex_stride() as usize;
        Ok(std::array::from_fn(|k| {
            if k > self.derivatives as usize {
                return Cow::Borrowed(&[][..]);
            }
            let raw = &staging[k * bytes..(k + 1) * bytes];
            match bytemuck::try_cast_slice::<u8, [R; 4]>(raw) {
                Ok(v) => Cow::Borrowed(v),
                Err(_) => Cow::Owned(bytemuck::pod_collect_to_vec(raw)),
            }
        }))
    }

    /// Copies the outputs (read back by the last `submit(.., true)`) into host vectors.
    pub fn read_back<R: Real>(&self) -> GpuResult<Outputs<R>> {
        let [positions, first, second] = self.read_back_parts::<R>()?;
        Ok(Outputs {
            positions: positions.into_owned(),
            first_derivatives: first.into_owned(),
            second_derivatives: second.into_owned(),
        })
    }

    /// [`Job::to_tessellation`] of a job that is done with: waits, frees its device buffers
    /// (host memory on lavapipe) and then converts, so that the peak is the result plus
    /// one copy in the kernels' precision (the readback buffer).
    pub(crate) fn into_tessellation(mut self) -> GpuResult<Tessellation> {
        self.wait(u64::MAX)?;
        // The submission has completed, and the job is consumed, so its
        // command buffer (which names these buffers) is never submitted again.
        self.inputs.clear();
        self.outputs.clear();
        self.to_tessellation()
    }

    /// The read-back outputs as a [`Tessellation`] (f64, the parameter of each vertex from
    /// the kernel's own `t`), converted straight from the readback buffer.
    pub fn to_tessellation(&self) -> GpuResult<Tessellation> {
        fn convert<R: Real>(job: &Job) -> GpuResult<Tessellation> {
            let [p, d1, d2] = job.read_back_parts::<R>()?;
            crate::counterparts::try_tessellation_of(
                [&p, &d1, &d2],
                &job.dims,
                &job.curve_first,
                &job.curve_count,
            )
            .map_err(|_| GpuError::OutOfHostMemory {
                call: "converting the read-back vertices to f64",
            })
        }
        match self.precision {
            Precision::F32 => convert::<f32>(self),
            Precision::F64 => convert::<f64>(self),
        }
    }
}

impl Drop for Job {
    fn drop(&mut self) {
        let _ = self.wait(u64::MAX);
        let ctx = self.ctx.clone();
        let device = ctx.device();
        // SAFETY: the job's submission has finished (waited above) and the caller's command
        // buffers that recorded the job must have completed before the job is dropped (the
        // documented contract of `record`).
        unsafe {
            device.destroy_query_pool(self.queries, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.command_pool, None);
            device.destroy_descriptor_pool(self.pool, None);
            self.outputs.clear();
            self.inputs.clear();
            self.readback = None;
        }
    }
}
