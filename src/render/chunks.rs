//! The fixed-size slots of stroke geometry and their draws, without the device: the fan
//! of a join or cap for a width, the runs one invocation of the stroke expansion takes,
//! the static index pattern of the slots, the chunks a layer's slots are expanded and
//! drawn in, and the index batches of hairlines. [`super::plan`] lays out frames with them.

use super::interface::{StrokeCurve, slot_triangles, slot_vertices};

/// Join and cap fans stay within this many pixels of the circle.
pub(super) const ARC_TOLERANCE_PX: f64 = 0.15;
/// Index values stay below this (`maxDrawIndexedIndexValue` without `fullDrawIndexUint32`).
pub(super) const MAX_INDEX: u64 = (1 << 24) - 1;
/// Primitive restart index.
pub(super) const RESTART: u32 = u32::MAX;

/// A run of slots of one stroke layer expanded by one dispatch into one arena range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Chunk {
    pub(super) layer: usize,
    pub(super) first_record: u32,
    pub(super) record_count: u32,
    pub(super) slot_begin: u32,
    pub(super) slot_end: u32,
    pub(super) vertex_base: u32,
    pub(super) vertex_end: u32,
    pub(super) offset: u64,
    pub(super) bytes: u64,
}

/// A hairline draw: indices `first .. first + count` relative to vertex `base`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct HairBatch {
    pub(super) first: u32,
    pub(super) count: u32,
    pub(super) base: u32,
}

/// Triangles per join or cap fan for a half width `half` in pixels: a half circle within
/// [`ARC_TOLERANCE_PX`] of the true one, 2 to 32 triangles.
pub(super) fn fan_for(half: f64) -> u32 {
    if half <= ARC_TOLERANCE_PX {
        return 2;
    }
    let step = 2.0 * (1.0 - ARC_TOLERANCE_PX / half).acos();
    ((std::f64::consts::PI / step).ceil() as u32).clamp(2, 32)
}

/// Slots one invocation of the stroke expansion handles: lavapipe ends an invocation's
/// loops after 65535 iterations in all (silently), and a slot costs at most `fan + 58` of
/// them (the fan, the quad, a search through 16 coincident vertices, a binary search of
/// the corners); half the budget is kept in reserve.
pub(super) fn run_slots(fan: u32) -> u32 {
    (32768 / (fan + 58)).clamp(16, 1024)
}

/// The static index pattern of `slots` stroke slots with fan `fan` (see
/// `shaders/stroke_expand.comp`): per slot the quad (0, 1, 2), (2, 1, 3) and the fan
/// (4, 5 + j, 6 + j).
pub(super) fn stroke_indices(fan: u32, slots: u32) -> Vec<u32> {
    let per = slot_vertices(fan);
    let mut out = Vec::with_capacity(slots as usize * 3 * slot_triangles(fan) as usize);
    for s in 0..slots {
        let b = s * per;
        out.extend_from_slice(&[b, b + 1, b + 2, b + 2, b + 1, b + 3]);
        for j in 0..fan {
            out.extend_from_slice(&[b + 4, b + 5 + j, b + 6 + j]);
        }
    }
    out
}

/// Splits a run of stroke records (slots consecutive from 0) into chunks of at most `cap`
/// slots whose vertices, with one neighbour before and two after (the shader looks that
/// far for directions), fit in a window of `window`
/// vertices (`None`: the whole source is bound), the window's start a multiple of `align`.
pub(super) fn plan_chunks(
    records: &[StrokeCurve],
    cap: u32,
    source_vertices: u32,
    window: Option<u32>,
    align: u32,
) -> Vec<Chunk> {
    // Slots of a record: its run of its polyline's slots.
    let range = |r: &StrokeCurve| (r.slot + r.run_begin, r.slot + r.run_end);
    let Some(last) = records.last() else {
        return Vec::new();
    };
    let total = range(last).1;
    let align = align.max(1);
    let mut chunks = Vec::new();
    let mut begin = 0u32;
    let mut r0 = 0usize;
    while begin < total {
        while range(&records[r0]).1 <= begin {
            r0 += 1;
        }
        let mut end = begin.saturating_add(cap).min(total);
        loop {
            let mut r1 = r0;
            let (mut lo, mut hi) = (u32::MAX, 0u32);
            loop {
                let rec = &records[r1];
                let (rs, re) = range(rec);
                // Local vertices of the polyline this chunk expands through this record.
                let a = rs.max(begin) - rec.slot;
                let b = re.min(end) - rec.slot;
                lo = lo.min(rec.first_vertex + a.saturating_sub(1));
                hi = hi.max(rec.first_vertex + (b + 2).min(rec.count));
                if r1 + 1 >= records.len() || range(&records[r1 + 1]).0 >= end {
                    break;
                }
                r1 += 1;
            }
            let (lo, hi) = match window {
                None => (0, source_vertices),
                Some(_) => (lo / align * align, hi),
            };
            let fits = window.is_none_or(|w| hi - lo <= w);
            if fits || end - begin <= 1 {
                chunks.push(Chunk {
                    layer: 0,
                    first_record: r0 as u32,
                    record_count: (r1 - r0 + 1) as u32,
                    slot_begin: begin,
                    slot_end: end,
                    vertex_base: lo,
                    vertex_end: hi,
                    offset: 0,
                    bytes: 0,
                });
                break;
            }
            end = begin + (end - begin) / 2;
        }
        begin = end;
    }
    chunks
}

/// Indices of hairline strips (each polyline, then the restart index), in batches whose
/// indices relative to the batch's lowest vertex stay below [`MAX_INDEX`].
pub(super) fn hairline_batches(lines: &[(u32, u32, u32)]) -> (Vec<u32>, Vec<HairBatch>) {
    let mut indices: Vec<u32> = Vec::new();
    let mut batches: Vec<HairBatch> = Vec::new();
    let mut start = 0usize;
    let (mut lo, mut hi) = (u32::MAX, 0u32);
    let mut close = |indices: &mut Vec<u32>, start: usize, lo: u32| {
        for i in &mut indices[start..] {
            if *i != RESTART {
                *i -= lo;
            }
        }
        batches.push(HairBatch {
            first: start as u32,
            count: (indices.len() - start) as u32,
            base: lo,
        });
    };
    for &(first, count, _) in lines {
        if count < 2 {
            continue;
        }
        let (a, b) = (first, first + count - 1);
        if indices.len() > start && (hi.max(b) - lo.min(a)) as u64 >= MAX_INDEX {
            close(&mut indices, start, lo);
            start = indices.len();
            (lo, hi) = (u32::MAX, 0);
        }
        lo = lo.min(a);
        hi = hi.max(b);
        indices.extend(first..first + count);
        indices.push(RESTART);
    }
    if indices.len() > start {
        close(&mut indices, start, lo);
    }
    (indices, batches)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records of polylines with these counts and first vertices, in runs of `run`.
    fn records(counts: &[u32], firsts: &[u32], run: u32) -> Vec<StrokeCurve> {
        let mut slot = 0;
        let mut out = Vec::new();
        for (&count, &first_vertex) in counts.iter().zip(firsts) {
            for run_begin in (0..count).step_by(run as usize) {
                out.push(StrokeCurve {
                    first_vertex,
                    count,
                    slot,
                    run_begin,
                    run_end: (run_begin + run).min(count),
                    ..Default::default()
                });
            }
            slot += count;
        }
        out
    }

    #[test]
    fn chunks_cover_every_slot_once() {
        for run in [1, 3, 1024] {
            let recs = records(&[5, 3, 10, 2], &[100, 0, 20, 5], run);
            for cap in [1, 2, 4, 7, 100] {
                let chunks = plan_chunks(&recs, cap, 200, None, 1);
                let mut next = 0;
                for c in &chunks {
                    assert_eq!(c.slot_begin, next);
                    assert!(c.slot_end - c.slot_begin <= cap);
                    assert!(c.slot_end > c.slot_begin);
                    // Its records are exactly those whose runs overlap its slots.
                    let first = &recs[c.first_record as usize];
                    let (fs, fe) = (first.slot + first.run_begin, first.slot + first.run_end);
                    assert!(fs <= c.slot_begin && c.slot_begin < fe);
                    let last = &recs[(c.first_record + c.record_count - 1) as usize];
                    let (ls, le) = (last.slot + last.run_begin, last.slot + last.run_end);
                    assert!(ls < c.slot_end && c.slot_end <= le);
                    assert_eq!((c.vertex_base, c.vertex_end), (0, 200));
                    next = c.slot_end;
                }
                assert_eq!(next, 20);
            }
        }
    }

    #[test]
    fn windows_hold_each_chunks_vertices() {
        // Vertices far apart: polylines 0 and 2 cannot share a window of 64.
        let recs = records(&[30, 30, 30], &[0, 1000, 40], 8);
        let chunks = plan_chunks(&recs, 100, 2000, Some(64), 16);
        let mut next = 0;
        for c in &chunks {
            assert!(c.vertex_end - c.vertex_base <= 64, "{c:?}");
            assert_eq!(c.vertex_base % 16, 0);
            for r in &recs[c.first_record as usize..(c.first_record + c.record_count) as usize] {
                let a = (r.slot + r.run_begin).max(c.slot_begin) - r.slot;
                let b = (r.slot + r.run_end).min(c.slot_end) - r.slot;
                assert!(r.first_vertex + a.saturating_sub(1) >= c.vertex_base);
                assert!(r.first_vertex + (b + 2).min(r.count) <= c.vertex_end);
            }
            next = c.slot_end;
        }
        assert_eq!(next, 90);
    }

    #[test]
    fn runs_stay_within_lavapipes_loop_budget() {
        for fan in 2..=32 {
            let run = run_slots(fan);
            // A slot: the loop itself, the quad, the fan, one search through coincident
            // vertices, one binary search of the corners (32 steps); plus the first
            // search of the run.
            assert!(run as u64 * (fan as u64 + 58) <= 32768, "fan {fan}");
            assert!(run >= 16);
        }
        assert_eq!(run_slots(2), 546);
    }

    #[test]
    fn index_patterns_and_fans() {
        let i = stroke_indices(2, 2);
        assert_eq!(i.len(), 2 * 3 * 4);
        assert_eq!(&i[..12], &[0, 1, 2, 2, 1, 3, 4, 5, 6, 4, 6, 7]);
        assert_eq!(i[12], 8);
        assert_eq!(fan_for(0.5), 2);
        assert_eq!(fan_for(1.0), 3);
        assert!(fan_for(50.0) > 10);
        assert_eq!(fan_for(1e6), 32);
    }

    #[test]
    fn hairline_batches_rebase_and_restart() {
        let lines = [(10, 3, 0), (0, 2, 1), (1 << 25, 2, 2)];
        let (indices, batches) = hairline_batches(&lines);
        assert_eq!(batches.len(), 2);
        assert_eq!(batches[0].base, 0);
        assert_eq!(
            &indices[..batches[0].count as usize],
            &[10, 11, 12, RESTART, 0, 1, RESTART]
        );
        assert_eq!(batches[1].base, 1 << 25);
        assert_eq!(&indices[batches[1].first as usize..], &[0, 1, RESTART]);
    }
}
