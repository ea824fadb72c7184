//! Adaptive tessellation on the GPU: a counting pass per piece (PASS 0 of one of three
//! modules of `shaders/adaptive.comp`, `WalkKernel`: `adaptive_cubic` for polynomial
//! cubics, `adaptive_low` for every other piece of degree 1 to 3, `adaptive` for the
//! rest) that walks the piece and stores the local
//! parameter of each vertex in the piece's room (sized by the host from the piece's uniform
//! count, the walk's most segments), a multi-level exclusive scan of the counts
//! (`shaders/scan.comp`), the total read back so the output is at least its exact size (no
//! fixed cap, nothing dropped), and an emitting pass (PASS 1) that evaluates exactly the
//! counted vertices at the stored parameters (walking again only a piece whose walk outgrew
//! its room) and writes one `VkDrawIndirectCommand` per curve; the draw count follows them
//! in the draws buffer (the layout `vkCmdDrawIndirectCount` reads). [`Tessellator::tessellate_adaptive`](super::Tessellator::tessellate_adaptive) reads
//! the vertices, the draws and the count back. Every buffer is kept in the [`Tessellator`](super::Tessellator)
//! for the next call (`AdaptivePath`). The algorithm and its bounds are in
//! [`crate::adaptive`], the packing in [`crate::packing::adaptive`], the CPU counterpart
//! of the kernels in [`crate::counterparts::adaptive`] and of the scan in
//! [`crate::counterparts::scan`].

mod record;
mod run;
mod scan;

use super::context::GpuContext;
use super::error::{GpuError, Result};
use super::pipelines::KernelCache;
use super::shaders;
use crate::Curve;
use crate::packing::adaptive::{
    AdaptiveBatch, AdaptiveOptions, AdaptiveOutput, ClampReason, DrawIndirect, Room, WALK_KERNELS,
    pack_adaptive,
};
use crate::real::{Precision, Real};
use crate::tessellate::Tessellation;
use ash::vk;
use glam::DVec3;
use record::{Kept, Submitter};
use run::{record_with, run_with};
pub(crate) use scan::exclusive_scan;
use std::marker::PhantomData;
use std::sync::Arc;

/// The barrier between the emitting pass's writes and a renderer's indirect draws of them
/// (`srcStageMask`, `srcAccessMask`, `dstStageMask`, `dstAccessMask`).
pub const INDIRECT_DRAW_BARRIER: (
    vk::PipelineStageFlags,
    vk::AccessFlags,
    vk::PipelineStageFlags,
    vk::AccessFlags,
) = (
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::COMPUTE_SHADER.as_raw() | vk::PipelineStageFlags::TRANSFER.as_raw(),
    ),
    // The draws are shader writes, the draw count a fill.
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_WRITE.as_raw() | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
    ),
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags::VERTEX_INPUT.as_raw(),
    ),
    vk::AccessFlags::from_raw(
        vk::AccessFlags::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags::VERTEX_ATTRIBUTE_READ.as_raw(),
    ),
);

/// [`INDIRECT_DRAW_BARRIER`] in synchronization2 form (`VkMemoryBarrier2`, for
/// `vkCmdPipelineBarrier2`): `srcStageMask`, `srcAccessMask`, `dstStageMask`,
/// `dstAccessMask`.
pub const INDIRECT_DRAW_BARRIER_2: (
    vk::PipelineStageFlags2,
    vk::AccessFlags2,
    vk::PipelineStageFlags2,
    vk::AccessFlags2,
) = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::CLEAR.as_raw()
            | vk::PipelineStageFlags2::COPY.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw() | vk::AccessFlags2::TRANSFER_WRITE.as_raw(),
    ),
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags2::VERTEX_ATTRIBUTE_READ.as_raw(),
    ),
);

/// The kernel modules of one precision, indexed by [`WalkKernel`].
type WalkModules = [&'static shaders::ShaderModuleInfo; WALK_KERNELS];

/// The module of each [`WalkKernel`] in `precision`.
fn walk_modules(precision: Precision) -> WalkModules {
    match precision {
        Precision::F32 => [
            &shaders::ADAPTIVE_F32,
            &shaders::ADAPTIVE_SMALL_F32,
            &shaders::ADAPTIVE_LOW_F32,
            &shaders::ADAPTIVE_CUBIC_F32,
        ],
        Precision::F64 => [
            &shaders::ADAPTIVE_F64,
            &shaders::ADAPTIVE_SMALL_F64,
            &shaders::ADAPTIVE_LOW_F64,
            &shaders::ADAPTIVE_CUBIC_F64,
        ],
    }
}

impl AdaptivePath {
    /// Packs `curves`, runs both passes and the scan, and leaves the output on the device
    /// (and, with `readback`, copies it to the host); at most `most` stored parameters per
    /// piece. The buffers stay here for the next call: nothing is allocated while batches
    /// fit what earlier ones needed.
    pub(crate) fn tessellate(
        &mut self,
        ctx: &Arc<GpuContext>,
        kernels: &mut KernelCache,
        curves: &[Curve],
        options: &AdaptiveOptions,
        most: u32,
        readback: bool,
    ) -> Result<Emitted> {
        match options.precision {
            Precision::F32 => self.run::<f32>(
                ctx,
                kernels,
                curves,
                options,
                walk_modules(Precision::F32),
                most,
                readback,
            ),
            Precision::F64 => {
                if !ctx.float64_enabled() {
                    return Err(GpuError::Unsupported {
                        device: ctx.info().name.clone(),
                        feature: "shaderFloat64 (f64 kernels)",
                    }
                    .into());
                }
                self.run::<f64>(
                    ctx,
                    kernels,
                    curves,
                    options,
                    walk_modules(Precision::F64),
                    most,
                    readback,
                )
            }
        }
    }

    /// Packs `curves` and records both passes and the scan into the caller's `cmd`, the
    /// output sized for `capacity` vertices.
    ///
    /// # Safety
    /// As [`run::record_with`]: the kept buffers and the returned pool must stay as they
    /// are until every submission of `cmd` has finished.
    pub(crate) unsafe fn record(
        &mut self,
        ctx: &Arc<GpuContext>,
        kernels: &mut KernelCache,
        curves: &[Curve],
        options: &AdaptiveOptions,
        capacity: u64,
        cmd: vk::CommandBuffer,
    ) -> Result<run::Recorded> {
        if curves.is_empty() {
            return Err(GpuError::Misuse {
                call: "Tessellator::record_adaptive",
                why: "no curves to record",
            }
            .into());
        }
        let modules = walk_modules(options.precision);
        if options.precision == Precision::F64 && !ctx.float64_enabled() {
            return Err(GpuError::Unsupported {
                device: ctx.info().name.clone(),
                feature: "shaderFloat64 (f64 kernels)",
            }
            .into());
        }
        // The call's arguments, and the precision's batch slot.
        #[allow(clippy::too_many_arguments)]
        fn go<R: Real + SpareBatch>(
            path: &mut AdaptivePath,
            ctx: &Arc<GpuContext>,
            kernels: &mut KernelCache,
            curves: &[Curve],
            options: &AdaptiveOptions,
            modules: WalkModules,
            capacity: u64,
            cmd: vk::CommandBuffer,
        ) -> Result<run::Recorded> {
            let real = std::mem::size_of::<R>() as u64;
            let room = Room {
                budget: (ctx.info().max_storage_buffer_range / real).min(u32::MAX as u64),
                most: u32::MAX,
            };
            let spare = R::slot(&mut path.spare_batches).take();
            let batch = pack_adaptive::<R>(curves, &options.tolerance, room, spare)?;
            // The buffers change: what an earlier call left there is gone.
            path.last = None;
            // SAFETY: as the caller guarantees.
            let result = unsafe {
                record_with(
                    ctx,
                    kernels,
                    path,
                    &batch,
                    modules,
                    &shaders::SCAN_F32,
                    capacity,
                    cmd,
                )
            };
            *R::slot(&mut path.spare_batches) = Some(batch);
            result
        }
        match options.precision {
            Precision::F32 => {
                go::<f32>(self, ctx, kernels, curves, options, modules, capacity, cmd)
            }
            Precision::F64 => {
                go::<f64>(self, ctx, kernels, curves, options, modules, capacity, cmd)
            }
        }
    }

    /// The status of the last recorded call and the clamp flags of its `curves` curves.
    ///
    /// # Safety
    /// Every submission of that call's commands has finished.
    pub(crate) unsafe fn recorded_status(&self, curves: usize) -> AdaptiveStatus {
        let words = |k: &Kept, n: usize| -> Vec<u32> {
            k.get()
                .mapped()
                .map(|b| bytemuck::pod_collect_to_vec::<u8, u32>(&b[..4 * n]))
                .unwrap_or_default()
        };
        let (slots, stride) = self.status_slots;
        let words_per_slot = (stride / 4) as usize;
        let status = words(&self.status, slots as usize * words_per_slot);
        let slot = |i: usize| &status[i * words_per_slot..i * words_per_slot + 2];
        let flags = words(&self.clamped, curves);
        AdaptiveStatus {
            needed_vertices: (0..slots as usize).map(|i| slot(i)[0]).max().unwrap_or(0) as u64,
            curves_not_fitted: (0..slots as usize).map(|i| slot(i)[1]).sum(),
            loop_limited: flags
                .iter()
                .position(|&f| f == crate::shader_constants::CLAMP_LOOP_LIMIT),
            clamped: flags
                .iter()
                .enumerate()
                .filter_map(|(i, &f)| {
                    (f == crate::shader_constants::CLAMP_SEGMENT_CAP)
                        .then_some((i, ClampReason::SegmentCap))
                })
                .collect(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn run<R: Real + SpareBatch>(
        &mut self,
        ctx: &Arc<GpuContext>,
        kernels: &mut KernelCache,
        curves: &[Curve],
        options: &AdaptiveOptions,
        walk_modules: WalkModules,
        most: u32,
        readback: bool,
    ) -> Result<Emitted> {
        if curves.is_empty() {
            // Nothing on the device: the last output is gone, as after any other call.
            self.last = None;
            return Ok(Emitted {
                run: AdaptiveDeviceRun {
                    device: AdaptiveDeviceOutput {
                        positions: vk::Buffer::null(),
                        vertex_stride: 4 * std::mem::size_of::<R>() as u64,
                        vertices: 0,
                        draws: vk::Buffer::null(),
                        draw_count: 0,
                        draw_count_offset: 0,
                        tessellator: PhantomData,
                    },
                    curve_first: Vec::new(),
                    curve_count: Vec::new(),
                    clamped: Vec::new(),
                    kernel_seconds: None,
                },
                dims: Vec::new(),
                host: Some(HostCopy::default()),
            });
        }
        let real = std::mem::size_of::<R>() as u64;
        let room = Room {
            budget: (ctx.info().max_storage_buffer_range / real).min(u32::MAX as u64),
            most,
        };
        let spare = R::slot(&mut self.spare_batches).take();
        // A refusal here comes before anything changed on the device: the last output stays.
        let batch = pack_adaptive::<R>(curves, &options.tolerance, room, spare)?;
        // The buffers are about to change: the last output is gone unless this call succeeds.
        self.last = None;
        let result = run_with(
            ctx,
            kernels,
            self,
            &batch,
            walk_modules,
            &shaders::SCAN_F32,
            readback,
        );
        *R::slot(&mut self.spare_batches) = Some(batch);
        let result = result?;
        ctx.check_validation()?;
        Ok(result)
    }
}

/// What adaptive tessellation keeps in the `Tessellator` from one call to the next, so that a
/// renderer tessellating every frame allocates nothing in the steady state (and, on CPU
/// devices such as lavapipe, whose kernels pay the page faults of fresh memory, touches
/// only mapped pages): the uploaded inputs (records, control points, knots, tolerances,
/// work items), the per-piece counts and first vertices, the scan's block sums, the stored
/// parameters, the clamp flags, the vertices, the indirect draws, the readback buffer, and
/// the command buffer, fence and timestamp queries, and on the host the last packed batch.
/// Each buffer grows (to a quarter more than the batch needs) only when a batch needs more
/// than it holds, and is freed with the Tessellator or by its `release_adaptive_buffers`.
#[derive(Debug, Default)]
pub(crate) struct AdaptivePath {
    records: Kept,
    controls: Kept,
    knots: Kept,
    tolerances: Kept,
    counts: Kept,
    firsts: Kept,
    clamped: Kept,
    pieces: Kept,
    segment_ends: Kept,
    spare: Kept,
    sums: Vec<Kept>,
    positions: Kept,
    draws: Kept,
    readback: Kept,
    /// The emitting pass's status, a slot per group (`run::STATUS_BYTES`), read for
    /// recorded calls.
    status: Kept,
    /// The last call's status slots: how many, and the bytes between them.
    status_slots: (u64, u64),
    /// A smaller output range than the device's `maxStorageBufferRange`, to test the
    /// splitting of large calls (`Tessellator::limit_adaptive_output_range`).
    pub(crate) output_range: Option<u64>,
    submitter: Option<Submitter>,
    /// What the last call left in `positions` and `draws`.
    last: Option<AdaptiveDeviceOutput<'static>>,
    /// The last call's packed batch of each precision, whose vectors the next call of that
    /// precision refills: fresh ones would page-fault on every call (about 5 ms of a
    /// 100,000-curve call here).
    spare_batches: SpareBatches,
}

/// The last packed batch of each precision.
#[derive(Default)]
struct SpareBatches {
    f32: Option<AdaptiveBatch<f32>>,
    f64: Option<AdaptiveBatch<f64>>,
}

impl std::fmt::Debug for SpareBatches {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpareBatches").finish_non_exhaustive()
    }
}

/// The precision's slot in [`SpareBatches`].
trait SpareBatch: Sized {
    fn slot(spares: &mut SpareBatches) -> &mut Option<AdaptiveBatch<Self>>;
}

impl SpareBatch for f32 {
    fn slot(spares: &mut SpareBatches) -> &mut Option<AdaptiveBatch<f32>> {
        &mut spares.f32
    }
}

impl SpareBatch for f64 {
    fn slot(spares: &mut SpareBatches) -> &mut Option<AdaptiveBatch<f64>> {
        &mut spares.f64
    }
}

/// Where the last adaptive tessellation left its output on the device, for a renderer
/// that draws it from there: bind `positions` as the vertex buffer (`(x, y, z, t)` per
/// vertex, `vertex_stride` bytes each; f32 or f64 as asked) and call
/// `vkCmdDrawIndirectCount(draws, 0, draws, draw_count_offset, draw_count, 16)` or
/// `vkCmdDrawIndirect(draws, 0, draw_count, 16)`. The buffers belong to the
/// `Tessellator` and stay valid, their contents unchanged, while this value borrows it:
/// until its next adaptive call, `release_adaptive_buffers` or its drop, none of which
/// compiles while the borrow lives. The call that wrote them has
/// finished; before drawing, record [`INDIRECT_DRAW_BARRIER`] on the same queue (a pipeline
/// barrier also orders earlier submissions), which makes the kernel's writes visible to the
/// indirect-command and vertex-input reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdaptiveDeviceOutput<'t> {
    /// The vertices (`VERTEX_BUFFER` usage).
    pub positions: vk::Buffer,
    /// Bytes per vertex.
    pub vertex_stride: u64,
    /// Vertices written.
    pub vertices: u64,
    /// One `VkDrawIndirectCommand` per curve, then the draw count (`INDIRECT_BUFFER` usage).
    pub draws: vk::Buffer,
    /// Draws written (the number of curves).
    pub draw_count: u32,
    /// Byte offset of the draw count in `draws`.
    pub draw_count_offset: u64,
    /// The borrow of the `Tessellator` that owns the buffers.
    tessellator: PhantomData<&'t ()>,
}

impl<'t> AdaptiveDeviceOutput<'t> {
    /// The same handles under the borrow `'b` of their owner.
    pub(crate) fn borrowed<'b>(self) -> AdaptiveDeviceOutput<'b> {
        AdaptiveDeviceOutput {
            tessellator: PhantomData,
            ..self
        }
    }
}

/// The result of [`super::Tessellator::tessellate_adaptive_on_device`]: the output on the device and the per-curve
/// layout the host read back with the total.
#[derive(Clone, Debug)]
pub struct AdaptiveDeviceRun<'t> {
    /// Where the vertices and draws lie.
    pub device: AdaptiveDeviceOutput<'t>,
    /// Each curve's first vertex in [`AdaptiveDeviceOutput::positions`].
    pub curve_first: Vec<u32>,
    /// Each curve's vertex count (the `vertexCount` of its draw).
    pub curve_count: Vec<u32>,
    /// Curves whose tolerance is not guaranteed, and why.
    pub clamped: Vec<(usize, ClampReason)>,
    /// GPU seconds of the counting pass with the scan, and of the emitting pass.
    pub kernel_seconds: Option<(f64, f64)>,
}

/// What a recorded adaptive call found on the device, read once its commands have run
/// ([`RecordedAdaptive::status`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AdaptiveStatus {
    /// Vertices the batch needs: the end of its last curve. Record again with at least
    /// this capacity when curves did not fit.
    pub needed_vertices: u64,
    /// Curves that would have ended past the capacity: each wrote no vertex and a draw of
    /// 0 vertices (the others are complete, at the same places as with room for all).
    pub curves_not_fitted: u32,
    /// A curve whose walk the device ended early (its vertices are not to be trusted; the
    /// read-back call refuses it as `AdaptiveError::DeviceLoopLimit`).
    pub loop_limited: Option<usize>,
    /// Curves whose tolerance is not guaranteed, and why.
    pub clamped: Vec<(usize, ClampReason)>,
}

impl AdaptiveStatus {
    /// Every curve was written, and every walk finished.
    pub fn is_complete(&self) -> bool {
        self.curves_not_fitted == 0 && self.loop_limited.is_none()
    }
}

/// An adaptive tessellation recorded into the caller's command buffer
/// ([`super::Tessellator::record_adaptive`]). It borrows the Tessellator, whose buffers
/// the commands use; dropping it frees the commands' descriptor sets, so it must live
/// until they have run.
pub struct RecordedAdaptive<'t> {
    pub(crate) ctx: Arc<GpuContext>,
    pub(crate) path: &'t AdaptivePath,
    pub(crate) pool: vk::DescriptorPool,
    pub(crate) device: AdaptiveDeviceOutput<'t>,
    pub(crate) curves: usize,
}

impl<'t> RecordedAdaptive<'t> {
    /// Where the output will lie once the commands have run: `positions` holds
    /// `vertices` (the capacity) vertices, of which the curves' draws name those written.
    pub fn device(&self) -> AdaptiveDeviceOutput<'t> {
        self.device
    }

    /// What the commands found: the vertices needed, the curves that did not fit.
    ///
    /// # Safety
    /// Every submission of the command buffer the call was recorded into has finished
    /// (its fence signalled, or the queue is idle); before that the device may still be
    /// writing what this reads.
    pub unsafe fn status(&self) -> AdaptiveStatus {
        // SAFETY: guaranteed by the caller.
        unsafe { self.path.recorded_status(self.curves) }
    }
}

impl Drop for RecordedAdaptive<'_> {
    fn drop(&mut self) {
        // SAFETY: `Tessellator::record_adaptive`'s contract: the commands using the pool's
        // sets have run before this is dropped.
        unsafe { self.ctx.device().destroy_descriptor_pool(self.pool, None) };
    }
}

impl std::fmt::Debug for RecordedAdaptive<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordedAdaptive")
            .field("device", &self.device)
            .field("curves", &self.curves)
            .finish_non_exhaustive()
    }
}

/// What the emitting submission copied to the host, when asked to.
#[derive(Debug, Default)]
struct HostCopy {
    params: Vec<f64>,
    points: Vec<DVec3>,
    draws: Vec<DrawIndirect>,
    draw_count: u32,
    seconds: Option<f64>,
}

/// One adaptive call's result.
pub(crate) struct Emitted {
    pub(crate) run: AdaptiveDeviceRun<'static>,
    dims: Vec<u8>,
    host: Option<HostCopy>,
}

impl Emitted {
    /// The read-back output ([`tessellate`]; called only when the host copy was made).
    pub(crate) fn into_output(self) -> AdaptiveOutput {
        let host = self.host.unwrap_or_default();
        let run = self.run;
        AdaptiveOutput {
            tessellation: Tessellation {
                dims: self.dims,
                first: run.curve_first.iter().map(|&f| f as usize).collect(),
                count: run.curve_count.iter().map(|&c| c as usize).collect(),
                params: host.params,
                points: host.points,
                d1: Vec::new(),
                d2: Vec::new(),
            },
            draws: host.draws,
            draw_count: host.draw_count,
            clamped: run.clamped,
            kernel_seconds: run.kernel_seconds,
            readback_seconds: host.seconds,
        }
    }
}

impl AdaptivePath {
    fn all(&mut self) -> impl Iterator<Item = &mut Kept> {
        [
            &mut self.records,
            &mut self.controls,
            &mut self.knots,
            &mut self.tolerances,
            &mut self.counts,
            &mut self.firsts,
            &mut self.clamped,
            &mut self.pieces,
            &mut self.segment_ends,
            &mut self.spare,
            &mut self.positions,
            &mut self.draws,
            &mut self.readback,
            &mut self.status,
        ]
        .into_iter()
        .chain(self.sums.iter_mut())
    }

    /// The most bytes one output binding may hold: the device's `maxStorageBufferRange`,
    /// or less for tests (`output_range`).
    pub(crate) fn output_limit(&self, info: &super::device::DeviceInfo) -> u64 {
        self.output_range
            .map_or(info.max_storage_buffer_range, |r| {
                r.min(info.max_storage_buffer_range)
            })
    }

    /// Where the last call left its output, if it succeeded.
    pub(crate) fn last(&self) -> Option<AdaptiveDeviceOutput<'_>> {
        self.last.map(AdaptiveDeviceOutput::borrowed)
    }

    /// Bytes of all kept buffers.
    pub(crate) fn bytes(&mut self) -> u64 {
        self.all().map(|k| k.bytes()).sum()
    }

    /// Frees everything.
    ///
    /// # Safety
    /// No submission may be pending.
    pub(crate) unsafe fn destroy(&mut self, ctx: &GpuContext) {
        // Dropped: no submission is pending (the caller's contract).
        for k in self.all() {
            k.release();
        }
        self.sums.clear();
        if let Some(s) = self.submitter.take() {
            // SAFETY: guaranteed by the caller.
            unsafe { s.destroy(ctx) };
        }
        self.last = None;
        self.spare_batches = SpareBatches::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packing::adaptive::WalkKernel;

    /// Every piece goes to a module built for its points, of its precision, and the three
    /// special modules are the ones their kernel names.
    #[test]
    fn each_walk_kernel_has_room_for_its_pieces() {
        let rational = [
            [1.0f32, 0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0, 0.5],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for precision in [Precision::F32, Precision::F64] {
            let modules = walk_modules(precision);
            for degree in 0..=crate::packing::batch::MAX_BEZIER_DEGREE {
                let controls: Vec<[f32; 4]> = (0..=degree).map(|k| rational[k % 4]).collect();
                let kernel = WalkKernel::of(degree, &controls);
                let module = modules[kernel as usize];
                assert!(
                    module.max_points() as usize > degree,
                    "{} at degree {degree}",
                    module.name
                );
                assert_eq!(module.precision, precision, "{}", module.name);
            }
            assert_eq!(
                modules[WalkKernel::Small as usize].max_points(),
                shaders::SMALL_POINTS
            );
            assert_eq!(modules[WalkKernel::Low as usize].max_points(), 4);
            assert_eq!(
                modules[WalkKernel::Cubic as usize].define("ADAPTIVE_CUBIC"),
                Some("1")
            );
            assert_eq!(modules[WalkKernel::General as usize].max_points(), 32);
        }
    }
}
