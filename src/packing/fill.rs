//! Shapes to the curves and draws of stencil-then-cover fills, decided on the host before
//! anything is allocated.
//!
//! Every fill and every stroke of a [`Shape`] becomes one [`FillLayer`], in painter's
//! order. A fill's subpaths are its own. A stroke's are its path's own too (its dashes,
//! when dashed, cut by arc length on the host), with a [`LayerStroke`] that says how the
//! device expands them into triangles (`render::shape_strokes`): in user units (scaled
//! uniformly), so that non-uniform transforms scale the stroke as SVG requires, then
//! mapped to pixels, and drawn into the stencil as one nonzero fill, so overlapping parts
//! of one stroke are painted once. [`StrokeExpansion::HostOutline`] instead outlines
//! strokes on the host (tiny-skia-path's stroker, the one resvg uses) and fills the
//! outline: the renderer's fallback for strokes whose triangles would not fit on the
//! device. Each segment of a subpath becomes one Bézier or
//! rational Bézier curve in device pixels, for the adaptive tessellation, which bounds the
//! distance of every chord from the curve by the pixel tolerance. The tessellator writes a
//! curve's vertices from its start to its end and the curves of a subpath one after
//! another, so a subpath's vertices are one contiguous run: [`fan_draws`] turns the runs
//! into one triangle fan each, which the renderer draws into the stencil.
//!
//! ```
//! use curvetess::packing::fill::{fan_draws, plan_fills};
//! use curvetess::path::{Fill, Path, Segment, Shape, Subpath, Transform};
//! let tri = Subpath {
//!     start: [0.0, 0.0],
//!     segments: vec![Segment::Line { to: [4.0, 0.0] }, Segment::Line { to: [0.0, 4.0] }],
//!     closed: true,
//! };
//! let shapes = [Shape::filled(Path { subpaths: vec![tri] }, Fill::default())];
//! let plan = plan_fills(&shapes, &Transform::scale_translate(2.0, 2.0, 0.0, 0.0)).unwrap();
//! assert_eq!(plan.curves.len(), 2);
//! assert_eq!(plan.layers[0].bounds, [0.0, 0.0, 8.0, 8.0]);
//! // The tessellator gave the two lines 2 vertices each, from vertex 10 on:
//! let fans = fan_draws(&plan, &[10, 12], &[2, 2]);
//! assert_eq!((fans[0].first_vertex, fans[0].vertex_count), (10, 4));
//! ```

use crate::model::Curve;
use crate::path::{
    Clip, FillRule, GradientKind, Group, LineCap, LineJoin, MaskKind, Paint, Path, Point, Segment,
    Shape, ShapeError, ShapeSite, Spread, Stroke, Transform, validate_shapes,
};
use std::ops::Range;
use std::sync::Arc;

/// What a layer paints of its shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayerPart {
    /// The fill.
    Fill,
    /// The stroke's outline.
    Stroke,
    /// A part of a clip ([`crate::path::ClipPart`]): drawn into the stencil only, to make
    /// the region its [`ClipRun`]'s layers are painted in.
    Clip,
    /// In draws only: a group's layer composited
    /// ([`crate::render::fill_geometry::GroupDraw`]).
    Group,
}

/// A row of shapes in one group ([`Shape::group`]): their layers are painted into a layer
/// of their own, multiplied by its masks and composited at `opacity`. A mask's level
/// ([`crate::path::Mask::levels`]) is a run too, of the mask's shapes' layers.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupRun {
    /// The group's opacity (below 1, or any with a mask; 1 for a mask's run).
    pub opacity: f64,
    /// Its layers in [`FillPlan::layers`], never empty: those of the groups and clipped
    /// rows inside it too (each clipped row lies inside one group, or outside all).
    pub layers: Range<usize>,
    /// The runs in [`FillPlan::groups`] of its mask's levels, one after another right
    /// after its layers.
    pub masks: Vec<usize>,
    /// For a mask's run: which value of its picture lets the group through.
    pub mask: Option<MaskKind>,
}

/// A row of shapes under one clip ([`Shape::clip`]), and the layers that make the clip in
/// the stencil: each level of the clip ([`crate::path::Clip::levels`]) is the union of its
/// parts, and the shapes are painted where every level covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClipRun {
    /// The levels, innermost first: each the range in [`FillPlan::layers`] of its parts'
    /// layers ([`LayerPart::Clip`]), none of them empty.
    pub levels: Vec<Range<usize>>,
    /// The clipped shapes' layers, right after the last level's, never empty.
    pub layers: Range<usize>,
}

/// A gradient as the cover pass evaluates it, per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerGradient {
    /// Its geometry in gradient coordinates.
    pub kind: GradientKind,
    /// Beyond its ends.
    pub spread: Spread,
    /// Maps device pixels to gradient coordinates.
    pub from_pixels: Transform,
    /// Its stops, in [`FillPlan::stops`].
    pub stops: Range<usize>,
}

/// What a layer paints with.
#[derive(Clone, Debug, PartialEq)]
pub enum LayerPaint {
    /// One colour, premultiplied, sRGB-encoded.
    Solid([f32; 4]),
    /// A gradient.
    Gradient(LayerGradient),
}

/// One stop of a planned gradient: its offset and its colour, sRGB-encoded and straight
/// (gradients interpolate unpremultiplied), the paint's opacity in its alpha.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedStop {
    /// Where.
    pub offset: f64,
    /// The colour.
    pub colour: [f64; 4],
}

/// One stencil-then-cover pass: the fans of `subpaths` into the stencil, then a cover of
/// `bounds` in `paint`.
#[derive(Clone, Debug, PartialEq)]
pub struct FillLayer {
    /// The shape it paints.
    pub shape: usize,
    /// Which part of it.
    pub part: LayerPart,
    /// Which samples the cover keeps.
    pub rule: FillRule,
    /// The paint.
    pub paint: LayerPaint,
    /// Its subpaths, in [`FillPlan::subpaths`].
    pub subpaths: Range<usize>,
    /// The bounding box of its curves' control points in pixels: `x0, y0, x1, y1` (the
    /// curves lie inside: each lies in the hull of its control points), grown by
    /// [`LayerStroke::reach_px`] for a stroke expanded on the device.
    pub bounds: [f64; 4],
    /// For a stroke expanded on the device: how; `None` for fills (and outlined strokes),
    /// whose subpaths are drawn as fans.
    pub stroke: Option<LayerStroke>,
}

/// Where strokes become geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StrokeExpansion {
    /// On the device, from the paths' own segments (layers with a [`LayerStroke`]).
    #[default]
    Device,
    /// On the host: tiny-skia-path's outline of each stroke, filled nonzero (needs feature
    /// `strokes`).
    HostOutline,
}

/// How the device expands a stroke layer's subpaths (`shaders/stroke_expand.comp`, in
/// user space): in *expansion coordinates*, the shape's user units scaled by
/// `√|det|` of its map to pixels, where the stroke is equally wide in every direction
/// and its units are about a pixel, then mapped to pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerStroke {
    /// Device pixels to expansion coordinates.
    pub to_expansion: Transform,
    /// Expansion coordinates to device pixels.
    pub from_expansion: Transform,
    /// Half the stroke's width in expansion coordinates.
    pub half_width: f64,
    /// Half the width in pixels where the map stretches most: the radius the round joins'
    /// and caps' fans approximate.
    pub half_width_px: f64,
    /// The farthest, in pixels, that the stroke reaches from its path (a miter's tip, a
    /// square cap's corner).
    pub reach_px: f64,
    /// Corners.
    pub join: LineJoin,
    /// Miter joins longer than this many half widths are bevelled.
    pub miter_limit: f64,
    /// Ends of open subpaths.
    pub cap: LineCap,
}

/// A subpath's curves, in [`FillPlan::curves`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SubpathCurves {
    /// The range.
    pub curves: Range<usize>,
    /// Whether a stroke joins its end to its start (its closing line, where it needs one,
    /// is its last curve). Fills close every subpath whatever this says.
    pub closed: bool,
}

/// The fills of a list of shapes, planned.
#[derive(Clone, Debug)]
pub struct FillPlan {
    /// The region of pixels drawn, `x0, y0, x1, y1`; subpaths outside it are left out.
    pub picture: [f64; 4],
    /// Every segment of every layer, in device pixels.
    pub curves: Vec<Curve>,
    /// Every subpath of every layer.
    pub subpaths: Vec<SubpathCurves>,
    /// The layers, in painter's order.
    pub layers: Vec<FillLayer>,
    /// The clipped rows of layers, in order. A clip that covers nothing of the picture
    /// (every part of a level left out) leaves out the shapes it clips.
    pub clips: Vec<ClipRun>,
    /// The groups and their masks' runs, in the order they begin (a group before those
    /// inside it, whose layers lie inside its own, and before its masks). Groups of
    /// opacity 1 without a mask have none, and those of opacity 0 leave their shapes out.
    pub groups: Vec<GroupRun>,
    /// The stops of every gradient.
    pub stops: Vec<PlannedStop>,
}

/// A picture without bounds: nothing is left out.
const EVERYWHERE: [f64; 4] = [
    f64::NEG_INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::INFINITY,
];

impl Default for FillPlan {
    fn default() -> Self {
        FillPlan {
            picture: EVERYWHERE,
            curves: Vec::new(),
            subpaths: Vec::new(),
            layers: Vec::new(),
            clips: Vec::new(),
            groups: Vec::new(),
            stops: Vec::new(),
        }
    }
}

/// One triangle fan of the stencil pass: `vertex_count` vertices of the positions buffer
/// from `first_vertex` on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FanDraw {
    /// Its first vertex (the fan's centre).
    pub first_vertex: u32,
    /// Its vertices.
    pub vertex_count: u32,
}

/// Plans the fills of `shapes`, mapped to device pixels by `view` after each shape's own
/// transform. Shapes are validated first ([`validate_shapes`]); layers that paint nothing
/// (no subpaths, zero alpha, zero stroke width) are left out. (Planning the shapes on
/// both cores and joining the plans was tried: slower, the allocator's work per curve
/// dominates.)
pub fn plan_fills(shapes: &[Shape], view: &Transform) -> Result<FillPlan, ShapeError> {
    plan_fills_within(shapes, view, EVERYWHERE)
}

/// [`plan_fills`] for a picture that shows only `picture` (`x0, y0, x1, y1` in pixels):
/// subpaths whose control points all lie on one side of it, outside, are left out. That
/// changes no pixel of it — a subpath's winding number is 0 outside the bounds of its
/// control points, which hold the curves and the fan's closing edge — and it keeps
/// content far outside the picture (a mask's frame in icon files, say) from pushing
/// coordinates past what f32 tessellates at the tolerance.
///
/// ```
/// use curvetess::packing::fill::plan_fills_within;
/// use curvetess::path::{Fill, Path, Segment, Shape, Subpath, Transform};
/// let square = |x: f64| Subpath {
///     start: [x, 0.0],
///     segments: [[x + 4.0, 0.0], [x + 4.0, 4.0], [x, 4.0]].map(|to| Segment::Line { to }).to_vec(),
///     closed: true,
/// };
/// let shapes = [Shape::filled(Path { subpaths: vec![square(0.0), square(1e7)] }, Fill::default())];
/// let plan = plan_fills_within(&shapes, &Transform::IDENTITY, [0.0, 0.0, 16.0, 16.0]).unwrap();
/// assert_eq!(plan.subpaths.len(), 1);
/// assert_eq!(plan.layers[0].bounds, [0.0, 0.0, 4.0, 4.0]);
/// ```
pub fn plan_fills_within(
    shapes: &[Shape],
    view: &Transform,
    picture: [f64; 4],
) -> Result<FillPlan, ShapeError> {
    plan_fills_with(shapes, view, picture, StrokeExpansion::Device)
}

/// [`plan_fills_within`], the strokes expanded where `strokes` says.
pub fn plan_fills_with(
    shapes: &[Shape],
    view: &Transform,
    picture: [f64; 4],
    strokes: StrokeExpansion,
) -> Result<FillPlan, ShapeError> {
    validate_shapes(shapes)?;
    let mut plan = FillPlan {
        picture,
        ..Default::default()
    };
    let how = HowPlanned { view, strokes };
    plan.plan_rows(shapes, how, None)?;
    Ok(plan)
}

/// What every shape of a plan is planned with.
#[derive(Clone, Copy)]
struct HowPlanned<'v> {
    view: &'v Transform,
    strokes: StrokeExpansion,
}

/// A group whose shapes are being planned.
struct OpenGroup {
    /// The model's group.
    group: Arc<Group>,
    /// Where the plan stood before it, to take it back when its mask covers nothing.
    marks: PlanMarks,
    /// The shape it was entered for: its mask's layers are named by it.
    owner: usize,
    /// Its run in [`FillPlan::groups`]; `None` for a group of opacity 1, which needs no
    /// layer of its own.
    run: Option<usize>,
    /// Of opacity 0: its shapes are left out.
    hidden: bool,
}

/// How long a plan's lists were, to take back what a clipped run or a group added.
#[derive(Clone, Copy, Debug)]
struct PlanMarks {
    curves: usize,
    subpaths: usize,
    layers: usize,
    clips: usize,
    groups: usize,
    stops: usize,
}

/// Appends the layers of shape `index` to `plan`.
fn plan_shape(
    plan: &mut FillPlan,
    index: usize,
    shape: &Shape,
    view: &Transform,
    strokes: StrokeExpansion,
) -> Result<(), ShapeError> {
    let to_pixels = view.then_after(&shape.transform);
    if let Some(fill) = &shape.fill
        && let Some(paint) = plan.layer_paint(&fill.paint, fill.opacity, &to_pixels)
    {
        plan.push_layer(
            index,
            LayerPart::Fill,
            fill.rule,
            paint,
            &shape.path,
            &to_pixels,
        )
        .map_err(|problem| site_error(shape, index, problem))?;
    }
    if let Some(stroke) = &shape.stroke {
        let paint = plan.layer_paint(&stroke.paint, stroke.opacity, &to_pixels);
        if let Some(paint) = paint.filter(|_| stroke.width > 0.0) {
            match strokes {
                StrokeExpansion::HostOutline => {
                    let outline = stroke_outline(&shape.path, stroke, to_pixels.max_scale())
                        .map_err(|problem| site_error(shape, index, problem))?;
                    plan.push_layer(
                        index,
                        LayerPart::Stroke,
                        FillRule::NonZero,
                        paint,
                        &outline,
                        &to_pixels,
                    )
                    .map_err(|problem| site_error(shape, index, problem))?;
                }
                StrokeExpansion::Device => {
                    // A singular map squashes the stroke onto a line: nothing to paint.
                    if let Some(how) = layer_stroke(stroke, &to_pixels) {
                        let dashed;
                        let path = match &stroke.dash {
                            Some(dash) => {
                                dashed = dash_path(&shape.path, dash, to_pixels.max_scale())
                                    .map_err(|problem| site_error(shape, index, problem))?;
                                &dashed
                            }
                            None => &shape.path,
                        };
                        plan.push_stroke_layer(index, paint, path, &to_pixels, how)
                            .map_err(|problem| site_error(shape, index, problem))?;
                    }
                }
            }
        }
    }
    Ok(())
}

fn site_error(shape: &Shape, index: usize, problem: String) -> ShapeError {
    ShapeError {
        site: ShapeSite {
            shape: index,
            id: shape.id.clone(),
            subpath: None,
            segment: None,
        },
        problem,
    }
}

impl FillPlan {
    /// Starts a row of shapes under `clip` with the layers of its parts, for shape
    /// `shape`: where the plan stood before, for [`FillPlan::close_clip_run`]. `None`
    /// when a level of it reaches nothing of the picture: then nothing is started, and
    /// the row's shapes paint nothing.
    fn open_clip_run(
        &mut self,
        shape: usize,
        owner: &Shape,
        clip: &Clip,
        view: &Transform,
    ) -> Result<Option<PlanMarks>, ShapeError> {
        let marks = self.marks();
        let mut levels = Vec::new();
        for level in clip.levels() {
            let first = self.layers.len();
            for part in &level.parts {
                let to_pixels = view.then_after(&part.transform);
                self.push_layer(
                    shape,
                    LayerPart::Clip,
                    part.rule,
                    LayerPaint::Solid([0.0; 4]),
                    &part.path,
                    &to_pixels,
                )
                .map_err(|problem| site_error(owner, shape, format!("clip: {problem}")))?;
            }
            if self.layers.len() == first {
                self.roll_back(marks);
                return Ok(None);
            }
            levels.push(first..self.layers.len());
        }
        let after = self.layers.len();
        self.clips.push(ClipRun {
            levels,
            layers: after..after,
        });
        Ok(Some(marks))
    }

    /// Appends the layers of `shapes` in rows: of a clip, of a group, or of neither. Their
    /// layers name the shapes by their index, or all by `owner` (a mask's shapes, by the
    /// shape whose group the mask is on).
    fn plan_rows(
        &mut self,
        shapes: &[Shape],
        how: HowPlanned<'_>,
        owner: Option<usize>,
    ) -> Result<(), ShapeError> {
        // The open row of clipped shapes: where it started, or `None` when its clip
        // covers nothing of the picture (its shapes are left out).
        let mut run: Option<Option<PlanMarks>> = None;
        // The open groups, outermost first.
        let mut groups: Vec<OpenGroup> = Vec::new();
        for (at, shape) in shapes.iter().enumerate() {
            let index = owner.unwrap_or(at);
            let new_groups = at == 0 || !shape.same_group(&shapes[at - 1]);
            if new_groups || !shape.same_clip(&shapes[at - 1]) {
                // A clipped row lies inside one group.
                if let Some(Some(marks)) = run.take() {
                    self.close_clip_run(marks);
                }
                if new_groups {
                    self.enter_groups(&mut groups, shape, index, how)?;
                }
                if let Some(clip) = &shape.clip {
                    run = Some(self.open_clip_run(index, shape, clip, how.view)?);
                }
            }
            if matches!(run, Some(None)) || groups.iter().any(|g| g.hidden) {
                continue;
            }
            plan_shape(self, index, shape, how.view, how.strokes)?;
        }
        if let Some(Some(marks)) = run {
            self.close_clip_run(marks);
        }
        self.leave_groups(&mut groups, 0, how)
    }

    /// Leaves the open groups that `shape` (shape `index`) does not lie in and enters
    /// those it does.
    fn enter_groups(
        &mut self,
        open: &mut Vec<OpenGroup>,
        shape: &Shape,
        index: usize,
        how: HowPlanned<'_>,
    ) -> Result<(), ShapeError> {
        let chain = shape.group.as_ref().map(Group::chain).unwrap_or_default();
        let kept = open
            .iter()
            .zip(&chain)
            .take_while(|(o, g)| Arc::ptr_eq(&o.group, g))
            .count();
        self.leave_groups(open, kept, how)?;
        for group in &chain[kept..] {
            let marks = self.marks();
            let hidden = group.opacity <= 0.0;
            // A group of opacity 1 without a mask changes nothing: no layer.
            let run = (!hidden && (group.opacity < 1.0 || group.mask.is_some())).then(|| {
                let at = self.layers.len();
                self.groups.push(GroupRun {
                    opacity: group.opacity,
                    layers: at..at,
                    masks: Vec::new(),
                    mask: None,
                });
                self.groups.len() - 1
            });
            open.push(OpenGroup {
                group: Arc::clone(group),
                marks,
                owner: index,
                run,
                hidden,
            });
        }
        Ok(())
    }

    /// Closes the open groups past the first `keep`, innermost first, each followed by
    /// the runs of its mask's levels. A group that paints nothing, or whose mask covers
    /// nothing of the picture, is taken back with the runs inside it.
    fn leave_groups(
        &mut self,
        open: &mut Vec<OpenGroup>,
        keep: usize,
        how: HowPlanned<'_>,
    ) -> Result<(), ShapeError> {
        while open.len() > keep {
            let Some(closing) = open.pop() else { break };
            let Some(run) = closing.run else { continue };
            let end = self.layers.len();
            self.groups[run].layers.end = end;
            if self.groups[run].layers.is_empty() {
                self.roll_back(closing.marks);
                continue;
            }
            for mask in closing.group.mask.iter().flat_map(|m| m.levels()) {
                let at = self.layers.len();
                self.groups.push(GroupRun {
                    opacity: 1.0,
                    layers: at..at,
                    masks: Vec::new(),
                    mask: Some(mask.kind),
                });
                let mask_run = self.groups.len() - 1;
                self.plan_rows(&mask.shapes, how, Some(closing.owner))?;
                self.groups[mask_run].layers.end = self.layers.len();
                if self.groups[mask_run].layers.is_empty() {
                    // Nothing of the mask reaches the picture: nothing shows.
                    self.roll_back(closing.marks);
                    break;
                }
                self.groups[run].masks.push(mask_run);
            }
        }
        Ok(())
    }

    /// Ends the row of clipped shapes started at `marks`: its clip's layers are taken
    /// back when none of its shapes paints anything.
    fn close_clip_run(&mut self, marks: PlanMarks) {
        let end = self.layers.len();
        let run = self.clips.last_mut().expect("an open run");
        run.layers.end = end;
        if run.layers.is_empty() {
            self.clips.pop();
            self.roll_back(marks);
        }
    }

    fn marks(&self) -> PlanMarks {
        PlanMarks {
            curves: self.curves.len(),
            subpaths: self.subpaths.len(),
            layers: self.layers.len(),
            clips: self.clips.len(),
            groups: self.groups.len(),
            stops: self.stops.len(),
        }
    }

    fn roll_back(&mut self, marks: PlanMarks) {
        self.curves.truncate(marks.curves);
        self.subpaths.truncate(marks.subpaths);
        self.layers.truncate(marks.layers);
        self.clips.truncate(marks.clips);
        self.groups.truncate(marks.groups);
        self.stops.truncate(marks.stops);
    }

    /// The layer whose subpaths hold curve `curve` of [`FillPlan::curves`].
    pub fn layer_of_curve(&self, curve: usize) -> Option<&FillLayer> {
        self.layers.iter().find(|layer| {
            self.subpaths[layer.subpaths.clone()]
                .iter()
                .any(|s| s.curves.contains(&curve))
        })
    }

    /// The layer paint of `paint` at `opacity` on a shape mapped to pixels by
    /// `to_pixels` (its gradient's stops appended to [`FillPlan::stops`]); `None` when it
    /// paints nothing.
    fn layer_paint(
        &mut self,
        paint: &Paint,
        opacity: f64,
        to_pixels: &Transform,
    ) -> Option<LayerPaint> {
        match paint {
            Paint::Solid(c) => {
                let colour = c.premultiplied(opacity);
                (colour[3] > 0.0).then_some(LayerPaint::Solid(colour))
            }
            Paint::Gradient(g) => {
                let stops: Vec<PlannedStop> = g
                    .stops
                    .iter()
                    .map(|s| {
                        let [r, gr, b, a] = s.color.0;
                        PlannedStop {
                            offset: s.offset,
                            colour: [r, gr, b, a * opacity],
                        }
                    })
                    .collect();
                if stops.iter().all(|s| s.colour[3] <= 0.0) {
                    return None;
                }
                // Validation made sure the gradient's transform is invertible; the view's
                // and the shape's are, or nothing of the shape has an area to paint.
                let from_pixels = to_pixels.then_after(&g.transform).inverse()?;
                // A map the shader's f32 cannot hold paints nothing visible anyway: its
                // shape is squashed to a line.
                if from_pixels
                    .0
                    .iter()
                    .any(|v| v.is_nan() || v.abs() >= f32::MAX as f64)
                {
                    return None;
                }
                let first = self.stops.len();
                self.stops.extend(stops);
                Some(LayerPaint::Gradient(LayerGradient {
                    kind: g.kind,
                    spread: g.spread,
                    from_pixels,
                    stops: first..self.stops.len(),
                }))
            }
        }
    }

    fn push_layer(
        &mut self,
        shape: usize,
        part: LayerPart,
        rule: FillRule,
        paint: LayerPaint,
        path: &Path,
        to_pixels: &Transform,
    ) -> Result<(), String> {
        if let Some(pushed) = self.push_subpaths(path, to_pixels, 0.0, false)? {
            self.layers.push(FillLayer {
                shape,
                part,
                rule,
                paint,
                subpaths: pushed.subpaths,
                bounds: pushed.bounds,
                stroke: None,
            });
        }
        Ok(())
    }

    /// A stroke layer expanded on the device: its subpaths are `path`'s, closed ones with
    /// their closing line.
    fn push_stroke_layer(
        &mut self,
        shape: usize,
        paint: LayerPaint,
        path: &Path,
        to_pixels: &Transform,
        how: LayerStroke,
    ) -> Result<(), String> {
        if let Some(pushed) = self.push_subpaths(path, to_pixels, how.reach_px, true)? {
            self.layers.push(FillLayer {
                shape,
                part: LayerPart::Stroke,
                rule: FillRule::NonZero,
                paint,
                subpaths: pushed.subpaths,
                bounds: pushed.bounds,
                stroke: Some(how),
            });
        }
        Ok(())
    }

    /// Appends the subpaths of `path` in pixels that reach the picture (their control
    /// points' bounds grown by `reach` pixels), one curve per segment (`closing`: with a
    /// closed subpath's closing line, where its end is not its start); their range and
    /// bounds, `None` when none does.
    fn push_subpaths(
        &mut self,
        path: &Path,
        to_pixels: &Transform,
        reach: f64,
        closing: bool,
    ) -> Result<Option<PushedSubpaths>, String> {
        let first_subpath = self.subpaths.len();
        let mut bounds = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let grow = |bounds: &mut [f64; 4], p: Point| {
            *bounds = [
                bounds[0].min(p[0]),
                bounds[1].min(p[1]),
                bounds[2].max(p[0]),
                bounds[3].max(p[1]),
            ];
        };
        let picture = self.picture;
        // One subpath's segments in pixels, kept across subpaths.
        let mut in_pixels: Vec<Segment> = Vec::new();
        for subpath in &path.subpaths {
            // A stroke's closed subpath of one point ("M x y Z") is a dot or a square, as
            // its caps say; a fill's, or an open one, is nothing.
            let dot = closing && subpath.closed && subpath.segments.is_empty();
            if subpath.segments.is_empty() && !dot {
                continue;
            }
            let start = to_pixels.apply(subpath.start);
            let mut own = [start[0], start[1], start[0], start[1]];
            in_pixels.clear();
            let close = (closing && subpath.closed && (dot || subpath.end() != subpath.start))
                .then_some(Segment::Line { to: subpath.start });
            for seg in subpath.segments.iter().chain(&close) {
                let seg = seg.transformed(to_pixels);
                seg.points().for_each(|p| grow(&mut own, p));
                in_pixels.push(seg);
            }
            let own = [
                own[0] - reach,
                own[1] - reach,
                own[2] + reach,
                own[3] + reach,
            ];
            // Left out before any curve is made: it changes no pixel of the picture.
            let outside = own[2] < picture[0]
                || own[0] > picture[2]
                || own[3] < picture[1]
                || own[1] > picture[3];
            if outside {
                continue;
            }
            let first_curve = self.curves.len();
            let mut from = start;
            for seg in &in_pixels {
                let mut points = [from; 4];
                let mut n = 1;
                for p in seg.points() {
                    points[n] = p;
                    n += 1;
                }
                let curve = match *seg {
                    Segment::Conic { weight, .. } => {
                        Curve::plane_rational_bezier(&points[..n], &[1.0, weight, 1.0])
                    }
                    _ => Curve::plane_bezier(&points[..n]),
                }
                .map_err(|e| format!("a segment in pixels: {e}"))?;
                self.curves.push(curve);
                from = seg.end();
            }
            for corner in [[own[0], own[1]], [own[2], own[3]]] {
                grow(&mut bounds, corner);
            }
            self.subpaths.push(SubpathCurves {
                curves: first_curve..self.curves.len(),
                closed: subpath.closed,
            });
        }
        Ok(
            (self.subpaths.len() > first_subpath).then_some(PushedSubpaths {
                subpaths: first_subpath..self.subpaths.len(),
                bounds,
            }),
        )
    }
}

/// Subpaths appended to a plan: their range in [`FillPlan::subpaths`], their bounds.
struct PushedSubpaths {
    subpaths: Range<usize>,
    bounds: [f64; 4],
}

/// How the device expands `stroke` on a shape mapped to pixels by `to_pixels`; `None`
/// when the map is singular (or beyond f64), which squashes the stroke to nothing.
fn layer_stroke(stroke: &Stroke, to_pixels: &Transform) -> Option<LayerStroke> {
    let [a, b, c, d, e, f] = to_pixels.0;
    let det = a * d - b * c;
    let scale = det.abs().sqrt();
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let from_expansion = Transform([a / scale, b / scale, c / scale, d / scale, e, f]);
    let to_expansion = from_expansion.inverse()?;
    let half_width_px = 0.5 * stroke.width * to_pixels.max_scale();
    let join_reach = match stroke.join {
        LineJoin::Miter => stroke.miter_limit.max(1.0),
        LineJoin::Round | LineJoin::Bevel => 1.0,
    };
    let cap_reach = match stroke.cap {
        LineCap::Square => std::f64::consts::SQRT_2,
        LineCap::Butt | LineCap::Round => 1.0,
    };
    // The expansion's mitres at smooth vertices stand up to 0.1 expansion units past the
    // half width (`SMOOTH_PX` of `shaders/stroke_expand.comp`), which the map stretches
    // by up to this much.
    let stretch = to_pixels.max_scale() / scale;
    Some(LayerStroke {
        to_expansion,
        from_expansion,
        half_width: 0.5 * stroke.width * scale,
        half_width_px,
        // And a pixel more for the f32 expansion's rounding: the cover rectangle must hold
        // every triangle, or the stencil would stay set outside it.
        reach_px: half_width_px * join_reach.max(cap_reach) + 0.1 * stretch + 1.0,
        join: stroke.join,
        miter_limit: stroke.miter_limit,
        cap: stroke.cap,
    })
}

/// The fans of every subpath of `plan`, from the first vertex and vertex count of each of
/// its curves as the tessellator reports them: one run from the subpath's first curve's
/// first vertex to its last curve's end.
pub fn fan_draws(plan: &FillPlan, curve_first: &[u32], curve_count: &[u32]) -> Vec<FanDraw> {
    plan.subpaths
        .iter()
        .map(|s| {
            let first = curve_first[s.curves.start];
            let last = s.curves.end - 1;
            FanDraw {
                first_vertex: first,
                vertex_count: curve_first[last] + curve_count[last] - first,
            }
        })
        .collect()
}

/// The dashes of `path` (open subpaths, cut by arc length in user units);
/// `pixels_per_unit` sets how finely curves are measured. Without feature `strokes` there
/// is no dasher, and dashed strokes are refused.
#[cfg(not(feature = "strokes"))]
pub fn dash_path(_: &Path, _: &crate::path::Dash, _: f64) -> Result<Path, String> {
    Err("stroke.dash: this build of curvetess has no dasher (feature `strokes`)".into())
}

/// The dashes of `path` (open subpaths, cut by arc length in user units, by
/// tiny-skia-path's dasher, as resvg cuts them); `pixels_per_unit` sets how finely curves
/// are measured.
#[cfg(feature = "strokes")]
pub fn dash_path(
    path: &Path,
    dash: &crate::path::Dash,
    pixels_per_unit: f64,
) -> Result<Path, String> {
    // Conics within a twentieth of a pixel, as the outlines take them.
    let Some(source) = path.to_tiny_skia(0.05 / pixels_per_unit) else {
        return Ok(Path::default());
    };
    let mut array: Vec<f32> = dash.array.iter().map(|&v| v as f32).collect();
    if array.len() % 2 == 1 {
        array.extend_from_within(..);
    }
    let pattern = tiny_skia_path::StrokeDash::new(array, dash.offset as f32)
        .ok_or("stroke.dash: tiny-skia refuses the dash pattern")?;
    Ok(source
        .dash(&pattern, pixels_per_unit as f32)
        .map(|dashed| Path::from_tiny_skia(&dashed))
        .unwrap_or_default())
}

/// The outline of `path` stroked with `stroke`: without feature `strokes` there is no
/// stroker, and stroked shapes are refused.
#[cfg(not(feature = "strokes"))]
pub fn stroke_outline(_: &Path, _: &Stroke, _: f64) -> Result<Path, String> {
    Err("stroke: this build of curvetess has no stroker (feature `strokes`)".into())
}

/// The outline of `path` stroked with `stroke`, in user units; `pixels_per_unit` sets how
/// finely the stroker approximates offset curves.
#[cfg(feature = "strokes")]
pub fn stroke_outline(path: &Path, stroke: &Stroke, pixels_per_unit: f64) -> Result<Path, String> {
    use crate::path::{LineCap, LineJoin};
    // Conics within a twentieth of a pixel (tiny-skia's stroker takes the rest as quads).
    let Some(source) = path.to_tiny_skia(0.05 / pixels_per_unit) else {
        return Ok(Path::default());
    };
    let scale = pixels_per_unit as f32;
    let source = match &stroke.dash {
        Some(dash) => {
            match dash_path(path, dash, pixels_per_unit)?.to_tiny_skia(0.05 / pixels_per_unit) {
                Some(dashed) => dashed,
                None => return Ok(Path::default()),
            }
        }
        None => source,
    };
    let params = tiny_skia_path::Stroke {
        width: stroke.width as f32,
        miter_limit: stroke.miter_limit as f32,
        line_cap: match stroke.cap {
            LineCap::Butt => tiny_skia_path::LineCap::Butt,
            LineCap::Round => tiny_skia_path::LineCap::Round,
            LineCap::Square => tiny_skia_path::LineCap::Square,
        },
        line_join: match stroke.join {
            LineJoin::Miter => tiny_skia_path::LineJoin::Miter,
            LineJoin::Round => tiny_skia_path::LineJoin::Round,
            LineJoin::Bevel => tiny_skia_path::LineJoin::Bevel,
        },
        dash: None,
    };
    Ok(source
        .stroke(&params, scale)
        .map(|outline| Path::from_tiny_skia(&outline))
        .unwrap_or_default())
}

#[cfg(test)]
mod tests;
