//! The rules every shape keeps before anything is packed ([`validate_shapes`]), and the
//! errors that name where one is broken ([`ShapeSite`], [`ShapeError`]).

use super::{Clip, Color, GradientKind, Group, Paint, Path, Point, Segment, Shape, Stroke};
use thiserror::Error;

/// Where in a list of shapes something is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeSite {
    /// The shape's index.
    pub shape: usize,
    /// Its id, if it has one.
    pub id: Option<String>,
    /// The subpath, where the problem is in one.
    pub subpath: Option<usize>,
    /// The segment of that subpath.
    pub segment: Option<usize>,
}

impl std::fmt::Display for ShapeSite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "shapes[{}]", self.shape)?;
        if let Some(id) = &self.id {
            write!(f, " (#{})", crate::scene::quote_user(id))?;
        }
        if let Some(s) = self.subpath {
            write!(f, ": subpaths[{s}]")?;
            if let Some(g) = self.segment {
                write!(f, ".segments[{g}]")?;
            }
        }
        Ok(())
    }
}

/// A shape that cannot be drawn, and where.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{site}: {problem}")]
pub struct ShapeError {
    /// Where.
    pub site: ShapeSite,
    /// What is wrong, for example "ctrl\[1\] is NaN, not a finite number".
    pub problem: String,
}

fn finite_problem(name: &str, v: f64) -> Option<String> {
    (!v.is_finite()).then(|| format!("{name} is {v}, not a finite number"))
}

fn point_problem(name: &str, p: Point) -> Option<String> {
    // Named only when wrong: shapes have millions of points.
    let i = p.iter().position(|v| !v.is_finite())?;
    finite_problem(&format!("{name}[{i}]"), p[i])
}

pub(crate) fn segment_problem(seg: &Segment) -> Option<String> {
    match *seg {
        Segment::Line { to } => point_problem("to", to),
        Segment::Quad { ctrl, to } => {
            point_problem("ctrl", ctrl).or_else(|| point_problem("to", to))
        }
        Segment::Cubic { ctrl1, ctrl2, to } => point_problem("ctrl1", ctrl1)
            .or_else(|| point_problem("ctrl2", ctrl2))
            .or_else(|| point_problem("to", to)),
        Segment::Conic { ctrl, to, weight } => point_problem("ctrl", ctrl)
            .or_else(|| point_problem("to", to))
            .or_else(|| finite_problem("weight", weight))
            .or_else(|| (weight <= 0.0).then(|| format!("weight is {weight}, not positive"))),
    }
}

fn unit_problem(name: &str, v: f64) -> Option<String> {
    finite_problem(name, v)
        .or_else(|| (!(0.0..=1.0).contains(&v)).then(|| format!("{name} is {v}, not in [0, 1]")))
}

fn color_problem(name: &str, c: &Color) -> Option<String> {
    c.0.iter()
        .enumerate()
        .find_map(|(i, &v)| unit_problem(&format!("{name}[{i}]"), v))
}

fn paint_problem(name: &str, paint: &Paint) -> Option<String> {
    let g = match paint {
        Paint::Solid(c) => return color_problem(name, c),
        Paint::Gradient(g) => g,
    };
    if g.stops.is_empty() {
        return Some(format!("{name}: a gradient without stops"));
    }
    let mut previous = 0.0;
    for (i, stop) in g.stops.iter().enumerate() {
        let at = format!("{name}.stops[{i}]");
        if let Some(p) = unit_problem(&format!("{at}.offset"), stop.offset)
            .or_else(|| color_problem(&format!("{at}.color"), &stop.color))
        {
            return Some(p);
        }
        if stop.offset < previous {
            return Some(format!(
                "{at}.offset is {}, below the previous stop's",
                stop.offset
            ));
        }
        previous = stop.offset;
    }
    let numbers = g.kind.named_numbers();
    if let Some(p) = numbers
        .iter()
        .find_map(|(field, v)| finite_problem(&format!("{name}.{field}"), *v))
    {
        return Some(p);
    }
    if let GradientKind::Radial {
        radius,
        focus_radius,
        ..
    } = g.kind
        && (radius < 0.0 || focus_radius < 0.0)
    {
        return Some(format!("{name}: a radius is negative"));
    }
    if let Some(p) = g
        .transform
        .0
        .iter()
        .enumerate()
        .find_map(|(i, &v)| finite_problem(&format!("{name}.transform[{i}]"), v))
    {
        return Some(p);
    }
    g.transform
        .inverse()
        .is_none()
        .then(|| format!("{name}.transform is not invertible"))
}

fn stroke_problem(s: &Stroke) -> Option<String> {
    paint_problem("stroke.paint", &s.paint)
        .or_else(|| unit_problem("stroke.opacity", s.opacity))
        .or_else(|| finite_problem("stroke.width", s.width))
        .or_else(|| (s.width < 0.0).then(|| format!("stroke.width is {}, negative", s.width)))
        .or_else(|| finite_problem("stroke.miter_limit", s.miter_limit))
        .or_else(|| {
            (s.miter_limit < 1.0)
                .then(|| format!("stroke.miter_limit is {}, below 1", s.miter_limit))
        })
        .or_else(|| {
            let dash = s.dash.as_ref()?;
            finite_problem("stroke.dash.offset", dash.offset)
                .or_else(|| {
                    dash.array.iter().enumerate().find_map(|(i, &v)| {
                        let name = format!("stroke.dash.array[{i}]");
                        finite_problem(&name, v)
                            .or_else(|| (v < 0.0).then(|| format!("{name} is {v}, negative")))
                    })
                })
                .or_else(|| {
                    (dash.array.iter().sum::<f64>() <= 0.0)
                        .then(|| "stroke.dash.array sums to 0: no dash would ever end".to_string())
                })
        })
}

/// Checks every shape: numbers finite (its clip's parts' too), conic weights positive,
/// colours and opacities (its groups' too) in [0, 1], stroke widths non-negative, miter limits at least 1,
/// dash patterns that end.
/// The first problem in shape order is returned.
pub fn validate_shapes(shapes: &[Shape]) -> Result<(), ShapeError> {
    for (index, shape) in shapes.iter().enumerate() {
        let site = |subpath: Option<usize>, segment: Option<usize>| ShapeSite {
            shape: index,
            id: shape.id.clone(),
            subpath,
            segment,
        };
        let fail = |site: ShapeSite, problem: String| Err(ShapeError { site, problem });
        if let Some(problem) = shape
            .transform
            .0
            .iter()
            .enumerate()
            .find_map(|(i, &v)| finite_problem(&format!("transform[{i}]"), v))
        {
            return fail(site(None, None), problem);
        }
        if let Some(problem) = shape.fill.as_ref().and_then(|fill| {
            paint_problem("fill.paint", &fill.paint)
                .or_else(|| unit_problem("fill.opacity", fill.opacity))
        }) {
            return fail(site(None, None), problem);
        }
        if let Some(problem) = shape.stroke.as_ref().and_then(stroke_problem) {
            return fail(site(None, None), problem);
        }
        if let Some((s, g, problem)) = path_problem(&shape.path) {
            return fail(site(Some(s), g), problem);
        }
        // A clip shared by a row of shapes is checked once.
        if let Some(clip) = &shape.clip
            && !(index > 0 && shape.same_clip(&shapes[index - 1]))
            && let Some(problem) = clip_problem(clip)
        {
            return fail(site(None, None), problem);
        }
        if let Some(group) = &shape.group
            && !(index > 0 && shape.same_group(&shapes[index - 1]))
            && let Some(problem) = group_problem(group)
        {
            return fail(site(None, None), problem);
        }
    }
    Ok(())
}

/// The first problem of `group` and the groups it lies in, named by its place: an
/// opacity not in [0, 1] (`group.within.opacity is 2, …`), or a mask's shape
/// (`group.mask.within.shapes[1] (#dot): fill.opacity is -1, …`).
fn group_problem(group: &Group) -> Option<String> {
    let mut name = String::from("group");
    for level in std::iter::successors(Some(group), |g| g.within.as_deref()) {
        if let Some(problem) = unit_problem(&format!("{name}.opacity"), level.opacity) {
            return Some(problem);
        }
        let mut mask_name = format!("{name}.mask");
        for mask in level.mask.iter().flat_map(|m| m.levels()) {
            if let Err(e) = validate_shapes(&mask.shapes) {
                return Some(format!("{mask_name}.{e}"));
            }
            mask_name.push_str(".within");
        }
        name.push_str(".within");
    }
    None
}

/// The first broken point or segment of `path`: its subpath, its segment (none for the
/// subpath's start) and what is wrong.
fn path_problem(path: &Path) -> Option<(usize, Option<usize>, String)> {
    for (s, subpath) in path.subpaths.iter().enumerate() {
        if let Some(problem) = point_problem("start", subpath.start) {
            return Some((s, None, problem));
        }
        for (g, seg) in subpath.segments.iter().enumerate() {
            if let Some(problem) = segment_problem(seg) {
                return Some((s, Some(g), format!("{} {problem}", seg.kind_name())));
            }
        }
    }
    None
}

/// The first broken number of `clip`'s parts, at every level, named by its place (for
/// example `clip.within.parts[1].subpaths[0].segments[2]: line to[0] is NaN, …`).
fn clip_problem(clip: &Clip) -> Option<String> {
    let mut name = String::from("clip");
    for level in clip.levels() {
        for (k, part) in level.parts.iter().enumerate() {
            let at = format!("{name}.parts[{k}]");
            if let Some(problem) = part
                .transform
                .0
                .iter()
                .enumerate()
                .find_map(|(i, &v)| finite_problem(&format!("{at}.transform[{i}]"), v))
            {
                return Some(problem);
            }
            if let Some((s, g, problem)) = path_problem(&part.path) {
                let segment = g.map(|g| format!(".segments[{g}]")).unwrap_or_default();
                return Some(format!("{at}.subpaths[{s}]{segment}: {problem}"));
            }
        }
        name.push_str(".within");
    }
    None
}
