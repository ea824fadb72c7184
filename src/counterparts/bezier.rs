//! Counterpart of `shaders/bezier.comp`: piecewise (rational) Bézier curves by de Casteljau.

use super::bindings::{gallop, project_and_store, uniform_param};
use super::{OutputView, V4, mix, scale, sub, zero};
use crate::packing::batch::{MAX_BEZIER_DEGREE, PackedBatch};
use crate::packing::interface::CurveRecord;
use crate::real::Real;

/// `de_casteljau` of bezier.comp: point and derivatives of one piece at `s`.
fn de_casteljau<R: Real>(
    controls: &[V4<R>],
    first: usize,
    degree: u32,
    s: R,
) -> (V4<R>, V4<R>, V4<R>) {
    let d = degree as usize;
    let mut b = [zero::<R>(); MAX_BEZIER_DEGREE + 1];
    b[..=d].copy_from_slice(&controls[first..=first + d]);
    let mut level = d;
    while level > 2 {
        for k in 0..level {
            b[k] = mix(b[k], b[k + 1], s);
        }
        level -= 1;
    }
    let n = R::from_u32(degree);
    if degree == 1 {
        (mix(b[0], b[1], s), scale(sub(b[1], b[0]), n), zero())
    } else {
        let ab = mix(b[0], b[1], s);
        let bc = mix(b[1], b[2], s);
        let two = R::from_f64(2.0);
        let ddp: V4<R> = std::array::from_fn(|k| b[2][k] - b[1][k] * two + b[0][k]);
        (
            mix(ab, bc, s),
            scale(sub(bc, ab), n),
            scale(ddp, n * (n - R::from_f64(1.0))),
        )
    }
}

/// `eval_sample` of bezier.comp; returns the piece (the next sample's search hint).
pub fn bezier_sample<R: Real>(
    batch: &PackedBatch<R>,
    degree: u32,
    rec: &CurveRecord,
    i: u32,
    piece: u32,
    flags: u32,
    out: &mut OutputView<'_, R>,
) -> u32 {
    let k = |j: u32| batch.knots[(rec.first_knot + j) as usize];
    let (a, b) = (k(0), k(rec.span_count));
    let t = uniform_param(a, b, i, rec.samples);
    let piece = gallop(&k, t, piece, rec.span_count - 1);
    let t0 = k(piece);
    let h = k(piece + 1) - t0;
    let first = (rec.first_control + piece * (degree + 1)) as usize;
    let point = de_casteljau(&batch.controls, first, degree, (t - t0) / h);
    project_and_store(
        out,
        flags,
        rec.first_vertex + i,
        t,
        point,
        R::from_f64(1.0) / h,
    );
    piece
}
