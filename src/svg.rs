//! Shapes from SVG files (feature `svg`), through usvg, which resolves CSS, `use`,
//! basic shapes, units and transforms into paths.
//!
//! Every path with a solid fill or stroke becomes a [`Shape`] in document order, under
//! its absolute transform. What the shapes cannot say is named, element by element, in
//! [`ShapeScene::skipped`], never dropped in silence: filters, patterns, raster images,
//! text (not converted to paths), blend modes, luminance masks in linearRGB (taken in
//! sRGB instead), and clip paths on the children of a `clipPath` that another
//! `clipPath` lies within. A group's
//! opacity over a single paint is folded into that paint; over several (shapes, or a
//! fill and a stroke), or with a mask, the group becomes each shape's [`Shape::group`],
//! painted into a layer of its own and composited at its opacity. A mask becomes the
//! group's [`Group::mask`]: its content's shapes in the group's coordinates, each
//! clipped by the mask's region, within the mask on the mask. Clip paths become each
//! shape's [`Shape::clip`] (or, for a `clipPath` whose children have clip paths of their
//! own, an alpha mask of those children, each clipped by its own): the
//! `clipPath`'s children in the clipped group's coordinates (its `clipPathUnits` and
//! `transform` applied by usvg), within the `clipPath`'s own `clip-path` and the clips of
//! the groups around it.
//!
//! ```
//! let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="16" height="16">
//!   <rect id="box" x="2" y="2" width="12" height="12" fill="#ff0000" opacity="0.5"/>
//! </svg>"##;
//! let scene = curvetess::svg::load(svg).unwrap();
//! assert_eq!(scene.shapes.len(), 1);
//! assert_eq!(scene.shapes[0].fill.as_ref().unwrap().opacity, 0.5);
//! assert!(scene.skipped.is_empty());
//! let view = scene.fit(32, 32);
//! assert_eq!(view.apply([16.0, 16.0]), [32.0, 32.0]);
//! ```

use crate::path::{
    Clip, ClipPart, Color, Dash, Fill, FillRule, Gradient, GradientKind, GradientStop, Group,
    LineCap, LineJoin, Mask, MaskKind, Paint, Path, Segment, Shape, ShapeScene, Skipped, Spread,
    Stroke, Subpath, Transform,
};
use std::sync::Arc;
use thiserror::Error;

/// An SVG file that could not be read.
#[derive(Debug, Error)]
pub enum SvgError {
    /// The file could not be read.
    #[error("reading {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// usvg refused the document.
    #[error("parsing the SVG: {0}")]
    Parse(String),
}

/// Reads the SVG file at `path`.
pub fn load_file(path: &std::path::Path) -> Result<ShapeScene, SvgError> {
    let data = std::fs::read(path).map_err(|source| SvgError::Io {
        path: path.display().to_string(),
        source,
    })?;
    load(&data)
}

/// Reads an SVG document.
pub fn load(data: &[u8]) -> Result<ShapeScene, SvgError> {
    let text = std::str::from_utf8(data).map_err(|_| SvgError::Parse("not UTF-8 text".into()))?;
    let tree = usvg::Tree::from_str(text, &usvg::Options::default(), &usvg::Resolvers::default())
        .map_err(|e| SvgError::Parse(e.to_string()))?;
    let mut scene = ShapeScene {
        shapes: Vec::new(),
        size: [tree.size().width() as f64, tree.size().height() as f64],
        skipped: Vec::new(),
    };
    // usvg drops text when it is built without fonts: name each text element here.
    if let Ok(doc) = usvg::roxmltree::Document::parse(text) {
        for node in doc.descendants().filter(|n| n.has_tag_name("text")) {
            scene.skipped.push(Skipped {
                feature: "text",
                element: element_name(node.attribute("id").unwrap_or(""), "text"),
                instead: "not drawn: text is drawn only when converted to paths",
            });
        }
    }
    let top = Inherited {
        opacity: 1.0,
        clip: None,
        group: None,
        base: usvg::Transform::identity(),
    };
    convert_group(tree.root(), top, &mut scene);
    Ok(scene)
}

fn element_name(id: &str, kind: &str) -> String {
    if id.is_empty() {
        format!("a {kind} without id")
    } else {
        format!("#{id}")
    }
}

/// What a group passes to what lies under it.
#[derive(Clone, Copy)]
struct Inherited<'a> {
    /// The opacity of the groups above that could be folded into paints.
    opacity: f64,
    /// The clip of the groups above.
    clip: Option<&'a Arc<Clip>>,
    /// The innermost group above painted into a layer of its own.
    group: Option<&'a Arc<Group>>,
    /// Maps the nodes' absolute transforms to the picture: the identity, or for a mask's
    /// content (whose transforms start at the mask) the masked group's.
    base: usvg::Transform,
}

/// The paths under `group`, under what the groups above pass down.
fn convert_group(group: &usvg::Group, above: Inherited<'_>, scene: &mut ShapeScene) {
    let name = || group_name(group);
    let skip = |scene: &mut ShapeScene, feature, instead| {
        scene.skipped.push(Skipped {
            feature,
            element: name(),
            instead,
        })
    };
    if !group.filters().is_empty() {
        skip(scene, "filter", "its content drawn unfiltered");
    }
    let to_picture = above.base.pre_concat(group.abs_transform());
    // The group's clip lies within the clips of the groups around it. A clipPath with a
    // clipped child is a union of intersections, which the stencil's clip bits cannot
    // hold: it clips as an alpha mask, within the rest.
    let own_clip;
    let mut clip_mask = None;
    let clip = match group.clip_path() {
        Some(c) if has_clipped_child(c.root()) => {
            clip_mask = Some(convert_clip_mask(c, to_picture, scene));
            own_clip = c
                .clip_path()
                .map(|inner| convert_clip(inner, to_picture, above.clip, scene));
            own_clip.as_ref().or(above.clip)
        }
        Some(c) => {
            own_clip = Some(convert_clip(c, to_picture, above.clip, scene));
            own_clip.as_ref()
        }
        None => above.clip,
    };
    let mask = group.mask().map(|m| convert_mask(m, to_picture, scene));
    let mask = match clip_mask {
        Some(clip) => Some(Arc::new(Mask {
            within: mask,
            ..clip
        })),
        None => mask,
    };
    if group.blend_mode() != usvg::BlendMode::Normal {
        skip(scene, "blend mode", "its content drawn in normal mode");
    }
    let mut opacity = above.opacity;
    let mut layer = above.group;
    let own_layer;
    let own = group.opacity().get() as f64;
    if let Some(mask) = mask {
        // A mask multiplies the group's layer, whatever it holds.
        own_layer = Arc::new(Group {
            opacity: own * opacity,
            within: layer.cloned(),
            mask: Some(mask),
        });
        layer = Some(&own_layer);
        opacity = 1.0;
    } else if own < 1.0 {
        if single_paint(group) {
            // One paint under it: the opacity multiplies that paint exactly.
            opacity *= own;
        } else {
            // Several: they are painted into a layer of their own, composited at it. The
            // opacity folded so far belongs to no paint under a layer, so it goes in too.
            own_layer = Arc::new(Group {
                opacity: own * opacity,
                within: layer.cloned(),
                mask: None,
            });
            layer = Some(&own_layer);
            opacity = 1.0;
        }
    }
    let under = Inherited {
        opacity,
        clip,
        group: layer,
        base: above.base,
    };
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => convert_group(g, under, scene),
            usvg::Node::Path(p) => convert_path(p, under, scene),
            usvg::Node::Image(i) => scene.skipped.push(Skipped {
                feature: "image",
                element: element_name(i.id(), "image"),
                instead: "not drawn",
            }),
            usvg::Node::Text(t) => scene.skipped.push(Skipped {
                feature: "text",
                element: element_name(t.id(), "text"),
                instead: "not drawn",
            }),
        }
    }
}

/// How messages name `group`: usvg wraps an element with a filter, mask, clip or opacity
/// in a group of its own, without id, so such a group is named by the element inside.
fn group_name(group: &usvg::Group) -> String {
    match (group.id(), first_id(group)) {
        ("", Some(inner)) => format!("#{inner}"),
        (id, _) => element_name(id, "group"),
    }
}

/// The first id under `group`.
fn first_id(group: &usvg::Group) -> Option<&str> {
    group.children().iter().find_map(|node| match node {
        usvg::Node::Group(g) if g.id().is_empty() => first_id(g),
        node => (!node.id().is_empty()).then(|| node.id()),
    })
}

/// Whether everything under `group` is one visible path with one paint, so its opacity
/// multiplies that paint exactly.
fn single_paint(group: &usvg::Group) -> bool {
    fn count(group: &usvg::Group, paints: &mut usize) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => {
                    if g.opacity().get() < 1.0 {
                        *paints += 2; // Nested opacities: not folded exactly.
                    }
                    count(g, paints)
                }
                usvg::Node::Path(p) if p.is_visible() => {
                    *paints += usize::from(p.fill().is_some()) + usize::from(p.stroke().is_some())
                }
                usvg::Node::Path(_) => {}
                _ => *paints += 1,
            }
        }
    }
    let mut paints = 0;
    count(group, &mut paints);
    paints <= 1
}

/// The clip of `clip_path` on a group whose coordinates `base` maps to the picture's,
/// within `outer`: its children's paths are the parts (their `clip-rule` is usvg's fill
/// rule), and a `clip-path` of its own, which shares the group's coordinates, clips it.
/// Whether a node under `group` (a `clipPath`'s root) has a `clip-path` of its own.
fn has_clipped_child(group: &usvg::Group) -> bool {
    group.children().iter().any(|node| match node {
        usvg::Node::Group(g) => g.clip_path().is_some() || has_clipped_child(g),
        _ => false,
    })
}

/// The clip of `clip_path`, whose children have clips of their own, on a group whose
/// coordinates `base` maps to the picture, as an alpha mask: each child's path filled
/// opaque by its `clip-rule`, clipped by its own clip. (Its own `clip-path` is the
/// caller's, as a clip.)
fn convert_clip_mask(
    clip_path: &usvg::ClipPath,
    base: usvg::Transform,
    scene: &mut ShapeScene,
) -> Mask {
    fn shapes(
        group: &usvg::Group,
        to_picture: usvg::Transform,
        clip: Option<&Arc<Clip>>,
        out: &mut Vec<Shape>,
        scene: &mut ShapeScene,
    ) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => {
                    let inner = to_picture.pre_concat(g.transform());
                    let own = g.clip_path().map(|c| convert_clip(c, inner, clip, scene));
                    shapes(g, inner, own.as_ref().or(clip), out, scene);
                }
                usvg::Node::Path(p) if p.is_visible() => out.push(Shape {
                    path: Path::from_tiny_skia(p.data()),
                    transform: transform(to_picture),
                    fill: Some(Fill {
                        paint: Color::BLACK.into(),
                        opacity: 1.0,
                        rule: clip_rule(p),
                    }),
                    clip: clip.cloned(),
                    ..Shape::default()
                }),
                // Text is named by `load`, images do not clip.
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    let to_picture = base.pre_concat(clip_path.transform());
    shapes(clip_path.root(), to_picture, None, &mut out, scene);
    Mask {
        shapes: out,
        kind: MaskKind::Alpha,
        within: None,
    }
}

fn convert_clip(
    clip_path: &usvg::ClipPath,
    base: usvg::Transform,
    outer: Option<&Arc<Clip>>,
    scene: &mut ShapeScene,
) -> Arc<Clip> {
    fn parts(
        group: &usvg::Group,
        to_picture: usvg::Transform,
        out: &mut Vec<ClipPart>,
        scene: &mut ShapeScene,
    ) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => {
                    // A group's own clip of clipped children goes through
                    // `convert_clip_mask`; a clip it lies within cannot.
                    if g.clip_path().is_some() {
                        scene.skipped.push(Skipped {
                            feature: "clip-path",
                            element: group_name(g),
                            instead: "a clip-path on a child of a clipPath that clips another: \
                                      the child clips unclipped",
                        });
                    }
                    parts(g, to_picture.pre_concat(g.transform()), out, scene);
                }
                usvg::Node::Path(p) if p.is_visible() => out.push(ClipPart {
                    path: Path::from_tiny_skia(p.data()),
                    transform: transform(to_picture),
                    rule: clip_rule(p),
                }),
                // Text is named by `load`, images do not clip.
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    parts(
        clip_path.root(),
        base.pre_concat(clip_path.transform()),
        &mut out,
        scene,
    );
    let within = match clip_path.clip_path() {
        Some(inner) => Some(convert_clip(inner, base, outer, scene)),
        None => outer.cloned(),
    };
    Arc::new(Clip { parts: out, within })
}

/// The mask of `mask` on a group whose coordinates `base` maps to the picture: its
/// content's shapes, each clipped by the mask's region (`x`, `y`, `width`, `height` in
/// the group's coordinates, as usvg resolves `maskUnits`), within the mask on it.
fn convert_mask(mask: &usvg::Mask, base: usvg::Transform, scene: &mut ShapeScene) -> Arc<Mask> {
    if mask.kind() == usvg::MaskType::Luminance
        && mask.color_interpolation() == usvg::ColorInterpolation::LinearRGB
    {
        scene.skipped.push(Skipped {
            feature: "mask in linearRGB",
            element: element_name(mask.id(), "mask"),
            instead: "its luminance taken of sRGB-encoded colours",
        });
    }
    let r = mask.rect();
    let region = Arc::new(Clip {
        parts: vec![ClipPart {
            path: Path {
                subpaths: vec![Subpath {
                    start: [r.left(), r.top()].map(f64::from),
                    segments: [
                        [r.right(), r.top()],
                        [r.right(), r.bottom()],
                        [r.left(), r.bottom()],
                    ]
                    .map(|to| Segment::Line {
                        to: to.map(f64::from),
                    })
                    .to_vec(),
                    closed: true,
                }],
            },
            transform: transform(base),
            rule: FillRule::NonZero,
        }],
        within: None,
    });
    let mut content = ShapeScene {
        shapes: Vec::new(),
        size: scene.size,
        skipped: std::mem::take(&mut scene.skipped),
    };
    let top = Inherited {
        opacity: 1.0,
        clip: Some(&region),
        group: None,
        base,
    };
    convert_group(mask.root(), top, &mut content);
    scene.skipped = content.skipped;
    let within = mask.mask().map(|m| convert_mask(m, base, scene));
    Arc::new(Mask {
        shapes: content.shapes,
        kind: match mask.kind() {
            usvg::MaskType::Luminance => MaskKind::Luminance,
            usvg::MaskType::Alpha => MaskKind::Alpha,
        },
        within,
    })
}

/// The rule a path inside a `clipPath` clips by: its `clip-rule`, which usvg gives as
/// its fill's rule.
fn clip_rule(path: &usvg::Path) -> FillRule {
    match path.fill().map(|f| f.rule()) {
        Some(usvg::FillRule::EvenOdd) => FillRule::EvenOdd,
        _ => FillRule::NonZero,
    }
}

fn transform(t: usvg::Transform) -> Transform {
    Transform([t.sx, t.ky, t.kx, t.sy, t.tx, t.ty].map(f64::from))
}

fn convert_path(path: &usvg::Path, above: Inherited<'_>, scene: &mut ShapeScene) {
    let Inherited {
        opacity,
        clip,
        group,
        base,
    } = above;
    if !path.is_visible() {
        return;
    }
    let name = || element_name(path.id(), "path");
    let geometry = Path::from_tiny_skia(path.data());
    let transform = transform(base.pre_concat(path.abs_transform()));
    let paint = |paint: &usvg::Paint, scene: &mut ShapeScene| -> Paint {
        match paint {
            usvg::Paint::Color(c) => Paint::Solid(Color::rgb8(c.red, c.green, c.blue)),
            usvg::Paint::LinearGradient(g) => Paint::Gradient(gradient(
                GradientKind::Linear {
                    start: [g.x1() as f64, g.y1() as f64],
                    end: [g.x2() as f64, g.y2() as f64],
                },
                g,
            )),
            usvg::Paint::RadialGradient(g) => Paint::Gradient(gradient(
                GradientKind::Radial {
                    centre: [g.cx() as f64, g.cy() as f64],
                    radius: g.r().get() as f64,
                    focus: [g.fx() as f64, g.fy() as f64],
                    focus_radius: g.fr().get() as f64,
                },
                g,
            )),
            usvg::Paint::Pattern(_) => {
                scene.skipped.push(Skipped {
                    feature: "pattern",
                    element: name(),
                    instead: "drawn in mid grey",
                });
                Paint::Solid(Color([0.5, 0.5, 0.5, 1.0]))
            }
        }
    };
    let fill = path.fill().map(|f| Fill {
        paint: paint(f.paint(), scene),
        opacity: f.opacity().get() as f64 * opacity,
        rule: match f.rule() {
            usvg::FillRule::NonZero => FillRule::NonZero,
            usvg::FillRule::EvenOdd => FillRule::EvenOdd,
        },
    });
    let stroke = path.stroke().map(|s| Stroke {
        paint: paint(s.paint(), scene),
        opacity: s.opacity().get() as f64 * opacity,
        width: s.width().get() as f64,
        join: match s.linejoin() {
            usvg::LineJoin::Miter | usvg::LineJoin::MiterClip => LineJoin::Miter,
            usvg::LineJoin::Round => LineJoin::Round,
            usvg::LineJoin::Bevel => LineJoin::Bevel,
        },
        miter_limit: s.miterlimit().get() as f64,
        cap: match s.linecap() {
            usvg::LineCap::Butt => LineCap::Butt,
            usvg::LineCap::Round => LineCap::Round,
            usvg::LineCap::Square => LineCap::Square,
        },
        dash: s.dasharray().map(|array| Dash {
            array: array.iter().map(|&v| v as f64).collect(),
            offset: s.dashoffset() as f64,
        }),
    });
    let id = (!path.id().is_empty()).then(|| path.id().to_string());
    let shape = |fill, stroke| Shape {
        path: geometry.clone(),
        transform,
        fill,
        stroke,
        id: id.clone(),
        clip: clip.cloned(),
        group: group.cloned(),
    };
    match path.paint_order() {
        usvg::PaintOrder::FillAndStroke => scene.shapes.push(shape(fill, stroke)),
        usvg::PaintOrder::StrokeAndFill => {
            if stroke.is_some() {
                scene.shapes.push(shape(None, stroke));
            }
            if fill.is_some() {
                scene.shapes.push(shape(fill, None));
            }
        }
    }
}

/// A gradient of `kind` with `base`'s stops, spread and transform.
fn gradient(kind: GradientKind, base: &usvg::BaseGradient) -> Gradient {
    let t = base.transform();
    Gradient {
        kind,
        stops: base
            .stops()
            .iter()
            .map(|stop| {
                let c = stop.color();
                GradientStop {
                    offset: stop.offset().get() as f64,
                    color: Color([
                        c.red as f64 / 255.0,
                        c.green as f64 / 255.0,
                        c.blue as f64 / 255.0,
                        stop.opacity().get() as f64,
                    ]),
                }
            })
            .collect(),
        spread: match base.spread_method() {
            usvg::SpreadMethod::Pad => Spread::Pad,
            usvg::SpreadMethod::Reflect => Spread::Reflect,
            usvg::SpreadMethod::Repeat => Spread::Repeat,
        },
        transform: Transform([t.sx, t.ky, t.kx, t.sy, t.tx, t.ty].map(f64::from)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsupported_features_are_named_per_element() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="20">
          <defs>
            <linearGradient id="g"><stop offset="0" stop-color="#000"/><stop offset="1" stop-color="#fff"/></linearGradient>
            <filter id="blur"><feGaussianBlur stdDeviation="1"/></filter>
          </defs>
          <g id="layer" opacity="0.5">
            <rect width="4" height="4"/>
            <rect x="2" width="4" height="4"/>
          </g>
          <rect id="shaded" width="4" height="4" fill="url(#g)"/>
          <rect id="soft" width="4" height="4" filter="url(#blur)"/>
          <text id="label" x="1" y="9">hi</text>
        </svg>"##;
        let scene = load(svg).unwrap();
        let said: Vec<String> = scene.skipped.iter().map(ToString::to_string).collect();
        for expected in ["skipped: text on #label", "skipped: filter on #soft"] {
            assert!(
                said.iter().any(|s| s.starts_with(expected)),
                "{expected} in {said:?}"
            );
        }
        assert_eq!(said.len(), 2, "{said:?}");
        assert_eq!(scene.size, [10.0, 20.0]);
        let view = scene.fit(20, 20);
        assert_eq!(view.apply([0.0, 0.0]), [5.0, 0.0], "centred horizontally");
    }

    #[test]
    fn group_opacity_over_several_paints_becomes_a_group() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20">
          <g id="layer" opacity="0.5">
            <rect width="4" height="4"/>
            <g opacity="0.8"><rect x="2" width="4" height="4"/><rect x="3" width="4" height="4"/></g>
            <g opacity="0.5"><rect y="8" width="4" height="4"/></g>
          </g>
          <circle id="ring" r="4" cx="10" cy="10" fill="red" stroke="blue" opacity="0.25"/>
          <rect id="alone" width="4" height="4" opacity="0.75"/>
        </svg>"##;
        let scene = load(svg).unwrap();
        assert!(scene.skipped.is_empty(), "{:?}", scene.skipped);
        let group = |i: usize| scene.shapes[i].group.as_ref();
        let opacity = |i: usize| scene.shapes[i].fill.as_ref().unwrap().opacity;
        let outer = group(0).expect("in the layer");
        assert_eq!(outer.opacity, 0.5);
        assert!(outer.within.is_none());
        // The nested group of two paints is a group within it.
        let inner = group(1).expect("in the nested group");
        assert!(Arc::ptr_eq(inner, group(2).unwrap()));
        assert_eq!(inner.opacity, 0.8f32 as f64);
        assert!(Arc::ptr_eq(inner.within.as_ref().unwrap(), outer));
        // One paint under a nested opacity: folded into it, in the outer group.
        assert!(Arc::ptr_eq(group(3).unwrap(), outer));
        assert_eq!((opacity(0), opacity(3)), (1.0, 0.5));
        // A fill and a stroke under one opacity: a group of their own.
        let ring = group(4).expect("the circle's group");
        assert_eq!(ring.opacity, 0.25);
        assert_eq!(scene.shapes[4].stroke.as_ref().unwrap().opacity, 1.0);
        // One paint: folded, no group.
        assert!(group(5).is_none());
        assert_eq!(opacity(5), 0.75);
    }

    #[test]
    fn masks_become_the_masks_of_groups() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20">
          <mask id="outer" maskUnits="userSpaceOnUse" x="0" y="0" width="10" height="20">
            <rect width="20" height="20" fill="#fff"/>
          </mask>
          <mask id="inner" mask="url(#outer)" mask-type="alpha" maskUnits="userSpaceOnUse"
                x="2" y="3" width="4" height="5">
            <rect width="8" height="8" fill="#000"/>
            <circle cx="4" cy="4" r="2"/>
          </mask>
          <mask id="linear" style="color-interpolation: linearRGB" maskUnits="userSpaceOnUse">
            <rect width="8" height="8" fill="#fff"/>
          </mask>
          <g transform="translate(10 0)" mask="url(#inner)">
            <rect id="only" width="4" height="4"/>
          </g>
          <rect width="4" height="4" mask="url(#linear)"/>
        </svg>"##;
        let scene = load(svg).unwrap();
        let said: Vec<String> = scene.skipped.iter().map(ToString::to_string).collect();
        assert_eq!(said.len(), 1, "{said:?}");
        assert!(
            said[0].starts_with("skipped: mask in linearRGB on #linear"),
            "{said:?}"
        );
        // A mask on a single shape still needs a group: it is its layer that is masked.
        let group = scene.shapes[0].group.as_ref().expect("a group");
        assert_eq!(group.opacity, 1.0);
        let mask = group.mask.as_ref().expect("masked");
        assert_eq!(mask.kind, MaskKind::Alpha);
        assert_eq!(mask.shapes.len(), 2);
        // The content in the masked group's coordinates, clipped by the mask's region.
        assert_eq!(mask.shapes[0].transform.0, [1.0, 0.0, 0.0, 1.0, 10.0, 0.0]);
        let region = mask.shapes[0].clip.as_ref().expect("the region");
        assert!(Arc::ptr_eq(region, mask.shapes[1].clip.as_ref().unwrap()));
        assert_eq!(region.parts[0].transform.apply([2.0, 3.0]), [12.0, 3.0]);
        assert_eq!(region.parts[0].path.subpaths[0].segments.len(), 3);
        // Within the mask on the mask, of luminance.
        let outer = mask.within.as_ref().expect("within the outer mask");
        assert_eq!(outer.kind, MaskKind::Luminance);
        assert_eq!(mask.levels().count(), 2);
        assert!(scene.shapes[1].group.as_ref().unwrap().mask.is_some());
    }

    #[test]
    fn clip_paths_become_the_clips_of_their_shapes() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" width="20" height="20">
          <clipPath id="band"><rect y="5" width="20" height="10"/></clipPath>
          <clipPath id="disc" clip-path="url(#band)" transform="translate(1 0)">
            <circle cx="10" cy="10" r="8" clip-rule="evenodd"/>
            <rect width="1" height="1" transform="scale(2)"/>
          </clipPath>
          <clipPath id="nested"><rect width="20" height="20" clip-path="url(#band)"/></clipPath>
          <g clip-path="url(#disc)" transform="translate(0 2)">
            <rect width="20" height="20"/>
            <rect width="10" height="10"/>
          </g>
          <rect width="20" height="20" clip-path="url(#nested)"/>
          <rect width="20" height="20"/>
        </svg>"##;
        let scene = load(svg).unwrap();
        assert_eq!(scene.shapes.len(), 4);
        let clip = scene.shapes[0].clip.as_ref().expect("clipped");
        // One clip for the group's shapes.
        assert!(Arc::ptr_eq(clip, scene.shapes[1].clip.as_ref().unwrap()));
        assert!(scene.shapes[3].clip.is_none());
        // The disc and the square, in the group's coordinates after the clip's transform.
        assert_eq!(clip.parts.len(), 2);
        assert_eq!(clip.parts[0].rule, FillRule::EvenOdd);
        assert_eq!(clip.parts[0].transform.0, [1.0, 0.0, 0.0, 1.0, 1.0, 2.0]);
        assert_eq!(clip.parts[1].transform.0, [2.0, 0.0, 0.0, 2.0, 1.0, 2.0]);
        // Within the band, in the group's coordinates without the clip's transform.
        let band = clip.within.as_ref().expect("within the band");
        assert_eq!(band.parts.len(), 1);
        assert_eq!(band.parts[0].transform.0, [1.0, 0.0, 0.0, 1.0, 0.0, 2.0]);
        assert!(band.within.is_none());
        // A clip-path on a clipPath's child: the clip is an alpha mask of the child,
        // clipped by its own clip, on a group of the clipped shape.
        assert!(scene.skipped.is_empty(), "{:?}", scene.skipped);
        assert!(scene.shapes[2].clip.is_none());
        let mask = scene.shapes[2]
            .group
            .as_ref()
            .unwrap()
            .mask
            .as_ref()
            .unwrap();
        assert_eq!(mask.kind, MaskKind::Alpha);
        assert_eq!(mask.shapes.len(), 1);
        let own = mask.shapes[0].clip.as_ref().expect("the child's own clip");
        assert_eq!(own.parts.len(), 1);
        assert_eq!(own.parts[0].path.subpaths[0].start, [0.0, 5.0], "the band");
    }

    #[test]
    fn strokes_keep_their_style_and_bad_documents_are_refused() {
        let svg = br##"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 8 8">
          <path d="M1 1 L7 7" stroke="#00ff00" stroke-width="2" stroke-linecap="round"
                stroke-linejoin="bevel" stroke-dasharray="1 2 3" fill="none"/>
        </svg>"##;
        let scene = load(svg).unwrap();
        let stroke = scene.shapes[0].stroke.as_ref().unwrap();
        assert_eq!(
            (stroke.width, stroke.cap, stroke.join),
            (2.0, LineCap::Round, LineJoin::Bevel)
        );
        assert!(scene.shapes[0].fill.is_none());
        assert_eq!(
            stroke.dash.as_ref().unwrap().array.len(),
            6,
            "odd dash arrays repeat"
        );
        assert!(matches!(load(b"<svg"), Err(SvgError::Parse(_))));
    }
}
