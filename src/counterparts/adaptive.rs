//! Counterpart of the adaptive kernels (the three modules of `shaders/adaptive.comp`:
//! the general walk for 32, 8 or 4 points, and `ADAPTIVE_CUBIC`): both passes, from the
//! same packed batch ([`crate::packing::adaptive`]) and the same walk
//! ([`crate::adaptive::walk_piece`]).

use crate::Curve;
use crate::packing::PackingError;
use crate::packing::adaptive::{Room, Tolerance, pack_adaptive};
use crate::real::Real;
use crate::shader_constants::PIECE_BEFORE_JUMP;

/// The CPU counterpart of both passes: the vertices `(x, y, z, t)` the kernel writes for
/// `curves`, in the kernel's precision and output order, from the same packed batch and the
/// same walk ([`crate::adaptive::walk_piece`]); the GPU must match it exactly. As the
/// kernel does, the counting walk stores the local parameter of every vertex but the first
/// (at most the piece's room) and the emitting pass evaluates the vertices there, or walks
/// again when the walk outgrew the room. A piece after which the curve jumps also writes
/// its end point, as the last piece does.
pub fn emit_cpu<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
) -> Result<Vec<[R; 4]>, PackingError> {
    emit_cpu_with_room(curves, tolerance, Room::UNLIMITED)
}

pub(crate) fn emit_cpu_with_room<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    room: Room,
) -> Result<Vec<[R; 4]>, PackingError> {
    let batch = pack_adaptive::<R>(curves, tolerance, room, None)?;
    let mut degree = vec![0u32; batch.records.len()];
    // Each (record, piece)'s room, and whether the curve jumps after the piece.
    let mut rooms = vec![Vec::new(); batch.records.len()];
    for g in &batch.groups {
        for item in &batch.pieces[g.items_range()] {
            degree[item[0] as usize] = g.degree;
            let piece = (item[1] & !PIECE_BEFORE_JUMP) as usize;
            let r = &mut rooms[item[0] as usize];
            if r.len() <= piece {
                r.resize(piece + 1, (0u32, false));
            }
            r[piece] = (item[3], item[1] & PIECE_BEFORE_JUMP != 0);
        }
    }
    let mut order: Vec<usize> = (0..batch.records.len()).collect();
    order.sort_by_key(|&r| batch.records[r].sample_offset);
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let mut ends: Vec<R> = Vec::new();
    let zero = R::from_f64(0.0);
    for r in order {
        let (rec, n) = (&batch.records[r], degree[r]);
        let tol = batch.tolerances[rec.curve as usize];
        let knot = |k: u32| batch.knots[(rec.first_knot + k) as usize];
        for piece in 0..rec.span_count {
            let first = (rec.first_control + piece * (n + 1)) as usize;
            let q = &batch.controls[first..first + n as usize + 1];
            let (t0, t1) = (knot(piece), knot(piece + 1));
            let global = |s: R| if s == zero { t0 } else { t0 + (t1 - t0) * s };
            // The counting pass: the walk, storing what fits.
            let (room, before_jump) = rooms[r][piece as usize];
            let room = room as usize;
            ends.clear();
            let (count, _) = crate::adaptive::walk_piece(q, tol, &mut scratch, |s| {
                if s != zero && ends.len() < room {
                    ends.push(s);
                }
            });
            // The emitting pass.
            if count as usize - 1 <= room {
                out.push(crate::adaptive::point_at(q, zero, global(zero)));
                for &s in &ends {
                    out.push(crate::adaptive::point_at(q, s, global(s)));
                }
            } else {
                crate::adaptive::walk_piece(q, tol, &mut scratch, |s| {
                    out.push(crate::adaptive::point_at(q, s, global(s)));
                });
            }
            if before_jump {
                out.push(crate::adaptive::point_at(q, R::from_f64(1.0), t1));
            }
        }
        let last = (rec.first_control + (rec.span_count - 1) * (n + 1)) as usize;
        let q = &batch.controls[last..last + n as usize + 1];
        out.push(crate::adaptive::point_at(
            q,
            R::from_f64(1.0),
            knot(rec.span_count),
        ));
    }
    Ok(out)
}

/// [`emit_cpu`] with at most `most` stored parameters per piece, as
/// `Tessellator::tessellate_adaptive_with_room`.
#[doc(hidden)]
pub fn emit_cpu_with_most<R: Real>(
    curves: &[Curve],
    tolerance: &Tolerance,
    most: u32,
) -> Result<Vec<[R; 4]>, PackingError> {
    emit_cpu_with_room(
        curves,
        tolerance,
        Room {
            most,
            ..Room::UNLIMITED
        },
    )
}
