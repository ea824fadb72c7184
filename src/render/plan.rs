//! A frame laid out without the device ([`plan_frame`]): layers, stroke records, chunks
//! and rounds, fills, paints. `frame.rs` allocates what the plan names and records it.

pub(super) use super::chunks::{
    Chunk, HairBatch, MAX_INDEX, fan_for, hairline_batches, plan_chunks, run_slots, stroke_indices,
};
use super::framing::Projection;
use super::interface::{
    DrawVertex, STROKE_CURVE_ALL_CORNERS, STROKE_CURVE_CLOSED, STROKE_CURVE_END_TANGENT,
    STROKE_CURVE_START_TANGENT, STROKE_ROUND_CAP, STROKE_ROUND_JOIN, StrokeCurve, slot_triangles,
    slot_vertices,
};
use super::options::{Cap, Join, RenderError, RenderOptions, ResolvedStyle, Rgba};
use super::outline::CurveOutline;
use super::overlay::{MarkerSizes, Overlay, Triangles, hull_triangles, marker_triangles};
use std::collections::HashMap;
use std::ops::Range;

/// Largest stroke chunk (one storage range) in bytes, besides the device's limit.
pub(super) const CHUNK_MAX_BYTES: u64 = 64 << 20;
/// Largest stroke arena; scenes needing more are drawn in rounds.
pub const ARENA_MAX_BYTES: u64 = 256 << 20;
/// Alignment of chunks in the arena.
pub(super) const CHUNK_ALIGN: u64 = 256;

/// Where a stroke or hairline layer's vertices come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Source {
    /// The tessellator's positions.
    Job,
    /// The overlay's polylines.
    Overlay,
}

pub(super) struct StrokeLayer {
    pub(super) source: Source,
    pub(super) records: Range<usize>,
    pub(super) half_width: f32,
    pub(super) fan: u32,
    pub(super) flags: u32,
    pub(super) slots: u64,
}

pub(super) struct HairLayer {
    pub(super) source: Source,
    /// (first vertex, count, paint) per polyline.
    pub(super) lines: Vec<(u32, u32, u32)>,
    /// Index of the first curve (a job layer's lines are consecutive curves).
    pub(super) first_curve: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub(super) enum Draw {
    Fill(Range<u32>),
    Stroke(usize),
    Hair(usize),
}

#[derive(Clone, Debug, PartialEq)]
pub(super) enum Item {
    Fill(Range<u32>),
    Hair(usize),
    Chunk(usize),
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Round {
    pub(super) chunks: Vec<usize>,
    pub(super) items: Vec<Item>,
}

/// Interned paints (linear colours in the paints buffer).
#[derive(Default)]
pub(super) struct Paints {
    pub(super) list: Vec<Rgba>,
    pub(super) index: HashMap<Rgba, u32>,
}

impl Paints {
    fn get(&mut self, c: Rgba) -> u32 {
        *self.index.entry(c).or_insert_with(|| {
            self.list.push(c);
            self.list.len() as u32 - 1
        })
    }
}

/// What the frame's layout needs of the curves' vertices.
pub(super) struct VertexCounts<'a> {
    /// Each curve's first vertex.
    pub(super) first: &'a [u32],
    /// Each curve's vertex count.
    pub(super) count: &'a [u32],
    /// Vertices of the source buffer.
    pub(super) total: u64,
    /// Each curve's outline (corners, end tangents, closure); empty when unknown, and then
    /// every curve is taken as smooth and open.
    pub(super) outlines: &'a [CurveOutline],
}

/// The device limits the layout depends on.
pub(super) struct FrameLimits {
    /// `maxStorageBufferRange`.
    pub(super) max_storage_buffer_range: u64,
    /// `minStorageBufferOffsetAlignment`.
    pub(super) min_storage_buffer_offset_alignment: u64,
    /// Distinct depths of the target's depth format below its cleared value, 1.0 (2²³ for
    /// D32_SFLOAT, 32,767 for D16_UNORM): strokes take them in turn.
    pub(super) depth_levels: u32,
}

/// A frame laid out, before anything is allocated or recorded: the paints, the stroke
/// records and layers, the hairline layers, the fill triangles, the draws in order, the
/// stroke chunks and the rounds they are expanded and drawn in, and the arena they need.
pub(super) struct FramePlan {
    pub(super) paints: Paints,
    pub(super) records: Vec<StrokeCurve>,
    /// The curves' corner parameters (the records' `first_corner`, `corner_count`); never
    /// empty, so that it can always be bound.
    pub(super) corners: Vec<f32>,
    /// Depth per unit of a record's `order`.
    pub(super) depth_step: f32,
    pub(super) strokes: Vec<StrokeLayer>,
    pub(super) hairs: Vec<HairLayer>,
    pub(super) fill: Vec<DrawVertex>,
    pub(super) chunks: Vec<Chunk>,
    pub(super) rounds: Vec<Round>,
    pub(super) arena_size: u64,
}

/// The polylines of one layer, drawn with one width.
pub(super) struct LineLayer {
    pub(super) source: Source,
    /// (first vertex, count, paint) per polyline.
    pub(super) lines: Vec<(u32, u32, u32)>,
    pub(super) width: f64,
    pub(super) flags: u32,
    pub(super) first_curve: usize,
}

/// Lays out a frame: hulls, control polygons, the curves in layers of equal width
/// (stroked or hairline), markers on top; stroke layers cut into chunks that fit a storage
/// range and the arena, and the chunks into rounds.
pub(super) fn plan_frame(
    verts: &VertexCounts<'_>,
    overlay: &Overlay,
    styles: &[ResolvedStyle],
    proj: &Projection,
    options: &RenderOptions,
    limits: &FrameLimits,
) -> Result<FramePlan, RenderError> {
    let mut paints = Paints::default();
    let mut records: Vec<StrokeCurve> = Vec::new();
    let mut corners: Vec<f32> = Vec::new();
    let mut strokes: Vec<StrokeLayer> = Vec::new();
    let mut hairs: Vec<HairLayer> = Vec::new();
    let mut fill: Vec<DrawVertex> = Vec::new();
    let mut draws: Vec<Draw> = Vec::new();
    let stroke = options.stroke as f64;
    let sizes = MarkerSizes::for_stroke(stroke.max(1.0));
    // Each stroked polyline's depth, in painter's order (see StrokeCurve::order).
    let levels = limits.depth_levels.max(1);
    let mut order = 0u64;

    let mut add_fill = |tris: &Triangles, color: Rgba, fill: &mut Vec<DrawVertex>| {
        let paint = paints.get(color);
        for t in tris {
            for p in t {
                fill.push(DrawVertex {
                    ndc: proj.pixels_to_ndc(*p),
                    depth: 0.0,
                    paint,
                });
            }
        }
    };
    // Hulls below everything.
    let first = fill.len() as u32;
    for (points, color) in &overlay.hulls {
        let mut tris = Triangles::new();
        hull_triangles(points, proj, &mut tris);
        add_fill(&tris, *color, &mut fill);
    }
    if fill.len() as u32 > first {
        draws.push(Draw::Fill(first..fill.len() as u32));
    }

    // Control polygons, then curves.
    let control_lines: Vec<(u32, u32, u32)> = overlay
        .lines
        .iter()
        .map(|l| (l.first, l.count, paints.get(l.color)))
        .collect();
    let flags = match options.join {
        Join::Round => STROKE_ROUND_JOIN,
        Join::Miter => 0,
    } | match options.cap {
        Cap::Round => STROKE_ROUND_CAP,
        Cap::Butt => 0,
    };
    let control_width = if stroke == 0.0 {
        0.0
    } else {
        (stroke * 0.5).clamp(1.0, 2.0)
    };
    let mut layers = vec![LineLayer {
        source: Source::Overlay,
        lines: control_lines,
        width: control_width,
        flags: STROKE_ROUND_JOIN | STROKE_ROUND_CAP,
        first_curve: 0,
    }];
    // The curves in input order, one layer per run of equal widths.
    for (i, style) in styles.iter().enumerate() {
        let line = (verts.first[i], verts.count[i], paints.get(style.color));
        let width = style.width as f64;
        match layers.last_mut() {
            Some(l) if l.source == Source::Job && l.width == width => l.lines.push(line),
            _ => layers.push(LineLayer {
                source: Source::Job,
                lines: vec![line],
                width,
                flags,
                first_curve: i,
            }),
        }
    }
    for LineLayer {
        source,
        lines,
        width,
        flags,
        first_curve,
    } in layers
    {
        if lines.is_empty() {
            continue;
        }
        if width == 0.0 {
            draws.push(Draw::Hair(hairs.len()));
            hairs.push(HairLayer {
                source,
                lines,
                first_curve,
            });
            continue;
        }
        let start = records.len();
        let half = width * 0.5;
        let fan = fan_for(half);
        let run = run_slots(fan);
        let mut slot = 0u64;
        for (j, (first, count, paint)) in lines.into_iter().enumerate() {
            if slot + count as u64 > u32::MAX as u64 {
                return Err(RenderError::Input(format!(
                    "more than {} stroked vertices in one layer",
                    u32::MAX
                )));
            }
            let mut curve = StrokeCurve {
                first_vertex: first,
                count,
                slot: slot as u32,
                paint,
                order: (order % levels as u64) as u32,
                first_corner: corners.len() as u32,
                ..Default::default()
            };
            order += 1;
            match source {
                Source::Overlay => curve.flags = STROKE_CURVE_ALL_CORNERS,
                Source::Job => {
                    if let Some(o) = verts.outlines.get(first_curve + j) {
                        curve_outline_into(o, &mut curve, &mut corners);
                    }
                }
            }
            for run_begin in (0..count).step_by(run as usize) {
                records.push(StrokeCurve {
                    run_begin,
                    run_end: (run_begin + run).min(count),
                    ..curve
                });
            }
            slot += count as u64;
        }
        draws.push(Draw::Stroke(strokes.len()));
        strokes.push(StrokeLayer {
            source,
            records: start..records.len(),
            half_width: half as f32,
            fan,
            flags,
            slots: slot,
        });
    }

    // Markers on top.
    let first = fill.len() as u32;
    let mut by_color: Vec<(Rgba, Triangles)> = Vec::new();
    for m in &overlay.markers {
        let mut tris = Triangles::new();
        marker_triangles(m, proj, &sizes, &mut tris);
        by_color.push((m.color, tris));
    }
    for (color, tris) in &by_color {
        let paint = paints.get(*color);
        for t in tris {
            for p in t {
                fill.push(DrawVertex {
                    ndc: proj.pixels_to_ndc(*p),
                    depth: 0.0,
                    paint,
                });
            }
        }
    }
    if fill.len() as u32 > first {
        draws.push(Draw::Fill(first..fill.len() as u32));
    }

    // Chunks and rounds.
    let storage_limit = limits.max_storage_buffer_range;
    let arena_max = options.arena_bytes.max(4096).next_multiple_of(CHUNK_ALIGN);
    let chunk_limit = storage_limit.min(CHUNK_MAX_BYTES).min(arena_max);
    let align_vertices = (limits.min_storage_buffer_offset_alignment.max(16) / 16) as u32;
    let source_vertices = |s: Source| match s {
        Source::Job => verts.total,
        Source::Overlay => overlay.points.len() as u64,
    };
    let mut chunks: Vec<Chunk> = Vec::new();
    let mut layer_chunks: Vec<Range<usize>> = Vec::new();
    for (l, layer) in strokes.iter().enumerate() {
        let per_slot = slot_vertices(layer.fan) as u64 * size_of::<DrawVertex>() as u64;
        let cap = (chunk_limit / per_slot)
            .min(MAX_INDEX / slot_vertices(layer.fan) as u64)
            .max(1) as u32;
        let total = source_vertices(layer.source);
        let window = if total * 16 <= storage_limit {
            None
        } else {
            Some((storage_limit / 16) as u32)
        };
        let start = chunks.len();
        for c in plan_chunks(
            &records[layer.records.clone()],
            cap,
            total as u32,
            window,
            align_vertices,
        ) {
            chunks.push(Chunk {
                layer: l,
                first_record: c.first_record + layer.records.start as u32,
                bytes: (c.slot_end - c.slot_begin) as u64 * per_slot,
                ..c
            });
        }
        layer_chunks.push(start..chunks.len());
    }
    let needed: u64 = chunks
        .iter()
        .map(|c| c.bytes.next_multiple_of(CHUNK_ALIGN))
        .sum();
    let arena_size = needed.min(arena_max);
    let mut rounds = vec![Round::default()];
    let mut used = 0u64;
    for d in &draws {
        match d {
            Draw::Fill(r) => rounds.last_mut().unwrap().items.push(Item::Fill(r.clone())),
            Draw::Hair(h) => rounds.last_mut().unwrap().items.push(Item::Hair(*h)),
            Draw::Stroke(l) => {
                for id in layer_chunks[*l].clone() {
                    let bytes = chunks[id].bytes.next_multiple_of(CHUNK_ALIGN);
                    if used + bytes > arena_size && !rounds.last().unwrap().chunks.is_empty() {
                        rounds.push(Round::default());
                        used = 0;
                    }
                    chunks[id].offset = used;
                    used += bytes;
                    let round = rounds.last_mut().unwrap();
                    round.chunks.push(id);
                    round.items.push(Item::Chunk(id));
                }
            }
        }
    }

    if corners.is_empty() {
        corners.push(0.0);
    }
    Ok(FramePlan {
        paints,
        records,
        corners,
        depth_step: 1.0 / levels as f32,
        strokes,
        hairs,
        fill,
        chunks,
        rounds,
        arena_size,
    })
}

/// Writes what `outline` tells the stroke into `curve` and its corners after `corners`.
fn curve_outline_into(outline: &CurveOutline, curve: &mut StrokeCurve, corners: &mut Vec<f32>) {
    let direction = |d: glam::DVec3| [d.x as f32, d.y as f32, d.z as f32, 0.0];
    if let Some(d) = outline.start_tangent {
        curve.flags |= STROKE_CURVE_START_TANGENT;
        curve.start_tangent = direction(d);
    }
    if let Some(d) = outline.end_tangent {
        curve.flags |= STROKE_CURVE_END_TANGENT;
        curve.end_tangent = direction(d);
    }
    if outline.closed {
        curve.flags |= STROKE_CURVE_CLOSED;
    }
    curve.first_corner = corners.len() as u32;
    corners.extend(outline.corners.iter().map(|&t| t as f32));
    curve.corner_count = outline.corners.len() as u32;
    // Sampled parameters are f32 sums and products of the domain's ends: within a few of
    // their ulps of the exact ones, far below this (16 ulps at the larger end).
    let (a, b) = outline.domain;
    curve.corner_eps = (CORNER_EPS * a.abs().max(b.abs())) as f32;
}

/// A vertex is at a corner whose parameter is within this share of the larger end of the
/// curve's domain ([`StrokeCurve::corner_eps`]).
const CORNER_EPS: f64 = 1.0 / (1 << 20) as f64;

/// Which layers draw blended: those with a translucent paint. Opaque paints draw without
/// blending (blending a multisampled target costs lavapipe three times as much).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(super) struct Blending {
    /// Per stroke layer.
    pub(super) strokes: Vec<bool>,
    /// Per hairline layer.
    pub(super) hairs: Vec<bool>,
}

impl FramePlan {
    fn translucent(&self, paint: u32) -> bool {
        self.paints.list[paint as usize].0[3] < 255
    }

    /// Which stroke and hairline layers draw blended.
    pub(super) fn blending(&self) -> Blending {
        Blending {
            strokes: self
                .strokes
                .iter()
                .map(|l| {
                    self.records[l.records.clone()]
                        .iter()
                        .any(|r| self.translucent(r.paint))
                })
                .collect(),
            hairs: self
                .hairs
                .iter()
                .map(|l| l.lines.iter().any(|&(_, _, p)| self.translucent(p)))
                .collect(),
        }
    }

    /// Whether the fill triangles `range` draw blended.
    pub(super) fn fill_blends(&self, range: &Range<u32>) -> bool {
        self.fill[range.start as usize..range.end as usize]
            .iter()
            .any(|v| self.translucent(v.paint))
    }

    /// Triangles and line segments the frame's draws submit.
    pub(super) fn primitives(&self) -> u64 {
        let items = self.rounds.iter().flat_map(|r| &r.items);
        items
            .map(|item| match item {
                Item::Fill(range) => (range.end - range.start) as u64 / 3,
                Item::Chunk(id) => {
                    let c = &self.chunks[*id];
                    let fan = self.strokes[c.layer].fan;
                    (c.slot_end - c.slot_begin) as u64 * slot_triangles(fan) as u64
                }
                Item::Hair(h) => self.hairs[*h]
                    .lines
                    .iter()
                    .map(|l| l.1.saturating_sub(1) as u64)
                    .sum(),
            })
            .sum()
    }

    /// Timestamps the frame writes: before and after the tessellation, after each round's
    /// expansion and render pass, and after the resolve.
    pub(super) fn query_count(&self) -> u32 {
        3 + 2 * self.rounds.len() as u32
    }

    /// The largest slot count of any chunk of each stroke fan (the static index pattern
    /// of that fan must cover it).
    pub(super) fn slots_per_fan(&self) -> Vec<(u32, u32)> {
        let mut most: Vec<(u32, u32)> = Vec::new();
        for c in &self.chunks {
            let fan = self.strokes[c.layer].fan;
            let slots = c.slot_end - c.slot_begin;
            match most.iter_mut().find(|(f, _)| *f == fan) {
                Some((_, m)) => *m = (*m).max(slots),
                None => most.push((fan, slots)),
            }
        }
        most
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn style(width: f32, color: Rgba) -> ResolvedStyle {
        ResolvedStyle {
            color,
            control_color: color,
            point_color: color,
            show_control: false,
            show_hull: false,
            width,
        }
    }

    /// Every stroked polyline gets its own order, in painter's order and repeating after
    /// the depth levels, the same on each of its records; curves carry their outlines'
    /// tangents, closure and corners, and the overlay's polygons are corners throughout.
    #[test]
    fn strokes_carry_their_order_and_their_curves_outlines() {
        use crate::render::options::ViewRect;
        use glam::DVec3;
        let n = 5u32;
        let first: Vec<u32> = (0..n).map(|i| i * 3000).collect();
        let count = vec![3000u32; n as usize];
        let grey = Rgba([0, 0, 0, 128]);
        let styles: Vec<ResolvedStyle> = (0..n).map(|_| style(4.0, grey)).collect();
        let mut outlines = vec![CurveOutline::default(); n as usize];
        outlines[1] = CurveOutline {
            start_tangent: Some(DVec3::X),
            end_tangent: Some(DVec3::Y),
            closed: true,
            corners: vec![0.25, 0.5],
            domain: (0.0, 1.0),
        };
        outlines[3].corners = vec![0.75];
        let verts = VertexCounts {
            first: &first,
            count: &count,
            total: (n * 3000) as u64,
            outlines: &outlines,
        };
        let view = ViewRect {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 1.0,
            ymax: 1.0,
        };
        let proj = Projection::view(&view, 64, 64);
        let overlay = Overlay {
            points: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            lines: vec![crate::render::overlay::OverlayLine {
                first: 0,
                count: 3,
                color: grey,
            }],
            ..Default::default()
        };
        let limits = FrameLimits {
            max_storage_buffer_range: 1 << 27,
            min_storage_buffer_offset_alignment: 64,
            depth_levels: 4,
        };
        let options = RenderOptions {
            show_control: true,
            ..RenderOptions::default()
        };
        let plan = plan_frame(&verts, &overlay, &styles, &proj, &options, &limits).unwrap();
        assert_eq!(plan.depth_step, 0.25);
        // The control polygon first (order 0), then the curves 1, 2, 3, 0, 1.
        let orders: Vec<(u32, u32)> = plan
            .records
            .iter()
            .map(|r| (r.first_vertex, r.order))
            .collect();
        let mut by_line: Vec<(u32, u32)> = orders.clone();
        by_line.dedup();
        assert_eq!(
            by_line,
            [(0, 0), (0, 1), (3000, 2), (6000, 3), (9000, 0), (12000, 1)]
        );
        assert!(
            plan.records.len() > by_line.len(),
            "curves of several records"
        );
        assert_eq!(plan.records[0].flags, STROKE_CURVE_ALL_CORNERS);
        for r in &plan.records[1..] {
            let corners = &plan.corners[r.first_corner as usize..][..r.corner_count as usize];
            match r.first_vertex {
                3000 => {
                    assert_eq!(
                        r.flags,
                        STROKE_CURVE_START_TANGENT | STROKE_CURVE_END_TANGENT | STROKE_CURVE_CLOSED
                    );
                    assert_eq!(r.start_tangent, [1.0, 0.0, 0.0, 0.0]);
                    assert_eq!(r.end_tangent, [0.0, 1.0, 0.0, 0.0]);
                    assert_eq!(corners, [0.25, 0.5]);
                    assert_eq!(r.corner_eps, 1.0 / (1 << 20) as f32);
                }
                9000 => assert_eq!((r.flags, corners), (0, &[0.75][..])),
                _ => assert_eq!((r.flags, r.corner_count), (0, 0)),
            }
        }
    }

    /// Curves of equal widths share a layer, a width change starts one, width 0 draws a
    /// hairline layer; every stroke chunk is in exactly one round, in draw order, within
    /// the arena; the paints are interned.
    #[test]
    fn frames_are_laid_out_in_layers_chunks_and_rounds() {
        use crate::render::options::ViewRect;
        let red = Rgba::rgb(255, 0, 0);
        let blue = Rgba::rgb(0, 0, 255);
        let n = 6;
        let first: Vec<u32> = (0..n).map(|i| i * 1000).collect();
        let count = vec![1000u32; n as usize];
        let styles = [
            style(2.0, red),
            style(2.0, blue),
            style(0.0, red),
            style(0.0, red),
            style(5.0, blue),
            style(2.0, red),
        ];
        let view = ViewRect {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 1.0,
            ymax: 1.0,
        };
        let proj = Projection::view(&view, 64, 64);
        let verts = VertexCounts {
            first: &first,
            count: &count,
            total: (n * 1000) as u64,
            outlines: &[],
        };
        let limits = FrameLimits {
            max_storage_buffer_range: 1 << 27,
            min_storage_buffer_offset_alignment: 64,
            depth_levels: 1 << 23,
        };
        for arena in [ARENA_MAX_BYTES, 4096] {
            let options = RenderOptions {
                arena_bytes: arena,
                ..RenderOptions::default()
            };
            let plan = plan_frame(
                &verts,
                &Overlay::default(),
                &styles,
                &proj,
                &options,
                &limits,
            )
            .unwrap();
            // Widths 2, 2 | 0, 0 | 5 | 2: three stroke layers and one hairline layer.
            let widths: Vec<f32> = plan.strokes.iter().map(|l| 2.0 * l.half_width).collect();
            assert_eq!(widths, [2.0, 5.0, 2.0]);
            assert_eq!(plan.hairs.len(), 1);
            assert_eq!(plan.hairs[0].lines.len(), 2);
            assert_eq!(plan.hairs[0].first_curve, 2);
            assert_eq!(plan.paints.list, [red, blue]);
            let mut seen = vec![0; plan.chunks.len()];
            let mut layers_in_order = Vec::new();
            for round in &plan.rounds {
                let mut used = 0;
                for &c in &round.chunks {
                    seen[c] += 1;
                    let chunk = &plan.chunks[c];
                    assert!(chunk.offset >= used, "chunks of a round do not overlap");
                    used = chunk.offset + chunk.bytes;
                    layers_in_order.push(chunk.layer);
                }
                assert!(used <= plan.arena_size, "a round fits the arena");
            }
            assert!(seen.iter().all(|&k| k == 1), "every chunk in one round");
            assert!(
                layers_in_order.windows(2).all(|w| w[0] <= w[1]),
                "draw order"
            );
            if arena == 4096 {
                assert!(plan.rounds.len() > 1, "a small arena takes several rounds");
            }
            assert_eq!(plan.query_count(), 3 + 2 * plan.rounds.len() as u32);
            // Every chunk's triangles and every hairline's segments, counted once.
            let triangles: u64 = plan
                .chunks
                .iter()
                .map(|c| {
                    let fan = plan.strokes[c.layer].fan;
                    (c.slot_end - c.slot_begin) as u64 * slot_triangles(fan) as u64
                })
                .sum();
            assert_eq!(plan.primitives(), triangles + 2 * 999);
            let fans = plan.slots_per_fan();
            for c in &plan.chunks {
                let fan = plan.strokes[c.layer].fan;
                let (_, most) = fans.iter().find(|(f, _)| *f == fan).unwrap();
                assert!(c.slot_end - c.slot_begin <= *most);
            }
            assert_eq!(
                plan.blending(),
                Blending {
                    strokes: vec![false; 3],
                    hairs: vec![false],
                },
                "opaque paints draw without blending"
            );
        }
        // A translucent paint makes its layer (only) blend.
        let mut translucent = styles;
        translucent[4].color = Rgba([0, 0, 255, 128]);
        translucent[3].color = Rgba([255, 0, 0, 200]);
        let plan = plan_frame(
            &verts,
            &Overlay::default(),
            &translucent,
            &proj,
            &RenderOptions::default(),
            &limits,
        )
        .unwrap();
        assert_eq!(
            plan.blending(),
            Blending {
                strokes: vec![false, true, false],
                hairs: vec![true],
            }
        );
    }
}
