//! Tests of the draw plan (`super`): layers, fans, clips' steps and scissors, groups'
//! regions, slots and masks.

use super::*;
use crate::packing::fill::{fan_draws, plan_fills};
use crate::path::{Color, Fill, Path, Segment, Shape, Subpath, Transform};

fn square(at: [f64; 2], size: f64) -> Subpath {
    let [x, y] = at;
    Subpath {
        start: at,
        segments: [[x + size, y], [x + size, y + size], [x, y + size]]
            .map(|to| Segment::Line { to })
            .to_vec(),
        closed: true,
    }
}

/// The draws of `shapes` at `width` × `height`, their fans from
/// [`two_vertices_a_curve`].
fn draws_of(shapes: &[Shape], width: u32, height: u32) -> DrawPlan {
    let plan = plan_fills(shapes, &Transform::IDENTITY).unwrap();
    plan_draws(
        &plan,
        &two_vertices_a_curve(&plan),
        &Default::default(),
        width,
        height,
    )
}

/// The fans of `plan` as if the tessellator gave each curve 2 vertices, one curve after
/// another.
fn two_vertices_a_curve(plan: &FillPlan) -> Vec<FanDraw> {
    let curves = plan.curves.len() as u32;
    let first: Vec<u32> = (0..curves).map(|i| i * 2).collect();
    fan_draws(plan, &first, &vec![2; curves as usize])
}

#[test]
fn a_clip_is_made_before_its_row_intersected_level_by_level_and_cleared_after() {
    use crate::path::{Clip, ClipPart};
    use std::sync::Arc;
    let part = |at, size| ClipPart {
        path: Path {
            subpaths: vec![square(at, size)],
        },
        ..Default::default()
    };
    let shape = |at, size, clip: Option<&Arc<Clip>>| Shape {
        clip: clip.cloned(),
        ..Shape::filled(
            Path {
                subpaths: vec![square(at, size)],
            },
            Fill::default(),
        )
    };
    let clip = Arc::new(Clip {
        parts: vec![part([0.0, 0.0], 16.0), part([20.0, 20.0], 10.0)],
        within: Some(Arc::new(Clip {
            parts: vec![part([4.0, 4.0], 36.0)],
            within: None,
        })),
    });
    // Beyond the picture: its shape is left out.
    let far = Arc::new(Clip {
        parts: vec![part([100.0, 100.0], 4.0)],
        within: None,
    });
    let shapes = [
        shape([0.0, 0.0], 8.0, None),
        shape([0.0, 0.0], 48.0, Some(&clip)),
        shape([10.0, 10.0], 8.0, Some(&clip)),
        shape([0.0, 0.0], 48.0, Some(&far)),
        shape([2.0, 2.0], 8.0, None),
    ];
    let plan = crate::packing::fill::plan_fills_within(
        &shapes,
        &Transform::IDENTITY,
        [0.0, 0.0, 64.0, 64.0],
    )
    .unwrap();
    let fans = two_vertices_a_curve(&plan);
    let draws = plan_draws(&plan, &fans, &Default::default(), 64, 64);
    let steps: Vec<_> = draws
        .layers
        .iter()
        .map(|l| (l.shape, l.clip_step, l.clipped, l.params.rect, l.fans.len()))
        .collect();
    use ClipStep::*;
    // The region: where the clipped layers may paint, inside every level's bounds,
    // [4, 4, 30, 30]; the steps reach 2 pixels beyond it, the scissor 1.
    let reach = [2.0, 2.0, 32.0, 32.0];
    assert_eq!(
        steps,
        [
            (0, None, false, [0.0, 0.0, 8.0, 8.0], 1),
            (1, Some(Part), false, [2.0, 2.0, 16.0, 16.0], 1),
            (1, Some(Part), false, [20.0, 20.0, 30.0, 30.0], 1),
            (1, Some(First), false, reach, 0),
            (1, Some(Part), false, [4.0, 4.0, 32.0, 32.0], 1),
            (1, Some(Within), false, reach, 0),
            (1, None, true, [0.0, 0.0, 48.0, 48.0], 1),
            (2, None, true, [10.0, 10.0, 18.0, 18.0], 1),
            (1, Some(Clear), false, reach, 0),
            (4, None, false, [2.0, 2.0, 10.0, 10.0], 1),
        ]
    );
    assert!(
        draws.layers[1..9]
            .iter()
            .all(|l| (l.part == LayerPart::Clip) == l.clip_step.is_some())
    );
    // The parts' fans are drawn within the region, and nothing else has a scissor.
    let scissors: Vec<_> = draws.layers.iter().map(|l| l.scissor).collect();
    let r = Some([3.0, 3.0, 31.0, 31.0]);
    assert_eq!(
        scissors,
        [None, r, r, None, r, None, None, None, None, None]
    );
    assert_eq!(draws.size, [64, 64]);
    // A clip far larger than what it clips is made over what it clips only.
    let wide = Arc::new(Clip {
        parts: vec![part([-1000.0, -1000.0], 5000.0)],
        within: None,
    });
    let small = [shape([10.0, 12.0], 4.0, Some(&wide))];
    let wide_plan = crate::packing::fill::plan_fills_within(
        &small,
        &Transform::IDENTITY,
        [0.0, 0.0, 64.0, 64.0],
    )
    .unwrap();
    let wide_fans = two_vertices_a_curve(&wide_plan);
    let wide_draws = plan_draws(&wide_plan, &wide_fans, &Default::default(), 64, 64);
    let rects: Vec<_> = wide_draws.layers.iter().map(|l| l.params.rect).collect();
    let reach = [8.0, 10.0, 16.0, 18.0];
    assert_eq!(rects, [reach, reach, [10.0, 12.0, 14.0, 16.0], reach]);
    // Fans of fewer than 3 vertices in a level: the clip covers nothing, and the row
    // is left out.
    let mut thin = fans.clone();
    let level = plan.clips[0].levels[1].start;
    for fan in &mut thin[plan.layers[level].subpaths.clone()] {
        fan.vertex_count = 2;
    }
    let draws = plan_draws(&plan, &thin, &Default::default(), 64, 64);
    assert_eq!(
        draws.layers.iter().map(|l| l.shape).collect::<Vec<_>>(),
        [0, 4]
    );
    assert_eq!(draws.draws.len(), 2);
}

#[test]
fn layers_that_draw_nothing_are_left_out_and_fans_follow_each_other() {
    let fill = |rgba: [f64; 4]| Fill {
        paint: Color(rgba).into(),
        ..Fill::default()
    };
    let shapes = [
        // Two subpaths: two fans.
        Shape::filled(
            Path {
                subpaths: vec![square([1.0, 1.0], 4.0), square([8.0, 8.0], 2.0)],
            },
            fill([1.0, 0.0, 0.0, 1.0]),
        ),
        // Outside the picture: no cover rectangle.
        Shape::filled(
            Path {
                subpaths: vec![square([100.0, 100.0], 4.0)],
            },
            fill([0.0, 1.0, 0.0, 1.0]),
        ),
        // Half transparent: blended.
        Shape::filled(
            Path {
                subpaths: vec![square([2.0, 2.0], 4.0)],
            },
            fill([0.0, 0.0, 1.0, 0.5]),
        ),
    ];
    let plan = plan_fills(&shapes, &Transform::IDENTITY).unwrap();
    // Each square is 4 lines (the closing one included).
    let fans = two_vertices_a_curve(&plan);
    let draws = plan_draws(&plan, &fans, &Default::default(), 32, 32);
    assert_eq!(draws.layers.len(), 2);
    assert_eq!(
        draws.layers.iter().map(|l| l.shape).collect::<Vec<_>>(),
        [0, 2]
    );
    assert_eq!(draws.layers[0].fans, 0..2);
    assert_eq!(draws.layers[1].fans, 2..3);
    assert!(draws.layers[0].opaque && !draws.layers[1].opaque);
    assert_eq!(draws.draws.len(), 3);
    for (draw, fan) in draws.draws.iter().zip([&fans[0], &fans[1], &fans[3]]) {
        assert_eq!(
            (draw.first_vertex, draw.vertex_count, draw.instance_count),
            (fan.first_vertex, fan.vertex_count, 1)
        );
    }
    // A storage buffer cannot be empty: one unused stop.
    assert_eq!(draws.stops, [GradientStopRecord::default()]);
    // Fans of fewer than 3 vertices draw nothing: their layer goes.
    let thin: Vec<FanDraw> = fans
        .iter()
        .map(|f| FanDraw {
            vertex_count: 2,
            ..*f
        })
        .collect();
    assert!(
        plan_draws(&plan, &thin, &Default::default(), 32, 32)
            .layers
            .is_empty()
    );
}

#[test]
fn groups_draw_into_layers_of_their_region_inner_ones_first() {
    use crate::path::{Gradient, GradientKind, GradientStop, Group, Paint, Spread};
    use std::sync::Arc;
    let outer = Arc::new(Group {
        opacity: 0.5,
        within: None,
        mask: None,
    });
    let inner = Arc::new(Group {
        opacity: 0.25,
        within: Some(outer.clone()),
        mask: None,
    });
    let fade = Paint::Gradient(Gradient {
        kind: GradientKind::Linear {
            start: [0.0, 0.0],
            end: [10.0, 0.0],
        },
        stops: vec![
            GradientStop {
                offset: 0.0,
                color: Color::BLACK,
            },
            GradientStop {
                offset: 1.0,
                color: Color::rgb8(255, 255, 255),
            },
        ],
        spread: Spread::Pad,
        transform: Transform::IDENTITY,
    });
    let shape = |at: [f64; 2], size, group: &Arc<Group>, paint: Paint| Shape {
        group: Some(group.clone()),
        ..Shape::filled(
            Path {
                subpaths: vec![square(at, size)],
            },
            Fill {
                paint,
                ..Fill::default()
            },
        )
    };
    let shapes = [
        shape([10.0, 12.0], 4.0, &outer, Color::BLACK.into()),
        shape([20.0, 30.0], 6.0, &inner, fade),
        shape([30.0, 20.0], 2.0, &outer, Color::BLACK.into()),
        // Past the picture's right edge: the region stops at it.
        shape([60.0, 8.0], 10.0, &outer, Color::BLACK.into()),
    ];
    let draws = draws_of(&shapes, 64, 48);
    // The picture holds the outer group's composite alone.
    assert_eq!(draws.layers.len(), 1);
    let composite = &draws.layers[0];
    assert_eq!(
        (composite.part, composite.composite),
        (LayerPart::Group, Some(1))
    );
    assert_eq!(composite.params.rect, [10.0, 8.0, 64.0, 36.0]);
    assert_eq!(composite.params.colour, [0.5; 4]);
    assert_eq!(composite.params.geometry[..2], [10.0, 8.0]);
    // The inner group first, then the outer, which composites it.
    let [inner_draw, outer_draw] = &draws.groups[..] else {
        panic!("{:?}", draws.groups)
    };
    assert_eq!(inner_draw.region, [20, 30, 26, 36]);
    assert_eq!(
        outer_draw.layers[1].params.colour, [0.25; 4],
        "the inner group's composite at its opacity"
    );
    assert_eq!(outer_draw.region, [10, 8, 64, 36]);
    let parts: Vec<(usize, Option<u32>)> = outer_draw
        .layers
        .iter()
        .map(|l| (l.shape, l.composite))
        .collect();
    assert_eq!(parts, [(0, None), (1, Some(0)), (2, None), (3, None)]);
    // In the outer layer's pixels: the inner layer's origin, less the outer's.
    assert_eq!(outer_draw.layers[1].params.geometry[..2], [10.0, 22.0]);
    assert_eq!(outer_draw.layers[1].params.rect, [20.0, 30.0, 26.0, 36.0]);
    // The gradient reads the inner layer's pixels: its pixel 0 is the picture's 20.
    let gradient = &inner_draw.layers[0].params;
    assert_eq!(gradient.from_pixels_offset[..2], [20.0, 30.0]);
    assert_eq!(
        gradient.rect,
        [20.0, 30.0, 26.0, 36.0],
        "rectangles stay in the picture's"
    );
}

#[test]
fn a_mask_is_drawn_over_its_groups_region_and_multiplies_its_layer_last() {
    use crate::path::{Group, Mask, MaskKind};
    use std::sync::Arc;
    let filled = |at: [f64; 2], size| {
        Shape::filled(
            Path {
                subpaths: vec![square(at, size)],
            },
            Fill::default(),
        )
    };
    let mask = Arc::new(Mask {
        // Larger than the group: its layer holds the group's region alone.
        shapes: vec![filled([0.0, 0.0], 40.0)],
        kind: MaskKind::Luminance,
        within: Some(Arc::new(Mask {
            shapes: vec![filled([12.0, 12.0], 2.0)],
            kind: MaskKind::Alpha,
            within: None,
        })),
    });
    let group = Arc::new(Group {
        opacity: 0.5,
        within: None,
        mask: Some(mask),
    });
    let shapes = [Shape {
        group: Some(group),
        ..filled([10.0, 10.0], 6.0)
    }];
    let draws = draws_of(&shapes, 64, 64);
    // The masks' pictures first, then the group, which the picture composites.
    let kinds: Vec<(Option<MaskKind>, [u32; 4])> =
        draws.groups.iter().map(|g| (g.mask, g.region)).collect();
    assert_eq!(
        kinds,
        [
            (Some(MaskKind::Luminance), [10, 10, 16, 16]),
            (Some(MaskKind::Alpha), [10, 10, 16, 16]),
            (None, [10, 10, 16, 16]),
        ]
    );
    assert_eq!(draws.layers[0].composite, Some(2));
    let layers = &draws.groups[2].layers;
    let steps: Vec<(Option<u32>, u32)> =
        layers.iter().map(|l| (l.mask, l.params.paint[0])).collect();
    assert_eq!(
        steps,
        [
            (None, crate::shader_constants::FILL_PAINT_SOLID),
            (Some(0), FILL_MASK_LUMINANCE),
            (Some(1), FILL_MASK_ALPHA)
        ]
    );
    // The mask's picture lies on the group's pixels: the same origin.
    assert_eq!(layers[1].params.geometry[..2], [0.0, 0.0]);
    assert_eq!(layers[1].params.rect, [10.0, 10.0, 16.0, 16.0]);
    // A mask that covers nothing of the group's region hides it.
    let away = Arc::new(Group {
        opacity: 1.0,
        within: None,
        mask: Some(Arc::new(Mask {
            shapes: vec![filled([40.0, 40.0], 4.0)],
            kind: MaskKind::Alpha,
            within: None,
        })),
    });
    let shapes = [
        Shape {
            group: Some(away),
            ..filled([10.0, 10.0], 6.0)
        },
        filled([50.0, 0.0], 4.0),
    ];
    let draws = draws_of(&shapes, 64, 64);
    assert!(draws.groups.is_empty());
    let left: Vec<usize> = draws.layers.iter().map(|l| l.shape).collect();
    assert_eq!(left, [1]);
    assert_eq!(draws.draws.len(), 1, "the hidden group's fans taken back");
}

#[test]
fn groups_of_one_depth_share_a_layer_image_in_rows() {
    use crate::path::Group;
    use std::sync::Arc;
    let group = |within: Option<&Arc<Group>>| {
        Arc::new(Group {
            opacity: 0.5,
            within: within.cloned(),
            mask: None,
        })
    };
    let shape = |at: [f64; 2], size, group: &Arc<Group>| Shape {
        group: Some(group.clone()),
        ..Shape::filled(
            Path {
                subpaths: vec![square(at, size)],
            },
            Fill::default(),
        )
    };
    // Three groups side by side (a pixel apart), the third with one inside it, and a
    // group too wide to share a row with the first.
    let wide = 4070.0;
    let (a, b, c) = (group(None), group(None), group(None));
    let inner = group(Some(&c));
    let d = group(None);
    let shapes = [
        shape([0.0, 0.0], 10.0, &a),
        shape([20.0, 0.0], 20.0, &b),
        shape([50.0, 0.0], 8.0, &c),
        shape([52.0, 2.0], 4.0, &inner),
        shape([0.0, 100.0], wide, &d),
    ];
    let draws = draws_of(&shapes, 5000, 5000);
    let regions: Vec<([u32; 4], u32, [u32; 2])> = draws
        .groups
        .iter()
        .map(|g| (g.region, g.atlas, g.slot))
        .collect();
    // In drawing order: a, b, the inner group, c (after it), d.
    assert_eq!(
        regions,
        [
            ([0, 0, 10, 10], 0, [0, 0]),
            ([20, 0, 40, 20], 0, [11, 0]),
            ([52, 2, 56, 6], 0, [32, 0]),
            ([50, 0, 58, 8], 1, [0, 0]),
            ([0, 100, 4070, 4170], 0, [0, 21]),
        ]
    );
    let atlases: Vec<(u32, [u32; 2], Vec<u32>)> = draws
        .atlases
        .iter()
        .map(|a| (a.depth, a.size, a.groups.clone()))
        .collect();
    assert_eq!(
        atlases,
        [(0, [4071, 4092], vec![0, 1, 2, 4]), (1, [9, 9], vec![3])]
    );
    // Composites read each slot: the picture's pixel less the region's origin plus
    // the slot, so geometry = region origin - slot (in the picture, whose shift is 0).
    let read: Vec<[f32; 2]> = draws
        .layers
        .iter()
        .map(|l| [l.params.geometry[0], l.params.geometry[1]])
        .collect();
    assert_eq!(read, [[0.0, 0.0], [9.0, 0.0], [50.0, 0.0], [0.0, 79.0]]);
    // In c's pass a pixel is the picture's less c's shift (50, 0); the inner group's
    // texel is the picture's less its shift (52 - 32, 2 - 0): geometry is the
    // difference, the inner shift less c's.
    let inner_read = &draws.groups[3].layers[1].params.geometry;
    assert_eq!(inner_read[..2], [20.0 - 50.0, 2.0 - 0.0]);
}
