//! Every draw of a frame of shapes, decided on the host by [`plan_draws`] from the fill
//! plan and the tessellator's vertex counts, before anything is recorded: the layers in
//! painting order with their push constants, the steps that make clips in the stencil,
//! the groups painted into layers of their own (multiplied by their masks' pictures) and
//! composited, one indirect draw per fan, and the strokes' indexed draws. Unit-tested without a
//! device; [`super::fill_geometry::FillGeometry::record`] records exactly this.

use super::fill::ClipStep;
use super::fill_paint::{layer_params, rect_params, stop_records};
use super::interface::{FillParams, GradientStopRecord, ShapeStrokeParams};
use super::shape_strokes::{ShapeStrokePlan, StrokeDrawBatch, StrokeLayerPlan};
use crate::packing::adaptive::DrawIndirect;
use crate::packing::fill::{ClipRun, FanDraw, FillPlan, GroupRun, LayerPaint, LayerPart};
use crate::path::{FillRule, MaskKind};
use crate::shader_constants::{FILL_MASK_ALPHA, FILL_MASK_LUMINANCE};
use std::ops::Range;

/// One layer of the frame, in painting order: a shape's fill or its stroke (its fans
/// into the stencil, then its cover), or a step that makes a clip in the stencil (a
/// clip's part, drawn as a fill is but marking the stencil instead of painting, or a step
/// over a rectangle alone).
#[derive(Clone, Debug, PartialEq)]
pub struct LayerDraw {
    /// The shape it belongs to (its index in the `shapes` given; for a clip's steps, the
    /// first shape the clip is made for).
    pub shape: usize,
    /// Whether it is the shape's fill, its stroke, or a step of a clip.
    pub part: LayerPart,
    /// The stencil pipeline it takes ([`FillPipelines::stencil`](super::fill::FillPipelines::stencil)).
    pub rule: FillRule,
    /// Its push constants, for the stencil and the cover draws.
    pub params: FillParams,
    /// Its fans: indices of draws in [`FillGeometry::draws`](super::fill_geometry::FillGeometry::draws) (none for a stroke expanded
    /// on the device).
    pub fans: Range<u32>,
    /// For a stroke expanded on the device, its triangles' draws instead of fans.
    pub stroke: Option<StrokeDraws>,
    /// An opaque solid paint, drawn without blending ([`FillPipelines::cover`](super::fill::FillPipelines::cover)).
    pub opaque: bool,
    /// Painted only inside the clip: its fans or triangles count only where
    /// [`STENCIL_CLIP`](super::fill::STENCIL_CLIP) is set
    /// ([`FillPipelines::stencil`](super::fill::FillPipelines::stencil)).
    pub clipped: bool,
    /// For a step of a clip ([`LayerPart::Clip`]): which, drawn over `params.rect` with
    /// [`FillPipelines::clip`](super::fill::FillPipelines::clip) instead of a cover, after the fans (a part's) or alone
    /// (`fans` empty).
    pub clip_step: Option<ClipStep>,
    /// For a clip's part: the rectangle (`x0, y0, x1, y1` in pixels) the scissor is set to
    /// while it is drawn, the region its clipped layers may paint; `None`: the whole
    /// picture ([`DrawPlan::size`]).
    pub scissor: Option<[f32; 4]>,
    /// For a group's composite ([`LayerPart::Group`]): the index of its [`GroupDraw`] in
    /// [`DrawPlan::groups`], whose layer is drawn over `params.rect` (its region) with
    /// [`FillPipelines::composite`](super::fill::FillPipelines::composite), the layer's
    /// origin in the target's pixels in `params.geometry[0..2]` and the group's opacity
    /// in every channel of `params.colour`.
    pub composite: Option<u32>,
    /// For a mask's step, the last of a masked group's layers: the index of the mask's
    /// [`GroupDraw`], whose picture multiplies the layer over `params.rect` (the group's
    /// region) with the layer pipelines' mask step (`shaders/render_composite.frag` with
    /// `MASK`), by its luminance or alpha ([`GroupDraw::mask`]).
    pub mask: Option<u32>,
}

/// A group ([`crate::path::Group`]) of the frame: its layers drawn over transparency into
/// a slot of a layer image ([`AtlasDraw`]), before the pass that composites it (the
/// picture's, or the group's it lies in).
///
/// The slot holds the group's region alone. Its layers' rectangles, scissors and clip
/// maps (`FillParams::to_clip`) stay in the picture's pixels, for a viewport that puts the
/// region's first pixel on the slot's (offset by `slot - region`, the picture's size);
/// what the fragment stage reads from the pixel's position (a gradient's
/// `from_pixels_offset`, a composite's origin) is in the layer image's own pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupDraw {
    /// The pixels the layer holds: `x0, y0, x1, y1`, whole pixels inside the picture.
    pub region: [u32; 4],
    /// Its layer image, in [`DrawPlan::atlases`].
    pub atlas: u32,
    /// Where in it the region's first pixel lies.
    pub slot: [u32; 2],
    /// Its layers, in painting order (composites of the groups inside it among them,
    /// and last the steps of its masks).
    pub layers: Vec<LayerDraw>,
    /// For a mask's picture (drawn over the region of the group it masks, and read by
    /// that group's mask step rather than composited): which of its values lets the group
    /// through.
    pub mask: Option<MaskKind>,
}

/// One layer image of a frame's groups, drawn in one render pass: the slots of the
/// groups in it, packed in rows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AtlasDraw {
    /// Its width and height in pixels.
    pub size: [u32; 2],
    /// The depth of its groups: 0 for groups with no composite or mask step, else one
    /// more than the deepest image they read.
    pub depth: u32,
    /// Its groups, indices in [`DrawPlan::groups`].
    pub groups: Vec<u32>,
}

/// The side of the layer images groups are packed into (a group's region larger than that
/// gets an image of its own size).
pub const ATLAS_SIDE: u32 = 4096;

/// The pixels between slots of a layer image.
const SLOT_GAP: u32 = 1;

/// The stencil draws of a stroke expanded on the device, with
/// [`FillPipelines::stencil_stroke`](super::fill::FillPipelines::stencil_stroke): indexed triangles of [`FillGeometry::stroke_vertices`](super::fill_geometry::FillGeometry::stroke_vertices)
/// by [`FillGeometry::stroke_indices`](super::fill_geometry::FillGeometry::stroke_indices).
#[derive(Clone, Debug, PartialEq)]
pub struct StrokeDraws {
    /// Push constants of the draws into the stencil.
    pub params: ShapeStrokeParams,
    /// Push constants of its cover ([`FillPipelines::cover_stroke`](super::fill::FillPipelines::cover_stroke)), which draws the same
    /// triangles again: the layer's [`FillParams`] with its first 32 bytes (`to_clip` and
    /// `rect`, which only the vertex stage of a rectangle's cover reads) holding `params`,
    /// as the stroke's vertex stage reads them.
    pub cover: FillParams,
    /// Its draws in [`DrawPlan::strokes`].
    pub batches: Range<u32>,
}

/// Every draw of a frame, decided on the host.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DrawPlan {
    /// The layers that draw anything, in painting order (a group's composite in the place
    /// of its layers).
    pub layers: Vec<LayerDraw>,
    /// The groups, a group after the groups inside it and its masks.
    pub groups: Vec<GroupDraw>,
    /// The layer images of the groups, in the order they are drawn: each holds groups of
    /// one depth (a group's layer lies in a later image than those it composites or is
    /// masked by), side by side.
    pub atlases: Vec<AtlasDraw>,
    /// One draw per fan of at least 3 vertices, layer after layer.
    pub draws: Vec<DrawIndirect>,
    /// The indexed draws of every stroke expanded on the device.
    pub strokes: Vec<StrokeDrawBatch>,
    /// The gradient stops, for set 0 (one unused record when there are none, since a
    /// storage buffer cannot be empty).
    pub stops: Vec<GradientStopRecord>,
    /// The picture's width and height in pixels: the scissor of every draw without one of
    /// its own.
    pub size: [u32; 2],
}

/// The draws of `plan` at `width` × `height` pixels, its subpaths' fans given by
/// [`fan_draws`](crate::packing::fill::fan_draws) and its device strokes by `strokes`: layers whose cover rectangle is
/// empty, that have no fan of 3 vertices or more, or strokes without triangles are left
/// out, since they would draw nothing.
///
/// ```
/// use curvetess::packing::fill::{fan_draws, plan_fills};
/// use curvetess::path::{Fill, Path, Segment, Shape, Subpath, Transform};
/// use curvetess::render::fill_geometry::plan_draws;
/// let tri = Subpath {
///     start: [0.0, 0.0],
///     segments: vec![Segment::Line { to: [4.0, 0.0] }, Segment::Line { to: [0.0, 4.0] }],
///     closed: true,
/// };
/// let shapes = [Shape::filled(Path { subpaths: vec![tri] }, Fill::default())];
/// let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
/// let fans = fan_draws(&plan, &[0, 2], &[2, 2]);
/// let draws = plan_draws(&plan, &fans, &Default::default(), 16, 16);
/// assert_eq!(draws.layers[0].fans, 0..1);
/// assert_eq!((draws.draws[0].first_vertex, draws.draws[0].vertex_count), (0, 4));
/// ```
pub fn plan_draws(
    plan: &FillPlan,
    fans: &[FanDraw],
    strokes: &ShapeStrokePlan,
    width: u32,
    height: u32,
) -> DrawPlan {
    let mut out = DrawPlan {
        stops: stop_records(&plan.stops),
        strokes: strokes.draws.clone(),
        size: [width, height],
        ..Default::default()
    };
    if out.stops.is_empty() {
        out.stops.push(GradientStopRecord::default());
    }
    let mut layers = LayerDraws {
        plan,
        fans,
        expanded: strokes.layers.iter().peekable(),
        runs: plan.clips.iter().peekable(),
        groups: plan.groups.iter().peekable(),
        width,
        height,
    };
    let mut picture = Vec::new();
    layers.sequence(0..plan.layers.len(), &mut picture, &mut out);
    out.layers = picture;
    place_groups(&mut out);
    out
}

/// Packs the groups of `plan` into layer images, depth by depth, in rows of at most
/// [`ATLAS_SIDE`] pixels, and moves what their layers' fragment stages read into their
/// slots' pixels (`plan_draws` left them at each region's first pixel).
fn place_groups(plan: &mut DrawPlan) {
    let reads = |g: &GroupDraw| -> Vec<usize> {
        g.layers
            .iter()
            .filter_map(|l| l.composite.or(l.mask))
            .map(|k| k as usize)
            .collect()
    };
    // A group comes after what it reads.
    let mut depths: Vec<u32> = Vec::with_capacity(plan.groups.len());
    for group in &plan.groups {
        let depth = reads(group)
            .iter()
            .map(|&k| depths[k] + 1)
            .max()
            .unwrap_or(0);
        depths.push(depth);
    }
    let deepest = depths.iter().copied().max();
    for depth in deepest.map_or(0..0, |d| 0..d + 1) {
        let mut rows = Rows::default();
        for (index, group) in plan.groups.iter_mut().enumerate() {
            if depths[index] != depth {
                continue;
            }
            let [x0, y0, x1, y1] = group.region;
            let (atlas, slot) = rows.place(&mut plan.atlases, depth, [x1 - x0, y1 - y0]);
            plan.atlases[atlas].groups.push(index as u32);
            group.atlas = atlas as u32;
            group.slot = slot;
        }
    }
    // Each slot's pixels are the region's less `region - slot`.
    let slots: Vec<[f32; 2]> = plan
        .groups
        .iter()
        .map(|g| g.slot.map(|v| v as f32))
        .collect();
    let read_from = |layer: &mut LayerDraw| {
        if let Some(k) = layer.composite.or(layer.mask) {
            let [sx, sy] = slots[k as usize];
            layer.params.geometry[0] -= sx;
            layer.params.geometry[1] -= sy;
        }
    };
    for (index, group) in plan.groups.iter_mut().enumerate() {
        let [sx, sy] = slots[index];
        for layer in &mut group.layers {
            into_layer_frame(layer, [-sx, -sy]);
            read_from(layer);
        }
    }
    plan.layers.iter_mut().for_each(read_from);
}

/// The rows of the layer image being filled.
#[derive(Default)]
struct Rows {
    /// The image, in the list.
    atlas: Option<usize>,
    /// The top of the open row, its height, and the end of its slots.
    top: u32,
    height: u32,
    end: u32,
}

impl Rows {
    /// A slot of `size` for a group of `depth`: its image (added to `atlases` where none
    /// has room) and its first pixel.
    fn place(
        &mut self,
        atlases: &mut Vec<AtlasDraw>,
        depth: u32,
        size: [u32; 2],
    ) -> (usize, [u32; 2]) {
        let [w, h] = size;
        let new_image = |atlases: &mut Vec<AtlasDraw>| {
            atlases.push(AtlasDraw {
                size: [0, 0],
                depth,
                groups: Vec::new(),
            });
            atlases.len() - 1
        };
        if w > ATLAS_SIDE || h > ATLAS_SIDE {
            // An image of its own, whatever its size.
            let atlas = new_image(atlases);
            atlases[atlas].size = size;
            return (atlas, [0, 0]);
        }
        if self.end + w > ATLAS_SIDE {
            // The next row.
            self.top += self.height;
            (self.height, self.end) = (0, 0);
        }
        let atlas = match self.atlas {
            Some(atlas) if self.top + h <= ATLAS_SIDE => atlas,
            _ => {
                (self.top, self.height, self.end) = (0, 0, 0);
                let atlas = new_image(atlases);
                self.atlas = Some(atlas);
                atlas
            }
        };
        let slot = [self.end, self.top];
        // A pixel apart: lavapipe (Mesa 22.3) lets multisampled triangles through up to
        // half a pixel before a scissor's low edges, so a slot's draws may reach into the
        // pixel before it, which no slot reads.
        self.end += w + SLOT_GAP;
        self.height = self.height.max(h + SLOT_GAP);
        let size = &mut atlases[atlas].size;
        *size = [size[0].max(self.end), size[1].max(self.top + self.height)];
        (atlas, slot)
    }
}

/// What [`plan_draws`] draws layers from.
struct LayerDraws<'p> {
    plan: &'p FillPlan,
    fans: &'p [FanDraw],
    /// The expanded strokes not yet drawn, in the layers' order.
    expanded: std::iter::Peekable<std::slice::Iter<'p, StrokeLayerPlan>>,
    /// The clipped rows not yet drawn.
    runs: std::iter::Peekable<std::slice::Iter<'p, ClipRun>>,
    /// The groups not yet drawn, in the order they begin.
    groups: std::iter::Peekable<std::slice::Iter<'p, GroupRun>>,
    width: u32,
    height: u32,
}

impl<'p> LayerDraws<'p> {
    /// The draws of the plan's layers `range` (whole groups and clipped rows) into
    /// `into`, the fans' into `out.draws` and the groups' into `out.groups`.
    fn sequence(&mut self, range: Range<usize>, into: &mut Vec<LayerDraw>, out: &mut DrawPlan) {
        let mut index = range.start;
        while index < range.end {
            // A group begins before a clipped row inside it.
            if let Some(group) = self.groups.next_if(|g| g.layers.start == index) {
                index = self.group(group, into, out);
                continue;
            }
            if let Some(run) = self.runs.next_if(|run| run.levels[0].start == index) {
                self.clip_run(run, into, &mut out.draws);
                index = run.layers.end;
                continue;
            }
            if let Some(draw) = self.layer(index, &mut out.draws) {
                into.push(draw);
            }
            index += 1;
        }
    }

    /// The draws of a group and of the runs of its masks, which follow its layers: its
    /// layers and a step per mask (multiplying the layer by the mask's picture) into a
    /// [`GroupDraw`] of their region, each mask's layers into a [`GroupDraw`] of the same
    /// region before it, and its composite into `into`. None when it draws nothing, or a
    /// mask nothing there. The index after its last mask's layers.
    fn group(
        &mut self,
        group: &'p GroupRun,
        into: &mut Vec<LayerDraw>,
        out: &mut DrawPlan,
    ) -> usize {
        let (draws_mark, groups_mark) = (out.draws.len(), out.groups.len());
        let mut layers = Vec::new();
        self.sequence(group.layers.clone(), &mut layers, out);
        let mut end = group.layers.end;
        let mut masks = Vec::new();
        for _ in &group.masks {
            let Some(run) = self.groups.next_if(|g| g.layers.start == end) else {
                break;
            };
            let mut mask_layers = Vec::new();
            self.sequence(run.layers.clone(), &mut mask_layers, out);
            end = run.layers.end;
            masks.push((run.mask.unwrap_or_default(), mask_layers));
        }
        // What paints (clips' steps lie inside what they clip), in whole pixels already.
        let painted = |layers: &[LayerDraw]| {
            layers
                .iter()
                .filter(|l| l.clip_step.is_none())
                .map(|l| l.params.rect)
                .reduce(rect_union)
                .filter(|r| r[0] < r[2] && r[1] < r[3])
        };
        let region = painted(&layers).filter(|r| {
            masks
                .iter()
                .all(|(_, m)| painted(m).is_some_and(|b| rect_overlap(b, *r)))
        });
        let Some(region) = region else {
            out.draws.truncate(draws_mark);
            out.groups.truncate(groups_mark);
            return end;
        };
        let origin = [region[0], region[1]];
        let at = out.draws.len() as u32;
        let shape = layers[0].shape;
        // A step over the region alone, reading layer image `image`.
        let step = |image: usize, colour: [f32; 4]| LayerDraw {
            shape,
            part: LayerPart::Group,
            rule: FillRule::NonZero,
            params: FillParams {
                rect: region,
                colour,
                geometry: [region[0], region[1], 0.0, 0.0],
                ..rect_params(self.width, self.height)
            },
            fans: at..at,
            stroke: None,
            opaque: false,
            clipped: false,
            clip_step: None,
            scissor: None,
            composite: None,
            mask: Some(image as u32),
        };
        let mut steps = Vec::new();
        for (kind, mut mask_layers) in masks {
            for layer in &mut mask_layers {
                into_layer_frame(layer, origin);
            }
            out.groups.push(GroupDraw {
                region: region.map(|v| v as u32),
                atlas: 0,
                slot: [0, 0],
                layers: mask_layers,
                mask: Some(kind),
            });
            let mut mask_step = step(out.groups.len() - 1, [1.0; 4]);
            mask_step.params.paint[0] = match kind {
                MaskKind::Luminance => FILL_MASK_LUMINANCE,
                MaskKind::Alpha => FILL_MASK_ALPHA,
            };
            steps.push(mask_step);
        }
        layers.extend(steps);
        for layer in &mut layers {
            into_layer_frame(layer, origin);
        }
        let opacity = group.opacity as f32;
        let composite = LayerDraw {
            mask: None,
            composite: Some(out.groups.len() as u32),
            ..step(0, [opacity; 4])
        };
        out.groups.push(GroupDraw {
            region: region.map(|v| v as u32),
            atlas: 0,
            slot: [0, 0],
            layers,
            mask: None,
        });
        into.push(composite);
        end
    }

    /// The draw of layer `index`, its fans appended to `draws`; `None` when it would draw
    /// nothing.
    fn layer(&mut self, index: usize, draws: &mut Vec<DrawIndirect>) -> Option<LayerDraw> {
        let layer = &self.plan.layers[index];
        // Strokes of layers left out (a clip's row that paints nothing) are passed by.
        while self.expanded.next_if(|s| s.layer < index).is_some() {}
        let params = layer_params(layer, self.width, self.height);
        let opaque = matches!(layer.paint, LayerPaint::Solid(c) if c[3] >= 1.0);
        let first = draws.len() as u32;
        let draw = |fans: Range<u32>, params, stroke| LayerDraw {
            shape: layer.shape,
            part: layer.part,
            rule: layer.rule,
            params,
            fans,
            stroke,
            opaque,
            clipped: false,
            clip_step: (layer.part == LayerPart::Clip).then_some(ClipStep::Part),
            scissor: None,
            composite: None,
            mask: None,
        };
        if layer.stroke.is_some() {
            let stroke = self.expanded.next_if(|s| s.layer == index)?;
            let params = params?;
            return Some(draw(
                first..first,
                params,
                Some(StrokeDraws {
                    params: stroke.draw,
                    cover: FillParams {
                        to_clip: stroke.draw.linear,
                        rect: stroke.draw.offset,
                        ..params
                    },
                    batches: stroke.draws.start as u32..stroke.draws.end as u32,
                }),
            ));
        }
        let params = params?;
        draws.extend(
            self.fans[layer.subpaths.clone()]
                .iter()
                .filter(|fan| fan.vertex_count >= 3)
                .map(|fan| DrawIndirect {
                    vertex_count: fan.vertex_count,
                    instance_count: 1,
                    first_vertex: fan.first_vertex,
                    first_instance: 0,
                }),
        );
        let end = draws.len() as u32;
        (end > first).then(|| draw(first..end, params, None))
    }

    /// The draws of a clipped row: each level's parts and the step that intersects it
    /// with the levels before, the clipped layers, the step that clears the clip. None
    /// when the clip or the row draws nothing.
    fn clip_run(
        &mut self,
        run: &ClipRun,
        into: &mut Vec<LayerDraw>,
        draws: &mut Vec<DrawIndirect>,
    ) {
        let mark = draws.len();
        let shape = run_shape(self.plan, run);
        // The clipped layers first: the clip matters only where they may paint, so the
        // clip is made only there (a clip far larger than what it clips costs no more).
        let mut painted = Vec::new();
        let mut region: Option<[f32; 4]> = None;
        for index in run.layers.clone() {
            if let Some(mut layer) = self.layer(index, draws) {
                layer.clipped = true;
                region =
                    Some(region.map_or(layer.params.rect, |r| rect_union(r, layer.params.rect)));
                painted.push(layer);
            }
        }
        let mut levels = Vec::new();
        for level in &run.levels {
            let parts: Vec<LayerDraw> = level
                .clone()
                .filter_map(|index| self.layer(index, draws))
                .collect();
            let bounds = parts.iter().map(|p| p.params.rect).reduce(rect_union);
            region = region.zip(bounds).map(|(r, b)| rect_intersection(r, b));
            levels.push(parts);
        }
        let Some(region) = region.filter(|r| r[0] < r[2] && r[1] < r[3]) else {
            draws.truncate(mark);
            return;
        };
        // The parts' fans are drawn with the scissor a pixel beyond the region, and every
        // step reaches a pixel beyond that: the scissor bounds the work, and need not be
        // exact (lavapipe, Mesa 22.3, lets multisampled triangles through up to half a
        // pixel before a scissor's low edges). Outside the region the clip is made as
        // exactly as inside, so the margin changes no pixel.
        let [w, h] = [self.width as f32, self.height as f32];
        let grown = |by: f32| {
            [
                (region[0] - by).max(0.0),
                (region[1] - by).max(0.0),
                (region[2] + by).min(w),
                (region[3] + by).min(h),
            ]
        };
        let (scissor, reach) = (grown(1.0), grown(2.0));
        let mut steps = Vec::new();
        for (k, parts) in levels.into_iter().enumerate() {
            // Each part's step resets its fans' counts wherever the scissor let them in.
            // (The region lies inside the level's bounds, so some part reaches it.)
            for mut part in parts {
                let rect = rect_intersection(part.params.rect, reach);
                if rect[0] < rect[2] && rect[1] < rect[3] {
                    part.params.rect = rect;
                    part.scissor = Some(scissor);
                    steps.push(part);
                }
            }
            let step = if k == 0 {
                ClipStep::First
            } else {
                ClipStep::Within
            };
            steps.push(self.step(step, shape, reach, draws.len()));
        }
        steps.extend(painted);
        steps.push(self.step(ClipStep::Clear, shape, reach, draws.len()));
        into.extend(steps);
    }

    /// A step of a clip alone, over `rect`.
    fn step(&self, step: ClipStep, shape: usize, rect: [f32; 4], draws: usize) -> LayerDraw {
        let at = draws as u32;
        LayerDraw {
            shape,
            part: LayerPart::Clip,
            rule: FillRule::NonZero,
            params: FillParams {
                rect,
                ..rect_params(self.width, self.height)
            },
            fans: at..at,
            stroke: None,
            opaque: false,
            clipped: false,
            clip_step: Some(step),
            scissor: None,
            composite: None,
            mask: None,
        }
    }
}

/// Moves what `layer`'s fragment stage reads from the pixel's position into the frame of
/// a layer image whose first pixel is the picture's `origin`: a gradient's map from
/// pixels, a composite's or a mask step's origin.
fn into_layer_frame(layer: &mut LayerDraw, origin: [f32; 2]) {
    let shift = |params: &mut FillParams| {
        // from_pixels(p + origin) = M p + (M origin + offset).
        let m = params.from_pixels;
        params.from_pixels_offset[0] += m[0] * origin[0] + m[2] * origin[1];
        params.from_pixels_offset[1] += m[1] * origin[0] + m[3] * origin[1];
    };
    if layer.composite.is_some() || layer.mask.is_some() {
        layer.params.geometry[0] -= origin[0];
        layer.params.geometry[1] -= origin[1];
    } else {
        shift(&mut layer.params);
        if let Some(stroke) = &mut layer.stroke {
            shift(&mut stroke.cover);
        }
    }
}

/// The first shape a clipped row's clip is made for.
fn run_shape(plan: &FillPlan, run: &ClipRun) -> usize {
    plan.layers[run.levels[0].start].shape
}

fn rect_union(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].max(b[3]),
    ]
}

fn rect_overlap(a: [f32; 4], b: [f32; 4]) -> bool {
    let [x0, y0, x1, y1] = rect_intersection(a, b);
    x0 < x1 && y0 < y1
}

fn rect_intersection(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    [
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ]
}

#[cfg(test)]
mod tests;
