//! Packing validated curves into the flat arrays the kernels read: one [`CurveRecord`] per
//! curve, homogeneous control points, knots or breaks, grouped by (kernel, degree) so that
//! each dispatch runs one specialised pipeline. Vertices keep the input order: curve `i`
//! owns `first_vertex[i] .. first_vertex[i] + samples[i]`.
//!
//! Packing is pure CPU work and the same for every device; it checks everything a kernel
//! relies on (degrees within the kernel's limit, values representable in the chosen
//! precision, knots that stay strictly ordered after rounding), so no input reaches a
//! kernel that could make it read out of bounds or divide by a zero span.

use crate::Curve;
use crate::error::CurveKind;
use crate::packing::interface::CurveRecord;
use crate::real::Real;
use crate::tessellate::{SampleError, check_samples};
use glam::DVec4;
use thiserror::Error;

/// Largest Bézier degree the Bézier kernel evaluates (its local array holds 32 points).
pub const MAX_BEZIER_DEGREE: usize = 31;
/// Largest B-spline degree the de Boor kernel evaluates (its local array holds 16 points).
pub const MAX_BSPLINE_DEGREE: usize = 15;

/// Which kernel evaluates a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// `bezier.comp`: piecewise (rational) Bézier by de Casteljau.
    Bezier,
    /// `bspline.comp`: (rational) B-splines by de Boor.
    BSpline,
}

/// Curves of one family and degree: records `first_record .. first_record + record_count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    /// The kernel.
    pub family: Family,
    /// The specialisation constant DEGREE.
    pub degree: u32,
    /// First record of the group.
    pub first_record: u32,
    /// Number of records.
    pub record_count: u32,
    /// Samples of all its curves.
    pub samples: u64,
}

/// Why a batch cannot be packed for the GPU.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PackError {
    /// The caller's vertex layout or output buffer cannot take the batch.
    #[error(transparent)]
    Layout(#[from] super::layout::LayoutError),
    /// The degree exceeds what the kernels evaluate.
    #[error(
        "curves[{curve}] ({kind}): degree {degree} is above the limit of {max} of the gpu and cpu-parallel backends"
    )]
    DegreeTooHigh {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// The degree the kernels would evaluate: the B-spline's, or that of the
        /// Bézier pieces the curve converts to.
        degree: usize,
        /// The highest degree the kernels for that form evaluate.
        max: usize,
    },
    /// A value does not fit the kernel's precision.
    #[error("curves[{curve}] ({kind}): {what} {value:e} does not fit in {precision}")]
    OutOfRange {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// What the value is (e.g. "knot", "control point coordinate", "weight").
        what: &'static str,
        /// The value, which is not finite once rounded to the precision.
        value: f64,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// Knots or breaks that are distinct in f64 coincide after rounding to f32.
    #[error("curves[{curve}] ({kind}): {what} {index} and {} coincide in {precision}", index + 1)]
    CollapsedKnots {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// "knots" or "piece boundaries".
        what: &'static str,
        /// Index of the first of the two values that coincide (the other is `index + 1`).
        index: usize,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// The weights of a rational curve span more than the kernel's precision holds: after
    /// scaling the largest to 1, the smallest would be below its normal range (a weight
    /// rounded to zero divides by zero).
    #[error(
        "curves[{curve}] ({kind}): weights[{index}] is {ratio:.3e} times the largest weight, less than {precision} holds ({min:.3e})"
    )]
    WeightRange {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// The input weight (or, for curves converted to Bézier pieces, the first
        /// input weight) that is smallest relative to the largest.
        index: usize,
        /// That weight over the largest.
        ratio: f64,
        /// The smallest ratio the precision holds.
        min: f64,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// Sample counts that do not fit the curves.
    #[error(transparent)]
    Samples(#[from] SampleError),
    /// A curve so small that the precision's normal range cannot resolve it: values
    /// below it are flushed or kept subnormal, with errors far above the rounding bound
    /// relative to the curve.
    #[error(
        "curves[{curve}] ({kind}): its largest coordinate {largest:.3e} is below {min:.3e}, under which {precision} cannot hold the curve to its rounding bound"
    )]
    BelowRange {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// The largest coordinate magnitude of the curve's control points.
        largest: f64,
        /// The smallest the precision resolves: its smallest normal value over its unit
        /// roundoff.
        min: f64,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// The host cannot give the memory for the batch's vertices.
    #[error("out of memory: {bytes} bytes for the vertices")]
    OutOfMemory {
        /// The bytes asked for.
        bytes: u64,
    },
    /// A curve whose change of basis to Bézier form ([`Curve::conversion_error`]) may lose
    /// more than the accuracy the kernels promise (README, Numerics), or makes that
    /// promise worthless next to the curve's size ([`MAX_RELATIVE_BOUND`]).
    #[error(
        "curves[{curve}] ({kind}): its Bézier form, which the {precision} kernels evaluate, is ill-conditioned: conversion error at least {error:.3e} against a rounding bound of {bound:.3e}, for a curve of scale {scale:.3e}"
    )]
    ConversionInaccurate {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// A conversion error the curve certainly has ([`crate::model::ConversionAccuracy`]).
        error: f64,
        /// The kernels' bound `8(n+1)·u·S·κ` for the curve.
        bound: f64,
        /// The curve's largest coordinate magnitude.
        scale: f64,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// A derivative the precision may not hold: a bound on what the kernels form on the way
    /// to it ([`crate::packing::range`]) reaches the precision's largest value.
    #[error(
        "curves[{curve}] ({kind}): its {} derivative may reach {bound:.3e} (a bound from its control points and knots), beyond {precision}'s largest value {max:.3e}",
        if *order == 1 { "first" } else { "second" }
    )]
    DerivativeOutOfRange {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The curve's kind.
        kind: CurveKind,
        /// The derivative order, 1 or 2.
        order: u8,
        /// The bound reached.
        bound: f64,
        /// The precision's largest finite value.
        max: f64,
        /// `f32` or `f64`.
        precision: &'static str,
    },
    /// A derivative order the kernels do not write (they write up to the second).
    #[error("derivative order {order} is above 2, the highest the kernels write")]
    DerivativeOrder {
        /// The order asked for.
        order: u8,
    },
    /// One curve needs more bytes in one binding (its vertices, control points or knots)
    /// than one storage-buffer descriptor may see.
    #[error(
        "curves[{curve}]: needs {bytes} bytes in one buffer binding, more than the device's {max} (maxStorageBufferRange)"
    )]
    CurveTooLarge {
        /// Index of the curve in the input (`curves[i]`).
        curve: usize,
        /// The bytes its largest binding would need.
        bytes: u64,
        /// The most one binding may see.
        max: u64,
    },
    /// A run of curves needs more workgroups than one dispatch may have.
    #[error(
        "a dispatch needs {workgroups} workgroups, more than the device's {max}; split the batch"
    )]
    TooManyWorkgroups {
        /// The workgroups needed.
        workgroups: u64,
        /// The most the device dispatches at once (x × y).
        max: u64,
    },
    /// The adaptive output of these curves is more than one storage-buffer binding holds
    /// (`Tessellator::tessellate_adaptive` then splits the batch; one curve alone this
    /// large is refused).
    #[error(
        "the adaptive output needs {bytes} bytes, more than one storage-buffer range holds ({max}); fewer curves, or a coarser tolerance, fit"
    )]
    AdaptiveOutputTooLarge {
        /// The bytes of vertices the counting pass found.
        bytes: u64,
        /// The most one binding holds.
        max: u64,
    },
    /// The batch has more vertices, control points or knots than 32-bit indices address.
    #[error(
        "the batch has {count} {what}, more than the kernels' 32-bit indices allow ({max}); split it"
    )]
    TooLarge {
        /// What is counted (e.g. "vertices", "control points or knots").
        what: &'static str,
        /// How many there are.
        count: u64,
        /// The most allowed.
        max: u64,
    },
}

impl PackError {
    /// The error with its curve index moved by `offset` (for a batch packed as part of a
    /// larger one, starting at curve `offset`).
    pub fn with_curve_offset(mut self, offset: usize) -> Self {
        match &mut self {
            PackError::DegreeTooHigh { curve, .. }
            | PackError::OutOfRange { curve, .. }
            | PackError::CollapsedKnots { curve, .. }
            | PackError::WeightRange { curve, .. }
            | PackError::BelowRange { curve, .. }
            | PackError::CurveTooLarge { curve, .. }
            | PackError::DerivativeOutOfRange { curve, .. }
            | PackError::ConversionInaccurate { curve, .. } => *curve += offset,
            PackError::Samples(e) => *e = e.clone().with_curve_offset(offset),
            PackError::OutOfMemory { .. }
            | PackError::Layout(_)
            | PackError::DerivativeOrder { .. }
            | PackError::TooManyWorkgroups { .. }
            | PackError::TooLarge { .. }
            | PackError::AdaptiveOutputTooLarge { .. } => {}
        }
        self
    }
}

/// The kernels' documented bound for a curve (README, Numerics): `8(n+1)·u·S·κ`, `S` the
/// largest coordinate of its Bézier points `controls` and `κ = 1 + W·max(|a|, |b|, 1)/h`
/// over its pieces `breaks` (a single piece on [0, 1] has κ = 1).
pub fn kernel_bound<R: Real>(curve: &Curve, controls: &[DVec4], breaks: &[f64]) -> f64 {
    let n = curve.degree() as f64;
    let s = crate::cpu::rational::largest_coordinate(controls);
    let (a, b) = curve.domain();
    let h_min = breaks
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let ratio = curve.weights().map_or(1.0, |w| {
        let (lo, hi) = w.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        hi / lo
    });
    let kappa = if breaks == [0.0, 1.0] {
        1.0
    } else {
        1.0 + ratio * a.abs().max(b.abs()).max(1.0) / h_min
    };
    8.0 * (n + 1.0) * R::UNIT_ROUNDOFF * s * kappa
}

/// The most the kernels' bound may be of a converted curve's own scale: beyond it the
/// Bézier form is so much larger than the curve (an ill-conditioned change of basis) that
/// the output would be meaningless though within the bound.
pub const MAX_RELATIVE_BOUND: f64 = 1.0 / 1024.0;

/// Refuses curve `index` when its change of basis to the Bézier points `controls` (on
/// `breaks`) certainly loses more than the kernels' bound (the check runs in double-double,
/// so "certainly" misses only the Lebesgue constant's factor between the check's points and
/// the whole domain), or when that bound is above [`MAX_RELATIVE_BOUND`] of the curve's scale
/// ([`PackError::ConversionInaccurate`]).
fn check_conversion<R: Real>(
    index: usize,
    curve: &Curve,
    controls: &[DVec4],
    breaks: &[f64],
) -> Result<(), PackError> {
    let Some(accuracy) = curve.conversion_accuracy() else {
        return Ok(());
    };
    let bound = kernel_bound::<R>(curve, controls, breaks);
    if accuracy.at_least <= bound && bound <= MAX_RELATIVE_BOUND * accuracy.scale {
        return Ok(());
    }
    Err(PackError::ConversionInaccurate {
        curve: index,
        kind: curve.kind(),
        error: accuracy.at_least.max(0.0),
        bound,
        scale: accuracy.scale,
        precision: R::NAME,
    })
}

/// A batch ready for upload, in precision `R`.
#[derive(Clone, Debug, PartialEq)]
pub struct PackedBatch<R> {
    /// One record per curve, sorted by group.
    pub records: Vec<CurveRecord>,
    /// For each input curve, its record index.
    pub record_of_curve: Vec<u32>,
    /// Homogeneous control points `(w·x, w·y, w·z, w)`.
    pub controls: Vec<[R; 4]>,
    /// Breaks (Bézier groups) and knot vectors (B-spline groups).
    pub knots: Vec<R>,
    /// The groups, in record order.
    pub groups: Vec<Group>,
    /// Dimension of each input curve.
    pub dims: Vec<u8>,
    /// Kind of each input curve (for messages naming it).
    pub kinds: Vec<CurveKind>,
    /// Vertices of the whole batch.
    pub total_vertices: u64,
}

impl<R> PackedBatch<R> {
    /// Each input curve's first vertex and vertex count, in input order.
    pub fn curve_vertices(&self) -> (Vec<u32>, Vec<u32>) {
        self.record_of_curve
            .iter()
            .map(|&r| {
                let rec = &self.records[r as usize];
                (rec.first_vertex, rec.samples)
            })
            .unzip()
    }
}

/// A curve converted for a kernel, before it is placed in the arrays.
struct Prepared {
    family: Family,
    degree: usize,
    controls: Vec<DVec4>,
    knots: Vec<f64>,
    span_count: usize,
}

/// The power of two that brings `largest`, a curve's largest weight, into [1, 2) (1 where
/// it is there already or is not a positive finite number). A rational curve does not
/// change when all its weights are scaled, and a power of two changes no bit of what the
/// kernels compute from them (unless a value leaves the normal range), so weights of any
/// magnitude (all 1e-300, say) reach the kernels in range; polynomial curves (every
/// weight 1) are left as they are.
pub(crate) fn weight_scale(largest: f64) -> f64 {
    if !(largest > 0.0 && largest.is_finite()) || (1.0..2.0).contains(&largest) {
        return 1.0;
    }
    let exponent = -(largest.log2().floor() as i32);
    // 2^exponent from two halves, so neither leaves f64's normal range.
    2f64.powi(exponent / 2) * 2f64.powi(exponent - exponent / 2)
}

/// Scales homogeneous control points by [`weight_scale`] of their largest weight.
fn normalise_weights(controls: &mut [DVec4]) {
    let factor = weight_scale(controls.iter().fold(0.0f64, |m, c| m.max(c.w)));
    if factor != 1.0 {
        for c in controls {
            *c *= factor;
        }
    }
}

/// The first weight, relative to the largest, that a precision with smallest normal value
/// `min_normal` cannot hold after [`normalise_weights`]: `(index, ratio)` in the curve's
/// input weights, or `None`.
/// Curve `index`'s weights hold in precision `R` once scaled by [`weight_scale`], or the
/// [`PackError::WeightRange`] that names the first that does not.
pub(crate) fn check_weights<R: Real>(index: usize, curve: &Curve) -> Result<(), PackError> {
    let min_normal = R::MIN_POSITIVE.to_f64();
    match weight_out_of_range(curve, min_normal) {
        Some((weight, ratio)) => Err(PackError::WeightRange {
            curve: index,
            kind: curve.kind(),
            index: weight,
            ratio,
            min: 2.0 * min_normal,
            precision: R::NAME,
        }),
        None => Ok(()),
    }
}

fn weight_out_of_range(curve: &Curve, min_normal: f64) -> Option<(usize, f64)> {
    let weights = curve.weights()?;
    let largest = weights.iter().fold(0.0f64, |m, &w| m.max(w));
    // The scaled largest weight is at least 1, so a ratio at or above `min_normal` keeps
    // every weight normal (twice that leaves room for the pieces' convex combinations).
    weights
        .iter()
        .map(|&w| w / largest)
        .enumerate()
        .find(|&(_, ratio)| ratio < 2.0 * min_normal)
}

fn prepare(curve: &Curve, pieces_only: bool) -> Prepared {
    let mut prepared = prepare_unscaled(curve, pieces_only);
    normalise_weights(&mut prepared.controls);
    prepared
}

fn prepare_unscaled(curve: &Curve, pieces_only: bool) -> Prepared {
    match curve.kind() {
        CurveKind::Bspline | CurveKind::Nurbs
            if curve.degree() <= MAX_BSPLINE_DEGREE && !pieces_only =>
        {
            let weights = curve.weights();
            let controls: Vec<DVec4> = curve
                .control_points()
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let w = weights.map_or(1.0, |w| w[i]);
                    (*p * w).extend(w)
                })
                .collect();
            Prepared {
                family: Family::BSpline,
                degree: curve.degree(),
                span_count: controls.len(),
                controls,
                knots: curve.knots().map(<[f64]>::to_vec).unwrap_or_default(),
            }
        }
        // Everything else (and B-splines above the de Boor kernel's degree) as Bézier pieces.
        _ => {
            let pieces = curve.to_bezier_pieces();
            let degree = pieces.pieces.first().map_or(1, |p| p.len() - 1);
            Prepared {
                family: Family::Bezier,
                degree,
                span_count: pieces.pieces.len(),
                controls: pieces.pieces.into_iter().flatten().collect(),
                knots: pieces.breaks,
            }
        }
    }
}

fn to_real<R: Real>(
    v: f64,
    curve: usize,
    kind: CurveKind,
    what: &'static str,
) -> Result<R, PackError> {
    let r = R::from_f64(v);
    if r.is_finite() {
        Ok(r)
    } else {
        Err(PackError::OutOfRange {
            curve,
            kind,
            what,
            value: v,
            precision: R::NAME,
        })
    }
}

/// Rounded knots must keep every span the f64 knots have (so no kernel divides by a span
/// that rounding made zero, and multiplicities stay as validated).
fn check_rounded_knots<R: Real>(
    p: &Prepared,
    knots: &[R],
    curve: usize,
    kind: CurveKind,
) -> Result<(), PackError> {
    let what = match p.family {
        Family::Bezier => "piece boundaries",
        Family::BSpline => "knots",
    };
    let collapsed = |index| PackError::CollapsedKnots {
        curve,
        kind,
        what,
        index,
        precision: R::NAME,
    };
    for i in 0..knots.len().saturating_sub(1) {
        if p.knots[i] < p.knots[i + 1] && knots[i] >= knots[i + 1] {
            return Err(collapsed(i));
        }
    }
    Ok(())
}

/// Packs `curves` with `samples[i]` uniform samples each.
pub fn pack<R: Real>(curves: &[Curve], samples: &[u32]) -> Result<PackedBatch<R>, PackError> {
    pack_with(curves, samples, false)
}

/// Packs every curve as (rational) Bézier pieces, B-splines included (the adaptive kernels
/// work piece by piece); sample counts are irrelevant there and set to 2.
pub fn pack_pieces<R: Real>(curves: &[Curve]) -> Result<PackedBatch<R>, PackError> {
    pack_with(curves, &vec![2; curves.len()], true)
}

fn pack_with<R: Real>(
    curves: &[Curve],
    samples: &[u32],
    pieces_only: bool,
) -> Result<PackedBatch<R>, PackError> {
    check_samples(curves.len(), samples)?;
    let mut prepared = Vec::with_capacity(curves.len());
    let mut first_vertex = Vec::with_capacity(curves.len());
    let mut total: u64 = 0;
    for (i, (curve, &n)) in curves.iter().zip(samples).enumerate() {
        check_weights::<R>(i, curve)?;
        let p = prepare(curve, pieces_only);
        check_conversion::<R>(i, curve, &p.controls, &p.knots)?;
        // Coordinates that only subnormals (or zero) hold: the kernels' error would be the
        // flush, not rounding. Zero curves are exact.
        let largest = crate::cpu::rational::largest_coordinate(&p.controls);
        let min = R::MIN_POSITIVE.to_f64() / R::UNIT_ROUNDOFF;
        if largest > 0.0 && largest < min {
            return Err(PackError::BelowRange {
                curve: i,
                kind: curve.kind(),
                largest,
                min,
                precision: R::NAME,
            });
        }
        let max = match p.family {
            Family::Bezier => MAX_BEZIER_DEGREE,
            Family::BSpline => MAX_BSPLINE_DEGREE,
        };
        if p.degree > max {
            return Err(PackError::DegreeTooHigh {
                curve: i,
                kind: curve.kind(),
                degree: p.degree,
                max,
            });
        }
        first_vertex.push(total);
        total += n as u64;
        prepared.push(p);
    }
    let limit = u32::MAX as u64;
    if total > limit {
        return Err(PackError::TooLarge {
            what: "vertices",
            count: total,
            max: limit,
        });
    }

    // Stable sort by (family, degree): curves of a group keep their input order.
    let mut order: Vec<usize> = (0..curves.len()).collect();
    order.sort_by_key(|&i| (prepared[i].family, prepared[i].degree));

    let mut batch = PackedBatch {
        records: Vec::with_capacity(curves.len()),
        record_of_curve: vec![0; curves.len()],
        controls: Vec::new(),
        knots: Vec::new(),
        groups: Vec::new(),
        dims: curves.iter().map(|c| c.dim() as u8).collect(),
        kinds: curves.iter().map(Curve::kind).collect(),
        total_vertices: total,
    };
    for &i in &order {
        let p = &prepared[i];
        let kind = curves[i].kind();
        let key = (p.family, p.degree as u32);
        let new_group = batch
            .groups
            .last()
            .is_none_or(|g| (g.family, g.degree) != key);
        if new_group {
            batch.groups.push(Group {
                family: p.family,
                degree: p.degree as u32,
                first_record: batch.records.len() as u32,
                record_count: 0,
                samples: 0,
            });
        }
        let group = batch.groups.last_mut().expect("a group was just pushed");
        let knots: Vec<R> = p
            .knots
            .iter()
            .map(|&k| to_real(k, i, kind, "knot"))
            .collect::<Result<_, _>>()?;
        check_rounded_knots(p, &knots, i, kind)?;
        let record = CurveRecord {
            first_control: batch.controls.len() as u32,
            first_knot: batch.knots.len() as u32,
            span_count: p.span_count as u32,
            samples: samples[i],
            first_vertex: first_vertex[i] as u32,
            sample_offset: group.samples as u32,
            curve: i as u32,
            ..Default::default()
        };
        for c in &p.controls {
            let coords = c.to_array();
            let mut out = [R::from_f64(0.0); 4];
            for (o, &v) in out.iter_mut().zip(&coords) {
                *o = to_real(v, i, kind, "control point coordinate")?;
            }
            batch.controls.push(out);
        }
        batch.knots.extend(knots);
        group.record_count += 1;
        group.samples += samples[i] as u64;
        batch.record_of_curve[i] = batch.records.len() as u32;
        batch.records.push(record);
        if batch.controls.len() as u64 > limit || batch.knots.len() as u64 > limit {
            return Err(PackError::TooLarge {
                what: "control points or knots",
                count: batch.controls.len().max(batch.knots.len()) as u64,
                max: limit,
            });
        }
    }
    Ok(batch)
}
