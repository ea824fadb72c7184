//! Vector content: paths of chained segments grouped into filled and stroked shapes, as
//! SVG files and font outlines describe them.
//!
//! A [`Path`] is a list of [`Subpath`]s; each starts at a point and chains [`Segment`]s
//! (lines, quadratic and cubic Béziers, and rational quadratics for exact conics and
//! elliptical [`Arc`]s), and is
//! open or closed. A [`Shape`] is a path with an optional [`Fill`] and an optional
//! [`Stroke`] under an affine [`Transform`], optionally painted only inside a [`Clip`].
//! [`validate_shapes`] checks them before anything
//! is packed: every number finite, weights positive, widths and limits in range, and each
//! refusal names the shape, subpath and segment.
//!
//! Fills reach the GPU as curves of the same adaptive tessellation that strokes use
//! (`packing::fill`), in device pixels, so the pixel tolerance holds for them too.
//!
//! ```
//! use curvetess::path::{Fill, Path, Segment, Shape, Subpath};
//! let square = Subpath {
//!     start: [0.0, 0.0],
//!     segments: vec![
//!         Segment::Line { to: [10.0, 0.0] },
//!         Segment::Line { to: [10.0, 10.0] },
//!         Segment::Line { to: [0.0, 10.0] },
//!     ],
//!     closed: true,
//! };
//! let shape = Shape::filled(Path { subpaths: vec![square] }, Fill::default());
//! curvetess::path::validate_shapes(&[shape]).unwrap();
//! ```

mod arc;
mod validate;
pub use arc::Arc;
pub(crate) use validate::segment_problem;
pub use validate::{ShapeError, ShapeSite, validate_shapes};

/// A point in the plane.
pub type Point = [f64; 2];

/// One piece of a subpath, from the end of the previous one (or the subpath's start).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// A straight line.
    Line {
        /// Its end.
        to: Point,
    },
    /// A quadratic Bézier.
    Quad {
        /// Its control point.
        ctrl: Point,
        /// Its end.
        to: Point,
    },
    /// A cubic Bézier.
    Cubic {
        /// Its first control point.
        ctrl1: Point,
        /// Its second control point.
        ctrl2: Point,
        /// Its end.
        to: Point,
    },
    /// A rational quadratic Bézier with end weights 1 and middle weight `weight`: an
    /// ellipse arc for `weight < 1` (`cos` of half the arc's angle for a circle), a
    /// parabola for 1, a hyperbola above.
    Conic {
        /// Its control point.
        ctrl: Point,
        /// Its end.
        to: Point,
        /// The control point's weight (positive).
        weight: f64,
    },
}

impl Segment {
    /// Where the segment ends.
    pub fn end(&self) -> Point {
        match *self {
            Segment::Line { to }
            | Segment::Quad { to, .. }
            | Segment::Cubic { to, .. }
            | Segment::Conic { to, .. } => to,
        }
    }

    /// Its points after the start: control points, then the end.
    pub fn points(&self) -> impl Iterator<Item = Point> {
        let (points, n) = match *self {
            Segment::Line { to } => ([to; 3], 1),
            Segment::Quad { ctrl, to } | Segment::Conic { ctrl, to, .. } => ([ctrl, to, to], 2),
            Segment::Cubic { ctrl1, ctrl2, to } => ([ctrl1, ctrl2, to], 3),
        };
        points.into_iter().take(n)
    }

    /// The same segment with every point mapped by `t` (Béziers and rational Béziers keep
    /// their form under affine maps).
    pub fn transformed(&self, t: &Transform) -> Segment {
        let m = |p: Point| t.apply(p);
        match *self {
            Segment::Line { to } => Segment::Line { to: m(to) },
            Segment::Quad { ctrl, to } => Segment::Quad {
                ctrl: m(ctrl),
                to: m(to),
            },
            Segment::Cubic { ctrl1, ctrl2, to } => Segment::Cubic {
                ctrl1: m(ctrl1),
                ctrl2: m(ctrl2),
                to: m(to),
            },
            Segment::Conic { ctrl, to, weight } => Segment::Conic {
                ctrl: m(ctrl),
                to: m(to),
                weight,
            },
        }
    }

    /// Its kind, as messages name it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Segment::Line { .. } => "line",
            Segment::Quad { .. } => "quad",
            Segment::Cubic { .. } => "cubic",
            Segment::Conic { .. } => "conic",
        }
    }
}

/// A start point and the segments chained from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Subpath {
    /// Where it starts.
    pub start: Point,
    /// Its segments, each from the previous one's end.
    pub segments: Vec<Segment>,
    /// Whether a line joins the last end back to the start (for strokes: joined there,
    /// not capped). Fills close every subpath either way.
    pub closed: bool,
}

impl Subpath {
    /// Where the last segment ends (the start when there is none).
    pub fn end(&self) -> Point {
        self.segments.last().map_or(self.start, Segment::end)
    }
}

/// Subpaths drawn as one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Path {
    /// Its subpaths.
    pub subpaths: Vec<Subpath>,
}

impl Path {
    /// The number of segments of all subpaths.
    pub fn segment_count(&self) -> usize {
        self.subpaths.iter().map(|s| s.segments.len()).sum()
    }
}

/// An affine map `(x, y) ↦ (a·x + c·y + e, b·x + d·y + f)`, in SVG's order
/// `[a, b, c, d, e, f]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform(pub [f64; 6]);

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);

    /// Scales by `sx`, `sy`, then translates by `tx`, `ty`.
    pub fn scale_translate(sx: f64, sy: f64, tx: f64, ty: f64) -> Transform {
        Transform([sx, 0.0, 0.0, sy, tx, ty])
    }

    /// Maps `p`.
    pub fn apply(&self, p: Point) -> Point {
        let [a, b, c, d, e, f] = self.0;
        [a * p[0] + c * p[1] + e, b * p[0] + d * p[1] + f]
    }

    /// `self` after `inner`: the map `p ↦ self(inner(p))`.
    pub fn then_after(&self, inner: &Transform) -> Transform {
        let [a, b, c, d, e, f] = self.0;
        let [a2, b2, c2, d2, e2, f2] = inner.0;
        Transform([
            a * a2 + c * b2,
            b * a2 + d * b2,
            a * c2 + c * d2,
            b * c2 + d * d2,
            a * e2 + c * f2 + e,
            b * e2 + d * f2 + f,
        ])
    }

    /// The inverse map, `None` when the map is singular.
    pub fn inverse(&self) -> Option<Transform> {
        let [a, b, c, d, e, f] = self.0;
        let det = a * d - b * c;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let (ia, ib, ic, id) = (d / det, -b / det, -c / det, a / det);
        Some(Transform([
            ia,
            ib,
            ic,
            id,
            -(ia * e + ic * f),
            -(ib * e + id * f),
        ]))
    }

    /// The largest factor by which the map stretches a length (the larger singular value).
    pub fn max_scale(&self) -> f64 {
        let [a, b, c, d, _, _] = self.0;
        let p = (a * a + b * b + c * c + d * d) / 2.0;
        let q = ((a * a + b * b - c * c - d * d) / 2.0).hypot(a * c + b * d);
        (p + q).sqrt()
    }
}

/// Which points a fill covers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FillRule {
    /// Points whose winding number is not zero (SVG's default).
    #[default]
    NonZero,
    /// Points whose winding number is odd.
    EvenOdd,
}

/// A solid colour: sRGB-encoded channels and straight alpha, each in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color(pub [f64; 4]);

impl Color {
    /// Opaque black.
    pub const BLACK: Color = Color([0.0, 0.0, 0.0, 1.0]);

    /// An opaque colour from 8-bit channels.
    pub fn rgb8(r: u8, g: u8, b: u8) -> Color {
        Color([r as f64 / 255.0, g as f64 / 255.0, b as f64 / 255.0, 1.0])
    }

    /// The colour with its alpha multiplied by `opacity`, premultiplied, as the blend
    /// stage takes it (sRGB-encoded channels, composited without linearisation as SVG
    /// renderers and browsers do).
    pub fn premultiplied(&self, opacity: f64) -> [f32; 4] {
        let [r, g, b, a] = self.0;
        let a = a * opacity;
        [(r * a) as f32, (g * a) as f32, (b * a) as f32, a as f32]
    }
}

/// How a gradient continues beyond its ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Spread {
    /// The end colours extend (SVG's default).
    #[default]
    Pad,
    /// The gradient repeats mirrored.
    Reflect,
    /// The gradient repeats.
    Repeat,
}

/// One colour of a gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientStop {
    /// Where along the gradient, in [0, 1], not below the previous stop's.
    pub offset: f64,
    /// The colour there (interpolated unpremultiplied, as SVG says).
    pub color: Color,
}

/// The geometry of a gradient, in its own coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GradientKind {
    /// Colour by the projection on the line from `start` (offset 0) to `end` (1).
    Linear {
        /// Where offset 0 lies.
        start: Point,
        /// Where offset 1 lies.
        end: Point,
    },
    /// Colour by the circle, interpolated from the focal circle (offset 0) to the end
    /// circle (offset 1), that passes through the point.
    Radial {
        /// The end circle's centre.
        centre: Point,
        /// Its radius.
        radius: f64,
        /// The focal circle's centre.
        focus: Point,
        /// Its radius.
        focus_radius: f64,
    },
}

impl GradientKind {
    /// Every number of the geometry with its field's name (`start[0]`, `radius`, …), for
    /// the checks that name what they refuse.
    pub(crate) fn named_numbers(&self) -> Vec<(&'static str, f64)> {
        match *self {
            GradientKind::Linear { start, end } => vec![
                ("start[0]", start[0]),
                ("start[1]", start[1]),
                ("end[0]", end[0]),
                ("end[1]", end[1]),
            ],
            GradientKind::Radial {
                centre,
                radius,
                focus,
                focus_radius,
            } => vec![
                ("centre[0]", centre[0]),
                ("centre[1]", centre[1]),
                ("radius", radius),
                ("focus[0]", focus[0]),
                ("focus[1]", focus[1]),
                ("focus_radius", focus_radius),
            ],
        }
    }
}

/// A linear or radial gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradient {
    /// Its geometry.
    pub kind: GradientKind,
    /// Its colours, at least one.
    pub stops: Vec<GradientStop>,
    /// Beyond its ends.
    pub spread: Spread,
    /// Maps the gradient's coordinates to the shape's user units (invertible).
    pub transform: Transform,
}

/// What paints a fill or a stroke.
#[derive(Clone, Debug, PartialEq)]
pub enum Paint {
    /// One colour.
    Solid(Color),
    /// A gradient, evaluated per pixel in the fragment shader.
    Gradient(Gradient),
}

impl From<Color> for Paint {
    fn from(c: Color) -> Paint {
        Paint::Solid(c)
    }
}

/// How a shape's inside is painted.
#[derive(Clone, Debug, PartialEq)]
pub struct Fill {
    /// The paint.
    pub paint: Paint,
    /// Multiplies the paint's alpha, in [0, 1].
    pub opacity: f64,
    /// Which points are inside.
    pub rule: FillRule,
}

impl Default for Fill {
    /// Opaque black, nonzero: SVG's default fill.
    fn default() -> Self {
        Fill {
            paint: Paint::Solid(Color::BLACK),
            opacity: 1.0,
            rule: FillRule::NonZero,
        }
    }
}

/// How the segments of a stroke meet at corners.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LineJoin {
    /// Outer edges extended to their intersection, bevelled past the miter limit
    /// (SVG's default).
    #[default]
    Miter,
    /// A circular arc.
    Round,
    /// A straight cut.
    Bevel,
}

/// How an open subpath's stroke ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LineCap {
    /// Square, at the end point (SVG's default).
    #[default]
    Butt,
    /// A half disc.
    Round,
    /// Square, half the width beyond the end point.
    Square,
}

/// A dash pattern along a stroke's arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Dash {
    /// Lengths of dashes and gaps in turn (an odd count repeats once, as SVG says); each
    /// non-negative, their sum positive.
    pub array: Vec<f64>,
    /// Where in the pattern the subpath starts.
    pub offset: f64,
}

/// How a shape's outline is painted.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// The paint.
    pub paint: Paint,
    /// Multiplies the paint's alpha, in [0, 1].
    pub opacity: f64,
    /// Width in user units (before the shape's transform, which scales it as SVG says).
    pub width: f64,
    /// Corners.
    pub join: LineJoin,
    /// The ratio of miter length to width beyond which a miter join is bevelled (≥ 1).
    pub miter_limit: f64,
    /// Ends of open subpaths.
    pub cap: LineCap,
    /// Dashes, if any.
    pub dash: Option<Dash>,
}

impl Default for Stroke {
    /// One unit wide, opaque black, miter joins with limit 4, butt caps: SVG's defaults.
    fn default() -> Self {
        Stroke {
            paint: Paint::Solid(Color::BLACK),
            opacity: 1.0,
            width: 1.0,
            join: LineJoin::Miter,
            miter_limit: 4.0,
            cap: LineCap::Butt,
            dash: None,
        }
    }
}

/// A path with its paints, drawn fill first, then stroke.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shape {
    /// The geometry, in user units.
    pub path: Path,
    /// Maps user units to the picture's units.
    pub transform: Transform,
    /// The fill, if any.
    pub fill: Option<Fill>,
    /// The stroke, if any.
    pub stroke: Option<Stroke>,
    /// A name for messages (an SVG element's id).
    pub id: Option<String>,
    /// The region it is painted in, if it is clipped. Shapes in a row that share one
    /// clip (the same `Arc`) are clipped together, with one clip made in the stencil.
    pub clip: Option<std::sync::Arc<Clip>>,
    /// The group it is painted in, if it lies in one with an opacity. Shapes in a row
    /// that share one group (the same `Arc`) are painted together into a layer of their
    /// own, which is then composited at the group's opacity.
    pub group: Option<std::sync::Arc<Group>>,
}

/// A group of shapes painted as one, as SVG's `opacity` on a group: its shapes are
/// painted over transparency into a layer of their own, and the layer is composited at
/// `opacity` (where they overlap, the lower shows through only as much as the upper
/// lets it, not once more for the group's opacity). A group lies `within` another where
/// that is given: its layer is painted into the other's.
///
/// ```
/// use curvetess::path::{Fill, Group, Path, Segment, Shape, Subpath};
/// use std::sync::Arc;
/// let square = |x: f64| Path {
///     subpaths: vec![Subpath {
///         start: [x, 0.0],
///         segments: [[x + 4.0, 0.0], [x + 4.0, 4.0], [x, 4.0]]
///             .map(|to| Segment::Line { to })
///             .to_vec(),
///         closed: true,
///     }],
/// };
/// // Two overlapping squares at half opacity together: their overlap is no darker.
/// let group = Arc::new(Group { opacity: 0.5, within: None, mask: None });
/// let shapes: Vec<Shape> = [0.0, 2.0]
///     .map(|x| Shape { group: Some(group.clone()), ..Shape::filled(square(x), Fill::default()) })
///     .to_vec();
/// assert!(shapes[0].same_group(&shapes[1]));
/// curvetess::path::validate_shapes(&shapes).unwrap();
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// How much of the layer shows, in [0, 1].
    pub opacity: f64,
    /// The group it lies in.
    pub within: Option<std::sync::Arc<Group>>,
    /// A mask the layer is multiplied by before it is composited, if any.
    pub mask: Option<std::sync::Arc<Mask>>,
}

/// A mask, as SVG's `mask` on a group: the picture of its shapes, drawn as any shapes
/// are (over transparency, in the picture's units), lets the group's layer through by
/// its luminance or its alpha at each pixel; and where it lies `within` another mask,
/// by that one's too.
///
/// ```
/// use curvetess::path::{Color, Fill, Group, Mask, MaskKind, Path, Segment, Shape, Subpath};
/// use std::sync::Arc;
/// let square = |x: f64, size: f64| Path {
///     subpaths: vec![Subpath {
///         start: [x, x],
///         segments: [[x + size, x], [x + size, x + size], [x, x + size]]
///             .map(|to| Segment::Line { to })
///             .to_vec(),
///         closed: true,
///     }],
/// };
/// // White lets everything through, so only the 4 × 4 corner of the square shows.
/// let white = Fill { paint: Color::rgb8(255, 255, 255).into(), ..Fill::default() };
/// let mask = Arc::new(Mask {
///     shapes: vec![Shape::filled(square(0.0, 4.0), white)],
///     kind: MaskKind::Luminance,
///     within: None,
/// });
/// let group = Arc::new(Group { opacity: 1.0, within: None, mask: Some(mask) });
/// let shape = Shape { group: Some(group), ..Shape::filled(square(0.0, 10.0), Fill::default()) };
/// curvetess::path::validate_shapes(&[shape]).unwrap();
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    /// What the mask's picture is drawn from (a mask's region, SVG's `x`, `y`, `width`
    /// and `height`, is a clip of each).
    pub shapes: Vec<Shape>,
    /// Which value of the picture lets the content through.
    pub kind: MaskKind,
    /// A mask the content lies within as well (SVG's `mask` on a `mask`).
    pub within: Option<std::sync::Arc<Mask>>,
}

/// How a mask's picture lets content through, as SVG's `mask-type`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MaskKind {
    /// By its luminance (`0.2126 R + 0.7152 G + 0.0722 B` of the encoded colour) times
    /// its alpha: white lets all through, black nothing.
    #[default]
    Luminance,
    /// By its alpha alone.
    Alpha,
}

impl Mask {
    /// The mask and those it lies within, innermost first: the masks whose product lets
    /// the content through.
    pub fn levels(&self) -> impl Iterator<Item = &Mask> {
        std::iter::successors(Some(self), |mask| mask.within.as_deref())
    }
}

impl Group {
    /// The groups from the outermost to this one.
    pub fn chain(self: &std::sync::Arc<Group>) -> Vec<&std::sync::Arc<Group>> {
        let mut chain: Vec<&std::sync::Arc<Group>> =
            std::iter::successors(Some(self), |g| g.within.as_ref()).collect();
        chain.reverse();
        chain
    }
}

/// A clip region, as SVG's `clip-path`: the union of its parts' interiors, each by its own
/// rule, and inside `within` as well where that is given (a `clipPath` that is itself
/// clipped, or a clipped element inside a clipped group).
///
/// ```
/// use curvetess::path::{Clip, ClipPart, Fill, FillRule, Path, Segment, Shape, Subpath, Transform};
/// use std::sync::Arc;
/// let square = |x: f64, size: f64| Path {
///     subpaths: vec![Subpath {
///         start: [x, x],
///         segments: [[x + size, x], [x + size, x + size], [x, x + size]]
///             .map(|to| Segment::Line { to })
///             .to_vec(),
///         closed: true,
///     }],
/// };
/// // The left half of a 10 × 10 square: a clip of one rectangle, scaled.
/// let clip = Arc::new(Clip {
///     parts: vec![ClipPart {
///         path: square(0.0, 1.0),
///         transform: Transform::scale_translate(5.0, 10.0, 0.0, 0.0),
///         rule: FillRule::NonZero,
///     }],
///     within: None,
/// });
/// let shape = Shape { clip: Some(clip), ..Shape::filled(square(0.0, 10.0), Fill::default()) };
/// curvetess::path::validate_shapes(&[shape]).unwrap();
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clip {
    /// The parts, whose union is the region (none: an empty region, which hides what it
    /// clips).
    pub parts: Vec<ClipPart>,
    /// A region the clip lies inside as well.
    pub within: Option<std::sync::Arc<Clip>>,
}

impl Clip {
    /// The clip and those it lies within, innermost first: the regions whose intersection
    /// it is.
    pub fn levels(&self) -> impl Iterator<Item = &Clip> {
        std::iter::successors(Some(self), |clip| clip.within.as_deref())
    }

    /// The same region mapped by `map` after the parts' own transforms (every level).
    pub fn mapped(&self, map: &Transform) -> Clip {
        Clip {
            parts: self
                .parts
                .iter()
                .map(|part| ClipPart {
                    transform: map.then_after(&part.transform),
                    ..part.clone()
                })
                .collect(),
            within: self
                .within
                .as_ref()
                .map(|within| std::sync::Arc::new(within.mapped(map))),
        }
    }
}

/// One path of a [`Clip`]: its interior by `rule`, under `transform` (user units to the
/// picture's units, as a shape's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClipPart {
    /// The geometry, in user units.
    pub path: Path,
    /// Maps user units to the picture's units.
    pub transform: Transform,
    /// Which points are inside (SVG's `clip-rule`).
    pub rule: FillRule,
}

impl Shape {
    /// Whether `self` and `other` are clipped by one clip (the same `Arc`), or neither is
    /// clipped: a row of such shapes is clipped together.
    pub fn same_clip(&self, other: &Shape) -> bool {
        match (&self.clip, &other.clip) {
            (Some(a), Some(b)) => std::sync::Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }

    /// Whether `self` and `other` lie in one group (the same `Arc`), or neither lies in
    /// one: a row of such shapes is painted into one layer.
    pub fn same_group(&self, other: &Shape) -> bool {
        match (&self.group, &other.group) {
            (Some(a), Some(b)) => std::sync::Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }

    /// A shape with only a fill.
    pub fn filled(path: Path, fill: Fill) -> Shape {
        Shape {
            path,
            fill: Some(fill),
            ..Default::default()
        }
    }
}

/// Shapes read from a file (an SVG document, or text set in a font), with the size of
/// the page they lie on.
#[derive(Clone, Debug, Default)]
pub struct ShapeScene {
    /// The shapes, in painting order.
    pub shapes: Vec<Shape>,
    /// The page's size in its units (an SVG's `width` and `height`, or its viewBox).
    pub size: [f64; 2],
    /// What was not drawn as the file says, one entry per element and feature.
    pub skipped: Vec<Skipped>,
}

/// An element, or a feature of one, that the shapes do not draw as the source says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Skipped {
    /// The feature: "filter", "mask in linearRGB", "clip-path" (on a child of a
    /// `clipPath` that another lies within), "pattern", "image", "text", "blend mode".
    pub feature: &'static str,
    /// The element: `#id`, or its kind where it has no id.
    pub element: String,
    /// What happened instead.
    pub instead: &'static str,
}

impl std::fmt::Display for Skipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "skipped: {} on {} ({})",
            self.feature, self.element, self.instead
        )
    }
}

impl ShapeScene {
    /// Maps the page to a picture of `width` × `height` pixels as resvg fits it:
    /// scaled uniformly to fit, centred (`xMidYMid meet`).
    pub fn fit(&self, width: u32, height: u32) -> Transform {
        let [w, h] = self.size;
        let scale = (width as f64 / w).min(height as f64 / h);
        Transform::scale_translate(
            scale,
            scale,
            (width as f64 - w * scale) / 2.0,
            (height as f64 - h * scale) / 2.0,
        )
    }

    /// The geometry of every shape as curves of a [`crate::scene::Scene`], one Bézier
    /// or rational Bézier per segment in document units (y down), each shape's transform
    /// applied, and closed subpaths with their closing line: what `curvetess tessellate
    /// ICON.svg` (or `--text`) tessellates. Paints are not part of it; a stroke
    /// contributes its centre line. A scene without a single segment is refused.
    pub fn to_scene(&self) -> Result<crate::scene::Scene, crate::scene::SceneError> {
        let curves = self.to_curves().map_err(crate::scene::SceneError::Shape)?;
        if curves.is_empty() {
            return Err(crate::scene::SceneError::NoSegments);
        }
        Ok(crate::scene::Scene {
            samples: None,
            curves,
            shapes: Vec::new(),
            view_box: None,
        })
    }

    /// The curves of [`ShapeScene::to_scene`]: [`shape_curves`] of its shapes.
    pub fn to_curves(&self) -> Result<Vec<crate::scene::SceneCurve>, ShapeError> {
        shape_curves(&self.shapes)
    }
}

/// One Bézier or rational Bézier curve per segment of `shapes`, in document units (each
/// shape's transform applied, closed subpaths with their closing line), none for shapes
/// without segments; a segment that is no valid curve once transformed (a coordinate past
/// 1e150) is refused with its place (the closing line of subpath `s` is its segment
/// `segments.len()`).
pub fn shape_curves(shapes: &[Shape]) -> Result<Vec<crate::scene::SceneCurve>, ShapeError> {
    let mut curves = Vec::new();
    for (index, shape) in shapes.iter().enumerate() {
        for (s, subpath) in shape.path.subpaths.iter().enumerate() {
            let mut from = shape.transform.apply(subpath.start);
            // A closed subpath's closing line is a segment too.
            let closing = (subpath.closed && subpath.end() != subpath.start)
                .then_some(Segment::Line { to: subpath.start });
            for (g, seg) in subpath.segments.iter().chain(&closing).enumerate() {
                let seg = seg.transformed(&shape.transform);
                let mut points = vec![from.to_vec()];
                points.extend(seg.points().map(|p| p.to_vec()));
                let (kind, weights) = match seg {
                    Segment::Conic { weight, .. } => (
                        crate::error::CurveKind::RationalBezier,
                        Some(vec![1.0, weight, 1.0]),
                    ),
                    _ => (crate::error::CurveKind::Bezier, None),
                };
                let spec = crate::model::CurveSpec {
                    kind: Some(kind),
                    points: Some(points),
                    weights,
                    ..Default::default()
                };
                let curve = crate::model::Curve::new(&spec).map_err(|e| ShapeError {
                    site: ShapeSite {
                        shape: index,
                        id: shape.id.clone(),
                        subpath: Some(s),
                        segment: Some(g),
                    },
                    problem: format!("as a curve in document units: {e}"),
                })?;
                curves.push(crate::scene::SceneCurve {
                    curve,
                    samples: None,
                });
                from = seg.end();
            }
        }
    }
    Ok(curves)
}

#[cfg(feature = "strokes")]
impl Path {
    /// The path for tiny-skia (f32; conics as quadratics, four per conic); `None` when empty.
    /// Conics become quadratics within `tolerance` (in the path's units) of them.
    pub fn to_tiny_skia(&self, tolerance: f64) -> Option<tiny_skia_path::Path> {
        let mut b = tiny_skia_path::PathBuilder::new();
        let f = |p: Point| (p[0] as f32, p[1] as f32);
        for subpath in &self.subpaths {
            let (x, y) = f(subpath.start);
            b.move_to(x, y);
            let mut from = subpath.start;
            for seg in &subpath.segments {
                match *seg {
                    Segment::Line { to } => {
                        let (x, y) = f(to);
                        b.line_to(x, y);
                    }
                    Segment::Quad { ctrl, to } => {
                        let ((x1, y1), (x, y)) = (f(ctrl), f(to));
                        b.quad_to(x1, y1, x, y);
                    }
                    Segment::Cubic { ctrl1, ctrl2, to } => {
                        let ((x1, y1), (x2, y2), (x, y)) = (f(ctrl1), f(ctrl2), f(to));
                        b.cubic_to(x1, y1, x2, y2, x, y);
                    }
                    Segment::Conic { ctrl, to, weight } => {
                        for (c, e) in conic_as_quads(from, ctrl, to, weight, tolerance) {
                            let ((x1, y1), (x, y)) = (f(c), f(e));
                            b.quad_to(x1, y1, x, y);
                        }
                    }
                }
                from = seg.end();
            }
            if subpath.closed {
                b.close();
            }
        }
        b.finish()
    }

    /// A tiny-skia path (usvg's too).
    pub fn from_tiny_skia(path: &tiny_skia_path::Path) -> Path {
        use tiny_skia_path::PathSegment as S;
        let p = |q: tiny_skia_path::Point| [q.x as f64, q.y as f64];
        let mut out = Path::default();
        for seg in path.segments() {
            let segment = match seg {
                S::MoveTo(at) => {
                    out.subpaths.push(Subpath {
                        start: p(at),
                        segments: Vec::new(),
                        closed: false,
                    });
                    continue;
                }
                S::Close => {
                    if let Some(last) = out.subpaths.last_mut() {
                        last.closed = true;
                    }
                    continue;
                }
                S::LineTo(to) => Segment::Line { to: p(to) },
                S::QuadTo(c, to) => Segment::Quad {
                    ctrl: p(c),
                    to: p(to),
                },
                S::CubicTo(c1, c2, to) => Segment::Cubic {
                    ctrl1: p(c1),
                    ctrl2: p(c2),
                    to: p(to),
                },
            };
            if let Some(last) = out.subpaths.last_mut() {
                last.segments.push(segment);
            }
        }
        out
    }
}

#[cfg(feature = "strokes")]
/// The conic `from, ctrl, to` with middle weight `weight` cut in halves (rational de
/// Casteljau at ½) until the quadratic with a piece's end points and control point lies
/// within `tolerance` of it at its middle, where they differ most (at most 2¹⁰ pieces):
/// `(ctrl, end)` per piece.
fn conic_as_quads(
    from: Point,
    ctrl: Point,
    to: Point,
    weight: f64,
    tolerance: f64,
) -> Vec<(Point, Point)> {
    let mut out = Vec::new();
    conic_pieces(from, ctrl, to, weight, tolerance, 10, &mut out);
    out
}

#[cfg(feature = "strokes")]
fn conic_pieces(
    from: Point,
    ctrl: Point,
    to: Point,
    weight: f64,
    tolerance: f64,
    levels: u32,
    out: &mut Vec<(Point, Point)>,
) {
    let w = weight;
    let conic_mid = |k: usize| (from[k] + 2.0 * w * ctrl[k] + to[k]) / (2.0 + 2.0 * w);
    let quad_mid = |k: usize| 0.25 * from[k] + 0.5 * ctrl[k] + 0.25 * to[k];
    let off = (conic_mid(0) - quad_mid(0)).hypot(conic_mid(1) - quad_mid(1));
    if levels == 0 || off.is_nan() || off <= tolerance {
        out.push((ctrl, to));
        return;
    }
    // Homogeneous halves: (P0 + P1)/2 and (P1 + P2)/2 weigh (1 + w)/2; the middle point
    // (P0 + 2P1 + P2)/4 weighs (1 + w)/2, so each half in standard form has middle weight
    // sqrt((1 + w)/2).
    let w = weight;
    let mid_w = (1.0 + w) / 2.0;
    let h = |a: Point, wa: f64, b: Point, wb: f64| {
        [
            (a[0] * wa + b[0] * wb) / (wa + wb),
            (a[1] * wa + b[1] * wb) / (wa + wb),
        ]
    };
    let left_ctrl = h(from, 1.0, ctrl, w);
    let right_ctrl = h(ctrl, w, to, 1.0);
    let middle = [
        (from[0] + 2.0 * w * ctrl[0] + to[0]) / (2.0 + 2.0 * w),
        (from[1] + 2.0 * w * ctrl[1] + to[1]) / (2.0 + 2.0 * w),
    ];
    let half_w = mid_w.sqrt();
    conic_pieces(from, left_ctrl, middle, half_w, tolerance, levels - 1, out);
    conic_pieces(middle, right_ctrl, to, half_w, tolerance, levels - 1, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> Path {
        Path {
            subpaths: vec![Subpath {
                start: [0.0, 0.0],
                segments: vec![
                    Segment::Line { to: [1.0, 0.0] },
                    Segment::Quad {
                        ctrl: [1.0, 1.0],
                        to: [0.0, 1.0],
                    },
                ],
                closed: true,
            }],
        }
    }

    #[test]
    fn refusals_name_the_shape_subpath_and_segment() {
        let mut bad = Shape::filled(triangle(), Fill::default());
        bad.id = Some("leaf".into());
        bad.path.subpaths[0].segments[1] = Segment::Quad {
            ctrl: [f64::NAN, 1.0],
            to: [0.0, 1.0],
        };
        let shapes = [Shape::filled(triangle(), Fill::default()), bad];
        let err = validate_shapes(&shapes).unwrap_err();
        assert_eq!(
            err.to_string(),
            "shapes[1] (#leaf): subpaths[0].segments[1]: quad ctrl[0] is NaN, not a finite number"
        );

        let mut conic = Shape::filled(triangle(), Fill::default());
        conic.path.subpaths[0].segments[0] = Segment::Conic {
            ctrl: [1.0, 0.0],
            to: [1.0, 1.0],
            weight: 0.0,
        };
        assert_eq!(
            validate_shapes(&[conic]).unwrap_err().to_string(),
            "shapes[0]: subpaths[0].segments[0]: conic weight is 0, not positive"
        );

        let mut stroke = Shape::filled(triangle(), Fill::default());
        stroke.stroke = Some(Stroke {
            dash: Some(Dash {
                array: vec![0.0, 0.0],
                offset: 0.0,
            }),
            ..Default::default()
        });
        assert!(
            validate_shapes(&[stroke])
                .unwrap_err()
                .to_string()
                .contains("sums to 0")
        );

        let mut fill = Shape::filled(triangle(), Fill::default());
        fill.fill.as_mut().unwrap().opacity = 1.5;
        assert_eq!(
            validate_shapes(&[fill]).unwrap_err().to_string(),
            "shapes[0]: fill.opacity is 1.5, not in [0, 1]"
        );
    }

    #[test]
    fn transforms_compose_and_measure_their_stretch() {
        let rotate = Transform([0.0, 1.0, -1.0, 0.0, 0.0, 0.0]);
        let scale = Transform::scale_translate(2.0, 3.0, 1.0, 0.0);
        let both = scale.then_after(&rotate);
        let p = [1.0, 2.0];
        assert_eq!(both.apply(p), scale.apply(rotate.apply(p)));
        assert!((both.max_scale() - 3.0).abs() < 1e-12);
        assert!((Transform::IDENTITY.max_scale() - 1.0).abs() < 1e-12);
        let back = both.inverse().unwrap().apply(both.apply(p));
        assert!((back[0] - p[0]).abs() < 1e-12 && (back[1] - p[1]).abs() < 1e-12);
        assert!(
            Transform::scale_translate(0.0, 1.0, 0.0, 0.0)
                .inverse()
                .is_none()
        );
    }
    #[cfg(feature = "strokes")]
    #[test]
    fn conic_pieces_lie_on_the_circle() {
        // A quarter circle: weight cos(45°).
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let mut fewer = 1;
        for tolerance in [1e-2, 1e-4, 1e-6] {
            let pieces = conic_as_quads([1.0, 0.0], [1.0, 1.0], [0.0, 1.0], w, tolerance);
            // Finer tolerances take more pieces (the error falls 16× per halving).
            assert!(pieces.len() > fewer, "{tolerance}: {}", pieces.len());
            fewer = pieces.len();
            let mut from = [1.0, 0.0];
            for &(ctrl, end) in &pieces {
                assert!((end[0].hypot(end[1]) - 1.0).abs() < 1e-12, "{end:?}");
                // The quadratic's middle is within the tolerance of the circle.
                let mid = [0, 1].map(|k| 0.25 * from[k] + 0.5 * ctrl[k] + 0.25 * end[k]);
                assert!(
                    (mid[0].hypot(mid[1]) - 1.0).abs() <= tolerance,
                    "{tolerance}"
                );
                from = end;
            }
            assert_eq!(pieces.last().unwrap().1, [0.0, 1.0]);
        }
    }
}
