//! The tessellation service: a long-lived [`Tessellator`] owns the kernels and specialised
//! pipelines; each batch becomes a [`Job`] that owns its input and output buffers and its
//! descriptor sets. A job can be recorded into a caller's command buffer
//! ([`Tessellator::record`]) or submitted on curvetess's own queue ([`Tessellator::submit`])
//! and waited for or polled; its output buffers have `VERTEX_BUFFER | STORAGE_BUFFER`
//! usage so a renderer draws them directly.
//!
//! Output layout: `positions[v] = (x, y, z, t)` as 4 f32 (16 bytes) or 4 f64, vertex `v`
//! of curve `i` at `curve_first[i] + k`, `k < curve_count[i]`; derivatives in their own
//! buffers, `(dx, dy, dz, 0)`.
//!
//! Before a renderer reads the positions as vertex input it must make the compute writes
//! visible: a pipeline barrier from `COMPUTE_SHADER` / `SHADER_WRITE` to `VERTEX_INPUT` /
//! `VERTEX_ATTRIBUTE_READ` (see [`VERTEX_INPUT_BARRIER`]).

use super::adaptive::AdaptivePath;
use super::context::GpuContext;
use super::error::{Error, GpuError, GpuResult, Result, vk_error};
use super::job::{Dispatch, Job};
use super::memory::GpuBuffer;
use super::pipelines::{Kernel, KernelCache, Specialization};
use super::shaders::{self, Precision};
use crate::Curve;
use crate::packing::batch::{Family, PackError, PackedBatch, pack};
use crate::packing::dispatch::{
    DispatchLimits, OutputTarget, UNIFORM_BINDINGS, plan_dispatches_to,
};
use crate::packing::interface::Mapping;
use crate::packing::layout::VertexLayout;
use crate::real::Real;
use crate::tessellate::Tessellation;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

// The adaptive calls: `impl Tessellator` continued.
mod adaptive_calls;

/// The barrier between the tessellation's compute writes and a renderer's vertex input
/// (`srcStageMask`, `srcAccessMask`, `dstStageMask`, `dstAccessMask`).
pub const VERTEX_INPUT_BARRIER: (
    vk::PipelineStageFlags,
    vk::AccessFlags,
    vk::PipelineStageFlags,
    vk::AccessFlags,
) = (
    vk::PipelineStageFlags::COMPUTE_SHADER,
    vk::AccessFlags::SHADER_WRITE,
    vk::PipelineStageFlags::VERTEX_INPUT,
    vk::AccessFlags::VERTEX_ATTRIBUTE_READ,
);

/// [`VERTEX_INPUT_BARRIER`] in synchronization2 form (`VkMemoryBarrier2`, for
/// `vkCmdPipelineBarrier2`): `srcStageMask`, `srcAccessMask`, `dstStageMask`,
/// `dstAccessMask`.
pub const VERTEX_INPUT_BARRIER_2: (
    vk::PipelineStageFlags2,
    vk::AccessFlags2,
    vk::PipelineStageFlags2,
    vk::AccessFlags2,
) = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_STORAGE_WRITE,
    vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
    vk::AccessFlags2::VERTEX_ATTRIBUTE_READ,
);

/// Storage bindings of the uniform kernels (records, controls, knots, three outputs, the
/// caller's buffer), as reflected from the compiled module; the plan has a range for each.
const BINDINGS: u32 = shaders::BEZIER_F32.bindings.len() as u32;
const _: () = assert!(BINDINGS as usize == UNIFORM_BINDINGS);

/// How to tessellate.
#[derive(Clone, Debug, PartialEq)]
pub struct TessellateOptions {
    /// f32 (default) or f64 (needs `shaderFloat64`).
    pub precision: Precision,
    /// 0 positions, 1 also first derivatives, 2 also second derivatives.
    pub derivatives: u8,
    /// Work-to-invocation mapping; default: [`Tessellator::default_mapping`].
    pub mapping: Option<Mapping>,
    /// Largest range bound to one storage descriptor; default and maximum: the device's
    /// `maxStorageBufferRange`. Smaller values force the chunked path (tests).
    pub max_binding_bytes: Option<u64>,
    /// Largest output buffer of one job in [`Tessellator::tessellate`]; default and
    /// maximum: the device's `maxMemoryAllocationSize`. A batch whose output is larger
    /// runs as several jobs of consecutive curves. Smaller values force that (tests).
    pub max_allocation_bytes: Option<u64>,
}

impl Default for TessellateOptions {
    fn default() -> Self {
        Self {
            precision: Precision::F32,
            derivatives: 0,
            mapping: None,
            max_binding_bytes: None,
            max_allocation_bytes: None,
        }
    }
}

/// A buffer of the caller's that a job writes its vertices into, in the caller's vertex
/// layout ([`Tessellator::prepare_into`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CallerBuffer {
    /// The buffer, on the Tessellator's device, with `STORAGE_BUFFER` usage.
    pub buffer: vk::Buffer,
    /// Its size in bytes, as created.
    pub size: u64,
    /// Byte of the batch's first vertex in it (a multiple of 4).
    pub offset: u64,
    /// Where each vertex's attributes go.
    pub layout: VertexLayout,
}

/// Which kernels a job runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernels {
    /// The tessellation kernels.
    Evaluating,
    /// Their store-floor twins (the bench).
    StoreFloor,
}

/// Splits curves with `samples[i]` vertices of `vertex_bytes` each into runs of consecutive
/// curves whose output fits `limit` bytes (at least one curve a run, and one run for an
/// empty batch): the jobs of [`Tessellator::tessellate`] for outputs larger than one
/// allocation may be.
pub fn split_by_output(
    samples: &[u32],
    vertex_bytes: u64,
    limit: u64,
) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let (mut start, mut bytes) = (0usize, 0u64);
    for (i, &n) in samples.iter().enumerate() {
        let b = n as u64 * vertex_bytes;
        if i > start && bytes + b > limit {
            runs.push(start..i);
            (start, bytes) = (i, 0);
        }
        bytes += b;
    }
    runs.push(start..samples.len());
    runs
}

/// Parts a large call of [`Tessellator::tessellate`] is cut into at least.
pub const JOB_PARTS: u64 = 8;

/// Output bytes below which a call is not cut for memory's sake.
pub const MIN_JOB_OUTPUT_BYTES: u64 = 64 << 20;

/// The most output bytes one job of [`Tessellator::tessellate`] writes, for a call of
/// `total_bytes` on a device whose allocations hold `allocation_limit`: a
/// [`JOB_PARTS`]th of the call (at least [`MIN_JOB_OUTPUT_BYTES`]), within one
/// allocation. The host then holds the f64 result and one job's readback at a time, about
/// 1 + 1/8 of the result in f64 instead of twice it (the f64 readback is as large as the
/// result).
pub fn job_output_limit(total_bytes: u64, allocation_limit: u64) -> u64 {
    (total_bytes / JOB_PARTS)
        .max(MIN_JOB_OUTPUT_BYTES)
        .min(allocation_limit)
}

/// The tessellation service on one device: the kernels, created as batches need them,
/// and the adaptive path's buffers, kept from one adaptive call to the next.
pub struct Tessellator {
    ctx: Arc<GpuContext>,
    kernels: KernelCache,
    adaptive: AdaptivePath,
}

impl Tessellator {
    /// A tessellator on `ctx` (its own device, or a renderer's through
    /// [`GpuContext::from_external`]).
    pub fn new(ctx: Arc<GpuContext>) -> GpuResult<Tessellator> {
        Ok(Tessellator {
            ctx,
            kernels: KernelCache::default(),
            adaptive: AdaptivePath::default(),
        })
    }

    /// The context.
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }

    /// The mapping measured to be fastest for this kind of device: one invocation per curve
    /// on CPU devices (lavapipe), one per sample elsewhere.
    pub fn default_mapping(&self) -> Mapping {
        if self.ctx.info().is_software() {
            Mapping::PerCurve
        } else {
            Mapping::PerSample
        }
    }

    fn kernel(
        &mut self,
        family: Family,
        degree: u32,
        precision: Precision,
    ) -> GpuResult<&mut Kernel> {
        let info = shaders::uniform_kernel(family, degree, precision);
        self.kernels.get(&self.ctx, info)
    }

    /// Packs and uploads a batch, allocates its outputs, and builds its dispatches.
    pub fn prepare(
        &mut self,
        curves: &[Curve],
        samples: &[u32],
        options: &TessellateOptions,
    ) -> Result<Job> {
        self.prepare_for(curves, samples, options, None, Kernels::Evaluating)
    }

    /// [`Tessellator::prepare`] with the store-floor twins of the kernels
    /// ([`shaders::store_floor_kernel`]): the same dispatches writing `(t, t, t, t)` for
    /// every vertex, for the bench's `store-floor` row.
    #[doc(hidden)]
    pub fn prepare_store_floor(
        &mut self,
        curves: &[Curve],
        samples: &[u32],
        options: &TessellateOptions,
    ) -> Result<Job> {
        self.prepare_for(curves, samples, options, None, Kernels::StoreFloor)
    }

    /// [`Tessellator::prepare`], the kernels writing into the caller's buffer, in its
    /// layout, instead of into buffers of the job's: vertex `v` of the batch at byte
    /// `target.offset + v · layout.stride`, each attribute as f32 (the f64 kernels round
    /// as they store). The layout must hold exactly the derivatives `options` asks for,
    /// and the buffer the whole batch from `target.offset`; bytes of each vertex that no
    /// attribute covers, and the bytes around the batch, are left as they are.
    ///
    /// The job records and submits as any other (without readback: the vertices are the
    /// caller's); before the caller's draw reads them, the barrier of
    /// [`VERTEX_INPUT_BARRIER`]. [`Tessellator::submit`] ends with a barrier to host reads,
    /// so that after [`Job::wait`] a mapped buffer shows the vertices (after an
    /// invalidation, if its memory is not host-coherent).
    ///
    /// ```
    /// use curvetess::gpu::{memory::GpuBuffer, tessellator::CallerBuffer};
    /// use curvetess::gpu::{ContextOptions, GpuContext, TessellateOptions, Tessellator};
    /// use curvetess::packing::layout::{Position, VertexLayout};
    /// use curvetess::{ash::vk, gpu_allocator::MemoryLocation, Curve};
    /// let ctx = std::sync::Arc::new(GpuContext::new(&ContextOptions::default())?);
    /// let mut tess = Tessellator::new(ctx.clone())?;
    /// // The caller's vertex: vec2 position and float t, 12 bytes, from byte 64 on.
    /// let layout = VertexLayout {
    ///     stride: 12,
    ///     position: Position { offset: 0, components: 2 },
    ///     param: Some(8),
    ///     first_derivative: None,
    ///     second_derivative: None,
    /// };
    /// let size = 64 + layout.bytes_for(3);
    /// let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER;
    /// let buffer = GpuBuffer::new(&ctx, "mine", size, usage, MemoryLocation::GpuToCpu)?;
    /// let target = CallerBuffer { buffer: buffer.buffer(), size, offset: 64, layout };
    /// let curve = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]])?;
    /// // SAFETY: the buffer is this device's, with storage usage and `size` bytes, and
    /// // outlives the job.
    /// let mut job = unsafe {
    ///     tess.prepare_into(&[curve], &[3], &TessellateOptions::default(), &target)?
    /// };
    /// tess.submit(&mut job, false)?;   // or tess.record(&job, the caller's command buffer)
    /// job.wait(u64::MAX)?;
    /// let vertices: &[[f32; 3]] = bytemuck::cast_slice(&buffer.mapped().unwrap()[64..]);
    /// assert_eq!(vertices, [[0.0, 0.0, 0.0], [1.0, 1.0, 0.5], [2.0, 0.0, 1.0]]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Safety
    /// `target.buffer` must be a buffer of this Tessellator's device, created with
    /// `STORAGE_BUFFER` usage and at least `target.size` bytes, and bound to memory. It
    /// must stay alive, and unbound from nothing, while any command buffer that records
    /// this job may execute: the job refers to it but does not own it.
    pub unsafe fn prepare_into(
        &mut self,
        curves: &[Curve],
        samples: &[u32],
        options: &TessellateOptions,
        target: &CallerBuffer,
    ) -> Result<Job> {
        self.prepare_for(curves, samples, options, Some(*target), Kernels::Evaluating)
    }

    fn prepare_for(
        &mut self,
        curves: &[Curve],
        samples: &[u32],
        options: &TessellateOptions,
        target: Option<CallerBuffer>,
        kernels: Kernels,
    ) -> Result<Job> {
        match options.precision {
            Precision::F32 => {
                let batch = pack::<f32>(curves, samples)?;
                self.prepare_packed_for(&batch, options, target, kernels)
            }
            Precision::F64 => {
                if !self.ctx.float64_enabled() {
                    return Err(GpuError::Unsupported {
                        device: self.ctx.info().name.clone(),
                        feature: "shaderFloat64 (f64 kernels)",
                    }
                    .into());
                }
                let batch = pack::<f64>(curves, samples)?;
                self.prepare_packed_for(&batch, options, target, kernels)
            }
        }
    }

    /// [`Tessellator::prepare`] for a batch packed already.
    pub fn prepare_packed<R: Real>(
        &mut self,
        batch: &PackedBatch<R>,
        options: &TessellateOptions,
    ) -> Result<Job> {
        self.prepare_packed_for(batch, options, None, Kernels::Evaluating)
    }

    fn prepare_packed_for<R: Real>(
        &mut self,
        batch: &PackedBatch<R>,
        options: &TessellateOptions,
        caller: Option<CallerBuffer>,
        kernels: Kernels,
    ) -> Result<Job> {
        if let Some(c) = &caller {
            c.layout
                .check_for(options.derivatives, batch.total_vertices, c.offset, c.size)
                .map_err(PackError::from)?;
        }
        let target = match &caller {
            None => OutputTarget::Canonical,
            Some(c) => OutputTarget::Caller {
                offset: c.offset,
                stride: c.layout.stride as u64,
            },
        };
        let precision = if R::NAME == "f64" {
            Precision::F64
        } else {
            Precision::F32
        };
        let ctx = self.ctx.clone();
        let info = ctx.info().clone();
        let mapping = options.mapping.unwrap_or_else(|| self.default_mapping());
        let limit = options
            .max_binding_bytes
            .unwrap_or(info.max_storage_buffer_range)
            .min(info.max_storage_buffer_range);
        let vstride = 4 * std::mem::size_of::<R>() as u64;

        // Plan: the dispatches, without the device.
        let plans = plan_dispatches_to(
            batch,
            options.derivatives,
            &DispatchLimits {
                max_binding_bytes: limit,
                offset_alignment: info.min_storage_buffer_offset_alignment,
                max_workgroups: [
                    info.max_compute_work_group_count[0] as u64,
                    info.max_compute_work_group_count[1] as u64,
                ],
                // One size for every uniform kernel (tests/shader_reflection.rs checks).
                workgroup_size: shaders::BEZIER_F32.workgroup_size[0] as u64,
                lanes: info.subgroup_size,
                mapping,
            },
            target,
        )?;

        // Allocate. Inputs: host-visible buffers written once.
        let upload = |name, bytes: &[u8]| -> GpuResult<GpuBuffer> {
            let mut b = GpuBuffer::new(
                &ctx,
                name,
                bytes.len() as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            if let Some(dst) = b.mapped_mut() {
                dst[..bytes.len()].copy_from_slice(bytes);
            }
            Ok(b)
        };
        let records = upload("curve records", bytemuck::cast_slice(&batch.records))?;
        let controls = upload("control points", bytemuck::cast_slice(&batch.controls))?;
        let knots = upload("knots", bytemuck::cast_slice(&batch.knots))?;

        // Outputs: device-local, drawable, readable back.
        let out_usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::VERTEX_BUFFER
            | vk::BufferUsageFlags::TRANSFER_SRC;
        let out_bytes = batch.total_vertices * vstride;
        let mut outputs = Vec::with_capacity(3);
        // Outputs not written (derivatives not asked for; all three when the vertices go to
        // the caller's buffer) are 16-byte placeholders, as is the fourth, bound to the
        // caller's binding when they do not.
        for (k, name) in [
            "positions",
            "first derivatives",
            "second derivatives",
            "caller-buffer placeholder",
        ]
        .into_iter()
        .enumerate()
        {
            let size = if k <= options.derivatives as usize && caller.is_none() {
                out_bytes
            } else {
                16
            };
            outputs.push(GpuBuffer::new(
                &ctx,
                name,
                size,
                out_usage,
                MemoryLocation::GpuOnly,
            )?);
        }

        // Descriptor sets, one per dispatch, destroyed when the job drops; then the pipelines
        // and sets each planned dispatch names.
        let pool = ctx.storage_descriptor_pool(plans.len().max(1) as u32, BINDINGS)?;
        let (curve_first, curve_count) = batch.curve_vertices();
        let mut job = Job {
            ctx: ctx.clone(),
            precision,
            derivatives: options.derivatives,
            inputs: vec![records, controls, knots],
            outputs,
            readback: None,
            pool,
            dispatches: Vec::with_capacity(plans.len()),
            command_pool: vk::CommandPool::null(),
            command_buffer: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            queries: vk::QueryPool::null(),
            submitted: false,
            curve_first,
            curve_count,
            dims: batch.dims.clone(),
            total_vertices: batch.total_vertices,
            caller,
        };
        for plan in plans {
            let kernel = match kernels {
                Kernels::Evaluating => self.kernel(plan.family, plan.degree, precision)?,
                Kernels::StoreFloor => self.kernels.get(
                    &self.ctx,
                    shaders::store_floor_kernel(plan.family, precision),
                )?,
            };
            let writes_layouts = kernel
                .info
                .spec_constants
                .iter()
                .any(|c| c.id == crate::packing::interface::spec::OUTPUT_LAYOUT);
            if caller.is_some() && !writes_layouts {
                return Err(GpuError::Misuse {
                    call: "Tessellator::prepare_into",
                    why: "a kernel of the batch has no caller layout",
                }
                .into());
            }
            let pipeline = kernel.pipeline(
                &ctx,
                Specialization {
                    degree: plan.degree,
                    mapping,
                    pass: 0,
                    samples_per_item: plan.samples_per_item,
                    layout: caller.map(|c| c.layout),
                },
            )?;
            let buffers = [
                job.inputs[0].buffer(),
                job.inputs[1].buffer(),
                job.inputs[2].buffer(),
                job.outputs[0].buffer(),
                job.outputs[1].buffer(),
                job.outputs[2].buffer(),
                caller.map_or(job.outputs[3].buffer(), |c| c.buffer),
            ];
            let bound: Vec<(vk::Buffer, u64, u64)> = buffers
                .iter()
                .zip(plan.ranges)
                .map(|(&b, r)| (b, r.offset, r.size))
                .collect();
            let set = kernel.storage_set(&ctx, job.pool, &bound)?;
            job.dispatches.push(Dispatch {
                pipeline,
                layout: kernel.layout,
                set,
                params: plan.params,
                groups: plan.groups,
            });
        }
        self.create_submission_objects(&mut job)?;
        Ok(job)
    }

    fn create_submission_objects(&self, job: &mut Job) -> GpuResult<()> {
        let device = self.ctx.device();
        let (_, family) = self.ctx.queue();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: a valid create info; the job destroys the pool on drop.
        job.command_pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(vk_error("vkCreateCommandPool"))?;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(job.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created on this device; freed with it.
        job.command_buffer = unsafe { device.allocate_command_buffers(&alloc) }
            .map_err(vk_error("vkAllocateCommandBuffers"))?[0];
        // SAFETY: a valid create info; the job destroys the fence on drop.
        job.fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }
            .map_err(vk_error("vkCreateFence"))?;
        let q = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(2);
        // SAFETY: a valid create info; the job destroys the query pool on drop.
        job.queries =
            unsafe { device.create_query_pool(&q, None) }.map_err(vk_error("vkCreateQueryPool"))?;
        Ok(())
    }

    /// Records the job's dispatches into `cmd` (no submit, no barrier after: see
    /// [`VERTEX_INPUT_BARRIER`]). The inputs were written by the host before this call and
    /// need no barrier.
    ///
    /// # Safety
    /// `cmd` must be a primary command buffer in the recording state on this context's
    /// device, from a pool of a compute-capable family. The job (its buffers and
    /// descriptor sets) and this Tessellator (its pipelines and layouts, bound by the
    /// recorded commands) must both outlive the command buffer's execution: drop neither
    /// until the caller's fence for that submission has signalled.
    pub unsafe fn record(&self, job: &Job, cmd: vk::CommandBuffer) {
        let device = self.ctx.device();
        for d in &job.dispatches {
            // SAFETY: the caller guarantees `cmd` is recording; all handles belong to the job.
            unsafe {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, d.pipeline);
                device.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    d.layout,
                    0,
                    &[d.set],
                    &[],
                );
                device.cmd_push_constants(
                    cmd,
                    d.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    bytemuck::bytes_of(&d.params),
                );
                device.cmd_dispatch(cmd, d.groups[0], d.groups[1], 1);
            }
        }
    }

    /// Submits the job on curvetess's queue, with timestamps around the dispatches, and
    /// with `readback` a copy of the outputs into host memory for [`Job::read_back`].
    /// Returns at once; wait with [`Job::wait`] or poll with [`Job::is_done`].
    pub fn submit(&self, job: &mut Job, readback: bool) -> GpuResult<()> {
        if readback && job.caller.is_some() {
            return Err(GpuError::Misuse {
                call: "Tessellator::submit",
                why: "the job writes into the caller's buffer, which the caller reads",
            });
        }
        job.wait(u64::MAX)?;
        let ctx = &self.ctx;
        let device = ctx.device();
        let bytes = job.total_vertices * job.vertex_stride();
        if readback && job.readback.is_none() {
            let total = bytes * (1 + job.derivatives as u64);
            job.readback = Some(GpuBuffer::new(
                ctx,
                "readback",
                total,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?);
        }
        let cmd = job.command_buffer;
        let timestamps = ctx.info().timestamp_valid_bits > 0;
        // SAFETY: the job's previous submission finished (waited above), so its command
        // buffer and fence may be reset and reused.
        unsafe {
            ctx.begin_one_time(cmd)?;
            if timestamps {
                device.cmd_reset_query_pool(cmd, job.queries, 0, 2);
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    job.queries,
                    0,
                );
            }
            self.record(job, cmd);
            if timestamps {
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    job.queries,
                    1,
                );
            }
            if let Some(staging) = &job.readback {
                record_readback(device, cmd, job, staging, bytes);
            }
            if job.caller.is_some() {
                // The caller's buffer may be mapped: after the wait its vertices are
                // visible to the host (a fence alone does not make them so).
                let to_host = vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ);
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::PipelineStageFlags::HOST,
                    vk::DependencyFlags::empty(),
                    &[to_host],
                    &[],
                    &[],
                );
            }
            ctx.end_and_submit(cmd, job.fence)?;
        }
        job.submitted = true;
        Ok(())
    }

    /// Tessellates and reads back in one call: prepare, submit, wait.
    pub fn tessellate(
        &mut self,
        curves: &[Curve],
        samples: &[u32],
        options: &TessellateOptions,
    ) -> Result<Tessellation> {
        crate::tessellate::check_samples(curves.len(), samples)
            .map_err(|e| Error::Pack(e.into()))?;
        let limit = options
            .max_allocation_bytes
            .unwrap_or(u64::MAX)
            .min(self.ctx.info().max_memory_allocation_size);
        let vertex_bytes = 4 * options.precision.bytes() as u64;
        let vertices: u64 = samples.iter().map(|&n| n as u64).sum();
        let jobs = split_by_output(
            samples,
            vertex_bytes,
            job_output_limit(vertices.saturating_mul(vertex_bytes), limit),
        );
        let mut out = Tessellation::default();
        if jobs.len() > 1 {
            // Appending job by job never reallocates the result.
            out.try_reserve(curves.len(), vertices as usize, options.derivatives)
                .map_err(|_| GpuError::OutOfHostMemory {
                    call: "reserving the f64 result",
                })?;
        }
        for range in jobs {
            let start = range.start;
            let mut job = self
                .prepare(&curves[range.clone()], &samples[range], options)
                .map_err(|e| e.with_curve_offset(start))?;
            self.submit(&mut job, true)?;
            job.wait(u64::MAX)?;
            self.check_validation()?;
            out.append(job.into_tessellation()?);
        }
        Ok(out)
    }

    /// With validation on: the messages reported since the last check, as an error.
    pub fn check_validation(&self) -> GpuResult<()> {
        self.ctx.check_validation()
    }
}

impl Drop for Tessellator {
    fn drop(&mut self) {
        self.ctx.wait_idle();
        // SAFETY: jobs hold their own resources; pipelines are only used by command
        // buffers of jobs, which wait for their submissions when dropped, and jobs recorded
        // into a caller's command buffer must have completed (the contract of `record`).
        unsafe {
            self.adaptive.destroy(&self.ctx);
            self.kernels.destroy(&self.ctx);
        }
    }
}

/// Records the copy of the job's outputs (positions, then each derivative) into its
/// staging buffer, after the dispatches and before the host reads it.
///
/// # Safety
/// `cmd` is recording on `device`, after the job's dispatches; `staging` holds
/// `derivatives + 1` outputs of `bytes` bytes each, and the job's buffers live until the
/// submission finished.
unsafe fn record_readback(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    job: &Job,
    staging: &GpuBuffer,
    bytes: u64,
) {
    // SAFETY: as the caller guarantees.
    unsafe {
        super::memory::memory_barrier(
            device,
            cmd,
            (
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::AccessFlags::SHADER_WRITE,
            ),
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_READ,
            ),
        );
        for k in 0..=job.derivatives as usize {
            let region = vk::BufferCopy {
                src_offset: 0,
                dst_offset: k as u64 * bytes,
                size: bytes.max(1),
            };
            if bytes > 0 {
                device.cmd_copy_buffer(cmd, job.outputs[k].buffer(), staging.buffer(), &[region]);
            }
        }
        super::memory::memory_barrier(
            device,
            cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
    }
}

#[cfg(test)]
mod split_tests {
    use super::split_by_output;

    #[test]
    fn runs_cover_every_curve_once_within_the_limit() {
        let samples = [5u32, 1000, 3, 3, 7000, 2, 2, 2];
        for limit in [1u64, 100, 16 * 1000, 16 * 1010, 1 << 40] {
            let runs = split_by_output(&samples, 16, limit);
            let mut next = 0;
            for r in &runs {
                assert_eq!(r.start, next);
                assert!(r.end > r.start);
                let bytes: u64 = samples[r.clone()].iter().map(|&n| n as u64 * 16).sum();
                // Within the limit, or a single curve that alone exceeds it.
                assert!(bytes <= limit || r.len() == 1, "{limit}: {r:?}");
                next = r.end;
            }
            assert_eq!(next, samples.len());
        }
        assert_eq!(split_by_output(&samples, 16, 1 << 40), vec![0..8]);
        assert_eq!(split_by_output(&[], 16, 100), vec![0..0]);
    }

    #[test]
    fn large_calls_are_cut_into_parts_within_one_allocation() {
        use super::{JOB_PARTS, MIN_JOB_OUTPUT_BYTES, job_output_limit};
        let gib = 1u64 << 30;
        // 2 GiB of f64 output on lavapipe (2 GiB allocations): eighths.
        assert_eq!(job_output_limit(2 * gib, 2 * gib), 2 * gib / JOB_PARTS);
        // Small calls stay one job; huge ones are held to one allocation.
        assert_eq!(job_output_limit(10 << 20, 2 * gib), MIN_JOB_OUTPUT_BYTES);
        assert_eq!(job_output_limit(100 * gib, 2 * gib), 2 * gib);
        assert_eq!(job_output_limit(1 << 30, 1 << 20), 1 << 20);
    }
}
