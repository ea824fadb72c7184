//! The dispatches of a uniform batch, planned without a device: every group split into
//! runs of consecutive records whose bound ranges fit one storage-buffer binding, each
//! run's push constants, the byte range bound to each of the kernels' seven bindings, its
//! samples per invocation (the loop-budget planner) and its workgroup grid. The Vulkan
//! side (`gpu::tessellator`) only creates what this plan names.

use super::batch::{Family, PackError, PackedBatch};
use super::interface::{
    CurveRecord, DispatchParams, Mapping, RunShape, derivative_flags, samples_per_item,
};
use crate::real::Real;

/// Bindings of the uniform kernels: records, control points, knots, positions, first and
/// second derivatives, and the caller's vertex buffer.
pub const UNIFORM_BINDINGS: usize = 7;

/// Where the kernels write the vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OutputTarget {
    /// Their own outputs: positions and each derivative in an array of its own, vertex 0
    /// at byte 0.
    #[default]
    Canonical,
    /// A buffer of the caller's, in its vertex layout
    /// ([`crate::packing::layout::VertexLayout`]): vertex 0 at byte `offset` (a multiple
    /// of 4), each `stride` bytes.
    Caller {
        /// Byte of vertex 0 in the buffer.
        offset: u64,
        /// Bytes per vertex.
        stride: u64,
    },
}

/// What the device allows and how the kernels run, as far as the plan depends on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DispatchLimits {
    /// The most bytes one binding may see (`maxStorageBufferRange`, or less to test).
    pub max_binding_bytes: u64,
    /// `minStorageBufferOffsetAlignment`: every bound range starts at a multiple of it.
    pub offset_alignment: u64,
    /// `maxComputeWorkGroupCount[0..2]`.
    pub max_workgroups: [u64; 2],
    /// Invocations per workgroup of the uniform kernels (`local_size_x`).
    pub workgroup_size: u64,
    /// Lanes of one SIMD vector (the subgroup size), for the loop-budget planner.
    pub lanes: u32,
    /// The work-to-invocation mapping.
    pub mapping: Mapping,
}

/// A byte range of a buffer bound to one binding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoundRange {
    /// First byte (a multiple of the offset alignment).
    pub offset: u64,
    /// Bytes from `offset`.
    pub size: u64,
}

/// One planned dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlannedDispatch {
    /// The kernel family.
    pub family: Family,
    /// The specialisation constant DEGREE.
    pub degree: u32,
    /// Its push constants.
    pub params: DispatchParams,
    /// What each binding sees; outputs not written (derivatives not asked for, the
    /// canonical ones when the caller's buffer is, or that one when they are) get a
    /// 16-byte placeholder at offset 0.
    pub ranges: [BoundRange; UNIFORM_BINDINGS],
    /// The specialisation constant SAMPLES_PER_ITEM.
    pub samples_per_item: u32,
    /// Workgroups in x and y.
    pub groups: [u32; 2],
}

/// Plans every dispatch of `batch` with outputs up to derivative order `derivatives`
/// (at most 2). A curve whose own ranges exceed one binding, or a run that needs more
/// workgroups than the device has, is refused.
pub fn plan_dispatches<R: Real>(
    batch: &PackedBatch<R>,
    derivatives: u8,
    limits: &DispatchLimits,
) -> Result<Vec<PlannedDispatch>, PackError> {
    plan_dispatches_to(batch, derivatives, limits, OutputTarget::Canonical)
}

/// [`plan_dispatches`] writing to `target`. For the caller's buffer each run binds the
/// bytes of its vertices, from the aligned offset at or below its first, and its push
/// constants say at which word of that range the first vertex starts.
pub fn plan_dispatches_to<R: Real>(
    batch: &PackedBatch<R>,
    derivatives: u8,
    limits: &DispatchLimits,
    target: OutputTarget,
) -> Result<Vec<PlannedDispatch>, PackError> {
    if derivatives > 2 {
        return Err(PackError::DerivativeOrder { order: derivatives });
    }
    super::range::check_derivative_range(batch, derivatives)?;
    let real = std::mem::size_of::<R>() as u64;
    let (vstride, cstride, kstride) = (4 * real, 4 * real, real);
    let rstride = std::mem::size_of::<CurveRecord>() as u64;
    let align = limits.offset_alignment.max(1);
    let limit = limits.max_binding_bytes;
    let flags = derivative_flags(derivatives);
    // The element index at or below `first` whose byte offset is aligned.
    let base_of = |first: u64, stride: u64| (first * stride / align * align) / stride;
    let mut plans = Vec::new();
    for g in &batch.groups {
        let recs =
            &batch.records[g.first_record as usize..(g.first_record + g.record_count) as usize];
        let controls_of = |r: &CurveRecord| match g.family {
            Family::Bezier => r.span_count as u64 * (g.degree as u64 + 1),
            Family::BSpline => r.span_count as u64,
        };
        let knots_of = |r: &CurveRecord| match g.family {
            Family::Bezier => r.span_count as u64 + 1,
            Family::BSpline => r.span_count as u64 + g.degree as u64 + 1,
        };
        let mut start = 0usize;
        while start < recs.len() {
            let first = &recs[start];
            // Canonical: the aligned element at or below the first vertex. The caller's
            // buffer: the first vertex itself, its range starting at the aligned byte at or
            // below it.
            let (vb, caller_start) = match target {
                OutputTarget::Canonical => (base_of(first.first_vertex as u64, vstride), 0),
                OutputTarget::Caller { offset, stride } => {
                    let byte = offset + first.first_vertex as u64 * stride;
                    (first.first_vertex as u64, byte / align * align)
                }
            };
            let cb = base_of(first.first_control as u64, cstride);
            let kb = base_of(first.first_knot as u64, kstride);
            let rb = base_of(g.first_record as u64 + start as u64, rstride);
            // The bytes each binding must see for the run `start..=end`.
            let ends = |end: usize| {
                let r = &recs[end];
                [
                    (g.first_record as u64 + end as u64 + 1 - rb) * rstride,
                    (r.first_control as u64 + controls_of(r) - cb) * cstride,
                    (r.first_knot as u64 + knots_of(r) - kb) * kstride,
                    match target {
                        OutputTarget::Canonical => {
                            (r.first_vertex as u64 + r.samples as u64 - vb) * vstride
                        }
                        OutputTarget::Caller { offset, stride } => {
                            offset + (r.first_vertex as u64 + r.samples as u64) * stride
                                - caller_start
                        }
                    },
                ]
            };
            // Largest run from `start` whose ranges all fit (at least one record).
            let mut end = start;
            while end < recs.len() && ends(end).iter().all(|&e| e <= limit) {
                end += 1;
            }
            if end == start {
                return Err(PackError::CurveTooLarge {
                    curve: first.curve as usize,
                    bytes: ends(start).into_iter().max().unwrap_or(0),
                    max: limit,
                });
            }
            let [records, controls, knots, vertices] = ends(end - 1);
            let placeholder = BoundRange {
                offset: 0,
                size: 16,
            };
            let (output, caller, layout_word_base) = match target {
                OutputTarget::Canonical => (
                    BoundRange {
                        offset: vb * vstride,
                        size: vertices,
                    },
                    placeholder,
                    0,
                ),
                OutputTarget::Caller { offset, stride } => (
                    placeholder,
                    BoundRange {
                        offset: caller_start,
                        size: vertices,
                    },
                    ((offset + vb * stride - caller_start) / 4) as u32,
                ),
            };
            let written = |order: u8| {
                if derivatives >= order && target == OutputTarget::Canonical {
                    output
                } else {
                    placeholder
                }
            };
            let ranges = [
                BoundRange {
                    offset: rb * rstride,
                    size: records,
                },
                BoundRange {
                    offset: cb * cstride,
                    size: controls,
                },
                BoundRange {
                    offset: kb * kstride,
                    size: knots,
                },
                output,
                written(1),
                written(2),
                caller,
            ];
            let run = &recs[start..end];
            let shape = RunShape::of(run);
            let spi = samples_per_item(g.degree, limits.mapping, shape, limits.lanes);
            let last = &run[run.len() - 1];
            let samples = (last.sample_offset + last.samples - run[0].sample_offset) as u64;
            let workgroups = samples
                .div_ceil(spi as u64)
                .div_ceil(limits.workgroup_size.max(1));
            let max_x = limits.max_workgroups[0].max(1);
            let gx = workgroups.min(max_x);
            let gy = workgroups.div_ceil(gx.max(1));
            if gy > limits.max_workgroups[1] {
                return Err(PackError::TooManyWorkgroups {
                    workgroups,
                    max: max_x * limits.max_workgroups[1],
                });
            }
            plans.push(PlannedDispatch {
                family: g.family,
                degree: g.degree,
                params: DispatchParams {
                    first_record: g.first_record + start as u32,
                    record_count: (end - start) as u32,
                    flags,
                    vertex_base: vb as u32,
                    record_base: rb as u32,
                    control_base: cb as u32,
                    knot_base: kb as u32,
                    layout_word_base,
                    vertex_capacity: 0,
                },
                ranges,
                samples_per_item: spi,
                groups: [gx as u32, gy as u32],
            });
            start = end;
        }
    }
    Ok(plans)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Curve;
    use crate::packing::batch::pack;

    fn limits(max_binding_bytes: u64) -> DispatchLimits {
        DispatchLimits {
            max_binding_bytes,
            offset_alignment: 64,
            max_workgroups: [65535, 65535],
            workgroup_size: 64,
            lanes: 8,
            mapping: Mapping::PerCurve,
        }
    }

    fn cubics(n: usize) -> Vec<Curve> {
        (0..n)
            .map(|i| {
                let x = i as f64;
                Curve::bezier(vec![
                    vec![x, 0.0],
                    vec![x + 1.0, 2.0],
                    vec![x + 2.0, -1.0],
                    vec![x + 3.0, 0.0],
                ])
                .unwrap()
            })
            .collect()
    }

    /// Each binding's range covers what its records read and write, starts aligned and
    /// fits the limit; the runs cover every record once, in order.
    fn check_plan(batch: &PackedBatch<f32>, plans: &[PlannedDispatch], l: &DispatchLimits) {
        let mut next = 0u32;
        for p in plans {
            assert_eq!(p.params.first_record, next, "runs are consecutive");
            next += p.params.record_count;
            for (b, r) in p.ranges.iter().enumerate() {
                assert!(r.size <= l.max_binding_bytes, "binding {b}: {r:?}");
                assert_eq!(r.offset % l.offset_alignment, 0, "binding {b}: {r:?}");
            }
            let recs = &batch.records[p.params.first_record as usize..next as usize];
            for rec in recs {
                let v_end = (rec.first_vertex as u64 + rec.samples as u64) * 16;
                let out = p.ranges[3];
                assert!(out.offset <= rec.first_vertex as u64 * 16);
                assert!(out.offset + out.size >= v_end);
                let c_end = (rec.first_control as u64 + rec.span_count as u64 * 4) * 16;
                assert!(p.ranges[1].offset + p.ranges[1].size >= c_end);
                assert_eq!(p.params.vertex_base as u64 * 16, out.offset);
            }
        }
        assert_eq!(next as usize, batch.records.len(), "every record once");
    }

    #[test]
    fn the_callers_buffer_is_bound_from_an_aligned_byte_at_or_below_each_run() {
        let curves = cubics(300);
        let batch = pack::<f32>(&curves, &vec![17; curves.len()]).unwrap();
        let (offset, stride) = (100u64, 28u64);
        let target = OutputTarget::Caller { offset, stride };
        for limit in [1 << 30, 4096, 1040] {
            let l = limits(limit);
            let plans = plan_dispatches_to(&batch, 1, &l, target).unwrap();
            assert_eq!(plans.len() == 1, limit == 1 << 30, "limit {limit}");
            let mut next = 0u32;
            for p in &plans {
                assert_eq!(p.params.first_record, next);
                next += p.params.record_count;
                let recs = &batch.records[p.params.first_record as usize..next as usize];
                let caller = p.ranges[6];
                assert!(
                    caller.size <= limit && caller.offset % 64 == 0,
                    "{caller:?}"
                );
                assert_eq!(p.params.vertex_base, recs[0].first_vertex);
                // The first vertex's word, from the range's start.
                let first_byte = offset + recs[0].first_vertex as u64 * stride;
                assert_eq!(
                    caller.offset + 4 * p.params.layout_word_base as u64,
                    first_byte
                );
                let last = recs[recs.len() - 1];
                let end = offset + (last.first_vertex + last.samples) as u64 * stride;
                assert_eq!(caller.offset + caller.size, end);
                for b in 3..6 {
                    assert_eq!(
                        p.ranges[b],
                        BoundRange {
                            offset: 0,
                            size: 16
                        },
                        "binding {b}"
                    );
                }
            }
            assert_eq!(next as usize, batch.records.len());
        }
        // The canonical plan leaves the caller's binding a placeholder.
        let p = plan_dispatches(&batch, 0, &limits(1 << 30)).unwrap()[0];
        assert_eq!(
            p.ranges[6],
            BoundRange {
                offset: 0,
                size: 16
            }
        );
        assert_eq!(p.params.layout_word_base, 0);
    }

    #[test]
    fn runs_fit_the_binding_limit_and_cover_every_record() {
        let curves = cubics(1000);
        let batch = pack::<f32>(&curves, &vec![64; curves.len()]).unwrap();
        for limit in [1 << 30, 1 << 16, 4096, 1040] {
            let l = limits(limit);
            let plans = plan_dispatches(&batch, 2, &l).unwrap();
            check_plan(&batch, &plans, &l);
            if limit == 1 << 30 {
                assert_eq!(plans.len(), 1, "one group, one run");
            } else {
                assert!(plans.len() > 1, "limit {limit}: {} runs", plans.len());
            }
        }
    }

    #[test]
    fn derivative_outputs_not_asked_for_bind_a_placeholder() {
        let curves = cubics(3);
        let batch = pack::<f32>(&curves, &[5, 5, 5]).unwrap();
        let l = limits(1 << 30);
        let p = plan_dispatches(&batch, 0, &l).unwrap()[0];
        assert_eq!(
            p.ranges[4],
            BoundRange {
                offset: 0,
                size: 16
            }
        );
        assert_eq!(
            p.ranges[5],
            BoundRange {
                offset: 0,
                size: 16
            }
        );
        let p = plan_dispatches(&batch, 1, &l).unwrap()[0];
        assert_eq!(p.ranges[4], p.ranges[3]);
        assert_eq!(p.ranges[5].size, 16);
        assert_eq!(p.params.flags, derivative_flags(1));
    }

    #[test]
    fn what_cannot_be_dispatched_is_refused_by_cause() {
        let curves = cubics(2);
        let batch = pack::<f32>(&curves, &[10, 1000]).unwrap();
        assert_eq!(
            plan_dispatches(&batch, 3, &limits(1 << 30)),
            Err(PackError::DerivativeOrder { order: 3 })
        );
        // Curve 1's 1000 vertices are 16,000 bytes, bound from byte 128 (its first vertex,
        // 10 · 16 bytes in, aligned down to 64) to 16,160: more than one binding of 4096.
        assert_eq!(
            plan_dispatches(&batch, 0, &limits(4096)),
            Err(PackError::CurveTooLarge {
                curve: 1,
                bytes: 16032,
                max: 4096
            })
        );
        let tiny = DispatchLimits {
            max_workgroups: [1, 1],
            ..limits(1 << 30)
        };
        let many = cubics(200);
        let batch = pack::<f32>(&many, &vec![1024; many.len()]).unwrap();
        assert!(matches!(
            plan_dispatches(
                &batch,
                0,
                &DispatchLimits {
                    mapping: Mapping::PerSample,
                    ..tiny
                }
            ),
            Err(PackError::TooManyWorkgroups { max: 1, .. })
        ));
    }
}
