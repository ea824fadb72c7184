//! The multi-level exclusive scan of the counting pass's counts (`shaders/scan.comp`):
//! its block-sum buffers, its steps and their recording, and the scan run alone for the
//! tests (its CPU counterpart is [`crate::counterparts::scan`]).

use super::super::context::GpuContext;
use super::super::error::GpuResult;
use super::super::pipelines::{KernelCache, Specialization};
use super::super::shaders;
use super::record::{Kept, Submitter, barrier, descriptor_set, record_dispatch};
use crate::packing::adaptive::{SCAN_BLOCK, grid, scan_level_sizes};
use crate::packing::interface::DispatchParams;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The block-sum buffers of every level above the first, grown as needed; their bindings.
pub(super) fn ensure_scan_sums(
    ctx: &Arc<GpuContext>,
    sums: &mut Vec<Kept>,
    level_sizes: &[u64],
) -> GpuResult<Vec<(vk::Buffer, u64)>> {
    if sums.len() < level_sizes.len() - 1 {
        sums.resize_with(level_sizes.len() - 1, Kept::default);
    }
    level_sizes[1..]
        .iter()
        .zip(sums.iter_mut())
        .map(|(&size, kept)| {
            let bytes = size.max(1) * 4;
            let b = kept.ensure(
                ctx,
                "scan block sums",
                bytes,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
            )?;
            Ok((b.buffer(), bytes))
        })
        .collect()
}

/// One level of the scan: its descriptor set (values, block sums), the block-scan and the
/// add pipelines, their layout, and how many values the level holds.
pub(super) struct ScanStep {
    set: vk::DescriptorSet,
    scan: vk::Pipeline,
    add: vk::Pipeline,
    layout: vk::PipelineLayout,
    values: u64,
}

/// The scan's steps over `values` (level 0) and the block sums of the levels above.
pub(super) fn scan_steps(
    kernels: &mut KernelCache,
    ctx: &GpuContext,
    pool: vk::DescriptorPool,
    module: &'static shaders::ShaderModuleInfo,
    values: (vk::Buffer, u64),
    sums: &[(vk::Buffer, u64)],
    level_sizes: &[u64],
) -> GpuResult<Vec<ScanStep>> {
    let kernel = kernels.get(ctx, module)?;
    let (scan, add) = (
        kernel.pipeline(ctx, Specialization::for_pass(0, 0))?,
        kernel.pipeline(ctx, Specialization::for_pass(0, 1))?,
    );
    let mut steps = Vec::with_capacity(sums.len());
    for (k, &size) in level_sizes.iter().enumerate().take(level_sizes.len() - 1) {
        let input = if k == 0 { values } else { sums[k - 1] };
        steps.push(ScanStep {
            set: descriptor_set(ctx, pool, kernel, &[input, sums[k]])?,
            scan,
            add,
            layout: kernel.layout,
            values: size,
        });
    }
    Ok(steps)
}

/// Records the multi-level exclusive scan: block scans from the bottom level up, then the
/// adds from the top down (the top level's single block needs no offset; every lower
/// level adds the scanned sums of the level above), a barrier after each dispatch.
///
/// # Safety
/// `cmd` must be recording, and every handle must live until its submission finished.
pub(super) unsafe fn record_scan(
    ctx: &GpuContext,
    cmd: vk::CommandBuffer,
    steps: &[ScanStep],
    max_x: u64,
) {
    let up = steps.iter().map(|s| (s, s.scan));
    let down = steps.iter().rev().skip(1).map(|s| (s, s.add));
    for (step, pipe) in up.chain(down) {
        let params = DispatchParams {
            record_count: step.values as u32,
            ..Default::default()
        };
        let groups = grid(step.values, SCAN_BLOCK, max_x);
        // SAFETY: guaranteed by the caller.
        unsafe { record_dispatch(ctx, cmd, pipe, step.layout, step.set, &params, groups) };
        barrier(ctx, cmd);
    }
}

/// Runs the scan kernel alone on `values` and reads back their exclusive prefix sums, so
/// that the scan can be checked on its own against
/// [`crate::counterparts::scan::exclusive_scan_cpu`] at sizes the tessellation tests do not
/// reach (one, two and three levels).
pub(crate) fn exclusive_scan(
    ctx: &Arc<GpuContext>,
    kernels: &mut KernelCache,
    values: &[u32],
) -> GpuResult<Vec<u32>> {
    if values.is_empty() {
        return Ok(Vec::new());
    }
    let max_x = ctx.info().max_compute_work_group_count[0] as u64;
    let level_sizes = scan_level_sizes(values.len() as u64);
    let mut data = Kept::default();
    let mut sums = Vec::new();
    let mut submitter = None;
    // One set (values, block sums) per level; destroyed below.
    let pool = ctx.storage_descriptor_pool(level_sizes.len() as u32, 2)?;
    let result = (|| -> GpuResult<Vec<u32>> {
        let bytes = std::mem::size_of_val(values) as u64;
        let buffer = data
            .upload(
                ctx,
                "scan values",
                bytemuck::cast_slice(values),
                vk::BufferUsageFlags::empty(),
            )?
            .buffer();
        let sum_ranges = ensure_scan_sums(ctx, &mut sums, &level_sizes)?;
        let steps = scan_steps(
            kernels,
            ctx,
            pool,
            &shaders::SCAN_F32,
            (buffer, bytes),
            &sum_ranges,
            &level_sizes,
        )?;
        let sub: &Submitter = submitter.insert(Submitter::new(ctx)?);
        sub.run(ctx, |cmd| {
            // SAFETY: `cmd` is recording; every handle lives until the wait in `run`.
            unsafe {
                record_scan(ctx, cmd, &steps, max_x);
                sub.mark(ctx, cmd);
                super::super::memory::memory_barrier(
                    ctx.device(),
                    cmd,
                    (
                        vk::PipelineStageFlags::COMPUTE_SHADER,
                        vk::AccessFlags::SHADER_WRITE,
                    ),
                    (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
                );
            }
        })?;
        let mapped = data.get().mapped().unwrap_or(&[]);
        Ok(bytemuck::pod_collect_to_vec(&mapped[..bytes as usize]))
    })();
    // SAFETY: no submission is pending (Submitter::run waits before it returns).
    unsafe {
        ctx.device().destroy_descriptor_pool(pool, None);
        if let Some(sub) = submitter {
            sub.destroy(ctx);
        }
    }
    // Dropped after the wait, as above.
    drop((data, sums));
    let out = result?;
    ctx.check_validation()?;
    Ok(out)
}
