//! Tests of the fill plan (`super`): layers, clips, strokes, culling, fans.

use super::*;
use crate::path::{Color, Fill, Subpath};

fn square(at: Point, size: f64) -> Subpath {
    Subpath {
        start: at,
        segments: vec![
            Segment::Line {
                to: [at[0] + size, at[1]],
            },
            Segment::Cubic {
                ctrl1: [at[0] + size, at[1] + size / 3.0],
                ctrl2: [at[0] + size, at[1] + 2.0 * size / 3.0],
                to: [at[0] + size, at[1] + size],
            },
            Segment::Line {
                to: [at[0], at[1] + size],
            },
        ],
        closed: true,
    }
}

#[test]
fn shapes_that_share_a_clip_share_one_run_after_its_parts() {
    use crate::path::{Clip, ClipPart};
    use std::sync::Arc;
    let part = |at, size, rule| ClipPart {
        path: Path {
            subpaths: vec![square(at, size)],
        },
        transform: Transform::scale_translate(2.0, 2.0, 0.0, 0.0),
        rule,
    };
    let shape = |at, clip: Option<&Arc<Clip>>| Shape {
        clip: clip.cloned(),
        ..Shape::filled(
            Path {
                subpaths: vec![square(at, 4.0)],
            },
            Fill::default(),
        )
    };
    let inner = Arc::new(Clip {
        parts: vec![part([0.0, 0.0], 8.0, FillRule::NonZero)],
        within: None,
    });
    let clip = Arc::new(Clip {
        parts: vec![
            part([1.0, 1.0], 2.0, FillRule::EvenOdd),
            part([5.0, 5.0], 2.0, FillRule::NonZero),
        ],
        within: Some(inner.clone()),
    });
    let outside = Arc::new(Clip {
        parts: vec![part([50.0, 50.0], 1.0, FillRule::NonZero)],
        within: None,
    });
    let shapes = [
        shape([0.0, 0.0], Some(&clip)),
        shape([2.0, 2.0], Some(&clip)),
        // Another clip equal in value is another run: runs go by the `Arc`.
        shape([0.0, 0.0], Some(&Arc::new((*inner).clone()))),
        // Clips reaching nothing of the picture: no layers, not even the shape's.
        shape([0.0, 0.0], Some(&outside)),
        // A clip whose shapes all lie outside: taken back with them.
        shape([40.0, 40.0], Some(&inner)),
        shape([0.0, 0.0], None),
    ];
    let plan = plan_fills_within(&shapes, &Transform::IDENTITY, [0.0, 0.0, 32.0, 32.0]).unwrap();
    let parts: Vec<_> = plan
        .layers
        .iter()
        .map(|l| (l.shape, l.part, l.rule))
        .collect();
    use FillRule::{EvenOdd, NonZero};
    use LayerPart::Clip as C;
    let f = LayerPart::Fill;
    assert_eq!(
        parts,
        [
            (0, C, EvenOdd),
            (0, C, NonZero),
            (0, C, NonZero),
            (0, f, NonZero),
            (1, f, NonZero),
            (2, C, NonZero),
            (2, f, NonZero),
            (5, f, NonZero),
        ]
    );
    assert_eq!(
        plan.clips,
        [
            ClipRun {
                levels: vec![0..2, 2..3],
                layers: 3..5,
            },
            ClipRun {
                levels: std::iter::once(5..6).collect(),
                layers: 6..7,
            },
        ]
    );
    // A part's layer is in pixels, under its own transform.
    assert_eq!(plan.layers[0].bounds, [2.0, 2.0, 6.0, 6.0]);
    // Nothing of the runs taken back is left over.
    let subpaths: usize = plan.layers.iter().map(|l| l.subpaths.len()).sum();
    assert_eq!(subpaths, plan.subpaths.len());
    assert_eq!(plan.subpaths.last().unwrap().curves.end, plan.curves.len());
}

#[cfg(feature = "strokes")]
#[test]
fn layers_follow_painters_order_and_leave_out_what_paints_nothing() {
    let mut shape = Shape::filled(
        Path {
            subpaths: vec![square([0.0, 0.0], 2.0), square([5.0, 5.0], 1.0)],
        },
        Fill {
            paint: Color::rgb8(255, 0, 0).into(),
            opacity: 0.5,
            rule: FillRule::EvenOdd,
        },
    );
    shape.stroke = Some(Stroke {
        width: 0.5,
        ..Default::default()
    });
    let invisible = Shape::filled(
        Path {
            subpaths: vec![square([0.0, 0.0], 1.0)],
        },
        Fill {
            opacity: 0.0,
            ..Default::default()
        },
    );
    let empty = Shape::filled(Path::default(), Fill::default());
    let plan = plan_fills(&[invisible, shape, empty], &Transform::IDENTITY).unwrap();
    assert_eq!(plan.layers.len(), 2);
    let fill = &plan.layers[0];
    assert_eq!(
        (fill.shape, fill.part, fill.rule),
        (1, LayerPart::Fill, FillRule::EvenOdd)
    );
    assert_eq!(fill.paint, LayerPaint::Solid([0.5, 0.0, 0.0, 0.5]));
    assert_eq!(fill.subpaths, 0..2);
    assert_eq!(plan.subpaths[1].curves, 3..6);
    assert_eq!(fill.bounds, [0.0, 0.0, 6.0, 6.0]);
    let stroke = &plan.layers[1];
    assert_eq!(
        (stroke.part, stroke.rule),
        (LayerPart::Stroke, FillRule::NonZero)
    );
    // The outline reaches half the width beyond the path (miter corners: further).
    assert!(stroke.bounds[0] <= -0.25 + 1e-6 && stroke.bounds[2] >= 6.25 - 1e-6);
}

#[test]
fn fans_run_from_a_subpaths_first_curve_to_its_last() {
    let shape = Shape::filled(
        Path {
            subpaths: vec![square([0.0, 0.0], 1.0), square([2.0, 0.0], 1.0)],
        },
        Fill::default(),
    );
    let plan = plan_fills(&[shape], &Transform::IDENTITY).unwrap();
    let first = [0, 2, 9, 11, 13, 20];
    let count = [2, 7, 2, 2, 7, 2];
    assert_eq!(
        fan_draws(&plan, &first, &count),
        vec![
            FanDraw {
                first_vertex: 0,
                vertex_count: 11
            },
            FanDraw {
                first_vertex: 11,
                vertex_count: 11
            },
        ]
    );
}

#[cfg(feature = "strokes")]
#[test]
fn strokes_scale_in_user_units() {
    let line = Path {
        subpaths: vec![Subpath {
            start: [0.0, 0.0],
            segments: vec![Segment::Line { to: [10.0, 0.0] }],
            closed: false,
        }],
    };
    let stroke = Stroke {
        width: 2.0,
        ..Default::default()
    };
    let mut shape = Shape {
        path: line,
        stroke: Some(stroke),
        ..Default::default()
    };
    shape.transform = Transform::scale_translate(1.0, 3.0, 0.0, 0.0);
    let everywhere = EVERYWHERE;
    let shapes = [shape];
    let plan = plan_fills_with(
        &shapes,
        &Transform::IDENTITY,
        everywhere,
        StrokeExpansion::HostOutline,
    )
    .unwrap();
    // Width 2 in user units is 6 pixels tall under the y scale of 3.
    let b = plan.layers[0].bounds;
    assert!(
        (b[1] + 3.0).abs() < 1e-5 && (b[3] - 3.0).abs() < 1e-5,
        "{b:?}"
    );
    assert!(b[0].abs() < 1e-5 && (b[2] - 10.0).abs() < 1e-5, "{b:?}");
    assert!(plan.layers[0].stroke.is_none());
    // On the device: the line itself, expanded in user units scaled by √3 (the
    // transform's determinant is 3), half the width 1 unit, 3 pixels along y.
    let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
    assert_eq!(plan.curves.len(), 1);
    let how = plan.layers[0].stroke.expect("a device stroke");
    assert!((how.half_width - 3f64.sqrt()).abs() < 1e-12);
    assert!((how.half_width_px - 3.0).abs() < 1e-12);
    // A miter (limit 4) reaches 4 half widths, a smooth vertex's mitre 0.1 units
    // (stretched by 3 / √3 here) more, and a pixel more for rounding.
    let reach = 12.0 + 0.1 * 3f64.sqrt() + 1.0;
    assert!((how.reach_px - reach).abs() < 1e-12);
    let u = how.to_expansion.apply([10.0, 3.0]);
    assert!((u[0] - 10.0 * 3f64.sqrt()).abs() < 1e-9 && (u[1] - 3f64.sqrt()).abs() < 1e-9);
    assert_eq!(plan.layers[0].bounds, [-reach, -reach, 10.0 + reach, reach]);
}

#[test]
fn groups_hold_their_shapes_layers_and_split_clipped_rows() {
    use crate::path::{Clip, ClipPart, Group};
    use std::sync::Arc;
    let group = |opacity, within: Option<&Arc<Group>>| {
        Arc::new(Group {
            opacity,
            within: within.cloned(),
            mask: None,
        })
    };
    let clip = Arc::new(Clip {
        parts: vec![ClipPart {
            path: Path {
                subpaths: vec![square([0.0, 0.0], 40.0)],
            },
            transform: Transform::IDENTITY,
            rule: FillRule::NonZero,
        }],
        within: None,
    });
    let shape = |at: f64, group: Option<&Arc<Group>>, clip: Option<&Arc<Clip>>| Shape {
        group: group.cloned(),
        clip: clip.cloned(),
        ..Shape::filled(
            Path {
                subpaths: vec![square([at, at], 4.0)],
            },
            Fill::default(),
        )
    };
    let outer = group(0.5, None);
    let inner = group(0.25, Some(&outer));
    let whole = group(1.0, None);
    let hidden = group(0.0, None);
    let elsewhere = group(0.5, None);
    let shapes = [
        shape(0.0, Some(&outer), Some(&clip)),
        shape(1.0, Some(&inner), Some(&clip)),
        shape(2.0, Some(&inner), None),
        shape(3.0, Some(&outer), None),
        shape(4.0, None, Some(&clip)),
        shape(5.0, Some(&whole), None),
        shape(6.0, Some(&hidden), None),
        // Outside the picture: its group paints nothing and is taken back.
        shape(500.0, Some(&elsewhere), None),
        shape(7.0, None, None),
    ];
    let plan = plan_fills_within(&shapes, &Transform::IDENTITY, [0.0, 0.0, 64.0, 64.0]).unwrap();
    let painted: Vec<(usize, LayerPart)> = plan.layers.iter().map(|l| (l.shape, l.part)).collect();
    use LayerPart::{Clip as C, Fill as F};
    assert_eq!(
        painted,
        [
            (0, C),
            (0, F),
            (1, C),
            (1, F),
            (2, F),
            (3, F),
            (4, C),
            (4, F),
            (5, F),
            (8, F)
        ],
        "the hidden group's shape is left out, the group of opacity 1 paints as if none"
    );
    assert_eq!(
        plan.groups,
        [
            GroupRun {
                opacity: 0.5,
                layers: 0..6,
                masks: Vec::new(),
                mask: None,
            },
            GroupRun {
                opacity: 0.25,
                layers: 2..5,
                masks: Vec::new(),
                mask: None,
            },
        ]
    );
    // One clip over shapes 0, 1 and 4, in three rows: a row lies inside one group.
    let rows: Vec<Range<usize>> = plan.clips.iter().map(|run| run.layers.clone()).collect();
    assert_eq!(rows, [1..2, 3..4, 7..8]);
}

#[test]
fn a_groups_masks_follow_its_layers_and_a_mask_of_nothing_hides_it() {
    use crate::path::{Group, Mask, MaskKind};
    use std::sync::Arc;
    let square_at = |at: f64| {
        Shape::filled(
            Path {
                subpaths: vec![square([at, at], 4.0)],
            },
            Fill::default(),
        )
    };
    let mask = |at: f64, kind, within: Option<Arc<Mask>>| {
        Arc::new(Mask {
            shapes: vec![square_at(at), square_at(at + 1.0)],
            kind,
            within,
        })
    };
    let masked = |mask: Arc<Mask>| {
        Arc::new(Group {
            opacity: 1.0,
            within: None,
            mask: Some(mask),
        })
    };
    let outer = mask(0.0, MaskKind::Luminance, None);
    let shown = masked(mask(2.0, MaskKind::Alpha, Some(outer)));
    // Its mask lies outside the picture: nothing of the group shows.
    let hidden = masked(mask(500.0, MaskKind::Alpha, None));
    let shapes = [
        Shape {
            group: Some(shown.clone()),
            ..square_at(0.0)
        },
        Shape {
            group: Some(shown),
            ..square_at(1.0)
        },
        Shape {
            group: Some(hidden),
            ..square_at(2.0)
        },
        square_at(3.0),
    ];
    let plan = plan_fills_within(&shapes, &Transform::IDENTITY, [0.0, 0.0, 64.0, 64.0]).unwrap();
    // The group's two layers, its mask's two, its mask's mask's two, the last shape's.
    let painted: Vec<usize> = plan.layers.iter().map(|l| l.shape).collect();
    assert_eq!(
        painted,
        [0, 1, 0, 0, 0, 0, 3],
        "mask layers are named by the group's shape"
    );
    let runs: Vec<(Range<usize>, Vec<usize>, Option<MaskKind>)> = plan
        .groups
        .iter()
        .map(|g| (g.layers.clone(), g.masks.clone(), g.mask))
        .collect();
    assert_eq!(
        runs,
        [
            (0..2, vec![1, 2], None),
            (2..4, vec![], Some(MaskKind::Alpha)),
            (4..6, vec![], Some(MaskKind::Luminance)),
        ]
    );
    assert_eq!(
        plan.groups[0].opacity, 1.0,
        "a mask needs a layer at any opacity"
    );
}
