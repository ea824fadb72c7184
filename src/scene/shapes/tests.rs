//! Tests of the JSON form of shapes (`super::shapes`), through `Scene::from_json`.

use crate::Scene;
use crate::path::{FillRule, GradientKind, LineCap, LineJoin, MaskKind, Paint, Segment, Spread};

/// A scene of one shape, written as `shape` (a JSON object's body).
fn one(shape: &str) -> String {
    format!(r#"{{"shapes": [{{{shape}}}]}}"#)
}

fn refusal(json: &str) -> String {
    match Scene::from_json(json) {
        Ok(_) => panic!("accepted: {json}"),
        Err(e) => {
            assert!(e.is_invalid_input());
            e.to_string()
        }
    }
}

#[test]
fn every_field_reaches_the_model() {
    let scene = Scene::from_json(
        r##"{"view_box": [0, 0, 10, 5], "shapes": [{
            "id": "s", "transform": [2, 0, 0, 1, 1, 0],
            "fill": {"paint": "#ff000080", "opacity": 0.5, "rule": "evenodd"},
            "stroke": {"paint": {"kind": "radial", "centre": [1, 1], "radius": 2,
                                 "stops": [{"offset": 0, "color": "#000000"},
                                           {"offset": 1, "color": "#ffffff"}],
                                 "spread": "reflect"},
                       "width": 3, "join": "round", "miter_limit": 5, "cap": "square",
                       "dash": {"array": [2, 1], "offset": 0.5}},
            "subpaths": [{"start": [0, 0], "closed": true, "segments": [
                {"kind": "line", "to": [1, 0]},
                {"kind": "quad", "ctrl": [2, 0], "to": [2, 1]},
                {"kind": "cubic", "ctrl1": [2, 2], "ctrl2": [1, 2], "to": [0, 2]},
                {"kind": "conic", "ctrl": [0, 3], "to": [1, 3], "weight": 0.5}]}]}]}"##,
    )
    .unwrap();
    assert!(scene.curves.is_empty());
    assert_eq!(scene.view_box, Some([0.0, 0.0, 10.0, 5.0]));
    let shape = &scene.shapes[0];
    assert_eq!(shape.id.as_deref(), Some("s"));
    assert_eq!(shape.transform.0, [2.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
    let fill = shape.fill.as_ref().unwrap();
    assert_eq!(fill.rule, FillRule::EvenOdd);
    assert_eq!(fill.opacity, 0.5);
    let Paint::Solid(c) = &fill.paint else {
        panic!("solid fill")
    };
    assert_eq!(c.0, [1.0, 0.0, 0.0, 128.0 / 255.0]);
    let stroke = shape.stroke.as_ref().unwrap();
    assert_eq!(
        (stroke.width, stroke.join, stroke.miter_limit, stroke.cap),
        (3.0, LineJoin::Round, 5.0, LineCap::Square)
    );
    let dash = stroke.dash.as_ref().unwrap();
    assert_eq!(
        (dash.array.as_slice(), dash.offset),
        ([2.0, 1.0].as_slice(), 0.5)
    );
    let Paint::Gradient(g) = &stroke.paint else {
        panic!("gradient stroke")
    };
    assert_eq!(g.spread, Spread::Reflect);
    assert_eq!(
        g.kind,
        GradientKind::Radial {
            centre: [1.0, 1.0],
            radius: 2.0,
            focus: [1.0, 1.0],
            focus_radius: 0.0
        }
    );
    let sub = &shape.path.subpaths[0];
    assert!(sub.closed);
    assert_eq!(
        sub.segments,
        [
            Segment::Line { to: [1.0, 0.0] },
            Segment::Quad {
                ctrl: [2.0, 0.0],
                to: [2.0, 1.0]
            },
            Segment::Cubic {
                ctrl1: [2.0, 2.0],
                ctrl2: [1.0, 2.0],
                to: [0.0, 2.0]
            },
            Segment::Conic {
                ctrl: [0.0, 3.0],
                to: [1.0, 3.0],
                weight: 0.5
            },
        ]
    );
}

#[test]
fn the_readmes_scene_examples_are_valid_scenes() {
    let readme = include_str!("../../../README.md");
    let blocks: Vec<&str> = readme
        .split("```json\n")
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap())
        .collect();
    assert!(blocks.len() >= 2);
    for block in blocks {
        if let Err(e) = Scene::from_json(block) {
            panic!("{e}\n{block}");
        }
    }
}

#[test]
fn defaults_are_svgs() {
    let scene =
        Scene::from_json(&one(r#""stroke": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [4, 2]}]}]"#))
            .unwrap();
    let stroke = scene.shapes[0].stroke.as_ref().unwrap();
    assert_eq!(
        (
            stroke.width,
            stroke.join,
            stroke.miter_limit,
            stroke.cap,
            stroke.opacity
        ),
        (1.0, LineJoin::Miter, 4.0, LineCap::Butt, 1.0)
    );
    assert!(matches!(stroke.paint, Paint::Solid(c) if c.0 == [0.0, 0.0, 0.0, 1.0]));
    assert!(!scene.shapes[0].path.subpaths[0].closed);
    // An empty dash array is no dashing, as in SVG.
    let undashed = Scene::from_json(&one(
        r#""stroke": {"dash": {"array": []}}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [4, 2]}]}]"#,
    ))
    .unwrap();
    assert_eq!(undashed.shapes[0].stroke.as_ref().unwrap().dash, None);
    // Without a view box, the bounds and half the miter-limited width around them.
    assert_eq!(scene.shape_view_box(), [-2.0, -2.0, 8.0, 6.0]);
}

#[test]
fn an_arc_becomes_conics_that_end_where_it_says() {
    let scene = Scene::from_json(&one(
        r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [
            {"kind": "arc", "radii": [2, 1], "rotation": 30, "large_arc": true, "sweep": true, "to": [1, 1]}]}]"#,
    ))
    .unwrap();
    let segments = &scene.shapes[0].path.subpaths[0].segments;
    assert!((2..=4).contains(&segments.len()), "{segments:?}");
    assert!(segments.iter().all(|s| matches!(s, Segment::Conic { .. })));
    assert_eq!(scene.shapes[0].path.subpaths[0].end(), [1.0, 1.0]);
    // The next segment starts where the arc ends: indices stay the file's.
    let e = refusal(&one(
        r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [
            {"kind": "arc", "radii": [2, 1], "to": [1, 1]},
            {"kind": "line"}]}]"#,
    ));
    assert_eq!(
        e,
        "shapes[0]: subpaths[0].segments[1]: a line segment needs to"
    );
}

#[test]
fn refusals_name_the_shape_subpath_segment_and_field() {
    let sub = r#""subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [1, 0]}]}]"#;
    let cases = [
        (
            one(
                r#""id": "logo", "fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [1, 0]}, {"kind": "cubic", "ctrl1": [1, 1], "to": [2, 2]}]}]"#,
            ),
            "shapes[0] (#logo): subpaths[0].segments[1]: a cubic segment needs ctrl2",
        ),
        (
            one(
                r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [1, 0], "weight": 2}]}]"#,
            ),
            "shapes[0]: subpaths[0].segments[0]: weight belongs to conic segments, not to a line",
        ),
        (
            one(
                r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "conic", "ctrl": [1, 1], "to": [2, 0], "weight": -1}]}]"#,
            ),
            "shapes[0]: subpaths[0].segments[0]: conic weight is -1, not positive",
        ),
        (
            one(r#""fill": {}, "subpaths": [{"start": [0, 1e151], "segments": []}]"#),
            "shapes[0]: subpaths[0]: start[1] = 1e151 is larger in magnitude than the limit 1e150",
        ),
        (
            one(sub),
            "shapes[0]: neither fill nor stroke: the shape would draw nothing",
        ),
        (
            one(
                r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "arc", "radii": [1, 1]}]}]"#,
            ),
            "shapes[0]: subpaths[0].segments[0]: an arc segment needs to",
        ),
        (
            one(&format!(r#""stroke": {{"width": 1e300}}, {sub}"#)),
            "shapes[0]: stroke.width = 1e300 is larger in magnitude than the limit 1e150",
        ),
        (
            one(&format!(
                r#""stroke": {{"dash": {{"array": [1, 2e200]}}}}, {sub}"#
            )),
            "shapes[0]: stroke.dash.array[1] = 2e200 is larger in magnitude than the limit 1e150",
        ),
        (
            one(&format!(
                r#""id": "a\u001bb", "stroke": {{"width": -1}}, {sub}"#
            )),
            "shapes[0] (#a\\u{1b}b): stroke.width is -1, negative",
        ),
        (
            one(r#""fill": {}, "subpaths": []"#),
            "shapes[0]: subpaths: the shape has no subpaths",
        ),
        (
            one(&format!(
                r#""fill": {{"paint": {{"kind": "linear", "start": [0, 0], "stops": []}}}}, {sub}"#
            )),
            "shapes[0]: fill.paint: a linear gradient needs end",
        ),
        (
            one(&format!(
                r#""fill": {{"paint": {{"kind": "linear", "start": [0, 0], "end": [1, 0], "radius": 1, "stops": []}}}}, {sub}"#
            )),
            "shapes[0]: fill.paint: radius belongs to radial gradients, not to a linear gradient",
        ),
        (
            one(&format!(
                r#""fill": {{"paint": {{"kind": "radial", "centre": [0, 0], "radius": 1e200, "stops": []}}}}, {sub}"#
            )),
            "shapes[0]: fill.paint.radius = 1e200 is larger in magnitude than the limit 1e150",
        ),
        (
            format!(r#"{{"view_box": [0, 0, 0, 1], "shapes": [{{"fill": {{}}, {sub}}}]}}"#),
            "view_box: width and height must be positive, not 0 and 1",
        ),
    ];
    let mut wrong = Vec::new();
    for (json, expected) in &cases {
        let got = refusal(json);
        if got != *expected {
            wrong.push(format!("  got:      {got}\n  expected: {expected}"));
        }
    }
    assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
}

#[test]
fn json_errors_give_the_path_into_the_shapes() {
    let colour = refusal(&one(
        r##""fill": {"paint": "#12"}, "subpaths": [{"start": [0, 0]}]"##,
    ));
    assert!(colour.starts_with("shapes[0].fill.paint: "), "{colour}");
    let field = refusal(&one(
        r#""fill": {}, "subpaths": [{"start": [0, 0], "segment": []}]"#,
    ));
    assert!(
        field.starts_with("shapes[0].subpaths[0].segment: unknown field `segment`"),
        "{field}"
    );
    let kind = refusal(&one(
        r#""fill": {}, "subpaths": [{"start": [0, 0], "segments": [{"kind": "spline", "to": [1, 0]}]}]"#,
    ));
    assert!(
        kind.starts_with("shapes[0].subpaths[0].segments[0].kind: unknown variant `spline`"),
        "{kind}"
    );
}

#[test]
fn a_scene_of_shapes_tessellates_as_one_curve_per_segment() {
    let scene = Scene::from_json(
        r##"{"curves": [{"kind": "bezier", "points": [[0, 0], [1, 1]]}],
             "shapes": [{"fill": {}, "transform": [1, 0, 0, 1, 10, 0],
                 "subpaths": [{"start": [0, 0], "closed": true, "segments": [
                     {"kind": "line", "to": [1, 0]}, {"kind": "quad", "ctrl": [1, 1], "to": [0, 1]}]}]}]}"##,
    )
    .unwrap()
    .with_shape_curves()
    .unwrap();
    // The curve, two segments and the closing line.
    assert_eq!(scene.curves.len(), 4);
    assert!(scene.shapes.is_empty());
    let first = scene.curves[1].curve.control_points();
    assert_eq!((first[0].x, first[0].y), (10.0, 0.0));
}

#[test]
fn clips_reach_the_model_and_shapes_that_name_one_share_it() {
    let square = r#""subpaths": [{"start": [0, 0], "closed": true, "segments": [
        {"kind": "line", "to": [4, 0]}, {"kind": "line", "to": [4, 4]},
        {"kind": "line", "to": [0, 4]}]}]"#;
    let scene = Scene::from_json(&format!(
        r#"{{"view_box": [-2, -2, 10, 10],
            "clips": [{{"id": "outer", "parts": [{{{square}}}]}},
                      {{"parts": [{{{square}, "transform": [2, 0, 0, 2, 1, 1], "rule": "evenodd"}},
                                 {{{square}}}], "within": 0}}],
            "shapes": [{{"fill": {{}}, {square}, "clip": 1}},
                       {{"fill": {{}}, {square}, "clip": 1}},
                       {{"fill": {{}}, {square}}}]}}"#
    ))
    .unwrap();
    let [a, b, c] = &scene.shapes[..] else {
        panic!("three shapes")
    };
    let clip = a.clip.as_ref().expect("clipped");
    assert!(std::sync::Arc::ptr_eq(clip, b.clip.as_ref().unwrap()));
    assert!(c.clip.is_none());
    assert_eq!(clip.parts.len(), 2);
    assert_eq!(clip.parts[0].rule, FillRule::EvenOdd);
    assert_eq!(clip.parts[0].transform.0, [2.0, 0.0, 0.0, 2.0, 1.0, 1.0]);
    assert_eq!(clip.parts[1].rule, FillRule::NonZero);
    assert_eq!(clip.levels().count(), 2);
    // On the page, the clips move with the shapes, and stay shared.
    let page = scene.shape_scene().unwrap();
    let clip = page.shapes[0].clip.as_ref().unwrap();
    assert!(std::sync::Arc::ptr_eq(
        clip,
        page.shapes[1].clip.as_ref().unwrap()
    ));
    assert_eq!(clip.parts[0].transform.apply([0.0, 0.0]), [3.0, 3.0]);
    let within = clip.within.as_ref().unwrap();
    assert_eq!(within.parts[0].transform.apply([0.0, 0.0]), [2.0, 2.0]);
}

#[test]
fn refusals_name_the_clip_part_subpath_and_segment() {
    let sub = r#""subpaths": [{"start": [0, 0], "segments": [{"kind": "line", "to": [1, 0]}]}]"#;
    let shape = format!(r#"{{"fill": {{}}, {sub}}}"#);
    let cases = [
        (
            format!(
                r#"{{"clips": [{{"parts": [{{{sub}}}]}}], "shapes": [{shape}, {{"fill": {{}}, {sub}, "clip": 1}}]}}"#
            ),
            "shapes[1]: clip is 1, but the scene has 1 clips".to_string(),
        ),
        (
            format!(
                r#"{{"clips": [{{"id": "a", "parts": [], "within": 0}}], "shapes": [{shape}]}}"#
            ),
            "clips[0] (#a): within is 0: a clip lies within an earlier clip, and this is the first"
                .into(),
        ),
        (
            format!(
                r#"{{"clips": [{{"parts": []}}, {{"parts": [], "within": 1}}], "shapes": [{shape}]}}"#
            ),
            "clips[1]: within is 1: a clip lies within an earlier clip (0 to 0)".into(),
        ),
        (
            format!(
                r#"{{"clips": [{{"parts": [{{{sub}}}]}}, {{"parts": [{{{sub}}}, {{"subpaths": [{{"start": [0, 0], "segments": [{{"kind": "conic", "ctrl": [1, 1], "to": [2, 0], "weight": 0}}]}}]}}]}}], "shapes": [{shape}]}}"#
            ),
            "clips[1]: parts[1].subpaths[0].segments[0]: conic weight is 0, not positive".into(),
        ),
        (
            format!(r#"{{"clips": [{{"parts": [{{"rule": "evenodd"}}]}}], "shapes": [{shape}]}}"#),
            "clips[0]: parts[0].subpaths: the part has no subpaths".into(),
        ),
        (
            format!(
                r#"{{"clips": [{{"parts": [{{{sub}, "transform": [1, 0, 0, 1, 0, 1e200]}}]}}], "shapes": [{shape}]}}"#
            ),
            "clips[0]: parts[0].transform[5] = 1e200 is larger in magnitude than the limit 1e150"
                .into(),
        ),
    ];
    for (json, expected) in cases {
        assert_eq!(refusal(&json), expected, "{json}");
    }
    // Unknown fields are refused with their path.
    let e = refusal(&format!(
        r#"{{"clips": [{{"parts": [{{{sub}, "fill": {{}}}}]}}], "shapes": [{shape}]}}"#
    ));
    assert!(
        e.starts_with("clips[0].parts[0].fill: unknown field `fill`"),
        "{e}"
    );
}

#[test]
fn groups_reach_the_model_and_refusals_name_the_group() {
    let square = r#""subpaths": [{"start": [0, 0], "closed": true, "segments": [
        {"kind": "line", "to": [4, 0]}, {"kind": "line", "to": [4, 4]},
        {"kind": "line", "to": [0, 4]}]}]"#;
    let scene = Scene::from_json(&format!(
        r#"{{"groups": [{{"id": "outer", "opacity": 0.5}}, {{"opacity": 0.25, "within": 0}}],
            "shapes": [{{"fill": {{}}, {square}, "group": 1}},
                       {{"fill": {{}}, {square}, "group": 1}},
                       {{"fill": {{}}, {square}, "group": 0}},
                       {{"fill": {{}}, {square}}}]}}"#
    ))
    .unwrap();
    let [a, b, c, d] = &scene.shapes[..] else {
        panic!("four shapes")
    };
    let inner = a.group.as_ref().expect("in a group");
    assert!(std::sync::Arc::ptr_eq(inner, b.group.as_ref().unwrap()));
    assert_eq!(inner.opacity, 0.25);
    let outer = c.group.as_ref().unwrap();
    assert!(std::sync::Arc::ptr_eq(
        inner.within.as_ref().unwrap(),
        outer
    ));
    assert!(d.group.is_none());
    // On the page the groups stay shared.
    let page = scene.shape_scene().unwrap();
    assert!(page.shapes[0].same_group(&page.shapes[1]));

    let shape = format!(r#"{{"fill": {{}}, {square}}}"#);
    for (json, expected) in [
        (
            format!(
                r#"{{"groups": [{{"opacity": 0.5}}], "shapes": [{{"fill": {{}}, {square}, "group": 2}}]}}"#
            ),
            "shapes[0]: group is 2, but the scene has 1 groups",
        ),
        (
            format!(r#"{{"groups": [{{"id": "g", "opacity": 1.5}}], "shapes": [{shape}]}}"#),
            "groups[0] (#g): opacity is 1.5, not in [0, 1]",
        ),
        (
            format!(r#"{{"groups": [{{"within": 0}}], "shapes": [{shape}]}}"#),
            "groups[0]: within is 0: a group lies within an earlier group, and this is the first",
        ),
        (
            format!(r#"{{"groups": [{{"opacity": 0.5, "within": 0}}], "shapes": [{shape}]}}"#),
            "groups[0]: within is 0: a group lies within an earlier group, and this is the first",
        ),
        (
            format!(r#"{{"groups": [{{}}], "shapes": [{shape}]}}"#),
            "groups[0]: opacity: a group needs its opacity",
        ),
    ] {
        assert_eq!(refusal(&json), expected, "{json}");
    }
    let e = refusal(&format!(
        r#"{{"groups": [{{"opacity": 0.5, "clip": 0}}], "shapes": [{shape}]}}"#
    ));
    assert!(e.starts_with("groups[0].clip: unknown field `clip`"), "{e}");
}

#[test]
fn masks_reach_their_groups_move_onto_the_page_and_refusals_name_them() {
    let square = |at: f64| {
        format!(
            r#""subpaths": [{{"start": [{at}, {at}], "closed": true, "segments": [
            {{"kind": "line", "to": [{b}, {at}]}}, {{"kind": "line", "to": [{b}, {b}]}},
            {{"kind": "line", "to": [{at}, {b}]}}]}}]"#,
            b = at + 4.0
        )
    };
    let (a, b) = (square(0.0), square(2.0));
    let scene = Scene::from_json(&format!(
        r##"{{"clips": [{{"parts": [{{{a}}}]}}],
            "masks": [{{"id": "soft", "kind": "alpha", "shapes": [{{"fill": {{}}, {a}, "clip": 0}}]}},
                      {{"within": 0, "shapes": [{{"fill": {{"paint": "#808080"}}, {b}}}]}}],
            "groups": [{{"opacity": 1, "mask": 1}}],
            "shapes": [{{"fill": {{}}, {b}, "group": 0}}, {{"fill": {{}}, {a}, "transform": [1, 0, 0, 1, -10, 0]}}]}}"##
    ))
    .unwrap();
    let mask = scene.shapes[0]
        .group
        .as_ref()
        .unwrap()
        .mask
        .as_ref()
        .unwrap();
    assert_eq!(mask.kind, MaskKind::Luminance);
    let within = mask.within.as_ref().expect("within the first mask");
    assert_eq!(within.kind, MaskKind::Alpha);
    assert!(within.shapes[0].clip.is_some());
    // On the page (its origin at the bounds' corner, x = -10), the masks' shapes and
    // their clips move with the shapes.
    let page = scene.shape_scene().unwrap();
    let mask = page.shapes[0]
        .group
        .as_ref()
        .unwrap()
        .mask
        .as_ref()
        .unwrap();
    assert_eq!(mask.shapes[0].transform.apply([0.0, 0.0]), [10.0, 0.0]);
    let within = mask.within.as_ref().unwrap();
    let clip = within.shapes[0].clip.as_ref().unwrap();
    assert_eq!(clip.parts[0].transform.apply([0.0, 0.0]), [10.0, 0.0]);

    let shape = format!(r#"{{"fill": {{}}, {a}}}"#);
    for (json, expected) in [
        (
            format!(r#"{{"groups": [{{"opacity": 1, "mask": 0}}], "shapes": [{shape}]}}"#),
            "groups[0]: mask is 0, but the scene has 0 masks".to_string(),
        ),
        (
            format!(
                r#"{{"masks": [{{"id": "m", "shapes": [{shape}, {{"fill": {{"opacity": 2}}, {a}}}]}}], "shapes": [{shape}]}}"#
            ),
            "masks[0] (#m): shapes[1]: fill.opacity is 2, not in [0, 1]".into(),
        ),
        (
            format!(
                r#"{{"masks": [{{"shapes": [{{"fill": {{}}, {a}, "group": 0}}]}}], "shapes": [{shape}]}}"#
            ),
            "masks[0]: shapes[0].group: a mask's shapes lie in no group".into(),
        ),
        (
            format!(r#"{{"masks": [{{"shapes": [], "within": 0}}], "shapes": [{shape}]}}"#),
            "masks[0]: within is 0: a mask lies within an earlier mask, and this is the first"
                .into(),
        ),
    ] {
        assert_eq!(refusal(&json), expected, "{json}");
    }
    let e = refusal(&format!(
        r#"{{"masks": [{{"kind": "luma", "shapes": []}}], "shapes": [{shape}]}}"#
    ));
    assert!(
        e.starts_with("masks[0].kind: unknown variant `luma`"),
        "{e}"
    );
}
