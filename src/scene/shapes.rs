//! Shapes in scene files: the JSON form of [`crate::path::Shape`] (format in the README),
//! read into the path model. Field names are the model's, so that a refusal names the
//! field as the file spells it: `shapes[2] (#logo): subpaths[0].segments[5]: weight is -1,
//! not positive`.

use super::{Described, ObjectOnly};
use crate::path::{
    Arc as EllipticalArc, Clip, ClipPart, Color, Dash, Fill, FillRule, Gradient, GradientKind,
    GradientStop, Group, LineCap, LineJoin, Mask, MaskKind, Paint, Path, Point, Segment, Shape,
    ShapeError, ShapeSite, Spread, Stroke, Subpath, Transform, segment_problem, validate_shapes,
};
use crate::render::Rgba;
use crate::validate::MAX_MAGNITUDE;
use serde::Deserialize;
use std::sync::Arc;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawShape {
    id: Option<String>,
    transform: Option<[f64; 6]>,
    fill: Option<ObjectOnly<RawFill>>,
    stroke: Option<ObjectOnly<RawStroke>>,
    subpaths: Option<Vec<ObjectOnly<RawSubpath>>>,
    clip: Option<usize>,
    group: Option<usize>,
}

impl Described for RawShape {
    const EXPECTING: &'static str = "a shape object such as {\"fill\": {}, \"subpaths\": [...]}";
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawClip {
    id: Option<String>,
    parts: Option<Vec<ObjectOnly<RawClipPart>>>,
    within: Option<usize>,
}

impl Described for RawClip {
    const EXPECTING: &'static str = "a clip object such as {\"parts\": [{\"subpaths\": [...]}]}";
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGroup {
    id: Option<String>,
    opacity: Option<f64>,
    within: Option<usize>,
    mask: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMask {
    id: Option<String>,
    kind: Option<RawMaskKind>,
    shapes: Option<Vec<ObjectOnly<RawShape>>>,
    within: Option<usize>,
}

impl Described for RawMask {
    const EXPECTING: &'static str = "a mask object such as {\"shapes\": [...]}";
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawMaskKind {
    Luminance,
    Alpha,
}

impl Described for RawGroup {
    const EXPECTING: &'static str = "a group object such as {\"opacity\": 0.5}";
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClipPart {
    transform: Option<[f64; 6]>,
    rule: Option<RawRule>,
    subpaths: Option<Vec<ObjectOnly<RawSubpath>>>,
}

impl Described for RawClipPart {
    const EXPECTING: &'static str =
        "a clip part object such as {\"subpaths\": [...], \"rule\": \"evenodd\"}";
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSubpath {
    start: [f64; 2],
    segments: Option<Vec<ObjectOnly<RawSegment>>>,
    closed: Option<bool>,
}

impl Described for RawSubpath {
    const EXPECTING: &'static str =
        "a subpath object such as {\"start\": [0, 0], \"segments\": [...], \"closed\": true}";
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
enum SegmentKind {
    Line,
    Quad,
    Cubic,
    Conic,
    Arc,
}

impl SegmentKind {
    fn name(self) -> &'static str {
        match self {
            SegmentKind::Line => "line",
            SegmentKind::Quad => "quad",
            SegmentKind::Cubic => "cubic",
            SegmentKind::Conic => "conic",
            SegmentKind::Arc => "arc",
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    kind: SegmentKind,
    to: Option<[f64; 2]>,
    ctrl: Option<[f64; 2]>,
    ctrl1: Option<[f64; 2]>,
    ctrl2: Option<[f64; 2]>,
    weight: Option<f64>,
    radii: Option<[f64; 2]>,
    rotation: Option<f64>,
    large_arc: Option<bool>,
    sweep: Option<bool>,
}

impl Described for RawSegment {
    const EXPECTING: &'static str = "a segment object such as {\"kind\": \"line\", \"to\": [1, 0]}";
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFill {
    paint: Option<RawPaint>,
    opacity: Option<f64>,
    rule: Option<RawRule>,
}

impl Described for RawFill {
    const EXPECTING: &'static str = "a fill object such as {\"paint\": \"#3070c0\"}";
}

#[derive(Clone, Copy, Deserialize)]
enum RawRule {
    #[serde(rename = "nonzero")]
    NonZero,
    #[serde(rename = "evenodd")]
    EvenOdd,
}

impl From<RawRule> for FillRule {
    fn from(rule: RawRule) -> FillRule {
        match rule {
            RawRule::NonZero => FillRule::NonZero,
            RawRule::EvenOdd => FillRule::EvenOdd,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStroke {
    paint: Option<RawPaint>,
    opacity: Option<f64>,
    width: Option<f64>,
    join: Option<RawJoin>,
    miter_limit: Option<f64>,
    cap: Option<RawCap>,
    dash: Option<ObjectOnly<RawDash>>,
}

impl Described for RawStroke {
    const EXPECTING: &'static str =
        "a stroke object such as {\"paint\": \"#000000\", \"width\": 2}";
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawJoin {
    Miter,
    Round,
    Bevel,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawCap {
    Butt,
    Round,
    Square,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDash {
    array: Vec<f64>,
    offset: Option<f64>,
}

impl Described for RawDash {
    const EXPECTING: &'static str = "a dash object such as {\"array\": [6, 3], \"offset\": 0}";
}

/// A paint as written: a colour string or a gradient object.
enum RawPaint {
    Solid(Color),
    Gradient(RawGradient),
}

/// `#rrggbb` or `#rrggbbaa` (straight alpha, sRGB-encoded, as SVG and the CLI write them).
struct HexColor(Color);

fn color_of(rgba: Rgba) -> Color {
    Color(rgba.0.map(|v| v as f64 / 255.0))
}

impl<'de> Deserialize<'de> for HexColor {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        let text = String::deserialize(de)?;
        Rgba::parse(&text)
            .map(|c| HexColor(color_of(c)))
            .map_err(serde::de::Error::custom)
    }
}

impl<'de> Deserialize<'de> for RawPaint {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct PaintVisitor;
        impl<'de> serde::de::Visitor<'de> for PaintVisitor {
            type Value = RawPaint;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a colour such as \"#3070c0\" or a gradient object such as \
                     {\"kind\": \"linear\", \"start\": [0, 0], \"end\": [1, 0], \"stops\": [...]}",
                )
            }
            fn visit_str<E: serde::de::Error>(self, text: &str) -> Result<RawPaint, E> {
                Rgba::parse(text)
                    .map(|c| RawPaint::Solid(color_of(c)))
                    .map_err(E::custom)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RawPaint, A::Error> {
                RawGradient::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(RawPaint::Gradient)
            }
        }
        de.deserialize_any(PaintVisitor)
    }
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
enum RawGradientKind {
    Linear,
    Radial,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawSpread {
    Pad,
    Reflect,
    Repeat,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGradient {
    kind: RawGradientKind,
    start: Option<[f64; 2]>,
    end: Option<[f64; 2]>,
    centre: Option<[f64; 2]>,
    radius: Option<f64>,
    focus: Option<[f64; 2]>,
    focus_radius: Option<f64>,
    stops: Vec<ObjectOnly<RawStop>>,
    spread: Option<RawSpread>,
    transform: Option<[f64; 6]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStop {
    offset: f64,
    color: HexColor,
}

impl Described for RawStop {
    const EXPECTING: &'static str = "a stop object such as {\"offset\": 0, \"color\": \"#ff0000\"}";
}

/// A problem with a field of the kind that does not take it.
fn foreign(field: &str, owner: &str, kind: &str) -> String {
    format!("{field} belongs to {owner}, not to {}", with_article(kind))
}

/// `a line`, `an arc`.
fn with_article(noun: &str) -> String {
    let vowel = noun.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {noun}", if vowel { "an" } else { "a" })
}

/// The first number of `values` whose magnitude is above [`MAX_MAGNITUDE`], as a problem.
fn too_large(name: &str, values: &[f64]) -> Option<String> {
    let (i, v) = values
        .iter()
        .enumerate()
        .find(|(_, v)| v.abs() > MAX_MAGNITUDE)?;
    let at = if values.len() > 1 {
        format!("{name}[{i}]")
    } else {
        name.to_string()
    };
    Some(format!(
        "{at} = {v:e} is larger in magnitude than the limit {MAX_MAGNITUDE:e}"
    ))
}

fn gradient(g: RawGradient, name: &str) -> Result<Gradient, String> {
    let kind_name = match g.kind {
        RawGradientKind::Linear => "linear gradient",
        RawGradientKind::Radial => "radial gradient",
    };
    let refuse =
        |field: &str, owner: &str| Err(format!("{name}: {}", foreign(field, owner, kind_name)));
    let need = |field: &str| format!("{name}: a {kind_name} needs {field}");
    let kind = match g.kind {
        RawGradientKind::Linear => {
            for (field, given) in [
                ("centre", g.centre.is_some()),
                ("radius", g.radius.is_some()),
                ("focus", g.focus.is_some()),
                ("focus_radius", g.focus_radius.is_some()),
            ] {
                if given {
                    return refuse(field, "radial gradients");
                }
            }
            GradientKind::Linear {
                start: g.start.ok_or_else(|| need("start"))?,
                end: g.end.ok_or_else(|| need("end"))?,
            }
        }
        RawGradientKind::Radial => {
            for (field, given) in [("start", g.start.is_some()), ("end", g.end.is_some())] {
                if given {
                    return refuse(field, "linear gradients");
                }
            }
            let centre = g.centre.ok_or_else(|| need("centre"))?;
            GradientKind::Radial {
                centre,
                radius: g.radius.ok_or_else(|| need("radius"))?,
                focus: g.focus.unwrap_or(centre),
                focus_radius: g.focus_radius.unwrap_or(0.0),
            }
        }
    };
    let too_large_number = kind
        .named_numbers()
        .into_iter()
        .find_map(|(field, v)| too_large(&format!("{name}.{field}"), &[v]));
    if let Some(p) = too_large_number.or_else(|| {
        g.transform
            .and_then(|t| too_large(&format!("{name}.transform"), &t))
    }) {
        return Err(p);
    }
    Ok(Gradient {
        kind,
        stops: g
            .stops
            .into_iter()
            .map(|ObjectOnly(s)| GradientStop {
                offset: s.offset,
                color: s.color.0,
            })
            .collect(),
        spread: match g.spread.unwrap_or(RawSpread::Pad) {
            RawSpread::Pad => Spread::Pad,
            RawSpread::Reflect => Spread::Reflect,
            RawSpread::Repeat => Spread::Repeat,
        },
        transform: g.transform.map_or(Transform::IDENTITY, Transform),
    })
}

fn paint(raw: Option<RawPaint>, name: &str) -> Result<Paint, String> {
    Ok(match raw {
        None => Paint::Solid(Color::BLACK),
        Some(RawPaint::Solid(c)) => Paint::Solid(c),
        Some(RawPaint::Gradient(g)) => Paint::Gradient(gradient(g, name)?),
    })
}

/// The model's segments for one written segment (an arc gives up to four conics).
fn segments(raw: &RawSegment, from: Point) -> Result<Vec<Segment>, String> {
    let kind = raw.kind;
    // Problems with a value read "conic weight is -1, not positive".
    let value = |p: String| format!("{} {p}", kind.name());
    let fields = [
        (
            "ctrl",
            raw.ctrl.is_some(),
            [SegmentKind::Quad, SegmentKind::Conic].as_slice(),
        ),
        ("ctrl1", raw.ctrl1.is_some(), &[SegmentKind::Cubic]),
        ("ctrl2", raw.ctrl2.is_some(), &[SegmentKind::Cubic]),
        ("weight", raw.weight.is_some(), &[SegmentKind::Conic]),
        ("radii", raw.radii.is_some(), &[SegmentKind::Arc]),
        ("rotation", raw.rotation.is_some(), &[SegmentKind::Arc]),
        ("large_arc", raw.large_arc.is_some(), &[SegmentKind::Arc]),
        ("sweep", raw.sweep.is_some(), &[SegmentKind::Arc]),
    ];
    for (field, given, owners) in fields {
        if given && !owners.contains(&kind) {
            let owner = owners
                .iter()
                .map(|k| format!("{} segments", k.name()))
                .collect::<Vec<_>>()
                .join(" and ");
            return Err(foreign(field, &owner, kind.name()));
        }
    }
    let need = |field: &'static str, value: Option<[f64; 2]>| {
        value.ok_or_else(|| format!("{} segment needs {field}", with_article(kind.name())))
    };
    let to = need("to", raw.to)?;
    let segment = match kind {
        SegmentKind::Line => Segment::Line { to },
        SegmentKind::Quad => Segment::Quad {
            ctrl: need("ctrl", raw.ctrl)?,
            to,
        },
        SegmentKind::Cubic => Segment::Cubic {
            ctrl1: need("ctrl1", raw.ctrl1)?,
            ctrl2: need("ctrl2", raw.ctrl2)?,
            to,
        },
        SegmentKind::Conic => Segment::Conic {
            ctrl: need("ctrl", raw.ctrl)?,
            to,
            weight: raw
                .weight
                .ok_or_else(|| "a conic segment needs weight".to_string())?,
        },
        SegmentKind::Arc => {
            let radii = need("radii", raw.radii)?;
            let rotation_deg = raw.rotation.unwrap_or(0.0);
            if let Some(p) = too_large("radii", &radii)
                .or_else(|| too_large("rotation", &[rotation_deg]))
                .or_else(|| too_large("to", &to))
            {
                return Err(value(p));
            }
            let arc = EllipticalArc {
                radii,
                rotation_deg,
                large_arc: raw.large_arc.unwrap_or(false),
                sweep: raw.sweep.unwrap_or(false),
                to,
            };
            let conics = arc.to_conics(from);
            if let Some(p) = conics.iter().find_map(segment_problem) {
                return Err(format!("arc: its conics are not finite: {p}"));
            }
            return Ok(conics);
        }
    };
    for (name, point) in [
        ("to", Some(to)),
        ("ctrl", raw.ctrl),
        ("ctrl1", raw.ctrl1),
        ("ctrl2", raw.ctrl2),
    ] {
        if let Some(p) = point.and_then(|p| too_large(name, &p)) {
            return Err(value(p));
        }
    }
    if let Some(p) = segment_problem(&segment) {
        return Err(value(p));
    }
    Ok(vec![segment])
}

fn stroke(raw: RawStroke) -> Result<Stroke, String> {
    let default = Stroke::default();
    let numbers = [
        ("stroke.width", raw.width),
        ("stroke.miter_limit", raw.miter_limit),
        (
            "stroke.dash.offset",
            raw.dash.as_ref().and_then(|ObjectOnly(d)| d.offset),
        ),
    ];
    for (name, value) in numbers {
        if let Some(p) = value.and_then(|v| too_large(name, &[v])) {
            return Err(p);
        }
    }
    if let Some(p) = raw
        .dash
        .as_ref()
        .and_then(|ObjectOnly(d)| too_large("stroke.dash.array", &d.array))
    {
        return Err(p);
    }
    Ok(Stroke {
        paint: paint(raw.paint, "stroke.paint")?,
        opacity: raw.opacity.unwrap_or(default.opacity),
        width: raw.width.unwrap_or(default.width),
        join: match raw.join {
            None => default.join,
            Some(RawJoin::Miter) => LineJoin::Miter,
            Some(RawJoin::Round) => LineJoin::Round,
            Some(RawJoin::Bevel) => LineJoin::Bevel,
        },
        miter_limit: raw.miter_limit.unwrap_or(default.miter_limit),
        cap: match raw.cap {
            None => default.cap,
            Some(RawCap::Butt) => LineCap::Butt,
            Some(RawCap::Round) => LineCap::Round,
            Some(RawCap::Square) => LineCap::Square,
        },
        // An empty array is no dashing, as SVG's `stroke-dasharray` reads it.
        dash: raw
            .dash
            .filter(|ObjectOnly(d)| !d.array.is_empty())
            .map(|ObjectOnly(d)| Dash {
                array: d.array,
                offset: d.offset.unwrap_or(0.0),
            }),
    })
}

/// Written subpaths as a path, or the first problem: its subpath, its segment (none for
/// the subpath's start) and what is wrong.
fn path(subpaths: &[ObjectOnly<RawSubpath>]) -> Result<Path, (usize, Option<usize>, String)> {
    let mut path = Path::default();
    for (s, ObjectOnly(sub)) in subpaths.iter().enumerate() {
        if let Some(p) = too_large("start", &sub.start) {
            return Err((s, None, p));
        }
        let mut out = Subpath {
            start: sub.start,
            segments: Vec::new(),
            closed: sub.closed.unwrap_or(false),
        };
        for (g, ObjectOnly(seg)) in sub.segments.iter().flatten().enumerate() {
            out.segments
                .extend(segments(seg, out.end()).map_err(|p| (s, Some(g), p))?);
        }
        path.subpaths.push(out);
    }
    Ok(path)
}

/// The written clips in the model, in file order, each within the earlier one its
/// `within` names; the first problem in file order wins.
pub(super) fn clips(raw: Vec<ObjectOnly<RawClip>>) -> Result<Vec<Arc<Clip>>, ListedError> {
    let mut made: Vec<Arc<Clip>> = Vec::with_capacity(raw.len());
    for (index, ObjectOnly(clip)) in raw.into_iter().enumerate() {
        let fail = |problem: String| ListedError {
            list: "clips",
            index,
            id: clip.id.clone(),
            problem,
        };
        let within = earlier(&made, clip.within, index, "clip").map_err(fail)?;
        let mut parts = Vec::new();
        for (k, ObjectOnly(part)) in clip.parts.iter().flatten().enumerate() {
            let at = format!("parts[{k}]");
            if let Some(p) = part.transform.and_then(|t| too_large("transform", &t)) {
                return Err(fail(format!("{at}.{p}")));
            }
            let Some(subpaths) = part.subpaths.as_deref().filter(|s| !s.is_empty()) else {
                return Err(fail(format!("{at}.subpaths: the part has no subpaths")));
            };
            let path = path(subpaths).map_err(|(s, g, p)| {
                let segment = g.map(|g| format!(".segments[{g}]")).unwrap_or_default();
                fail(format!("{at}.subpaths[{s}]{segment}: {p}"))
            })?;
            parts.push(ClipPart {
                path,
                transform: part.transform.map_or(Transform::IDENTITY, Transform),
                rule: part.rule.map_or(FillRule::NonZero, FillRule::from),
            });
        }
        made.push(Arc::new(Clip { parts, within }));
    }
    Ok(made)
}

/// The earlier item `within` names, for item `index` of a list of `what`s.
fn earlier<T>(
    made: &[Arc<T>],
    within: Option<usize>,
    index: usize,
    what: &str,
) -> Result<Option<Arc<T>>, String> {
    match within {
        None => Ok(None),
        Some(w) if w < index => Ok(Some(made[w].clone())),
        Some(w) if index == 0 => Err(format!(
            "within is {w}: a {what} lies within an earlier {what}, and this is the first"
        )),
        Some(w) => Err(format!(
            "within is {w}: a {what} lies within an earlier {what} (0 to {})",
            index - 1
        )),
    }
}

/// The written masks in the model, in file order, each within the earlier one its
/// `within` names; their shapes may name `clips` (and no group); the first problem in
/// file order wins.
pub(super) fn masks(
    raw: Vec<ObjectOnly<RawMask>>,
    clips: &[Arc<Clip>],
) -> Result<Vec<Arc<Mask>>, ListedError> {
    let mut made: Vec<Arc<Mask>> = Vec::with_capacity(raw.len());
    for (index, ObjectOnly(mask)) in raw.into_iter().enumerate() {
        let fail = |problem: String| ListedError {
            list: "masks",
            index,
            id: mask.id.clone(),
            problem,
        };
        let within = earlier(&made, mask.within, index, "mask").map_err(fail)?;
        let raw_shapes = mask.shapes.unwrap_or_default();
        if let Some(at) = raw_shapes.iter().position(|s| s.0.group.is_some()) {
            return Err(fail(format!(
                "shapes[{at}].group: a mask's shapes lie in no group"
            )));
        }
        let listed = Listed { clips, groups: &[] };
        let shapes = shapes(raw_shapes, listed).map_err(|e| fail(e.to_string()))?;
        made.push(Arc::new(Mask {
            shapes,
            kind: match mask.kind {
                Some(RawMaskKind::Alpha) => MaskKind::Alpha,
                Some(RawMaskKind::Luminance) | None => MaskKind::Luminance,
            },
            within,
        }));
    }
    Ok(made)
}

/// The written groups in the model, in file order, each within the earlier one its
/// `within` names and masked by the mask its `mask` names; the first problem in file
/// order wins.
pub(super) fn groups(
    raw: Vec<ObjectOnly<RawGroup>>,
    masks: &[Arc<Mask>],
) -> Result<Vec<Arc<Group>>, ListedError> {
    let mut made: Vec<Arc<Group>> = Vec::with_capacity(raw.len());
    for (index, ObjectOnly(group)) in raw.into_iter().enumerate() {
        let fail = |problem: String| ListedError {
            list: "groups",
            index,
            id: group.id.clone(),
            problem,
        };
        let within = earlier(&made, group.within, index, "group").map_err(fail)?;
        let opacity = match group.opacity {
            None => return Err(fail("opacity: a group needs its opacity".into())),
            Some(o) if !(0.0..=1.0).contains(&o) => {
                return Err(fail(format!("opacity is {o}, not in [0, 1]")));
            }
            Some(o) => o,
        };
        let mask = match group.mask {
            None => None,
            Some(m) => Some(masks.get(m).cloned().ok_or_else(|| {
                fail(format!(
                    "mask is {m}, but the scene has {} masks",
                    masks.len()
                ))
            })?),
        };
        made.push(Arc::new(Group {
            opacity,
            within,
            mask,
        }));
    }
    Ok(made)
}

/// A written clip, group or mask that breaks a rule, and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{list}[{index}]{}: {problem}", id.as_ref().map(|id| format!(" (#{})", super::quote_user(id))).unwrap_or_default())]
pub struct ListedError {
    /// The top-level list: `clips`, `groups` or `masks`.
    pub list: &'static str,
    /// Its index in the list.
    pub index: usize,
    /// Its id, if it has one.
    pub id: Option<String>,
    /// What is wrong, for example "opacity is 2, not in \[0, 1\]".
    pub problem: String,
}

/// One written shape in the model, or the first problem with it.
fn shape(index: usize, raw: RawShape, listed: Listed<'_>) -> Result<Shape, ShapeError> {
    let site = |subpath: Option<usize>, segment: Option<usize>| ShapeSite {
        shape: index,
        id: raw.id.clone(),
        subpath,
        segment,
    };
    let fail = |site: ShapeSite, problem: String| ShapeError { site, problem };
    if raw.fill.is_none() && raw.stroke.is_none() {
        return Err(fail(
            site(None, None),
            "neither fill nor stroke: the shape would draw nothing".into(),
        ));
    }
    let subpaths = match &raw.subpaths {
        Some(list) if !list.is_empty() => list,
        _ => {
            return Err(fail(
                site(None, None),
                "subpaths: the shape has no subpaths".into(),
            ));
        }
    };
    if let Some(p) = raw.transform.and_then(|t| too_large("transform", &t)) {
        return Err(fail(site(None, None), p));
    }
    let path = path(subpaths).map_err(|(s, g, p)| fail(site(Some(s), g), p))?;
    let clip = match raw.clip {
        None => None,
        Some(c) => Some(listed.clips.get(c).cloned().ok_or_else(|| {
            fail(
                site(None, None),
                format!(
                    "clip is {c}, but the scene has {} clips",
                    listed.clips.len()
                ),
            )
        })?),
    };
    let group = match raw.group {
        None => None,
        Some(g) => Some(listed.groups.get(g).cloned().ok_or_else(|| {
            fail(
                site(None, None),
                format!(
                    "group is {g}, but the scene has {} groups",
                    listed.groups.len()
                ),
            )
        })?),
    };
    let fill = match raw.fill {
        None => None,
        Some(ObjectOnly(f)) => Some(Fill {
            paint: paint(f.paint, "fill.paint").map_err(|p| fail(site(None, None), p))?,
            opacity: f.opacity.unwrap_or(1.0),
            rule: f.rule.map_or(FillRule::NonZero, FillRule::from),
        }),
    };
    let stroke = match raw.stroke {
        None => None,
        Some(ObjectOnly(s)) => Some(stroke(s).map_err(|p| fail(site(None, None), p))?),
    };
    let made = Shape {
        path,
        transform: raw.transform.map_or(Transform::IDENTITY, Transform),
        fill,
        stroke,
        id: raw.id,
        clip,
        group,
    };
    // Paints, opacities, widths and dashes by the model's own rules (segments passed
    // above, with the file's segment indices); the one shape is `shapes[index]`.
    validate_shapes(std::slice::from_ref(&made)).map_err(|mut e| {
        e.site.shape = index;
        e
    })?;
    Ok(made)
}

/// The scene's clips and groups, which shapes name by index.
#[derive(Clone, Copy)]
pub(super) struct Listed<'a> {
    pub(super) clips: &'a [Arc<Clip>],
    pub(super) groups: &'a [Arc<Group>],
}

/// The written shapes in the model, in file order; the first problem in file order wins.
pub(super) fn shapes(
    raw: Vec<ObjectOnly<RawShape>>,
    listed: Listed<'_>,
) -> Result<Vec<Shape>, ShapeError> {
    raw.into_iter()
        .enumerate()
        .map(|(i, ObjectOnly(s))| shape(i, s, listed))
        .collect()
}

/// A view box as written, `[x, y, width, height]`, or what is wrong with it.
pub(super) fn view_box(raw: [f64; 4]) -> Result<[f64; 4], String> {
    if let Some(p) = too_large("view_box", &raw) {
        return Err(p);
    }
    if !(raw[2] > 0.0 && raw[3] > 0.0) {
        return Err(format!(
            "view_box: width and height must be positive, not {} and {}",
            raw[2], raw[3]
        ));
    }
    Ok(raw)
}

/// The view box that shows every shape: the bounds of their points (the curves lie in
/// their control polygons' hulls) after each shape's transform, widened by the furthest a
/// stroke can reach past them (half its width, times the miter limit for miter joins or
/// √2 for square caps). A flat extent takes the other's, so the box is never empty.
pub(crate) fn bounding_view_box(shapes: &[Shape]) -> [f64; 4] {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut reach: f64 = 0.0;
    for shape in shapes {
        let mut grow = |p: Point| {
            let p = shape.transform.apply(p);
            for axis in 0..2 {
                lo[axis] = lo[axis].min(p[axis]);
                hi[axis] = hi[axis].max(p[axis]);
            }
        };
        for sub in &shape.path.subpaths {
            grow(sub.start);
            for seg in &sub.segments {
                seg.points().for_each(&mut grow);
            }
        }
        if let Some(s) = &shape.stroke {
            let corner = match (s.join, s.cap) {
                (LineJoin::Miter, _) => s.miter_limit.max(std::f64::consts::SQRT_2),
                (_, LineCap::Square) => std::f64::consts::SQRT_2,
                _ => 1.0,
            };
            reach = reach.max(s.width / 2.0 * corner * shape.transform.max_scale());
        }
    }
    if lo[0] > hi[0] {
        return [0.0, 0.0, 1.0, 1.0];
    }
    let mut size = [hi[0] - lo[0] + 2.0 * reach, hi[1] - lo[1] + 2.0 * reach];
    let fallback = size[0].max(size[1]).max(1.0);
    for extent in &mut size {
        if *extent <= 0.0 {
            *extent = fallback;
        }
    }
    [
        (lo[0] + hi[0]) / 2.0 - size[0] / 2.0,
        (lo[1] + hi[1]) / 2.0 - size[1] / 2.0,
        size[0],
        size[1],
    ]
}

#[cfg(test)]
mod tests;
