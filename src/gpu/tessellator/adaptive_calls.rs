//! The Tessellator's adaptive calls (the uniform ones are in the parent module): read
//! back, left on the device, or recorded into the caller's command buffer; and the
//! buffers the adaptive path keeps between them.

use super::Tessellator;
use crate::Curve;
use crate::gpu::adaptive::{AdaptiveDeviceOutput, AdaptiveDeviceRun, RecordedAdaptive};
use crate::gpu::error::{Error, GpuResult, Result};
use crate::packing::adaptive::{AdaptiveOptions, AdaptiveOutput};
use crate::packing::batch::PackError;
use ash::vk;

impl Tessellator {
    /// Tessellates adaptively (the tolerance guaranteed per curve, see
    /// [`crate::adaptive`]) and reads the result back. The device buffers stay in the
    /// Tessellator for the next call: nothing is allocated while batches fit what earlier
    /// ones needed; [`Tessellator::release_adaptive_buffers`] frees them.
    ///
    /// A batch whose output one storage-buffer binding cannot hold is split in halves,
    /// each tessellated in turn and appended; only a single curve that large is refused
    /// ([`crate::packing::batch::PackError::AdaptiveOutputTooLarge`]).
    pub fn tessellate_adaptive(
        &mut self,
        curves: &[Curve],
        options: &AdaptiveOptions,
    ) -> Result<AdaptiveOutput> {
        match self.tessellate_adaptive_with_room(curves, options, u32::MAX) {
            Err(Error::Pack(PackError::AdaptiveOutputTooLarge { .. })) if curves.len() > 1 => {
                let mid = curves.len() / 2;
                let mut out =
                    self.tessellate_adaptive(&curves[..mid], &options.for_curves(0..mid))?;
                let rest = self
                    .tessellate_adaptive(&curves[mid..], &options.for_curves(mid..curves.len()))
                    .map_err(|e| e.with_curve_offset(mid))?;
                out.append(rest, mid);
                Ok(out)
            }
            other => other,
        }
    }

    /// Records adaptive tessellation into the caller's command buffer: the counting pass,
    /// the scan and the emitting pass, with room for `capacity` vertices, then a barrier
    /// that makes the status visible to the host. Nothing is submitted or waited for. A
    /// curve that would end past the capacity writes no vertex and a draw of 0 vertices,
    /// and is counted in the status: no curve is ever partly written, and the others lie
    /// where they would with room for all. After the commands have run,
    /// [`RecordedAdaptive::status`] says how many vertices the batch needs and how many
    /// curves did not fit; the caller records again with a larger capacity if any did.
    ///
    /// Drawing the output ([`RecordedAdaptive::device`]: the vertex buffer, and the draws
    /// with their count for `vkCmdDrawIndirectCount`) needs, after these commands and
    /// before the draws, in synchronization1 form [`INDIRECT_DRAW_BARRIER`]
    /// (`vkCmdPipelineBarrier` with a `VkMemoryBarrier`), or in synchronization2 form
    /// (`vkCmdPipelineBarrier2` with a `VkMemoryBarrier2`) [`INDIRECT_DRAW_BARRIER_2`]:
    /// compute-shader and transfer writes before indirect-command and vertex-attribute
    /// reads.
    ///
    /// The inputs are uploaded now (the host writes them before the call returns); the
    /// capacity must fit one storage-buffer binding
    /// ([`crate::packing::batch::PackError::AdaptiveOutputTooLarge`] otherwise).
    ///
    /// # Safety
    /// `cmd` must be a primary command buffer in the recording state on this
    /// Tessellator's device, from a pool of a compute-capable family. The returned value
    /// must be kept — neither dropped nor forgotten — until every submission of `cmd` has
    /// finished: it holds the Tessellator's buffers that the commands use (so that no
    /// other call can change them) and frees the commands' descriptor sets when dropped.
    ///
    /// [`INDIRECT_DRAW_BARRIER`]: crate::gpu::adaptive::INDIRECT_DRAW_BARRIER
    /// [`INDIRECT_DRAW_BARRIER_2`]: crate::gpu::adaptive::INDIRECT_DRAW_BARRIER_2
    pub unsafe fn record_adaptive(
        &mut self,
        curves: &[Curve],
        options: &AdaptiveOptions,
        capacity: u64,
        cmd: vk::CommandBuffer,
    ) -> Result<RecordedAdaptive<'_>> {
        // SAFETY: as the caller guarantees.
        let recorded = unsafe {
            self.adaptive
                .record(&self.ctx, &mut self.kernels, curves, options, capacity, cmd)?
        };
        Ok(RecordedAdaptive {
            ctx: self.ctx.clone(),
            path: &self.adaptive,
            pool: recorded.pool,
            device: recorded.device.borrowed(),
            curves: curves.len(),
        })
    }

    /// Caps the adaptive output's storage-buffer range below the device's, so tests reach
    /// the splitting of large calls with small batches; `None` restores the device's.
    #[doc(hidden)]
    pub fn limit_adaptive_output_range(&mut self, bytes: Option<u64>) {
        self.adaptive.output_range = bytes;
    }

    /// Tessellates adaptively and leaves the vertices and draws on the device, for a
    /// renderer to draw with `vkCmdDrawIndirect(Count)`: as
    /// [`Tessellator::tessellate_adaptive`] without copying them to the host. The host
    /// still learns each curve's first vertex and count, which it reads back with the total
    /// to size the output. The result borrows the Tessellator: its buffers stay valid, and
    /// no other call on the Tessellator compiles, while it lives.
    ///
    /// ```compile_fail,E0499
    /// # use curvetess::{Curve, gpu::Tessellator, packing::adaptive::AdaptiveOptions};
    /// # fn draw(tess: &mut Tessellator, curves: &[Curve]) {
    /// let run = tess.tessellate_adaptive_on_device(curves, &AdaptiveOptions::default()).unwrap();
    /// tess.release_adaptive_buffers(); // frees the buffers `run` names: does not compile
    /// let _vertex_buffer = run.device.positions;
    /// # }
    /// ```
    pub fn tessellate_adaptive_on_device(
        &mut self,
        curves: &[Curve],
        options: &AdaptiveOptions,
    ) -> Result<AdaptiveDeviceRun<'_>> {
        let emitted = self.adaptive.tessellate(
            &self.ctx,
            &mut self.kernels,
            curves,
            options,
            u32::MAX,
            false,
        )?;
        let run = emitted.run;
        Ok(AdaptiveDeviceRun {
            device: run.device.borrowed(),
            ..run
        })
    }

    /// [`Tessellator::tessellate_adaptive`] with at most `most` stored parameters per
    /// piece, so that the emitting pass walks again every piece with more segments (its
    /// fallback, otherwise taken only by pieces the host could not split into the uniform
    /// bound); the vertices are the same.
    #[doc(hidden)]
    pub fn tessellate_adaptive_with_room(
        &mut self,
        curves: &[Curve],
        options: &AdaptiveOptions,
        most: u32,
    ) -> Result<AdaptiveOutput> {
        let emitted =
            self.adaptive
                .tessellate(&self.ctx, &mut self.kernels, curves, options, most, true)?;
        Ok(emitted.into_output())
    }

    /// Runs the adaptive path's scan kernel alone on `values` and reads back their
    /// exclusive prefix sums, to check it against its counterpart at sizes the
    /// tessellation tests do not reach.
    #[doc(hidden)]
    pub fn exclusive_scan(&mut self, values: &[u32]) -> GpuResult<Vec<u32>> {
        crate::gpu::adaptive::exclusive_scan(&self.ctx, &mut self.kernels, values)
    }

    /// Frees the buffers that adaptive tessellation keeps from one call to the next (inputs,
    /// counts, scan levels, stored parameters, vertices, draws, readback, and the host's
    /// last packed batch); the next call allocates them again.
    pub fn release_adaptive_buffers(&mut self) {
        // SAFETY: every adaptive call waits for its submissions before returning, and no
        // borrow of the output (`AdaptiveDeviceOutput`) outlives `&mut self`.
        unsafe { self.adaptive.destroy(&self.ctx) };
    }

    /// Where the last adaptive tessellation left its vertices and indirect draws on the
    /// device, to draw them without reading them back; `None` before the first call, after
    /// one that failed once it had packed its batch, and after
    /// [`Tessellator::release_adaptive_buffers`] (a call refused while packing leaves the
    /// previous output as it was).
    pub fn adaptive_device_output(&self) -> Option<AdaptiveDeviceOutput<'_>> {
        self.adaptive.last()
    }

    /// Bytes of the buffers adaptive tessellation keeps (0 before the first call and after
    /// [`Tessellator::release_adaptive_buffers`]).
    pub fn adaptive_buffer_bytes(&mut self) -> u64 {
        self.adaptive.bytes()
    }
}
