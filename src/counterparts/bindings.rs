//! Counterpart of `shaders/include/bindings.glsl`, the code every uniform kernel includes:
//! the uniform parameter, the projection and store of a homogeneous point, and the
//! bounded piece search.

use super::{OutputView, V4, scale};
use crate::packing::interface::{FLAG_WRITE_D1, FLAG_WRITE_D2};
use crate::real::Real;

/// `uniform_param` of bindings.glsl.
pub fn uniform_param<R: Real>(a: R, b: R, i: u32, n: u32) -> R {
    if i + 1 == n {
        b
    } else {
        a + (b - a) * (R::from_u32(i) / R::from_u32(n - 1))
    }
}

/// A homogeneous point with its first two derivatives.
pub(crate) type Homogeneous<R> = (V4<R>, V4<R>, V4<R>);

/// `project_and_store` of bindings.glsl.
pub(crate) fn project_and_store<R: Real>(
    out: &mut OutputView<'_, R>,
    flags: u32,
    v: u32,
    t: R,
    (h, dh, ddh): Homogeneous<R>,
    s: R,
) {
    let slot = (v - out.base) as usize;
    let w = h[3];
    let p = [h[0] / w, h[1] / w, h[2] / w, t];
    out.positions[slot] = p;
    if flags & (FLAG_WRITE_D1 | FLAG_WRITE_D2) != 0 {
        let d1 = [
            (dh[0] - p[0] * dh[3]) / w,
            (dh[1] - p[1] * dh[3]) / w,
            (dh[2] - p[2] * dh[3]) / w,
            R::from_f64(0.0),
        ];
        if flags & FLAG_WRITE_D1 != 0 {
            out.first_derivatives[slot] = scale(d1, s);
        }
        if flags & FLAG_WRITE_D2 != 0 {
            let two = R::from_f64(2.0);
            let d2: V4<R> = std::array::from_fn(|k| {
                if k == 3 {
                    R::from_f64(0.0)
                } else {
                    (ddh[k] - d1[k] * (two * dh[3]) - p[k] * ddh[3]) / w
                }
            });
            // Scaled twice rather than by s²: for pieces shorter than 1e-19 (f32) s² would
            // overflow where the second derivative itself fits.
            out.second_derivatives[slot] = scale(scale(d2, s), s);
        }
    }
}

/// `gallop` of bindings.glsl: the smallest `j` in `[lo, hi]` with `t < key(j + 1)`, or
/// `hi` where there is none (`key` never decreasing), in at most
/// [`search_iterations`]`(hi − lo + 1)` iterations.
///
/// [`search_iterations`]: crate::packing::interface::search_iterations
pub fn gallop<R: Real>(key: &impl Fn(u32) -> R, t: R, lo: u32, hi: u32) -> u32 {
    gallop_counted(key, t, lo, hi).0
}

/// [`gallop`] and the iterations its loop took.
pub(crate) fn gallop_counted<R: Real>(
    key: &impl Fn(u32) -> R,
    t: R,
    mut lo: u32,
    mut hi: u32,
) -> (u32, u32) {
    let (mut width, mut iterations) = (1u32, 0u32);
    while lo < hi {
        iterations += 1;
        let mid = lo
            + if width != 0 {
                (width - 1).min(hi - 1 - lo)
            } else {
                (hi - lo) / 2
            };
        if t < key(mid + 1) {
            hi = mid;
            width = 0;
        } else {
            lo = mid + 1;
            width = width.wrapping_mul(2);
        }
    }
    (lo, iterations)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk the kernels did before `gallop`, one piece at a time: the specification
    /// the bounded search must agree with.
    fn walk_piece(breaks: &[f32], t: f32, mut piece: u32) -> u32 {
        while piece + 1 < breaks.len() as u32 - 1 && t >= breaks[piece as usize + 1] {
            piece += 1;
        }
        piece
    }

    #[test]
    fn gallop_is_the_walk_within_its_iteration_bound() {
        // Every start and every parameter position (below, on and between breaks, repeated
        // breaks included) for up to 70 pieces.
        for pieces in 1..=70u32 {
            for repeat in [1usize, 3] {
                let breaks: Vec<f32> = (0..=pieces).map(|j| (j as usize / repeat) as f32).collect();
                let last = *breaks.last().unwrap();
                let key = |j: u32| breaks[j as usize];
                for lo in 0..pieces {
                    let mut t = -0.5f32;
                    while t <= last + 0.5 {
                        let expected = walk_piece(&breaks, t, lo);
                        let (got, iterations) = gallop_counted(&key, t, lo, pieces - 1);
                        assert_eq!(got, expected, "pieces {pieces} lo {lo} t {t}");
                        let bound = crate::packing::interface::search_iterations(pieces - lo);
                        assert!(iterations <= bound, "{iterations} > {bound}");
                        t += 0.25;
                    }
                }
            }
        }
        // A curve of 2^31 pieces (breaks 0, 1, 2, …): no index arithmetic wraps.
        let key = |j: u32| j as f64;
        for t in [0.0, 1.5, 1e9, 2147483646.5, 3e9] {
            let (got, iterations) = gallop_counted(&key, t, 0, (1 << 31) - 1);
            assert_eq!(got as f64, t.floor().min(((1u64 << 31) - 1) as f64));
            assert!(iterations <= 63);
        }
    }
}
