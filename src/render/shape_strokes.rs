//! The strokes of shapes expanded on the device, planned on the host once the adaptive
//! tessellation has said how many vertices each segment got.
//!
//! A stroke layer ([`crate::packing::fill::LayerStroke`]) keeps its path's subpaths, one
//! curve per segment in device pixels; the tessellator writes a subpath's vertices as one
//! run. Each run becomes one polyline of `shaders/stroke_expand.comp` — the kernel the
//! curve renderer strokes with — expanded in the layer's expansion coordinates (its user
//! units, scaled uniformly: SVG strokes in user space, so a non-uniform transform
//! scales the stroke as it scales the path) and mapped to pixels by the draw's vertex
//! shader (`shaders/render_shape_stroke.vert`):
//! - the dispatch reads the tessellator's positions through `world_to_clip`, pixels to
//!   expansion coordinates (less 1, with a 2 × 2 viewport, so that the kernel's "pixels"
//!   are expansion coordinates and its output is those less 1);
//! - the joins the stroke asks for go at the segment joints, which the records name by
//!   local vertex ([`STROKE_CURVE_CORNER_VERTICES`]: the last vertex of each segment but
//!   the last, whose next vertex is the next segment's first, the same point), each with
//!   the exact tangents its segments arrive and leave with, so that a mitre points where
//!   the curves do, not where their last and first chords do; the rest of a curve is
//!   smooth, and its stroke the union of discs along it (round joins);
//! - caps are square to the subpath's end tangents, a closed subpath is joined at its
//!   start by its tangents there (its closing line is its last curve);
//! - bevel joins are miter joins of limit 1.
//!
//! Each layer's slots start at an output vertex that is a multiple of its slot size, so
//! one binding of the whole output serves every dispatch (`slot_begin` 0). The triangles
//! are drawn indexed by the static slot pattern (`render::chunks::stroke_indices`) in
//! batches of [`DRAW_SLOTS`] slots into the stencil, as one nonzero fill: each sample
//! that any triangle of the stroke covers is painted once by the layer's cover.
//!
//! ```
//! use curvetess::packing::fill::plan_fills;
//! use curvetess::path::{Path, Segment, Shape, Stroke, Subpath, Transform};
//! use curvetess::render::shape_strokes::plan_shape_strokes;
//! let corner = Subpath {
//!     start: [0.0, 0.0],
//!     segments: vec![Segment::Line { to: [10.0, 0.0] }, Segment::Line { to: [10.0, 10.0] }],
//!     closed: false,
//! };
//! let shape = Shape {
//!     stroke: Some(Stroke { width: 2.0, ..Default::default() }),
//!     ..Shape::filled(Path { subpaths: vec![corner] }, Default::default())
//! };
//! let shape = Shape { fill: None, ..shape };
//! let plan = plan_fills(&[shape], &Transform::IDENTITY).unwrap();
//! // The tessellator gave each line its two ends: vertices 0..4.
//! let strokes = plan_shape_strokes(&plan, &[0, 2], &[2, 2], 32, 32);
//! assert_eq!(strokes.records[0].count, 4);
//! // The joint, the first line's last vertex, arrived at along x and left along y.
//! assert_eq!(strokes.corners, vec![1.0, 1.0, 0.0, 0.0, 1.0]);
//! ```

use super::chunks::{fan_for, run_slots, stroke_indices};
use super::interface::{
    STROKE_CURVE_CLOSED, STROKE_CURVE_CORNER_VERTICES, STROKE_CURVE_END_TANGENT,
    STROKE_CURVE_START_TANGENT, STROKE_ROUND_CAP, STROKE_ROUND_JOIN, STROKE_SQUARE_CAP,
    ShapeStrokeParams, StrokeCurve, StrokeParams, slot_triangles, slot_vertices,
};
use crate::packing::fill::{FillPlan, LayerStroke};
use crate::path::{LineCap, LineJoin, Transform};
use glam::DVec2;
use std::ops::Range;

/// Slots per indexed draw: the index pattern holds this many slots of each fan drawn.
pub const DRAW_SLOTS: u32 = 1024;

/// Corners by vertex are exact integers in f32: a vertex within a quarter is the one.
const CORNER_EPS: f32 = 0.25;

/// One indexed draw of stroke triangles: `index_count` indices of the pattern from
/// `first_index`, added to `vertex_offset`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StrokeDrawBatch {
    /// The pattern's first index in the index buffer.
    pub first_index: u32,
    /// Indices drawn.
    pub index_count: u32,
    /// The output vertex of the batch's first slot.
    pub vertex_offset: u32,
}

/// One stroke layer's expansion and draws.
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeLayerPlan {
    /// Its layer in [`FillPlan::layers`].
    pub layer: usize,
    /// Its style (map, width, joins, caps, fan; the styles buffer holds these), and the
    /// range of its records and slots: the push constants of a dispatch of this layer
    /// alone.
    pub params: StrokeParams,
    /// The push constants of its draws into the stencil.
    pub draw: ShapeStrokeParams,
    /// Its draws, in [`ShapeStrokePlan::draws`].
    pub draws: Range<usize>,
}

/// The expansion and draws of every stroke layer of a fill plan that has vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShapeStrokePlan {
    /// The push constants of the one dispatch that expands every layer
    /// (`stroke_expand_shapes_f32`: one invocation per record, each with the style of its
    /// layer, [`StrokeLayerPlan::params`] at its `order`).
    pub dispatch: StrokeParams,
    /// The records of every layer, layer after layer; a record's `order` is its layer's
    /// index in [`ShapeStrokePlan::layers`].
    pub records: Vec<StrokeCurve>,
    /// The corners of every record's polyline: its joints' local vertex indices, then
    /// per joint its arriving and leaving tangent directions (x, y each; 0 where unknown).
    pub corners: Vec<f32>,
    /// The layers, in the plan's order.
    pub layers: Vec<StrokeLayerPlan>,
    /// Every draw.
    pub draws: Vec<StrokeDrawBatch>,
    /// The index patterns of the fans drawn, one after another.
    pub indices: Vec<u32>,
    /// Output vertices ([`super::interface::DrawVertex`]) of all layers.
    pub vertices: u64,
}

/// The expansion of `plan`'s device strokes at `width` × `height` pixels, from the first
/// vertex and vertex count of each of its curves as the tessellator reports them.
pub fn plan_shape_strokes(
    plan: &FillPlan,
    curve_first: &[u32],
    curve_count: &[u32],
    width: u32,
    height: u32,
) -> ShapeStrokePlan {
    let source_vertices = curve_first
        .iter()
        .zip(curve_count)
        .map(|(f, c)| f + c)
        .max()
        .unwrap_or(0);
    let mut out = ShapeStrokePlan::default();
    // Where each fan's pattern starts in `indices`.
    let mut patterns: Vec<(u32, u32)> = Vec::new();
    for (index, layer) in plan.layers.iter().enumerate() {
        let Some(how) = &layer.stroke else {
            continue;
        };
        let mut fan = fan_for(how.half_width_px);
        if how.cap == LineCap::Square {
            // The half square takes three triangles.
            fan = fan.max(3);
        }
        let per_slot = slot_vertices(fan) as u64;
        let first_slot = out.vertices.div_ceil(per_slot) as u32;
        let first_record = out.records.len();
        let run = run_slots(fan);
        let mut slots = 0u32;
        for subpath in &plan.subpaths[layer.subpaths.clone()] {
            let curves = subpath.curves.clone();
            let first = curve_first[curves.start];
            let last = curves.end - 1;
            let count = curve_first[last] + curve_count[last] - first;
            if count == 0 {
                continue;
            }
            let first_corner = out.corners.len() as u32;
            // The joints: each curve's last vertex but the subpath's last curve's.
            let joints: Vec<usize> = curves
                .clone()
                .take(curves.len() - 1)
                .filter(|&c| curve_count[c] > 0)
                .collect();
            out.corners.extend(
                joints
                    .iter()
                    .map(|&c| (curve_first[c] + curve_count[c] - 1 - first) as f32),
            );
            // Then their tangents, arriving and leaving: the nearest segments' that have
            // one (a segment that is a point has none).
            let tangents: Vec<(Option<DVec2>, Option<DVec2>)> = curves
                .clone()
                .map(|c| curve_tangents(&plan.curves[c]))
                .collect();
            let local = |c: usize| c - curves.start;
            for &c in &joints {
                let arriving = tangents[..=local(c)].iter().rev().find_map(|t| t.1);
                let leaving = tangents[local(c) + 1..].iter().find_map(|t| t.0);
                for t in [arriving, leaving] {
                    let t = t.unwrap_or(DVec2::ZERO);
                    out.corners.extend([t.x as f32, t.y as f32]);
                }
            }
            let start = tangents.iter().find_map(|t| t.0);
            let end = tangents.iter().rev().find_map(|t| t.1);
            let mut flags = STROKE_CURVE_CORNER_VERTICES;
            let mut record = StrokeCurve {
                first_vertex: first,
                count,
                slot: first_slot + slots,
                order: out.layers.len() as u32,
                first_corner,
                corner_count: joints.len() as u32,
                corner_eps: CORNER_EPS,
                ..Default::default()
            };
            if let Some(t) = start {
                flags |= STROKE_CURVE_START_TANGENT;
                record.start_tangent = [t.x as f32, t.y as f32, 0.0, 0.0];
            }
            if let Some(t) = end {
                flags |= STROKE_CURVE_END_TANGENT;
                record.end_tangent = [t.x as f32, t.y as f32, 0.0, 0.0];
            }
            if subpath.closed && start.is_some() && end.is_some() {
                flags |= STROKE_CURVE_CLOSED;
            }
            record.flags = flags;
            for run_begin in (0..count).step_by(run as usize) {
                out.records.push(StrokeCurve {
                    run_begin,
                    run_end: (run_begin + run).min(count),
                    ..record
                });
            }
            slots += count;
        }
        if slots == 0 {
            continue;
        }
        let pattern = match patterns.iter().find(|(f, _)| *f == fan) {
            Some(&(_, at)) => at,
            None => {
                let at = out.indices.len() as u32;
                out.indices.extend(stroke_indices(fan, DRAW_SLOTS));
                patterns.push((fan, at));
                at
            }
        };
        let first_draw = out.draws.len();
        for batch in (0..slots).step_by(DRAW_SLOTS as usize) {
            let n = (slots - batch).min(DRAW_SLOTS);
            out.draws.push(StrokeDrawBatch {
                first_index: pattern,
                index_count: n * 3 * slot_triangles(fan),
                vertex_offset: ((first_slot + batch) as u64 * per_slot) as u32,
            });
        }
        out.layers.push(StrokeLayerPlan {
            layer: index,
            params: dispatch_params(
                how,
                fan,
                first_record as u32..out.records.len() as u32,
                first_slot + slots,
                source_vertices,
            ),
            draw: draw_params(how, width, height),
            draws: first_draw..out.draws.len(),
        });
        out.vertices = (first_slot + slots) as u64 * per_slot;
    }
    out.dispatch = StrokeParams {
        first_curve: 0,
        curve_count: out.records.len() as u32,
        slot_begin: 0,
        // Each record's slots lie in its layer's part of the output.
        slot_end: u32::MAX,
        vertex_base: 0,
        vertex_end: source_vertices,
        ..Default::default()
    };
    out
}

impl ShapeStrokePlan {
    /// The styles buffer of the dispatch: each layer's [`StrokeLayerPlan::params`].
    pub fn styles(&self) -> Vec<StrokeParams> {
        self.layers.iter().map(|l| l.params).collect()
    }

    /// The slots of `layer` (one of [`ShapeStrokePlan::layers`]) and the output vertices
    /// of each: its triangles are vertices `slots.start * per ..  slots.end * per`, and
    /// the padding before it holds nothing.
    pub fn layer_slots(&self, layer: &StrokeLayerPlan) -> (Range<usize>, usize) {
        let per = slot_vertices(layer.params.fan) as usize;
        let first = self.records[layer.params.first_curve as usize].slot as usize;
        (first..layer.params.slot_end as usize, per)
    }
}

/// Two points closer than this share of a segment's extent are one.
const SAME_POINT: f64 = 1e-9;

/// The unit tangent directions in which a segment (a Bézier or rational Bézier curve in
/// pixels) leaves its start and arrives at its end: towards its first control point apart
/// from its start, from its last apart from its end (positive weights keep that true of
/// rational ones); `None` for a segment that is a point.
fn curve_tangents(curve: &crate::Curve) -> (Option<DVec2>, Option<DVec2>) {
    let mut buffer = [glam::DVec4::ZERO; 4];
    let points: Vec<DVec2> = match curve.single_bezier_piece(&mut buffer) {
        Some(piece) => piece
            .iter()
            .map(|q| q.truncate().truncate() / q.w)
            .collect(),
        None => curve
            .control_points()
            .iter()
            .map(|p| p.truncate())
            .collect(),
    };
    let (Some(&p0), Some(&p1)) = (points.first(), points.last()) else {
        return (None, None);
    };
    let extent = points.iter().fold(0.0f64, |m, p| m.max((*p - p0).length()));
    let same = SAME_POINT * extent;
    let leaving = points
        .iter()
        .map(|&q| q - p0)
        .find(|d| d.length() > same)
        .map(DVec2::normalize);
    let arriving = points
        .iter()
        .rev()
        .map(|&q| p1 - q)
        .find(|d| d.length() > same)
        .map(DVec2::normalize);
    (leaving, arriving)
}

/// The dispatch of a layer's `records`, its slots ending at `slot_end`, reading the
/// first `source_vertices` of the positions.
fn dispatch_params(
    how: &LayerStroke,
    fan: u32,
    records: Range<u32>,
    slot_end: u32,
    source_vertices: u32,
) -> StrokeParams {
    // Pixels to expansion coordinates, less 1: with a viewport of 2 × 2 the kernel's
    // pixels are then the expansion coordinates.
    let [a, b, c, d, e, f] = how.to_expansion.0;
    let world_to_clip = [
        [a as f32, b as f32, 0.0, 0.0],
        [c as f32, d as f32, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [(e - 1.0) as f32, (f - 1.0) as f32, 0.0, 1.0],
    ];
    let mut flags = 0;
    if how.join == LineJoin::Round {
        flags |= STROKE_ROUND_JOIN;
    }
    match how.cap {
        LineCap::Round => flags |= STROKE_ROUND_CAP,
        LineCap::Square => flags |= STROKE_SQUARE_CAP,
        LineCap::Butt => {}
    }
    StrokeParams {
        world_to_clip,
        viewport: [2.0, 2.0],
        half_width: how.half_width as f32,
        // A bevel is a miter that is always too long.
        miter_limit: match how.join {
            LineJoin::Miter => how.miter_limit.max(1.0) as f32,
            LineJoin::Round | LineJoin::Bevel => 1.0,
        },
        flags,
        fan,
        first_curve: records.start,
        curve_count: records.end - records.start,
        slot_begin: 0,
        slot_end,
        vertex_base: 0,
        vertex_end: source_vertices,
        near_w: 0.0,
        depth_step: 0.0,
        reserved: [0; 2],
    }
}

/// The map of the kernel's output (expansion coordinates less 1) to clip space at
/// `width` × `height` pixels.
fn draw_params(how: &LayerStroke, width: u32, height: u32) -> ShapeStrokeParams {
    // Output q = u - 1: pixels = from_expansion(q + 1); clip = pixels · 2 / size - 1.
    let shift = Transform([1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let to_clip = Transform::scale_translate(2.0 / width as f64, 2.0 / height as f64, -1.0, -1.0);
    let [a, b, c, d, e, f] = to_clip.then_after(&how.from_expansion.then_after(&shift)).0;
    ShapeStrokeParams {
        linear: [a as f32, b as f32, c as f32, d as f32],
        offset: [e as f32, f as f32, 0.0, 0.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packing::fill::plan_fills;
    use crate::path::{Path, Segment, Shape, Stroke, Subpath};
    use crate::render::interface::DrawVertex;

    fn stroked(subpaths: Vec<Subpath>, stroke: Stroke, transform: Transform) -> Shape {
        Shape {
            fill: None,
            stroke: Some(stroke),
            transform,
            ..Shape::filled(Path { subpaths }, Default::default())
        }
    }

    fn square(closed: bool) -> Subpath {
        Subpath {
            start: [1.0, 1.0],
            segments: [[5.0, 1.0], [5.0, 5.0], [1.0, 5.0], [1.0, 1.0]]
                .map(|to| Segment::Line { to })
                .to_vec(),
            closed,
        }
    }

    #[test]
    fn layers_start_on_their_slot_size_and_runs_cover_each_polyline() {
        let wide = Stroke {
            width: 8.0,
            cap: LineCap::Round,
            join: LineJoin::Round,
            ..Default::default()
        };
        let thin = Stroke {
            width: 1.0,
            cap: LineCap::Square,
            join: LineJoin::Bevel,
            ..Default::default()
        };
        let shapes = [
            stroked(vec![square(true), square(false)], wide, Transform::IDENTITY),
            stroked(
                vec![square(false)],
                thin,
                Transform::scale_translate(3.0, 1.0, 0.0, 0.0),
            ),
        ];
        let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
        // Four lines per subpath, the closed square's end already at its start.
        assert_eq!(plan.curves.len(), 12);
        // Each line's two ends, and one subpath of 2,000 vertices (its last line's).
        let mut counts = vec![2u32; 12];
        counts[11] = 1994;
        let firsts: Vec<u32> = counts
            .iter()
            .scan(0, |at, c| {
                let first = *at;
                *at += c;
                Some(first)
            })
            .collect();
        let strokes = plan_shape_strokes(&plan, &firsts, &counts, 64, 64);
        assert_eq!(strokes.layers.len(), 2);
        for layer in &strokes.layers {
            let per = slot_vertices(layer.params.fan);
            let records = &strokes.records[layer.params.first_curve as usize..]
                [..layer.params.curve_count as usize];
            let first = records[0].slot * per;
            assert_eq!(strokes.draws[layer.draws.start].vertex_offset, first);
            // Runs tile each polyline, within the loop budget of one invocation.
            let mut at = 0;
            for r in records {
                if r.run_begin == 0 {
                    at = 0;
                }
                assert_eq!(r.run_begin, at);
                assert!(r.run_end - r.run_begin <= run_slots(layer.params.fan));
                at = r.run_end;
            }
            // The draws cover exactly the layer's slots.
            let drawn: u32 = strokes.draws[layer.draws.clone()]
                .iter()
                .map(|d| d.index_count / (3 * slot_triangles(layer.params.fan)))
                .sum();
            assert_eq!(drawn, layer.params.slot_end - records[0].slot);
        }
        let (wide, thin) = (&strokes.layers[0], &strokes.layers[1]);
        assert_eq!(wide.params.flags, STROKE_ROUND_JOIN | STROKE_ROUND_CAP);
        assert_eq!(thin.params.flags, STROKE_SQUARE_CAP);
        assert_eq!(
            thin.params.miter_limit, 1.0,
            "a bevel is a miter of limit 1"
        );
        assert!(thin.params.fan >= 3, "a square cap's fan");
        // The closed square is joined at its seam, the open one is not.
        assert_ne!(strokes.records[0].flags & STROKE_CURVE_CLOSED, 0);
        let open = strokes
            .records
            .iter()
            .find(|r| r.first_vertex == 8)
            .unwrap();
        assert_eq!(open.flags & STROKE_CURVE_CLOSED, 0);
        // Joints at each line's last vertex but the subpath's last.
        let c = &strokes.corners[open.first_corner as usize..][..open.corner_count as usize];
        assert_eq!(c, [1.0, 3.0, 5.0]);
        // The last layer's 2,000 + 8 vertices in three runs at most 1024 slots each, and
        // its outputs end where the plan says.
        assert_eq!(
            strokes.vertices,
            thin.params.slot_end as u64 * slot_vertices(thin.params.fan) as u64
        );
        assert!(strokes.layers[1].draws.len() >= 2);
    }

    #[test]
    fn the_draw_maps_the_kernels_output_back_to_pixels_through_the_shapes_transform() {
        // A non-uniform, rotated map: the expansion runs in user units scaled by √|det|.
        let t = Transform([3.0, 1.0, -0.5, 2.0, 10.0, 20.0]);
        let shapes = [stroked(vec![square(false)], Stroke::default(), t)];
        let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
        let how = plan.layers[0].stroke.unwrap();
        let det: f64 = 3.0 * 2.0 + 0.5;
        assert!((how.half_width - 0.5 * det.sqrt()).abs() < 1e-12);
        let strokes = plan_shape_strokes(&plan, &[0, 2, 4, 6], &[2, 2, 2, 2], 100, 50);
        let layer = &strokes.layers[0];
        let m = layer.params.world_to_clip;
        // A user point, in pixels, through the dispatch's map, the kernel's 2 × 2 viewport
        // and the draw's map, comes back to the same pixel in clip space.
        let user = [2.0, 3.0];
        let px = t.apply(user);
        let clip = [
            m[0][0] as f64 * px[0] + m[1][0] as f64 * px[1] + m[3][0] as f64,
            m[0][1] as f64 * px[0] + m[1][1] as f64 * px[1] + m[3][1] as f64,
        ];
        let kernel_px = [(clip[0] * 0.5 + 0.5) * 2.0, (clip[1] * 0.5 + 0.5) * 2.0];
        let out = [
            kernel_px[0] / 2.0 * 2.0 - 1.0,
            kernel_px[1] / 2.0 * 2.0 - 1.0,
        ];
        let d = layer.draw;
        let drawn = [
            d.linear[0] as f64 * out[0] + d.linear[2] as f64 * out[1] + d.offset[0] as f64,
            d.linear[1] as f64 * out[0] + d.linear[3] as f64 * out[1] + d.offset[1] as f64,
        ];
        let want = [px[0] / 50.0 - 1.0, px[1] / 25.0 - 1.0];
        for k in 0..2 {
            assert!(
                (drawn[k] - want[k]).abs() < 1e-5,
                "{drawn:?} against {want:?}"
            );
        }
        // And the kernel's pixels are the user point scaled by √|det|.
        let s = det.sqrt();
        assert!(
            (kernel_px[0] - user[0] * s).abs() < 1e-4 && (kernel_px[1] - user[1] * s).abs() < 1e-4
        );
    }

    /// The first slot of `strokes` (not the padding between layers, which nothing writes
    /// or draws) where `a` and `b` differ by more than `eps`, described. A join or cap fan
    /// may run either way round: where a turn reverses the polyline, rounding decides its
    /// side, and the fan's triangles are the same when its points come in reverse.
    fn differing_slot(
        strokes: &ShapeStrokePlan,
        a: &[DrawVertex],
        b: &[DrawVertex],
        eps: f32,
    ) -> Option<String> {
        let near = |p: &DrawVertex, q: &DrawVertex| {
            (p.ndc[0] - q.ndc[0]).abs().max((p.ndc[1] - q.ndc[1]).abs()) <= eps
        };
        for layer in &strokes.layers {
            let (slots, per) = strokes.layer_slots(layer);
            for slot in slots {
                let (x, y) = (&a[slot * per..][..per], &b[slot * per..][..per]);
                let quad = x[..5].iter().zip(&y[..5]).all(|(p, q)| near(p, q));
                let fan = x[5..].iter().zip(&y[5..]).all(|(p, q)| near(p, q))
                    || x[5..]
                        .iter()
                        .zip(y[5..].iter().rev())
                        .all(|(p, q)| near(p, q));
                if !(quad && fan) {
                    return Some(format!(
                        "layer {}, slot {slot}: {x:?} against {y:?}",
                        layer.layer
                    ));
                }
            }
        }
        None
    }

    /// Every segment of `plan` sampled as the tessellator would write it: a line at its
    /// ends, a curve at 17 parameters, `w` the parameter.
    /// The CPU counterpart's expansion of `strokes` from `positions`: every slot's
    /// vertices, as the kernel writes them.
    fn expanded_on_the_host(strokes: &ShapeStrokePlan, positions: &[[f32; 4]]) -> Vec<DrawVertex> {
        use crate::render::stroke_expand::expand_shape_dispatch;
        let mut cpu = vec![DrawVertex::default(); strokes.vertices as usize];
        expand_shape_dispatch(
            &strokes.dispatch,
            &strokes.styles(),
            positions,
            &strokes.records,
            &strokes.corners,
            &mut cpu,
        );
        cpu
    }

    fn sampled(plan: &FillPlan) -> (Vec<[f32; 4]>, Vec<u32>, Vec<u32>) {
        let (mut positions, mut first, mut count) = (Vec::new(), Vec::new(), Vec::new());
        for curve in &plan.curves {
            let n = if curve.degree() == 1 { 1 } else { 16 };
            first.push(positions.len() as u32);
            count.push(n + 1);
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let p = curve.eval(t);
                positions.push([p.x as f32, p.y as f32, 0.0, t as f32]);
            }
        }
        (positions, first, count)
    }

    /// The kernel and its counterpart write the same triangles, to a hundredth of an
    /// expansion unit, for shape strokes: every join and cap, joints between lines and
    /// curves, a zero-length segment, closed subpaths with and without their closing
    /// line, a dot, under a non-uniform, sheared map.
    #[test]
    fn kernel_matches_its_counterpart_on_shape_strokes() {
        use crate::gpu::{ContextOptions, GpuContext};
        use crate::render::Renderer;
        use crate::render::stroke_dispatch::expand_strokes_on_device;
        let zigzag = Subpath {
            start: [1.0, 8.0],
            segments: vec![
                Segment::Line { to: [3.0, 2.0] },
                Segment::Line { to: [3.0, 2.0] },
                Segment::Line { to: [5.0, 8.0] },
                Segment::Quad {
                    ctrl: [7.0, 0.0],
                    to: [9.0, 8.0],
                },
                Segment::Cubic {
                    ctrl1: [10.0, 9.0],
                    ctrl2: [12.0, 1.0],
                    to: [11.0, 4.0],
                },
            ],
            closed: false,
        };
        let blob = Subpath {
            start: [2.0, 12.0],
            segments: vec![
                Segment::Cubic {
                    ctrl1: [4.0, 10.0],
                    ctrl2: [8.0, 14.0],
                    to: [9.0, 12.0],
                },
                Segment::Line { to: [6.0, 16.0] },
            ],
            closed: true,
        };
        let dot = Subpath {
            start: [12.0, 14.0],
            segments: vec![Segment::Line { to: [12.0, 14.0] }],
            closed: false,
        };
        let ctx = GpuContext::new(&ContextOptions::default()).expect("a Vulkan device");
        let mut renderer = Renderer::new(std::sync::Arc::new(ctx)).expect("a renderer");
        let mut compared = 0;
        // Every style in one frame: one dispatch, each record with its layer's style.
        let mut shapes = Vec::new();
        for (join, cap, miter_limit) in [
            (LineJoin::Miter, LineCap::Butt, 10.0),
            (LineJoin::Miter, LineCap::Square, 1.5),
            (LineJoin::Round, LineCap::Round, 4.0),
            (LineJoin::Bevel, LineCap::Square, 4.0),
        ] {
            for (width, t) in [
                (0.3, Transform([14.0, 2.0, 5.0, 6.0, 10.0, 4.0])),
                (1.5, Transform([-3.0, 8.0, 9.0, 1.0, 200.0, 30.0])),
            ] {
                let stroke = Stroke {
                    width,
                    join,
                    cap,
                    miter_limit,
                    ..Default::default()
                };
                let subpaths = vec![zigzag.clone(), blob.clone(), dot.clone()];
                shapes.push(stroked(subpaths, stroke, t));
            }
        }
        let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
        let (positions, first, count) = sampled(&plan);
        let strokes = plan_shape_strokes(&plan, &first, &count, 320, 200);
        assert_eq!(strokes.layers.len(), 8);
        let pipes = renderer.fill_pipelines().expect("fill pipelines");
        let device =
            expand_strokes_on_device(pipes, &positions, &strokes).expect("the kernel runs");
        let cpu = expanded_on_the_host(&strokes, &positions);
        if let Some(bad) = differing_slot(&strokes, &device, &cpu, 0.01) {
            panic!("{bad}");
        }
        compared += device.len();
        // And each layer alone through the curve renderer's kernel (its style in the
        // push constants) writes the same.
        for layer in &strokes.layers {
            let params = layer.params;
            let alone = renderer
                .expand_strokes(&params, &positions, &strokes.records, &strokes.corners)
                .expect("the kernel runs");
            let (slots, per) = strokes.layer_slots(layer);
            let range = slots.start * per..slots.end * per;
            for (i, (a, g)) in alone[range.clone()].iter().zip(&device[range]).enumerate() {
                let d = (a.ndc[0] - g.ndc[0]).abs().max((a.ndc[1] - g.ndc[1]).abs());
                assert!(
                    d <= 0.01,
                    "layer {}, vertex {i}: {a:?} against {g:?}",
                    layer.layer
                );
            }
        }
        // Nothing is left unwritten: every slot vertex of a layer is a point of its
        // stroke, none the zero a missed slot would hold.
        for layer in &strokes.layers {
            let (slots, per) = strokes.layer_slots(layer);
            let written = &device[slots.start * per..slots.end * per];
            assert!(written.iter().all(|v| v.ndc != [0.0, 0.0]));
        }
        assert!(compared > 1000, "{compared}");
    }

    /// Random paths (lines, quadratics and cubics, coincident points, closed or not) with
    /// random strokes (every join and cap, widths from a twentieth of a pixel to 40, miter
    /// limits from 1 to 20) under random maps (mirrored, sheared, anisotropic): the kernel
    /// writes what its counterpart does (within [`random::BRANCH_EPS`]).
    mod random {
        use super::*;
        use proptest::prelude::*;

        fn point() -> impl Strategy<Value = [f64; 2]> {
            prop_oneof![
                4 => [-40.0..40.0f64, -40.0..40.0f64],
                1 => Just([3.0, 3.0]),
            ]
        }

        fn segment() -> impl Strategy<Value = Segment> {
            prop_oneof![
                point().prop_map(|to| Segment::Line { to }),
                (point(), point()).prop_map(|(ctrl, to)| Segment::Quad { ctrl, to }),
                (point(), point(), point()).prop_map(|(ctrl1, ctrl2, to)| Segment::Cubic {
                    ctrl1,
                    ctrl2,
                    to
                }),
            ]
        }

        fn subpath() -> impl Strategy<Value = Subpath> {
            (
                point(),
                prop::collection::vec(segment(), 1..7),
                any::<bool>(),
            )
                .prop_map(|(start, segments, closed)| Subpath {
                    start,
                    segments,
                    closed,
                })
        }

        fn stroke() -> impl Strategy<Value = Stroke> {
            let join = prop_oneof![
                Just(LineJoin::Miter),
                Just(LineJoin::Round),
                Just(LineJoin::Bevel)
            ];
            let cap = prop_oneof![
                Just(LineCap::Butt),
                Just(LineCap::Round),
                Just(LineCap::Square)
            ];
            (0.05..40.0f64, join, cap, 1.0..20.0f64).prop_map(|(width, join, cap, miter_limit)| {
                Stroke {
                    width,
                    join,
                    cap,
                    miter_limit,
                    ..Default::default()
                }
            })
        }

        fn transform() -> impl Strategy<Value = Transform> {
            (
                0.05..4.0f64,
                0.05..4.0f64,
                -1.0..1.0f64,
                0.0..std::f64::consts::TAU,
                any::<bool>(),
            )
                .prop_map(|(sx, sy, shear, angle, mirror)| {
                    let (s, c) = angle.sin_cos();
                    let m = if mirror { -1.0 } else { 1.0 };
                    let scale = Transform([sx * m, 0.0, shear * sx, sy, 0.0, 0.0]);
                    Transform([c, s, -s, c, 160.0, 100.0]).then_after(&scale)
                })
        }

        fn renderer() -> std::sync::MutexGuard<'static, Renderer> {
            use crate::gpu::{ContextOptions, GpuContext};
            static RENDERER: std::sync::OnceLock<std::sync::Mutex<Renderer>> =
                std::sync::OnceLock::new();
            RENDERER
                .get_or_init(|| {
                    let ctx = GpuContext::new(&ContextOptions::default()).expect("a device");
                    std::sync::Mutex::new(Renderer::new(std::sync::Arc::new(ctx)).unwrap())
                })
                .lock()
                .unwrap_or_else(|e| e.into_inner())
        }

        use crate::render::Renderer;
        use crate::render::stroke_dispatch::expand_strokes_on_device;

        /// Random geometry reaches vertices where rounding decides a branch (a chord of
        /// about `MIN_LENGTH`, a mitre about `SMOOTH_PX` from its round join, whether a
        /// short chord fits its mitre), and the kernel's fused multiply-adds may take the
        /// other one: a sliver of a fan where the counterpart collapsed it, or a mitre
        /// where it drew a round join. The slots then differ in their vertices but not in
        /// what they cover: per slot, the bounding box of its vertices within
        /// `BRANCH_EPS` and its triangles' area within `BRANCH_EPS` times the box's
        /// perimeter.
        const BRANCH_EPS: f32 = 0.15;

        /// The bounding box of the triangles of a slot that cover something (a degenerate
        /// fan's points, wherever they lie, or a sliver thinner than a thousandth of a
        /// unit, cover nothing), and their total area.
        fn slot_shape(v: &[DrawVertex], fan: usize) -> ([f32; 4], f32) {
            let mut triangles = vec![[0, 1, 2], [2, 1, 3]];
            triangles.extend((0..fan).map(|j| [4, 5 + j, 6 + j]));
            let mut b = [
                f32::INFINITY,
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::NEG_INFINITY,
            ];
            let mut total = 0.0;
            for t in triangles {
                let [a, p, q] = t.map(|i| v[i].ndc);
                let area =
                    0.5 * ((p[0] - a[0]) * (q[1] - a[1]) - (p[1] - a[1]) * (q[0] - a[0])).abs();
                let edge = |u: [f32; 2], w: [f32; 2]| (u[0] - w[0]).hypot(u[1] - w[1]);
                let longest = edge(a, p).max(edge(p, q)).max(edge(q, a));
                // Thinner than a thousandth of a unit: a sliver that covers nothing.
                if area <= 0.0 || 2.0 * area / longest <= 1e-3 {
                    continue;
                }
                total += area;
                for c in [a, p, q] {
                    b = [
                        b[0].min(c[0]),
                        b[1].min(c[1]),
                        b[2].max(c[0]),
                        b[3].max(c[1]),
                    ];
                }
            }
            (b, total)
        }

        /// The first slot whose shape differs, described.
        fn differing_slot_shape(
            strokes: &ShapeStrokePlan,
            a: &[DrawVertex],
            b: &[DrawVertex],
        ) -> Option<String> {
            for layer in &strokes.layers {
                let fan = layer.params.fan as usize;
                let (slots, per) = strokes.layer_slots(layer);
                for slot in slots {
                    let (x, y) = (&a[slot * per..][..per], &b[slot * per..][..per]);
                    let ((bx, ax), (by, ay)) = (slot_shape(x, fan), slot_shape(y, fan));
                    // Two slots that cover nothing are the same, whatever their boxes.
                    let empty = ax == 0.0 && ay == 0.0;
                    let boxes =
                        empty || bx.iter().zip(&by).all(|(p, q)| (p - q).abs() <= BRANCH_EPS);
                    let perimeter = if empty {
                        0.0
                    } else {
                        2.0 * ((bx[2] - bx[0]) + (bx[3] - bx[1]))
                    };
                    if !boxes || (ax - ay).abs() > BRANCH_EPS * perimeter.max(1.0) {
                        return Some(format!(
                            "layer {}, slot {slot}: box {bx:?} area {ax} against box {by:?} \
                             area {ay}: {x:?} against {y:?}",
                            layer.layer
                        ));
                    }
                }
            }
            None
        }

        proptest! {
            // A fixed seed: CI runs the same cases each time.
            #![proptest_config(ProptestConfig {
                cases: 200,
                rng_seed: proptest::test_runner::RngSeed::Fixed(0x005e_ed0f_5742_0ce5),
                ..ProptestConfig::default()
            })]
            #[test]
            fn the_kernel_matches_its_counterpart(
                shapes in prop::collection::vec(
                    (prop::collection::vec(subpath(), 1..4), stroke(), transform()),
                    1..4,
                )
            ) {
                let shapes: Vec<Shape> = shapes
                    .into_iter()
                    .map(|(subpaths, s, t)| stroked(subpaths, s, t))
                    .collect();
                let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
                let (positions, first, count) = sampled(&plan);
                let strokes = plan_shape_strokes(&plan, &first, &count, 320, 200);
                prop_assume!(!strokes.records.is_empty());
                let mut r = renderer();
                let pipes = r.fill_pipelines().expect("fill pipelines");
                let device = expand_strokes_on_device(pipes, &positions, &strokes).unwrap();
                let cpu = expanded_on_the_host(&strokes, &positions);
                if let Some(bad) = differing_slot_shape(&strokes, &device, &cpu) {
                    prop_assert!(false, "{}", bad);
                }
                // Every triangle lies inside its layer's cover rectangle (the bounds),
                // which must hold it, or the stencil would stay set outside the cover.
                for layer in &strokes.layers {
                    let (slots, per) = strokes.layer_slots(layer);
                    let b = plan.layers[layer.layer].bounds;
                    let (l, o) = (layer.draw.linear.map(f64::from), layer.draw.offset.map(f64::from));
                    for v in &device[slots.start * per..slots.end * per] {
                        let [x, y] = v.ndc.map(f64::from);
                        let clip = [l[0] * x + l[2] * y + o[0], l[1] * x + l[3] * y + o[1]];
                        let px = [(clip[0] + 1.0) * 160.0, (clip[1] + 1.0) * 100.0];
                        prop_assert!(
                            px[0] >= b[0] && px[0] <= b[2] && px[1] >= b[1] && px[1] <= b[3],
                            "layer {}: {:?} outside {:?}", layer.layer, px, b
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn singular_maps_and_fills_expand_nothing() {
        let squashed = Transform([1.0, 2.0, 2.0, 4.0, 0.0, 0.0]);
        let shapes = [
            stroked(vec![square(true)], Stroke::default(), squashed),
            Shape::filled(
                Path {
                    subpaths: vec![square(true)],
                },
                Default::default(),
            ),
        ];
        let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
        assert_eq!(plan.layers.len(), 1);
        let strokes = plan_shape_strokes(&plan, &[0, 2, 4, 6], &[2; 4], 8, 8);
        assert!(strokes.layers.is_empty() && strokes.records.is_empty());
        assert_eq!(strokes.vertices, 0);
    }
}
