//! CPU counterparts of the compute kernels, one file per shader, line for line: same
//! inputs (a [`PackedBatch`] and a dispatch's [`DispatchParams`]), same arithmetic in the
//! same precision and order, same outputs. Any stage can so be run and checked without a
//! GPU, and a GPU result that differs from its counterpart by more than rounding points at
//! the device, not the math.
//!
//! | shader | counterpart |
//! |---|---|
//! | `shaders/include/bindings.glsl` | [`bindings`] |
//! | `shaders/bezier.comp` | [`bezier`] |
//! | `shaders/bspline.comp` | [`bspline`] |
//! | `shaders/adaptive*.comp` | [`adaptive`] |
//! | `shaders/scan.comp` | [`scan`] |
//! | `shaders/stroke_expand.comp` | [`crate::render::stroke_expand`] (with the renderer, whose interface it shares; agrees to a hundredth of a pixel, not bit for bit: it uses `sin`, `cos` and `atan`) |
//!
//! The uniform kernels' per-curve loops (`run_bezier`, `run_bspline`) keep a piece's or
//! span's data in locals (degrees up to 3 in named variables) and visit the samples piece
//! by piece, but every sample gets the operations of these functions in the same order.
//! Pieces and spans are found by [`bindings::gallop`], whose iterations are bounded by the
//! logarithm of the piece count (lavapipe's loop budget).

pub mod adaptive;
pub mod bezier;
pub mod bindings;
pub mod bspline;
pub mod scan;

use crate::packing::batch::{Family, PackedBatch};
use crate::packing::interface::{CurveRecord, DispatchParams, derivative_flags};
use crate::real::Real;
use crate::tessellate::Tessellation;
use glam::DVec3;

pub use bindings::uniform_param;

pub(crate) type V4<R> = [R; 4];

pub(crate) fn zero<R: Real>() -> V4<R> {
    [R::from_f64(0.0); 4]
}

/// GLSL `mix(a, b, s) = a·(1 − s) + b·s`.
pub(crate) fn mix<R: Real>(a: V4<R>, b: V4<R>, s: R) -> V4<R> {
    let one_minus = R::from_f64(1.0) - s;
    std::array::from_fn(|k| a[k] * one_minus + b[k] * s)
}

pub(crate) fn sub<R: Real>(a: V4<R>, b: V4<R>) -> V4<R> {
    std::array::from_fn(|k| a[k] - b[k])
}

pub(crate) fn scale<R: Real>(a: V4<R>, s: R) -> V4<R> {
    std::array::from_fn(|k| a[k] * s)
}

pub(crate) fn div<R: Real>(a: V4<R>, s: R) -> V4<R> {
    std::array::from_fn(|k| a[k] / s)
}

/// The outputs of a batch, indexed by batch vertex − `vertex_base`.
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs<R> {
    /// `(x, y, z, t)` per vertex.
    pub positions: Vec<V4<R>>,
    /// `(dx, dy, dz, 0)` per vertex, when requested (else empty).
    pub first_derivatives: Vec<V4<R>>,
    /// `(d²x, d²y, d²z, 0)` per vertex, when requested (else empty).
    pub second_derivatives: Vec<V4<R>>,
}

impl<R: Real> Outputs<R> {
    /// Zeroed outputs for `vertices` vertices, derivatives up to order `derivatives`.
    pub fn zeroed(vertices: usize, derivatives: u8) -> Self {
        let with = |k: u8| {
            if derivatives >= k {
                vec![zero(); vertices]
            } else {
                Vec::new()
            }
        };
        Outputs {
            positions: vec![zero(); vertices],
            first_derivatives: with(1),
            second_derivatives: with(2),
        }
    }

    /// [`Outputs::zeroed`], or the bytes that could not be had where the allocator cannot
    /// give them.
    pub fn try_zeroed(vertices: usize, derivatives: u8) -> Result<Self, u64> {
        let with = |k: u8| -> Result<Vec<V4<R>>, u64> {
            let n = if derivatives >= k { vertices } else { 0 };
            // Zeroed by the allocator (fresh pages come zeroed from the system): not written
            // here, so the kernels' first writes touch them, on every core.
            bytemuck::try_zeroed_vec::<V4<R>>(n)
                .map_err(|_| (n as u64).saturating_mul(std::mem::size_of::<V4<R>>() as u64))
        };
        Ok(Outputs {
            positions: with(0)?,
            first_derivatives: with(1)?,
            second_derivatives: with(2)?,
        })
    }

    /// The whole outputs as one view, element 0 being batch vertex `base`.
    pub fn view(&mut self, base: u32) -> OutputView<'_, R> {
        OutputView {
            positions: &mut self.positions,
            first_derivatives: &mut self.first_derivatives,
            second_derivatives: &mut self.second_derivatives,
            base,
        }
    }

    /// As a [`Tessellation`] (in f64) of curves with the given dimensions, first vertices
    /// and counts.
    pub fn to_tessellation(&self, dims: &[u8], first: &[u32], count: &[u32]) -> Tessellation {
        tessellation_of(
            [
                &self.positions,
                &self.first_derivatives,
                &self.second_derivatives,
            ],
            dims,
            first,
            count,
        )
    }
}

/// A [`Tessellation`] (in f64) from kernel outputs `[positions, first derivatives, second
/// derivatives]` (the derivatives empty when not written) wherever they lie: host vectors
/// or a mapped readback buffer, which is then read once and not copied first.
pub fn tessellation_of<R: Real>(
    outputs: [&[V4<R>]; 3],
    dims: &[u8],
    first: &[u32],
    count: &[u32],
) -> Tessellation {
    try_tessellation_of(outputs, dims, first, count)
        .unwrap_or_else(|bytes| std::alloc::handle_alloc_error(layout_of(bytes)))
}

fn layout_of(bytes: u64) -> std::alloc::Layout {
    std::alloc::Layout::from_size_align(bytes as usize, 8)
        .unwrap_or_else(|_| std::alloc::Layout::new::<u8>())
}

/// [`tessellation_of`], or the bytes the allocator could not give (the vertices' vectors
/// are reserved fallibly, so a result the budget allows but the machine cannot hold is an
/// error rather than an abort).
pub fn try_tessellation_of<R: Real>(
    outputs: [&[V4<R>]; 3],
    dims: &[u8],
    first: &[u32],
    count: &[u32],
) -> Result<Tessellation, u64> {
    fn filled<T: Send, S: Sync>(
        from: &[S],
        f: impl Fn(&S) -> T + Sync + Send,
    ) -> Result<Vec<T>, u64> {
        use rayon::prelude::*;
        let mut v = Vec::new();
        v.try_reserve_exact(from.len())
            .map_err(|_| (from.len() as u64).saturating_mul(std::mem::size_of::<T>() as u64))?;
        // On every core: converting (and first touching) the result costs as much as
        // computing it.
        v.par_extend(from.par_iter().with_min_len(1 << 14).map(f));
        Ok(v)
    }
    let v3 = |v: &V4<R>| DVec3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64());
    let [positions, d1, d2] = outputs;
    Ok(Tessellation {
        dims: dims.to_vec(),
        first: first.iter().map(|&f| f as usize).collect(),
        count: count.iter().map(|&c| c as usize).collect(),
        params: filled(positions, |p| p[3].to_f64())?,
        points: filled(positions, v3)?,
        d1: filled(d1, v3)?,
        d2: filled(d2, v3)?,
    })
}

/// Output ranges of consecutive vertices, element 0 being batch vertex `base` (the
/// counterpart of the bound sub-ranges of a dispatch; derivative slices are empty when not
/// requested).
pub struct OutputView<'a, R> {
    /// `(x, y, z, t)` per vertex.
    pub positions: &'a mut [V4<R>],
    /// First derivatives, or empty.
    pub first_derivatives: &'a mut [V4<R>],
    /// Second derivatives, or empty.
    pub second_derivatives: &'a mut [V4<R>],
    /// Batch vertex index of element 0.
    pub base: u32,
}

impl<'a, R> OutputView<'a, R> {
    /// Splits off the first `n` vertices: returns them, `self` keeps the rest.
    pub fn split_off_front(&mut self, n: usize) -> OutputView<'a, R> {
        fn front<'a, T>(s: &mut &'a mut [T], n: usize) -> &'a mut [T] {
            if s.is_empty() {
                return &mut [];
            }
            let (head, tail) = std::mem::take(s).split_at_mut(n);
            *s = tail;
            head
        }
        let head = OutputView {
            positions: front(&mut self.positions, n),
            first_derivatives: front(&mut self.first_derivatives, n),
            second_derivatives: front(&mut self.second_derivatives, n),
            base: self.base,
        };
        self.base += n as u32;
        head
    }
}

/// The samples of one record, as an invocation of the per-curve mapping evaluates them.
pub fn run_record<R: Real>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: u32,
    rec: &CurveRecord,
    flags: u32,
    out: &mut OutputView<'_, R>,
) {
    match family {
        Family::Bezier => {
            let mut piece = 0;
            for i in 0..rec.samples {
                piece = bezier::bezier_sample(batch, degree, rec, i, piece, flags, out);
            }
        }
        Family::BSpline => {
            // The per-curve loop's capped search gives the hint; find_span keeps it.
            let knot = |j: u32| batch.knots[(rec.first_knot + j) as usize];
            let (a, b) = (knot(degree), knot(rec.span_count));
            let l_last = bspline::last_nonempty_span(&knot, rec, degree);
            let mut l = degree;
            for i in 0..rec.samples {
                l = bindings::gallop(&knot, uniform_param(a, b, i, rec.samples), l, l_last);
                l = bspline::bspline_sample(batch, degree, rec, i, l, flags, out);
            }
        }
    }
}

/// Runs one dispatch (records `params.first_record ..`) as the per-curve mapping does.
pub fn run_dispatch<R: Real>(
    batch: &PackedBatch<R>,
    family: Family,
    degree: u32,
    params: &DispatchParams,
    out: &mut Outputs<R>,
) {
    let first = params.first_record as usize;
    let mut view = out.view(params.vertex_base);
    for rec in &batch.records[first..first + params.record_count as usize] {
        run_record(batch, family, degree, rec, params.flags, &mut view);
    }
}

/// Runs every group of the batch into fresh outputs (one dispatch per group, no chunking).
pub fn run_batch<R: Real>(batch: &PackedBatch<R>, derivatives: u8) -> Outputs<R> {
    let mut out = Outputs::zeroed(batch.total_vertices as usize, derivatives);
    for g in &batch.groups {
        let params = DispatchParams {
            first_record: g.first_record,
            record_count: g.record_count,
            flags: derivative_flags(derivatives),
            ..Default::default()
        };
        run_dispatch(batch, g.family, g.degree, &params, &mut out);
    }
    out
}
