//! The device side of a planned frame: its per-frame buffers (paints, stroke records,
//! overlay points, fill triangles, hairline indices and paint runs) and descriptor sets,
//! held by [`FrameResources`] until the frame's fence signalled, and the handles the
//! recording binds ([`FrameBindings`]).

use super::interface::PaintRun;
use super::overlay::Overlay;
use super::pipelines::Pipelines;
use super::plan::{FramePlan, HairBatch, Source, hairline_batches};
use super::record::CurveVertices;
use crate::gpu::GpuContext;
use crate::gpu::GpuError;
use crate::gpu::error::{GpuResult, vk_error};
use crate::gpu::memory::GpuBuffer;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::Arc;

/// One hairline layer's draws: its index buffer (null for layers drawn indirectly), its
/// paint runs and their count, its index batches and its descriptor set.
pub(super) struct HairDraw {
    pub(super) indices: vk::Buffer,
    pub(super) runs: vk::Buffer,
    pub(super) run_count: u32,
    pub(super) batches: Vec<HairBatch>,
    pub(super) set: vk::DescriptorSet,
}

/// The handles a frame's commands bind, in the order of its plan.
pub(super) struct FrameBindings {
    /// Fill triangles (vertex buffer); null without fills.
    pub(super) fill: vk::Buffer,
    /// Overlay polylines (storage and vertex buffer); null without an overlay.
    pub(super) overlay: vk::Buffer,
    /// The stroke arena; null when nothing is stroked.
    pub(super) arena: vk::Buffer,
    /// The static index pattern of each stroke fan the chunks use.
    pub(super) stroke_indices: HashMap<u32, vk::Buffer>,
    /// Per hairline layer of the plan.
    pub(super) hairs: Vec<HairDraw>,
    /// The triangle pipelines' set: the paints.
    pub(super) triangle_set: vk::DescriptorSet,
    /// Per stroke chunk of the plan: its window of source vertices, the stroke records,
    /// its range of the arena, the corners.
    pub(super) chunk_sets: Vec<vk::DescriptorSet>,
}

impl FrameBindings {
    /// The buffer a layer's vertices come from.
    pub(super) fn source(&self, source: Source, verts: &CurveVertices) -> vk::Buffer {
        match source {
            Source::Job => verts.positions,
            Source::Overlay => self.overlay,
        }
    }
}

/// The renderer's cached buffers a frame binds (sized for it beforehand).
pub(super) struct CachedBuffers {
    /// The stroke arena, null when the plan strokes nothing.
    pub(super) arena: vk::Buffer,
    /// The static index pattern of each stroke fan.
    pub(super) stroke_indices: HashMap<u32, vk::Buffer>,
}

/// Uploads what `plan` draws into `frame`'s buffers and writes its descriptor sets.
pub(super) fn bind_frame(
    ctx: &Arc<GpuContext>,
    pipes: &Pipelines,
    plan: &FramePlan,
    overlay: &Overlay,
    verts: &CurveVertices,
    cached: CachedBuffers,
    frame: &mut FrameResources,
) -> GpuResult<FrameBindings> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let vertex = vk::BufferUsageFlags::VERTEX_BUFFER;
    let linear: Vec<[f32; 4]> = plan.paints.list.iter().map(|c| c.to_linear()).collect();
    let paints = frame.upload(ctx, "paints", bytemuck::cast_slice(&linear), storage)?;
    let records = frame.upload_any(
        ctx,
        "stroke curves",
        bytemuck::cast_slice(&plan.records),
        storage,
    )?;
    let corners = frame.upload(
        ctx,
        "stroke corners",
        bytemuck::cast_slice(&plan.corners),
        storage,
    )?;
    // The fourth component is the stroke expansion's parameter, where two equal ones mark a
    // break: the overlay's lines have none, so each point gets its own (its index, exact
    // in f32 for the overlay's sizes).
    let points: Vec<[f32; 4]> = overlay
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| [p.x as f32, p.y as f32, p.z as f32, i as f32])
        .collect();
    let overlay_points = frame.upload_any(
        ctx,
        "overlay points",
        bytemuck::cast_slice(&points),
        storage | vertex,
    )?;
    let fill = frame.upload_any(ctx, "fills", bytemuck::cast_slice(&plan.fill), vertex)?;
    frame.pool = create_pool(ctx, plan)?;
    let mut bindings = FrameBindings {
        fill,
        overlay: overlay_points,
        arena: cached.arena,
        stroke_indices: cached.stroke_indices,
        hairs: Vec::new(),
        triangle_set: frame.allocate_sets(ctx, pipes.triangles.set_layout, 1)?[0],
        chunk_sets: frame.allocate_sets(ctx, pipes.expand.set_layout, plan.chunks.len())?,
    };
    let hair_sets = frame.allocate_sets(ctx, pipes.hairlines.set_layout, plan.hairs.len())?;
    for (layer, set) in plan.hairs.iter().zip(hair_sets) {
        // Layers drawn indirectly take their draws from the GPU, without indices.
        let (indices, batches) = if layer.source == Source::Job && verts.indirect.is_some() {
            (Vec::new(), Vec::new())
        } else {
            hairline_batches(&layer.lines)
        };
        let mut runs: Vec<PaintRun> = layer
            .lines
            .iter()
            .map(|&(first, _, paint)| PaintRun {
                first_vertex: first,
                paint,
            })
            .collect();
        runs.sort_by_key(|r| r.first_vertex);
        bindings.hairs.push(HairDraw {
            indices: frame.upload_any(
                ctx,
                "hairline indices",
                bytemuck::cast_slice(&indices),
                vk::BufferUsageFlags::INDEX_BUFFER,
            )?,
            runs: frame.upload(ctx, "paint runs", bytemuck::cast_slice(&runs), storage)?,
            run_count: runs.len() as u32,
            batches,
            set,
        });
    }
    write_sets(ctx, plan, verts, &bindings, paints, [records, corners]);
    Ok(bindings)
}

/// A descriptor pool for every set of `plan`: the triangle set, one per hairline layer
/// and one per stroke chunk.
fn create_pool(ctx: &GpuContext, plan: &FramePlan) -> GpuResult<vk::DescriptorPool> {
    let (chunks, hairs) = (plan.chunks.len() as u32, plan.hairs.len() as u32);
    let sizes = [vk::DescriptorPoolSize {
        ty: vk::DescriptorType::STORAGE_BUFFER,
        descriptor_count: 1 + 2 * hairs + 4 * chunks,
    }];
    let info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(1 + hairs + chunks)
        .pool_sizes(&sizes);
    // SAFETY: a valid create info; the caller's FrameResources destroys it.
    unsafe { ctx.device().create_descriptor_pool(&info, None) }
        .map_err(vk_error("vkCreateDescriptorPool"))
}

/// Points every set of `bindings` at its buffers (`strokes`: the stroke records and the
/// corners).
fn write_sets(
    ctx: &GpuContext,
    plan: &FramePlan,
    verts: &CurveVertices,
    bindings: &FrameBindings,
    paints: vk::Buffer,
    [records, corners]: [vk::Buffer; 2],
) {
    let whole = |buffer| vk::DescriptorBufferInfo {
        buffer,
        offset: 0,
        range: vk::WHOLE_SIZE,
    };
    // (set, binding, buffer range)
    let mut targets = vec![(bindings.triangle_set, 0, whole(paints))];
    for hair in &bindings.hairs {
        targets.push((hair.set, 0, whole(paints)));
        targets.push((hair.set, 1, whole(hair.runs)));
    }
    for (c, &set) in plan.chunks.iter().zip(&bindings.chunk_sets) {
        let source = vk::DescriptorBufferInfo {
            buffer: bindings.source(plan.strokes[c.layer].source, verts),
            offset: c.vertex_base as u64 * 16,
            range: ((c.vertex_end - c.vertex_base) as u64 * 16).max(16),
        };
        let arena = vk::DescriptorBufferInfo {
            buffer: bindings.arena,
            offset: c.offset,
            range: c.bytes,
        };
        targets.extend([
            (set, 0, source),
            (set, 1, whole(records)),
            (set, 2, arena),
            (set, 3, whole(corners)),
        ]);
    }
    let writes: Vec<vk::WriteDescriptorSet> = targets
        .iter()
        .map(|(set, binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(*binding)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(std::slice::from_ref(info))
        })
        .collect();
    // SAFETY: every set was allocated from this frame's pool and is not in use; every
    // buffer is alive and each range lies within its buffer (the plan sized the arena
    // ranges, the vertex windows lie within the positions).
    unsafe { ctx.device().update_descriptor_sets(&writes, &[]) };
}

/// Buffers and descriptor sets of one frame, freed once its fence signalled.
#[derive(Default)]
pub(super) struct FrameResources {
    buffers: Vec<GpuBuffer>,
    pub(super) pool: vk::DescriptorPool,
}

impl FrameResources {
    /// # Safety
    /// The GPU must be done with the frame.
    pub(super) unsafe fn destroy(&mut self, ctx: &GpuContext) {
        // SAFETY: the caller guarantees the frame's submission finished.
        unsafe {
            self.buffers.clear();
            if self.pool != vk::DescriptorPool::null() {
                ctx.device().destroy_descriptor_pool(self.pool, None);
                self.pool = vk::DescriptorPool::null();
            }
        }
    }

    /// `n` descriptor sets of `layout` from the frame's pool.
    pub(super) fn allocate_sets(
        &self,
        ctx: &GpuContext,
        layout: vk::DescriptorSetLayout,
        n: usize,
    ) -> GpuResult<Vec<vk::DescriptorSet>> {
        if n == 0 {
            return Ok(Vec::new());
        }
        let layouts = vec![layout; n];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for every set of the frame (`create_pool`).
        unsafe { ctx.device().allocate_descriptor_sets(&alloc) }
            .map_err(vk_error("vkAllocateDescriptorSets"))
    }

    pub(super) fn upload(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<vk::Buffer> {
        let b = upload(ctx, name, bytes, usage)?;
        let handle = b.buffer();
        self.buffers.push(b);
        Ok(handle)
    }

    /// [`FrameResources::upload`], or no buffer for no bytes.
    pub(super) fn upload_any(
        &mut self,
        ctx: &Arc<GpuContext>,
        name: &'static str,
        bytes: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<vk::Buffer> {
        if bytes.is_empty() {
            return Ok(vk::Buffer::null());
        }
        self.upload(ctx, name, bytes, usage)
    }
}

/// A host-visible buffer holding `bytes`.
pub(super) fn upload(
    ctx: &Arc<GpuContext>,
    name: &'static str,
    bytes: &[u8],
    usage: vk::BufferUsageFlags,
) -> GpuResult<GpuBuffer> {
    let mut b = GpuBuffer::new(
        ctx,
        name,
        (bytes.len() as u64).max(16),
        usage,
        MemoryLocation::CpuToGpu,
    )?;
    match b.mapped_mut() {
        Some(m) => {
            m[..bytes.len()].copy_from_slice(bytes);
            Ok(b)
        }
        None => {
            drop(b);
            Err(GpuError::NotMapped {
                what: "an upload buffer",
            })
        }
    }
}
