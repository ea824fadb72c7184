//! One adaptive call on the device, planned, allocated and recorded in that order: the
//! buffer sizes from the packed batch ([`AdaptiveSizes`]); the kept buffers sized and the
//! inputs uploaded ([`PassBuffers`]); the counting submission (count, copy the counts to
//! the first vertices, scan them); the counts read back and the outputs sized to the exact
//! total ([`EmitSizes`]); the emitting submission; the host copy.

use super::record::{GroupDispatch, Kept, Submitter, barrier, record_groups};
use super::scan::{ScanStep, ensure_scan_sums, record_scan, scan_steps};
use super::{
    AdaptiveDeviceOutput, AdaptiveDeviceRun, AdaptivePath, Emitted, HostCopy, WalkModules,
};
use crate::adaptive::AdaptiveError;
use crate::gpu::context::GpuContext;
use crate::gpu::error::{Error, GpuResult, Result};
use crate::gpu::memory::memory_barrier;
use crate::gpu::pipelines::{KernelCache, Specialization};
use crate::gpu::shaders::ShaderModuleInfo;
use crate::packing::adaptive::{
    AdaptiveBatch, AdaptiveSizes, ClampReason, EmitSizes, PieceGroup, curve_vertex_ranges,
};
use crate::packing::interface::DispatchParams;
use crate::real::Real;
use crate::shader_constants::{CLAMP_LOOP_LIMIT, CLAMP_SEGMENT_CAP};
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use std::marker::PhantomData;
use std::sync::Arc;

/// A bound buffer range: the buffer and the bytes bound from its start.
type Range = (vk::Buffer, u64);

/// The ranges both passes bind, besides the vertices and draws.
#[derive(Clone, Copy)]
struct PassBuffers {
    /// Bindings 0–5: records, control points, knots, tolerances, counts, first vertices.
    inputs: [Range; 6],
    /// Bindings 8–10: clamp flags, the piece table, the stored parameters.
    tail: [Range; 3],
    /// Stands in for bindings 6 and 7 (vertices and draws) in the counting pass.
    spare: Range,
}

impl PassBuffers {
    fn counts(&self) -> Range {
        self.inputs[4]
    }

    fn firsts(&self) -> Range {
        self.inputs[5]
    }

    /// Bindings 0–10, with `outputs` (the vertices and the draws) as 6 and 7.
    fn bindings(&self, outputs: [Range; 2]) -> Vec<Range> {
        self.inputs
            .iter()
            .copied()
            .chain(outputs)
            .chain(self.tail)
            .collect()
    }
}

/// The status buffer (binding 11): one slot per group, `stride` bytes apart.
#[derive(Clone, Copy)]
struct StatusSlots {
    buffer: vk::Buffer,
    stride: u64,
}

/// The status buffer kept in `res`, with a slot per group of `sizes`.
fn ensure_status(
    ctx: &Arc<GpuContext>,
    res: &mut AdaptivePath,
    sizes: &AdaptiveSizes,
) -> GpuResult<StatusSlots> {
    let (stride, bytes) = sizes.status_slots(ctx.info().min_storage_buffer_offset_alignment);
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
    let buffer = res
        .status
        .ensure(
            ctx,
            "adaptive status",
            bytes,
            usage,
            MemoryLocation::GpuToCpu,
        )?
        .buffer();
    res.status_slots = (sizes.groups, stride);
    Ok(StatusSlots { buffer, stride })
}

/// The emitting pass's outputs: the vertices, the draws (their count follows them), and
/// the readback buffer when the host reads them.
struct EmitBuffers {
    positions: Range,
    draws: Range,
    readback: Option<vk::Buffer>,
}

/// A descriptor pool for one call's sets, destroyed when the call returns. Every
/// submission that uses its sets has been waited for by then: [`Submitter::run`] returns
/// only after its fence signalled (or the submission failed).
struct CallPool<'a> {
    ctx: &'a GpuContext,
    pool: vk::DescriptorPool,
}

impl<'a> CallPool<'a> {
    /// A pool for the sets of a call of `sizes` with `kernels` and `scan`: as many
    /// bindings per set as the widest module reflects.
    fn new(
        ctx: &'a GpuContext,
        kernels: &WalkModules,
        scan: &ShaderModuleInfo,
        sizes: &AdaptiveSizes,
    ) -> GpuResult<CallPool<'a>> {
        let bindings_per_set = kernels.iter().chain([&scan]).map(|m| m.bindings.len());
        let pool = ctx.storage_descriptor_pool(
            sizes.descriptor_sets(),
            bindings_per_set.max().unwrap_or(0) as u32,
        )?;
        Ok(CallPool { ctx, pool })
    }

    /// The pool, no longer destroyed here: for commands recorded into a caller's command
    /// buffer, whose owner destroys it once they have run.
    fn keep(mut self) -> vk::DescriptorPool {
        std::mem::replace(&mut self.pool, vk::DescriptorPool::null())
    }
}

impl Drop for CallPool<'_> {
    fn drop(&mut self) {
        if self.pool == vk::DescriptorPool::null() {
            return;
        }
        // SAFETY: no submission using the pool's sets is pending (see the type).
        unsafe { self.ctx.device().destroy_descriptor_pool(self.pool, None) };
    }
}

/// What the two passes' dispatches are made from.
struct Passes<'a> {
    ctx: &'a GpuContext,
    kernels: WalkModules,
    groups: &'a [PieceGroup],
    pool: vk::DescriptorPool,
    buffers: PassBuffers,
}

impl Passes<'_> {
    /// One dispatch per group of pass `pass` (0 counts, 1 emits), each with a set binding
    /// `outputs` as the vertices and draws and its own slot of `status`; `capacity` the
    /// vertices the output holds. Slots of their own keep the groups' status atomics apart
    /// (dispatches are not ordered against each other).
    fn dispatches(
        &self,
        cache: &mut KernelCache,
        pass: u32,
        outputs: [Range; 2],
        status: StatusSlots,
        capacity: u32,
    ) -> GpuResult<Vec<GroupDispatch>> {
        let ctx = self.ctx;
        let mut out = Vec::with_capacity(self.groups.len());
        for (i, g) in self.groups.iter().enumerate() {
            let slot = (status.buffer, i as u64 * status.stride, STATUS_BYTES);
            let list: Vec<(vk::Buffer, u64, u64)> = self
                .buffers
                .bindings(outputs)
                .into_iter()
                .map(|(b, size)| (b, 0, size))
                .chain([slot])
                .collect();
            let kernel = cache.get(ctx, self.kernels[g.kernel as usize])?;
            let set = kernel.storage_set(ctx, self.pool, &list)?;
            out.push(GroupDispatch {
                params: DispatchParams {
                    first_record: g.first_item,
                    record_count: g.items,
                    vertex_capacity: capacity,
                    ..Default::default()
                },
                pipeline: kernel.pipeline(ctx, Specialization::for_pass(g.degree, pass))?,
                layout: kernel.layout,
                set,
                workgroup_size: kernel.info.workgroup_size[0] as u64,
            });
        }
        Ok(out)
    }
}

/// What both kinds of call set up before the counting pass: the inputs uploaded, the
/// status slots, the call's descriptor pool, the scan's steps and the counting dispatches,
/// and the means to make the emitting ones.
struct Counting<'a> {
    passes: Passes<'a>,
    status: StatusSlots,
    pool: CallPool<'a>,
    steps: Vec<ScanStep>,
    groups: Vec<GroupDispatch>,
}

/// Uploads `batch` (planned as `sizes`) into the buffers `res` keeps and builds the
/// counting pass and the scan with `kernels` and the `scan` module.
fn set_up_counting<'a, R: Real>(
    ctx: &'a Arc<GpuContext>,
    cache: &mut KernelCache,
    res: &mut AdaptivePath,
    batch: &'a AdaptiveBatch<R>,
    kernels: WalkModules,
    scan: &'static ShaderModuleInfo,
    sizes: &AdaptiveSizes,
) -> Result<Counting<'a>> {
    let buffers = upload_inputs(ctx, res, batch, sizes)?;
    let sums = ensure_scan_sums(ctx, &mut res.sums, &sizes.scan_levels)?;
    let status = ensure_status(ctx, res, sizes)?;
    let pool = CallPool::new(ctx, &kernels, scan, sizes)?;
    let passes = Passes {
        ctx,
        kernels,
        groups: &batch.groups,
        pool: pool.pool,
        buffers,
    };
    let levels = &sizes.scan_levels;
    let steps = scan_steps(cache, ctx, pool.pool, scan, buffers.firsts(), &sums, levels)?;
    let spare = buffers.spare;
    let groups = passes.dispatches(cache, 0, [spare, spare], status, 0)?;
    Ok(Counting {
        passes,
        status,
        pool,
        steps,
        groups,
    })
}

/// Where the emitting pass leaves the output: `outputs`, holding `vertices` vertices.
fn device_output(
    outputs: &EmitBuffers,
    sizes: &AdaptiveSizes,
    out: &EmitSizes,
    vertices: u64,
) -> AdaptiveDeviceOutput<'static> {
    AdaptiveDeviceOutput {
        positions: outputs.positions.0,
        vertex_stride: 4 * sizes.real,
        vertices,
        draws: outputs.draws.0,
        draw_count: out.draw_count,
        draw_count_offset: out.draws,
        tessellator: PhantomData,
    }
}

/// Runs `batch` through both passes with `kernels` and the `scan` module, into the
/// buffers `res` keeps; with `readback`, copies the output to the host.
pub(super) fn run_with<R: Real>(
    ctx: &Arc<GpuContext>,
    cache: &mut KernelCache,
    res: &mut AdaptivePath,
    batch: &AdaptiveBatch<R>,
    kernels: WalkModules,
    scan: &'static ShaderModuleInfo,
    readback: bool,
) -> Result<Emitted> {
    let info = ctx.info();
    let sizes = AdaptiveSizes::plan(batch);
    let counting = set_up_counting(ctx, cache, res, batch, kernels, scan, &sizes)?;
    if res.submitter.is_none() {
        res.submitter = Some(Submitter::new(ctx)?);
    }
    let submitter = res.submitter.as_ref().expect("created above");
    let count_seconds = submitter.run(ctx, |cmd| {
        let c = &counting;
        // SAFETY: `cmd` is recording (inside `run`); every handle lives until its wait.
        unsafe {
            record_counting(
                ctx,
                submitter,
                cmd,
                &c.groups,
                &c.steps,
                &c.passes.buffers,
                &sizes,
            )
        }
    })?;

    let read_u32 = |kept: &Kept, len: u64| -> Vec<u32> {
        kept.get()
            .mapped()
            .map(|bytes| bytemuck::pod_collect_to_vec::<u8, u32>(&bytes[..(len * 4) as usize]))
            .unwrap_or_default()
    };
    let counts = read_u32(&res.counts, sizes.slots);
    let firsts = read_u32(&res.firsts, sizes.slots);
    let flags = read_u32(&res.clamped, sizes.curves);
    if let Some(curve) = flags.iter().position(|&f| f == CLAMP_LOOP_LIMIT) {
        return Err(Error::Adaptive(AdaptiveError::DeviceLoopLimit { curve }));
    }
    let ranges = curve_vertex_ranges(&batch.records, &counts, &firsts);
    let out = sizes
        .outputs(ranges.total, res.output_limit(info))
        .map_err(Error::Pack)?;
    let readback_kept = readback.then_some(&mut res.readback);
    let outputs = ensure_outputs(ctx, &mut res.positions, &mut res.draws, readback_kept, &out)?;
    // Sized to the exact total: every curve fits, the status is not read.
    let capacity = out.vertices as u32;
    let emit_groups = counting.passes.dispatches(
        cache,
        1,
        [outputs.positions, outputs.draws],
        counting.status,
        capacity,
    )?;
    let emit_seconds = submitter.run(ctx, |cmd| {
        // SAFETY: as for the counting submission.
        unsafe { record_emitting(ctx, submitter, cmd, &emit_groups, &outputs, &out) }
    })?;

    let device = device_output(&outputs, &sizes, &out, out.vertices);
    res.last = Some(device);
    let host = readback.then(|| {
        let bytes = res.readback.get().mapped().unwrap_or(&[]);
        host_copy::<R>(bytes, &out, emit_seconds.map(|e| e.1))
    });
    let clamped = flags
        .iter()
        .enumerate()
        .filter_map(|(i, &f)| (f == CLAMP_SEGMENT_CAP).then_some((i, ClampReason::SegmentCap)))
        .collect();
    Ok(Emitted {
        run: AdaptiveDeviceRun {
            device,
            curve_first: ranges.first,
            curve_count: ranges.count,
            clamped,
            kernel_seconds: count_seconds.zip(emit_seconds).map(|(c, e)| (c.0, e.0)),
        },
        dims: batch.dims.clone(),
        host,
    })
}

/// An adaptive call recorded into a caller's command buffer: the descriptor pool its
/// commands use (the caller's to keep until they have run) and where the output will lie.
pub(crate) struct Recorded {
    pub(crate) pool: vk::DescriptorPool,
    pub(crate) device: AdaptiveDeviceOutput<'static>,
}

/// Records `batch`'s counting pass, scan and emitting pass into the caller's `cmd`, the
/// output sized for `capacity` vertices (a curve that would end past it writes only an
/// empty draw, and the status counts it), then a barrier that makes the status and clamp
/// flags visible to the host.
///
/// # Safety
/// `cmd` is a primary command buffer recording on `ctx`'s device, from a compute-capable
/// family; the kept buffers and the returned pool live, unchanged, until every submission
/// of `cmd` has finished.
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn record_with<R: Real>(
    ctx: &Arc<GpuContext>,
    cache: &mut KernelCache,
    res: &mut AdaptivePath,
    batch: &AdaptiveBatch<R>,
    kernels: WalkModules,
    scan: &'static ShaderModuleInfo,
    capacity: u64,
    cmd: vk::CommandBuffer,
) -> Result<Recorded> {
    let info = ctx.info();
    let sizes = AdaptiveSizes::plan(batch);
    let out = sizes
        .outputs(capacity, res.output_limit(info))
        .map_err(Error::Pack)?;
    let counting = set_up_counting(ctx, cache, res, batch, kernels, scan, &sizes)?;
    let outputs = ensure_outputs(ctx, &mut res.positions, &mut res.draws, None, &out)?;
    let emit_groups = counting.passes.dispatches(
        cache,
        1,
        [outputs.positions, outputs.draws],
        counting.status,
        capacity as u32,
    )?;
    let device = ctx.device();
    let max_x = info.max_compute_work_group_count[0] as u64;
    // SAFETY: as the caller guarantees; the draws buffer holds the draws and their count,
    // the status a slot per group.
    unsafe {
        let c = &counting;
        record_count_and_scan(ctx, cmd, &c.groups, &c.steps, &c.passes.buffers, &sizes);
        device.cmd_fill_buffer(cmd, c.status.buffer, 0, vk::WHOLE_SIZE, 0);
        device.cmd_fill_buffer(cmd, outputs.draws.0, out.draws, 4, out.draw_count);
        barrier(ctx, cmd);
        record_groups(ctx, cmd, &emit_groups, max_x);
        memory_barrier(device, cmd, WRITES, HOST_READ);
    }
    Ok(Recorded {
        device: device_output(&outputs, &sizes, &out, capacity),
        pool: counting.pool.keep(),
    })
}

/// Bytes of one group's status: the vertices needed, the curves that did not fit.
pub(super) const STATUS_BYTES: u64 = 8;

/// Sizes the kept buffers for `sizes`, uploads the batch's inputs (and zeroed clamp
/// flags), and gives the ranges the passes bind.
fn upload_inputs<R: Real>(
    ctx: &Arc<GpuContext>,
    res: &mut AdaptivePath,
    batch: &AdaptiveBatch<R>,
    sizes: &AdaptiveSizes,
) -> GpuResult<PassBuffers> {
    let none = vk::BufferUsageFlags::empty();
    let upload = |k: &mut Kept, name, bytes: &[u8]| k.upload(ctx, name, bytes, none).map(|_| ());
    upload(
        &mut res.records,
        "curve records",
        bytemuck::cast_slice(&batch.records),
    )?;
    upload(
        &mut res.controls,
        "control points",
        bytemuck::cast_slice(&batch.controls),
    )?;
    upload(&mut res.knots, "knots", bytemuck::cast_slice(&batch.knots))?;
    upload(
        &mut res.tolerances,
        "tolerances",
        bytemuck::cast_slice(&batch.tolerances),
    )?;
    upload(
        &mut res.pieces,
        "piece table",
        bytemuck::cast_slice(&batch.pieces),
    )?;
    upload(
        &mut res.clamped,
        "clamp flags",
        &vec![0u8; (sizes.curves * 4) as usize],
    )?;
    // Read and written by the host too: the counts are read back, the first vertices
    // copied from the counts on the device before the scan.
    let host_rw = |k: &mut Kept, name, usage| {
        let usage = usage | vk::BufferUsageFlags::STORAGE_BUFFER;
        k.ensure(ctx, name, sizes.counts, usage, MemoryLocation::CpuToGpu)
            .map(|_| ())
    };
    host_rw(
        &mut res.counts,
        "vertex counts",
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    host_rw(
        &mut res.firsts,
        "first vertices",
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let device_only = |k: &mut Kept, name, size| {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        k.ensure(ctx, name, size, usage, MemoryLocation::GpuOnly)
            .map(|_| ())
    };
    device_only(
        &mut res.segment_ends,
        "stored parameters",
        sizes.segment_ends,
    )?;
    device_only(&mut res.spare, "scan spare", 16)?;
    let range = |k: &Kept, bytes: u64| (k.get().buffer(), bytes);
    Ok(PassBuffers {
        inputs: [
            range(&res.records, sizes.records),
            range(&res.controls, sizes.controls),
            range(&res.knots, sizes.knots),
            range(&res.tolerances, sizes.tolerances),
            range(&res.counts, sizes.counts),
            range(&res.firsts, sizes.firsts),
        ],
        tail: [
            range(&res.clamped, sizes.clamped),
            range(&res.pieces, sizes.pieces),
            range(&res.segment_ends, sizes.segment_ends),
        ],
        spare: range(&res.spare, 16),
    })
}

/// Sizes the emitting pass's outputs (and, when given, the readback buffer) for `out`.
fn ensure_outputs(
    ctx: &Arc<GpuContext>,
    positions: &mut Kept,
    draws: &mut Kept,
    readback: Option<&mut Kept>,
    out: &EmitSizes,
) -> GpuResult<EmitBuffers> {
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER
        | vk::BufferUsageFlags::VERTEX_BUFFER
        | vk::BufferUsageFlags::TRANSFER_SRC;
    let location = MemoryLocation::GpuOnly;
    let positions = positions.ensure(ctx, "adaptive positions", out.positions, usage, location)?;
    let positions = (positions.buffer(), out.positions.max(4));
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER
        | vk::BufferUsageFlags::INDIRECT_BUFFER
        | vk::BufferUsageFlags::TRANSFER_SRC
        | vk::BufferUsageFlags::TRANSFER_DST;
    let draws = draws.ensure(ctx, "indirect draws", out.draws_buffer, usage, location)?;
    let draws = (draws.buffer(), out.draws);
    let readback = match readback {
        Some(k) => Some(
            k.ensure(
                ctx,
                "adaptive readback",
                out.readback,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?
            .buffer(),
        ),
        None => None,
    };
    Ok(EmitBuffers {
        positions,
        draws,
        readback,
    })
}

/// The counting submission: count, copy the counts to the first vertices, scan them, and
/// make the counts, first vertices and clamp flags visible to the host.
///
/// # Safety
/// `cmd` is recording (inside [`Submitter::run`]), and every handle lives until its wait.
unsafe fn record_counting(
    ctx: &GpuContext,
    submitter: &Submitter,
    cmd: vk::CommandBuffer,
    groups: &[GroupDispatch],
    steps: &[ScanStep],
    buffers: &PassBuffers,
    sizes: &AdaptiveSizes,
) {
    // SAFETY: as the caller guarantees.
    unsafe {
        record_count_and_scan(ctx, cmd, groups, steps, buffers, sizes);
        submitter.mark(ctx, cmd);
        memory_barrier(ctx.device(), cmd, WRITES, HOST_READ);
    }
}

/// Compute and transfer writes, the first scope of the barriers to the host.
const WRITES: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::COMPUTE_SHADER.as_raw() | vk::PipelineStageFlags::TRANSFER.as_raw(),
    ),
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_WRITE.as_raw() | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
    ),
);

/// Host reads, their second scope.
const HOST_READ: (vk::PipelineStageFlags, vk::AccessFlags) =
    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);

/// The counting pass, the counts copied to the first vertices, and their scan.
///
/// # Safety
/// `cmd` is recording, and every handle lives until its submission finished.
unsafe fn record_count_and_scan(
    ctx: &GpuContext,
    cmd: vk::CommandBuffer,
    groups: &[GroupDispatch],
    steps: &[ScanStep],
    buffers: &PassBuffers,
    sizes: &AdaptiveSizes,
) {
    let max_x = ctx.info().max_compute_work_group_count[0] as u64;
    let copy = vk::BufferCopy {
        src_offset: 0,
        dst_offset: 0,
        size: sizes.slots * 4,
    };
    // SAFETY: as the caller guarantees; every record has at least one slot, so the copy
    // is not empty.
    unsafe {
        record_groups(ctx, cmd, groups, max_x);
        barrier(ctx, cmd);
        let (counts, firsts) = (buffers.counts().0, buffers.firsts().0);
        ctx.device().cmd_copy_buffer(cmd, counts, firsts, &[copy]);
        barrier(ctx, cmd);
        record_scan(ctx, cmd, steps, max_x);
    }
}

/// The emitting submission: the draw count filled in, the vertices and draws written,
/// and with a readback buffer all three copied there for the host.
///
/// # Safety
/// `cmd` is recording (inside [`Submitter::run`]), and every handle lives until its wait.
unsafe fn record_emitting(
    ctx: &GpuContext,
    submitter: &Submitter,
    cmd: vk::CommandBuffer,
    groups: &[GroupDispatch],
    outputs: &EmitBuffers,
    out: &EmitSizes,
) {
    let device = ctx.device();
    let max_x = ctx.info().max_compute_work_group_count[0] as u64;
    let draws = outputs.draws.0;
    // SAFETY: as the caller guarantees; the draws buffer holds the draws and the count.
    unsafe {
        device.cmd_fill_buffer(cmd, draws, out.draws, 4, out.draw_count);
        record_groups(ctx, cmd, groups, max_x);
        submitter.mark(ctx, cmd);
    }
    // Without one, a renderer's own barrier makes the writes visible to its draws.
    let Some(readback) = outputs.readback else {
        return;
    };
    let vertices = vk::BufferCopy {
        src_offset: 0,
        dst_offset: 0,
        size: out.positions,
    };
    let draws_and_count = vk::BufferCopy {
        src_offset: 0,
        dst_offset: out.positions,
        size: out.draws_buffer,
    };
    let transfer = (
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
    );
    // SAFETY: as the caller guarantees; the readback buffer holds `out.readback` bytes.
    unsafe {
        // The kernel's vertices and draws and the filled count, for the copies.
        barrier(ctx, cmd);
        if out.positions > 0 {
            device.cmd_copy_buffer(cmd, outputs.positions.0, readback, &[vertices]);
        }
        device.cmd_copy_buffer(cmd, draws, readback, &[draws_and_count]);
        memory_barrier(device, cmd, transfer, HOST_READ);
    }
}

/// The host's copy of the output from the readback buffer's `bytes`: `(x, y, z, t)`
/// vertices, then the draws, then their count.
fn host_copy<R: Real>(bytes: &[u8], out: &EmitSizes, seconds: Option<f64>) -> HostCopy {
    let draws_at = out.positions as usize;
    let count_at = draws_at + out.draws as usize;
    let vertices: Vec<[R; 4]> = bytemuck::pod_collect_to_vec(&bytes[..draws_at]);
    HostCopy {
        params: vertices.iter().map(|v| v[3].to_f64()).collect(),
        points: vertices
            .iter()
            .map(|v| DVec3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64()))
            .collect(),
        draws: bytemuck::pod_collect_to_vec(&bytes[draws_at..count_at]),
        draw_count: bytemuck::pod_read_unaligned::<u32>(&bytes[count_at..count_at + 4]),
        seconds,
    }
}
