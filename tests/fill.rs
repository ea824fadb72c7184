//! Fills and strokes of shapes by stencil-then-cover (`render::fill`), on the GPU
//! (lavapipe in CI) under the validation layer with synchronization validation, checked
//! against what the geometry says: areas, holes, winding rules, and strokes that overlap
//! themselves painted once.

mod pictures;

use curvetess::path::{
    Clip, ClipPart, Color, Dash, Fill, FillRule, Group, LineCap, LineJoin, Path, Segment, Shape,
    Stroke, Subpath, Transform,
};
use curvetess::render::{FillOptions, RenderedImage, Renderer};
use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// One renderer on one validated context for the whole test binary; tests take turns.
fn renderer() -> MutexGuard<'static, Renderer> {
    static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();
    RENDERER
        .get_or_init(|| Mutex::new(pictures::renderer()))
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

fn draw(shapes: &[Shape], width: u32, height: u32) -> RenderedImage {
    draw_within(shapes, width, height, FillOptions::default().tolerance_px)
}

/// With a tolerance of `tolerance_px`: a fill's area may differ from the true one by up to
/// its perimeter times the tolerance, so area checks take a fine one.
fn draw_within(shapes: &[Shape], width: u32, height: u32, tolerance_px: f64) -> RenderedImage {
    let mut r = renderer();
    let image = r
        .render_shapes(
            shapes,
            &FillOptions {
                width,
                height,
                tolerance_px,
                ..Default::default()
            },
        )
        .expect("render_shapes");
    r.check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    image
}

/// `shapes` over opaque white, `size` pixels square, under the validation layer.
fn draw_over_white(shapes: &[Shape], size: u32) -> RenderedImage {
    let mut r = renderer();
    let image = r
        .render_shapes(
            shapes,
            &FillOptions {
                width: size,
                height: size,
                background: Some(Color::rgb8(255, 255, 255)),
                ..Default::default()
            },
        )
        .expect("render_shapes");
    r.check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    image
}

/// Each `(x, y, colour, what)`: the pixel is `colour` (premultiplied, in [0, 1]) to
/// within one step of 255 in every channel.
fn assert_pixels_near(image: &RenderedImage, expected: &[(u32, u32, [f32; 4], &str)]) {
    for &(x, y, colour, what) in expected {
        let want = colour.map(|v| (v * 255.0).round() as i32);
        let got = image.pixel(x, y).map(i32::from);
        assert!(
            got.iter().zip(want).all(|(g, w)| (g - w).abs() <= 1),
            "({x}, {y}), {what}: {got:?}, expected {want:?}"
        );
    }
}

/// An open subpath of one line.
fn line(from: [f64; 2], to: [f64; 2]) -> Subpath {
    Subpath {
        start: from,
        segments: vec![Segment::Line { to }],
        closed: false,
    }
}

/// The closed rectangle `x0..x1 × y0..y1`.
fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Subpath {
    polygon(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

fn polygon(points: &[[f64; 2]]) -> Subpath {
    Subpath {
        start: points[0],
        segments: points[1..].iter().map(|&to| Segment::Line { to }).collect(),
        closed: true,
    }
}

/// A circle of four conic quarters (exact), counter-clockwise in y-down pixels when
/// `reverse` is false.
fn circle(centre: [f64; 2], r: f64, reverse: bool) -> Subpath {
    let [cx, cy] = centre;
    let s = if reverse { -1.0 } else { 1.0 };
    let at = |x: f64, y: f64| [cx + x * r, cy + s * y * r];
    let quarter = |ctrl, to| Segment::Conic {
        ctrl,
        to,
        weight: FRAC_1_SQRT_2,
    };
    Subpath {
        start: at(1.0, 0.0),
        segments: vec![
            quarter(at(1.0, 1.0), at(0.0, 1.0)),
            quarter(at(-1.0, 1.0), at(-1.0, 0.0)),
            quarter(at(-1.0, -1.0), at(0.0, -1.0)),
            quarter(at(1.0, -1.0), at(1.0, 0.0)),
        ],
        closed: true,
    }
}

fn fill(rule: FillRule, color: Color, opacity: f64) -> Fill {
    Fill {
        paint: color.into(),
        opacity,
        rule,
    }
}

/// The sum of the alpha channel over the picture, in pixels.
fn coverage(image: &RenderedImage) -> f64 {
    image.pixels.chunks(4).map(|p| p[3] as f64 / 255.0).sum()
}

fn star() -> Subpath {
    // A pentagram: its centre pentagon has winding number 2.
    let points: Vec<[f64; 2]> = (0..5)
        .map(|i| {
            let a = -PI / 2.0 + i as f64 * 4.0 * PI / 5.0;
            [32.0 + 28.0 * a.cos(), 34.0 + 28.0 * a.sin()]
        })
        .collect();
    polygon(&points)
}

#[test]
fn even_odd_leaves_the_stars_centre_empty_and_nonzero_fills_it() {
    let red = Color::rgb8(255, 0, 0);
    let even_odd = draw(
        &[Shape::filled(
            Path {
                subpaths: vec![star()],
            },
            fill(FillRule::EvenOdd, red, 1.0),
        )],
        64,
        64,
    );
    let nonzero = draw(
        &[Shape::filled(
            Path {
                subpaths: vec![star()],
            },
            fill(FillRule::NonZero, red, 1.0),
        )],
        64,
        64,
    );
    assert_eq!(
        even_odd.pixel(32, 34),
        [0, 0, 0, 0],
        "centre of the even-odd star"
    );
    assert_eq!(
        nonzero.pixel(32, 34),
        [255, 0, 0, 255],
        "centre of the nonzero star"
    );
    // A point of the star is in both.
    assert_eq!(even_odd.pixel(32, 10), [255, 0, 0, 255]);
    assert_eq!(nonzero.pixel(32, 10), [255, 0, 0, 255]);
    // Areas against the exact ones: nonzero, the star's outline (ten triangles from the
    // centre to an outer point and an inner vertex); even-odd, that less the pentagon.
    let (outer, inner) = (28.0f64, 28.0 * 0.381_966_011_250_105_1); // inner: R / φ²
    let star = 10.0 * 0.5 * outer * inner * (PI / 5.0).sin();
    let pentagon = 0.5 * 5.0 * inner * inner * (2.0 * PI / 5.0).sin();
    for (image, area) in [(&nonzero, star), (&even_odd, star - pentagon)] {
        let got = coverage(image);
        assert!((got - area).abs() < 0.01 * area, "{got} vs {area}");
    }
}

#[test]
fn a_circle_of_conics_covers_its_area_and_a_reversed_inner_circle_cuts_a_hole() {
    let black = Color::BLACK;
    let disc = draw_within(
        &[Shape::filled(
            Path {
                subpaths: vec![circle([40.0, 40.0], 30.0, false)],
            },
            fill(FillRule::NonZero, black, 1.0),
        )],
        80,
        80,
        0.01,
    );
    let area = PI * 30.0 * 30.0;
    assert!(
        (coverage(&disc) - area).abs() < 0.005 * area,
        "{} vs {area}",
        coverage(&disc)
    );
    // Nonzero: an inner circle wound the other way is a hole; wound the same way it is not.
    for (reverse, expected) in [(true, PI * (900.0 - 225.0)), (false, area)] {
        let ring = draw(
            &[Shape::filled(
                Path {
                    subpaths: vec![
                        circle([40.0, 40.0], 30.0, false),
                        circle([40.0, 40.0], 15.0, reverse),
                    ],
                },
                fill(FillRule::NonZero, black, 1.0),
            )],
            80,
            80,
        );
        let got = coverage(&ring);
        assert!(
            (got - expected).abs() < 0.005 * expected,
            "reverse {reverse}: {got} vs {expected}"
        );
        assert_eq!(ring.pixel(40, 40)[3], if reverse { 0 } else { 255 });
    }
}

#[test]
fn a_self_intersecting_figure_eight_and_degenerate_segments_fill_as_their_winding_says() {
    // A figure eight of two cubic lobes: +1 on one side, -1 on the other; nonzero fills both.
    let eight = Subpath {
        start: [32.0, 32.0],
        segments: vec![
            Segment::Cubic {
                ctrl1: [60.0, 0.0],
                ctrl2: [60.0, 64.0],
                to: [32.0, 32.0],
            },
            // Zero-length and coincident segments change nothing.
            Segment::Line { to: [32.0, 32.0] },
            Segment::Quad {
                ctrl: [32.0, 32.0],
                to: [32.0, 32.0],
            },
            Segment::Cubic {
                ctrl1: [4.0, 0.0],
                ctrl2: [4.0, 64.0],
                to: [32.0, 32.0],
            },
        ],
        closed: true,
    };
    let image = draw_within(
        &[Shape::filled(
            Path {
                subpaths: vec![eight],
            },
            fill(FillRule::NonZero, Color::BLACK, 1.0),
        )],
        64,
        64,
        0.01,
    );
    assert_eq!(image.pixel(45, 32)[3], 255, "right lobe");
    assert_eq!(image.pixel(18, 32)[3], 255, "left lobe");
    assert_eq!(image.pixel(32, 10)[3], 0, "above the crossing");
    // The lobes mirror each other: the same coverage on both halves.
    let half = |x0: u32, x1: u32| -> f64 {
        (0..64)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| image.pixel(x, y)[3] as f64 / 255.0)
            .sum()
    };
    // Each lobe covers the area its cubic encloses (Green's theorem over fine samples).
    let lobe = |c1: [f64; 2], c2: [f64; 2]| -> f64 {
        let p = |t: f64| -> [f64; 2] {
            let u = 1.0 - t;
            let b = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            let pts = [[32.0, 32.0], c1, c2, [32.0, 32.0]];
            [0, 1].map(|k| (0..4).map(|i| b[i] * pts[i][k]).sum())
        };
        let n = 10_000;
        (0..n)
            .map(|i| {
                let (a, b) = (p(i as f64 / n as f64), p((i + 1) as f64 / n as f64));
                0.5 * (a[0] * b[1] - b[0] * a[1])
            })
            .sum::<f64>()
            .abs()
    };
    let exact_right = lobe([60.0, 0.0], [60.0, 64.0]);
    let exact_left = lobe([4.0, 0.0], [4.0, 64.0]);
    let (left, right) = (half(0, 32), half(32, 64));
    assert!(
        (left - exact_left).abs() < 0.01 * exact_left,
        "{left} vs {exact_left}"
    );
    assert!(
        (right - exact_right).abs() < 0.01 * exact_right,
        "{right} vs {exact_right}"
    );
}

#[test]
fn a_semi_transparent_stroke_is_painted_once_where_it_overlaps_itself() {
    // A closed circle stroked wide and half transparent: every pixel well inside the ring
    // has the same alpha, the seam included; so does the crossing of a stroked X.
    let stroke = Stroke {
        opacity: 0.5,
        width: 12.0,
        join: LineJoin::Round,
        cap: LineCap::Round,
        ..Default::default()
    };
    let ring = Shape {
        path: Path {
            subpaths: vec![circle([40.0, 40.0], 24.0, false)],
        },
        stroke: Some(stroke.clone()),
        ..Default::default()
    };
    let cross = Shape {
        path: Path {
            subpaths: vec![
                line([10.0, 10.0], [70.0, 70.0]),
                line([70.0, 10.0], [10.0, 70.0]),
            ],
        },
        stroke: Some(stroke),
        ..Default::default()
    };
    let image = draw(&[ring], 80, 80);
    for angle in 0..36 {
        let a = angle as f64 * PI / 18.0;
        let (x, y) = (40.0 + 24.0 * a.cos(), 40.0 + 24.0 * a.sin());
        assert_eq!(image.pixel(x as u32, y as u32)[3], 128, "ring at {angle}0°");
    }
    let image = draw(&[cross], 80, 80);
    assert_eq!(image.pixel(40, 40)[3], 128, "the crossing");
    assert_eq!(image.pixel(25, 25)[3], 128, "one arm");
}

#[test]
fn clipped_shapes_paint_inside_their_clip_only_and_leave_the_stencil_clean() {
    // The union of a square and an even-odd ring, within the right part of the picture.
    let part = |subpaths, rule| ClipPart {
        path: Path { subpaths },
        transform: Transform::IDENTITY,
        rule,
    };
    let clip = Arc::new(Clip {
        parts: vec![
            part(vec![rectangle(0.0, 0.0, 32.0, 32.0)], FillRule::NonZero),
            part(
                vec![
                    rectangle(40.0, 40.0, 64.0, 64.0),
                    rectangle(48.0, 48.0, 56.0, 56.0),
                ],
                FillRule::EvenOdd,
            ),
        ],
        within: Some(Arc::new(Clip {
            parts: vec![part(
                vec![rectangle(8.0, 0.0, 64.0, 64.0)],
                FillRule::NonZero,
            )],
            within: None,
        })),
    });
    let red = Shape {
        clip: Some(clip.clone()),
        ..Shape::filled(
            Path {
                subpaths: vec![rectangle(0.0, 0.0, 64.0, 64.0)],
            },
            fill(FillRule::NonZero, Color::rgb8(255, 0, 0), 1.0),
        )
    };
    // A stroke under the same clip, across the picture.
    let line = Shape {
        path: Path {
            subpaths: vec![line([0.0, 20.0], [64.0, 20.0])],
        },
        stroke: Some(Stroke {
            paint: Color::rgb8(0, 0, 255).into(),
            opacity: 0.5,
            width: 4.0,
            ..Default::default()
        }),
        clip: Some(clip),
        ..Default::default()
    };
    // Not clipped, drawn after: its cover rectangle spans the clip, so a count the clip
    // left in the stencil would paint it there.
    let after = Shape::filled(
        Path {
            subpaths: vec![polygon(&[[0.0, 0.0], [34.0, 64.0], [0.0, 64.0]])],
        },
        fill(FillRule::NonZero, Color::BLACK, 1.0),
    );
    // Clipped again, by a strip at the top right: a clip bit the first clip left in the
    // stencil would let this one paint there.
    let strip = Arc::new(Clip {
        parts: vec![part(
            vec![rectangle(40.0, 0.0, 64.0, 16.0)],
            FillRule::NonZero,
        )],
        within: None,
    });
    let blue = Shape {
        clip: Some(strip),
        ..Shape::filled(
            Path {
                subpaths: vec![rectangle(0.0, 0.0, 64.0, 64.0)],
            },
            fill(FillRule::NonZero, Color::rgb8(0, 0, 255), 1.0),
        )
    };
    let image = draw(&[red, line, after, blue], 64, 64);
    let (red, black, clear) = ([255, 0, 0, 255], [0, 0, 0, 255], [0, 0, 0, 0]);
    for (x, y, expected, what) in [
        (24, 8, red, "inside the square part"),
        (6, 2, clear, "outside the level it lies within"),
        (36, 8, clear, "outside every part"),
        (50, 8, [0, 0, 255, 255], "the second clip"),
        (44, 44, red, "in the ring"),
        (52, 52, clear, "in the ring's even-odd hole"),
        (36, 44, clear, "between the parts"),
        (36, 20, clear, "the stroke outside the clip"),
        (2, 40, black, "the shape after the clip"),
    ] {
        assert_eq!(image.pixel(x, y), expected, "({x}, {y}): {what}");
    }
    let blended = image.pixel(20, 20);
    assert!(
        blended[0].abs_diff(128) <= 1 && blended[1] == 0 && blended[2].abs_diff(128) <= 1,
        "the stroke inside the clip, half blue over red: {blended:?}"
    );
}

#[test]
fn shapes_in_a_group_are_composited_once_at_its_opacity() {
    use curvetess::render::fill::composite_pixel;
    let square = |x0, y0, x1, y1, colour, group: &Arc<Group>| Shape {
        group: Some(group.clone()),
        ..Shape::filled(
            Path {
                subpaths: vec![rectangle(x0, y0, x1, y1)],
            },
            fill(FillRule::NonZero, colour, 1.0),
        )
    };
    let (red, blue, green) = (
        Color::rgb8(255, 0, 0),
        Color::rgb8(0, 0, 255),
        Color::rgb8(0, 255, 0),
    );
    let outer = Arc::new(Group {
        opacity: 0.5,
        within: None,
        mask: None,
    });
    let inner = Arc::new(Group {
        opacity: 0.5,
        within: Some(outer.clone()),
        mask: None,
    });
    // Clipped inside the outer group, to a 4 × 4 square: its layer has a stencil too.
    let corner = Arc::new(Clip {
        parts: vec![ClipPart {
            path: Path {
                subpaths: vec![rectangle(40.0, 4.0, 44.0, 8.0)],
            },
            transform: Transform::IDENTITY,
            rule: FillRule::NonZero,
        }],
        within: None,
    });
    let hidden = Arc::new(Group {
        opacity: 0.0,
        within: None,
        mask: None,
    });
    // Reaching past the picture's top left corner: its layer is cut to the picture.
    let edge = Arc::new(Group {
        opacity: 0.5,
        within: None,
        mask: None,
    });
    let shapes = [
        square(4.0, 4.0, 28.0, 28.0, red, &outer),
        square(16.0, 16.0, 40.0, 40.0, blue, &outer),
        square(8.0, 32.0, 14.0, 38.0, green, &inner),
        square(10.0, 34.0, 16.0, 40.0, blue, &inner),
        Shape {
            clip: Some(corner),
            ..square(36.0, 0.0, 48.0, 12.0, green, &outer)
        },
        square(0.0, 0.0, 64.0, 64.0, Color::BLACK, &hidden),
        square(-20.0, 44.0, 8.0, 70.0, red, &edge),
        square(2.0, 50.0, 12.0, 60.0, blue, &edge),
        // After the groups, unaffected by them.
        Shape::filled(
            Path {
                subpaths: vec![rectangle(56.0, 56.0, 64.0, 64.0)],
            },
            fill(FillRule::NonZero, Color::BLACK, 1.0),
        ),
    ];
    let image = draw_over_white(&shapes, 64);
    let n = image.stats.samples_per_pixel as usize;
    let white = [1.0; 4];
    // A layer's pixel is stored in 8 bits, as the picture's is.
    let byte = |v: f32| (v * 255.0).round() / 255.0;
    let over_white = |layer: [f32; 4], opacity: f32| {
        let layer = layer.map(byte);
        composite_pixel(&vec![layer; n], opacity, white)
    };
    let opaque = |c: Color| c.premultiplied(1.0);
    // The inner group's layer composited into the outer's (transparent there).
    let inner_in_outer = |c: Color| composite_pixel(&vec![opaque(c); n], 0.5, [0.0; 4]);
    let expected = [
        (8, 8, over_white(opaque(red), 0.5), "red alone"),
        (
            20,
            20,
            over_white(opaque(blue), 0.5),
            "blue over red: blue only",
        ),
        (36, 36, over_white(opaque(blue), 0.5), "blue alone"),
        (
            9,
            33,
            over_white(inner_in_outer(green), 0.5),
            "the inner group",
        ),
        (12, 36, over_white(inner_in_outer(blue), 0.5), "its overlap"),
        (42, 6, over_white(opaque(green), 0.5), "inside the clip"),
        (38, 2, white, "outside the clip"),
        (
            4,
            52,
            over_white(opaque(blue), 0.5),
            "the edge group's overlap",
        ),
        (
            1,
            46,
            over_white(opaque(red), 0.5),
            "the edge group at the edge",
        ),
        (50, 50, white, "under the group of opacity 0"),
        (60, 60, opaque(Color::BLACK), "the shape after"),
    ];
    assert_pixels_near(&image, &expected);
}

#[test]
fn masks_let_their_groups_through_by_luminance_or_alpha() {
    use curvetess::path::{Mask, MaskKind};
    use curvetess::render::fill::{composite_pixel, mask_value};
    let square = |x0, y0, x1, y1, colour: Color, opacity| {
        Shape::filled(
            Path {
                subpaths: vec![rectangle(x0, y0, x1, y1)],
            },
            fill(FillRule::NonZero, colour, opacity),
        )
    };
    let grey = Color::rgb8(128, 128, 128);
    // By luminance: grey over the left half, white over the right, within a mask by
    // alpha that lets a quarter through below y = 16.
    let lower = Arc::new(Mask {
        shapes: vec![
            square(0.0, 0.0, 32.0, 16.0, Color::BLACK, 1.0),
            square(0.0, 16.0, 32.0, 32.0, Color::rgb8(0, 0, 255), 0.25),
        ],
        kind: MaskKind::Alpha,
        within: None,
    });
    let mask = Arc::new(Mask {
        shapes: vec![
            square(0.0, 0.0, 16.0, 32.0, grey, 1.0),
            square(16.0, 0.0, 32.0, 32.0, Color::rgb8(255, 255, 255), 1.0),
        ],
        kind: MaskKind::Luminance,
        within: Some(lower),
    });
    let group = Arc::new(Group {
        opacity: 1.0,
        within: None,
        mask: Some(mask),
    });
    let shapes = [
        Shape {
            group: Some(group),
            ..square(0.0, 0.0, 32.0, 32.0, Color::rgb8(255, 0, 0), 1.0)
        },
        // Unmasked, after the group.
        square(28.0, 28.0, 32.0, 32.0, Color::BLACK, 1.0),
    ];
    let image = draw_over_white(&shapes, 32);
    let n = image.stats.samples_per_pixel as usize;
    let byte = |v: f32| (v * 255.0).round() / 255.0;
    let value = |c: Color, opacity: f64, kind| {
        mask_value(&vec![c.premultiplied(opacity).map(byte); n], kind)
    };
    let red = Color::rgb8(255, 0, 0).premultiplied(1.0);
    // The layer, multiplied by each mask's value, stored in 8 bits, over white.
    let masked = |values: &[f32]| {
        let m: f32 = values.iter().product();
        let layer = red.map(|v| byte(v * m));
        composite_pixel(&vec![layer; n], 1.0, [1.0; 4])
    };
    let (lum, alpha) = (MaskKind::Luminance, MaskKind::Alpha);
    let grey_lum = value(grey, 1.0, lum);
    let white_lum = value(Color::rgb8(255, 255, 255), 1.0, lum);
    let quarter = value(Color::rgb8(0, 0, 255), 0.25, alpha);
    assert!((grey_lum - 0.502).abs() < 0.01 && (quarter - 0.251).abs() < 0.01);
    let expected = [
        (4, 4, masked(&[grey_lum, 1.0]), "grey, above"),
        (20, 4, masked(&[white_lum, 1.0]), "white, above"),
        (4, 20, masked(&[grey_lum, quarter]), "grey, below"),
        (20, 20, masked(&[white_lum, quarter]), "white, below"),
        (30, 30, Color::BLACK.premultiplied(1.0), "the shape after"),
    ];
    assert_pixels_near(&image, &expected);
}

#[test]
fn strokes_scale_with_non_uniform_transforms_and_dashes_leave_gaps() {
    let line = Path {
        subpaths: vec![line([0.0, 0.0], [60.0, 0.0])],
    };
    let stroke = Stroke {
        width: 4.0,
        dash: Some(Dash {
            array: vec![10.0, 10.0],
            offset: 0.0,
        }),
        ..Default::default()
    };
    let shape = Shape {
        path: line,
        stroke: Some(stroke),
        transform: Transform([1.0, 0.0, 0.0, 2.0, 2.0, 32.0]),
        ..Default::default()
    };
    let image = draw(&[shape], 64, 64);
    // Width 4 scaled by 2 in y: rows 28 to 35 inked within a dash, none outside.
    assert_eq!(image.pixel(7, 29)[3], 255);
    assert_eq!(image.pixel(7, 34)[3], 255);
    assert_eq!(image.pixel(7, 26)[3], 0);
    assert_eq!(image.pixel(7, 37)[3], 0);
    // The first gap: x from 12 to 22.
    assert_eq!(image.pixel(17, 32)[3], 0, "a gap");
    assert_eq!(image.pixel(27, 32)[3], 255, "the second dash");
    // Three dashes of 10 × 8 pixels.
    let got = coverage(&image);
    assert!((got - 240.0).abs() < 3.0, "{got}");
}

/// A miter join between two curved segments stands where the segments' tangents at the
/// joint put it, not where their last and first chords would: the tangents of
/// `Q30 10 50 80` and `Q70 10 90 80` at (50, 80) meet at 148°, so with a stroke of 12
/// the mitre's tip lies 6 / sin(15.95°) = 21.8 px below the joint.
#[test]
fn a_miter_between_curved_segments_reaches_the_tip_of_their_tangents() {
    let path = Path {
        subpaths: vec![Subpath {
            start: [10.5, 80.0],
            segments: vec![
                Segment::Quad {
                    ctrl: [30.5, 10.0],
                    to: [50.5, 80.0],
                },
                Segment::Quad {
                    ctrl: [70.5, 10.0],
                    to: [90.5, 80.0],
                },
            ],
            closed: false,
        }],
    };
    let stroke = Stroke {
        width: 12.0,
        miter_limit: 10.0,
        join: LineJoin::Miter,
        ..Default::default()
    };
    let shape = Shape {
        path,
        stroke: Some(stroke),
        ..Default::default()
    };
    let image = draw(&[shape], 100, 120);
    let half_angle = ((20.0f64 * 20.0 - 70.0 * 70.0) / (20.0 * 20.0 + 70.0 * 70.0))
        .acos()
        .mul_add(-0.5, PI / 2.0);
    let tip = 80.0 + 6.0 / half_angle.sin();
    assert!((tip - 101.8).abs() < 0.1, "{tip}");
    // Column 50 (the tip's) is inked until 2 px before the tip, and nothing is a pixel
    // past it. (From the chords, the tip stood 2.5 px short.)
    let before = (tip - 2.3) as u32;
    assert!(
        image.pixel(50, before)[3] >= 160,
        "{:?}",
        image.pixel(50, before)
    );
    let past = (tip + 1.0).ceil() as u32;
    assert_eq!(image.pixel(50, past)[3], 0);
}

/// A frame whose stroke triangles would pass `FillOptions::stroke_vertex_bytes` draws
/// the strokes from their outlines instead (host stroker), and looks the same.
#[test]
fn strokes_past_the_device_budget_are_drawn_from_their_outlines() {
    let wave = Subpath {
        start: [4.0, 32.0],
        segments: (0..6)
            .map(|i| Segment::Quad {
                ctrl: [9.0 + 10.0 * i as f64, if i % 2 == 0 { 4.0 } else { 60.0 }],
                to: [14.0 + 10.0 * i as f64, 32.0],
            })
            .collect(),
        closed: false,
    };
    let shape = Shape {
        path: Path {
            subpaths: vec![wave, polygon(&[[8.0, 8.0], [24.0, 12.0], [12.0, 24.0]])],
        },
        stroke: Some(Stroke {
            paint: Color([0.1, 0.3, 0.8, 0.7]).into(),
            width: 3.0,
            join: LineJoin::Miter,
            cap: LineCap::Round,
            ..Default::default()
        }),
        ..Default::default()
    };
    let mut r = renderer();
    let mut frame = |stroke_vertex_bytes| {
        r.render_shapes(
            std::slice::from_ref(&shape),
            &FillOptions {
                width: 72,
                height: 64,
                stroke_vertex_bytes,
                ..Default::default()
            },
        )
        .expect("render_shapes")
    };
    let device = frame(FillOptions::default().stroke_vertex_bytes);
    let outlined = frame(0);
    // The outlines are many more segments than the path's seven.
    assert!(
        outlined.stats.curve_vertices > 2 * device.stats.curve_vertices,
        "{} against {}",
        outlined.stats.curve_vertices,
        device.stats.curve_vertices
    );
    let c = pictures::compare(&device.pixels, &outlined.pixels, 72, 64);
    assert!(c.passes(), "{c:?}");
    assert!(coverage(&device) > 100.0);
    r.check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
}

#[test]
fn fills_take_the_most_samples_the_device_offers_up_to_16() {
    let mut r = renderer();
    let square = Shape::filled(
        Path {
            subpaths: vec![polygon(&[[1.0, 1.0], [7.0, 1.0], [7.0, 7.0], [1.0, 7.0]])],
        },
        Fill::default(),
    );
    let image = r
        .render_shapes(
            &[square],
            &FillOptions {
                width: 8,
                height: 8,
                ..Default::default()
            },
        )
        .unwrap();
    let samples = image.stats.samples_per_pixel;
    assert!(
        samples.is_power_of_two() && (4..=16).contains(&samples),
        "{samples}"
    );
    let name = r.context().info().name.clone();
    if name.contains("llvmpipe") {
        assert_eq!(samples, 4, "lavapipe offers 4× and no more");
    }
}

#[test]
fn paints_blend_premultiplied_in_encoded_values_over_the_background() {
    // 50 % red over opaque white, in encoded values: (255, 128, 128), as browsers do.
    let square = Path {
        subpaths: vec![polygon(&[
            [0.0, 0.0],
            [16.0, 0.0],
            [16.0, 16.0],
            [0.0, 16.0],
        ])],
    };
    let mut r = renderer();
    let image = r
        .render_shapes(
            &[Shape::filled(
                square,
                fill(FillRule::NonZero, Color::rgb8(255, 0, 0), 0.5),
            )],
            &FillOptions {
                width: 16,
                height: 16,
                background: Some(Color::rgb8(255, 255, 255)),
                ..Default::default()
            },
        )
        .unwrap();
    r.check_validation().unwrap();
    let p = image.pixel(8, 8);
    assert_eq!(p[0], 255);
    assert!(
        (p[1] as i32 - 128).abs() <= 1 && (p[2] as i32 - 128).abs() <= 1,
        "{p:?}"
    );
    assert_eq!(p[3], 255);
}

#[test]
fn gradients_on_the_gpu_match_their_cpu_counterpart_pixel_by_pixel() {
    use curvetess::packing::fill::plan_fills;
    use curvetess::path::{Gradient, GradientKind, GradientStop, Paint, Spread};
    use curvetess::render::fill::{layer_params, paint_at, stop_records};
    let stops = vec![
        GradientStop {
            offset: 0.0,
            color: Color([1.0, 0.8, 0.0, 1.0]),
        },
        GradientStop {
            offset: 0.4,
            color: Color([0.1, 0.2, 0.9, 0.4]),
        },
        GradientStop {
            offset: 1.0,
            color: Color([0.0, 0.6, 0.2, 1.0]),
        },
    ];
    let kinds = [
        (
            GradientKind::Linear {
                start: [0.2, 0.1],
                end: [0.7, 0.5],
            },
            Spread::Reflect,
        ),
        (
            GradientKind::Radial {
                centre: [0.5, 0.5],
                radius: 0.3,
                focus: [0.6, 0.45],
                focus_radius: 0.05,
            },
            Spread::Repeat,
        ),
        (
            GradientKind::Radial {
                centre: [0.5, 0.5],
                radius: 0.4,
                focus: [0.5, 0.5],
                focus_radius: 0.0,
            },
            Spread::Pad,
        ),
    ];
    for (kind, spread) in kinds {
        // A square of 1 × 1 user units with its gradient in those units (as SVG's
        // objectBoundingBox gives it), scaled and skewed onto 48 × 48 pixels.
        let square = Path {
            subpaths: vec![polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])],
        };
        let mut shape = Shape::filled(
            square,
            Fill {
                paint: Paint::Gradient(Gradient {
                    kind,
                    stops: stops.clone(),
                    spread,
                    transform: Transform([1.0, 0.2, 0.0, 1.0, 0.0, 0.0]),
                }),
                opacity: 0.8,
                rule: FillRule::NonZero,
            },
        );
        shape.transform = Transform([40.0, 0.0, 4.0, 38.0, 2.0, 3.0]);
        let image = draw(std::slice::from_ref(&shape), 48, 48);
        let plan = plan_fills(&[shape], &Transform::IDENTITY).unwrap();
        let params = layer_params(&plan.layers[0], 48, 48).unwrap();
        let records = stop_records(&plan.stops);
        let mut checked = 0;
        for y in 6..36 {
            for x in 10..38 {
                // Well inside the square: every sample covered.
                let want = paint_at(&params, &records, [x as f32 + 0.5, y as f32 + 0.5]);
                let got = image.pixel(x, y);
                for c in 0..4 {
                    let w = (want[c] * 255.0).round();
                    assert!(
                        (got[c] as f32 - w).abs() <= 1.0,
                        "{kind:?} at ({x}, {y}): {got:?} vs {want:?}"
                    );
                }
                checked += 1;
            }
        }
        assert_eq!(checked, 30 * 28);
    }
}

/// Subpaths outside the picture change none of its pixels and are left out before
/// tessellation, so content far away (icons keep masks' frames 600 units off their
/// 16-unit view box: 40,000 px away at 1024 px) neither costs time nor pushes f32 past
/// the tolerance.
#[test]
fn subpaths_far_outside_the_picture_are_left_out() {
    let square = |x: f64, y: f64, size: f64| {
        polygon(&[[x, y], [x + size, y], [x + size, y + size], [x, y + size]])
    };
    let near = Shape::filled(
        Path {
            subpaths: vec![square(4.0, 4.0, 20.0)],
        },
        fill(FillRule::NonZero, Color([0.2, 0.4, 0.8, 1.0]), 1.0),
    );
    let mut both = near.clone();
    both.path.subpaths.push(square(-1e12, 5e11, 1e6));
    let far_only = Shape::filled(
        Path {
            subpaths: vec![square(4e9, 4e9, 1e9)],
        },
        fill(FillRule::NonZero, Color([1.0, 0.0, 0.0, 1.0]), 1.0),
    );
    let alone = draw(std::slice::from_ref(&near), 32, 32);
    let with_far = draw(&[both, far_only], 32, 32);
    assert_eq!(alone.pixels, with_far.pixels);
    assert_eq!(alone.stats.curve_vertices, with_far.stats.curve_vertices);
}

#[test]
fn bad_shapes_are_refused_with_their_place() {
    let mut bad = Shape::filled(
        Path {
            subpaths: vec![polygon(&[[0.0, 0.0], [1.0, f64::INFINITY], [0.0, 1.0]])],
        },
        Fill::default(),
    );
    bad.id = Some("leaf".into());
    let err = renderer()
        .render_shapes(&[bad], &FillOptions::default())
        .unwrap_err();
    assert!(err.is_invalid_input());
    assert_eq!(
        err.to_string(),
        "shapes[0] (#leaf): subpaths[0].segments[0]: line to[1] is inf, not a finite number"
    );
    // A broken clip: named by its level and part.
    let triangle = Path {
        subpaths: vec![polygon(&[[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])],
    };
    let part = |path: Path| ClipPart {
        path,
        transform: Transform::IDENTITY,
        rule: FillRule::NonZero,
    };
    let clipped = Shape {
        id: Some("leaf".into()),
        clip: Some(Arc::new(Clip {
            parts: vec![part(triangle.clone())],
            within: Some(Arc::new(Clip {
                parts: vec![
                    part(triangle.clone()),
                    part(Path {
                        subpaths: vec![polygon(&[[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]])],
                    }),
                ],
                within: None,
            })),
        })),
        ..Shape::filled(triangle.clone(), Fill::default())
    };
    let err = renderer()
        .render_shapes(&[clipped], &FillOptions::default())
        .unwrap_err();
    assert!(err.is_invalid_input());
    assert_eq!(
        err.to_string(),
        "shapes[0] (#leaf): clip.within.parts[1].subpaths[0].segments[0]: line to[0] is NaN, \
         not a finite number"
    );
    // A group's opacity, and a shape of the mask of the group it lies within.
    use curvetess::path::{Mask, MaskKind};
    let bad_dot = Shape {
        id: Some("dot".into()),
        ..Shape::filled(
            triangle.clone(),
            fill(FillRule::NonZero, Color::BLACK, -1.0),
        )
    };
    let outer = Arc::new(Group {
        opacity: 1.0,
        within: None,
        mask: Some(Arc::new(Mask {
            shapes: vec![Shape::filled(triangle.clone(), Fill::default()), bad_dot],
            kind: MaskKind::Luminance,
            within: None,
        })),
    });
    for (group, expected) in [
        (
            Group {
                opacity: 2.0,
                within: None,
                mask: None,
            },
            "shapes[0]: group.opacity is 2, not in [0, 1]",
        ),
        (
            Group {
                opacity: 0.5,
                within: Some(outer),
                mask: None,
            },
            "shapes[0]: group.within.mask.shapes[1] (#dot): fill.opacity is -1, not in [0, 1]",
        ),
    ] {
        let shape = Shape {
            group: Some(Arc::new(group)),
            ..Shape::filled(triangle.clone(), Fill::default())
        };
        let err = renderer()
            .render_shapes(&[shape], &FillOptions::default())
            .unwrap_err();
        assert!(err.is_invalid_input());
        assert_eq!(err.to_string(), expected);
    }
    // Coordinates whose squares f32 cannot hold: the error names the shape and its part.
    let mut far = Shape::filled(
        Path {
            subpaths: vec![polygon(&[[0.0, 0.0], [1e25, 0.0], [0.0, 1e25]])],
        },
        Fill::default(),
    );
    far.id = Some("far".into());
    let ok = Shape::filled(
        Path {
            subpaths: vec![polygon(&[[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])],
        },
        Fill::default(),
    );
    let err = renderer()
        .render_shapes(&[ok, far], &FillOptions::default())
        .unwrap_err();
    assert!(err.is_invalid_input(), "{err}");
    assert!(
        err.to_string().starts_with("shapes[1] (#far): fill: ")
            && !err.to_string().contains("curves["),
        "{err}"
    );
    let err = renderer()
        .render_shapes(
            &[],
            &FillOptions {
                width: 0,
                ..Default::default()
            },
        )
        .unwrap_err();
    assert!(err.to_string().contains("0×256"), "{err}");
    // A stroke too wide for f32 to place its outline within the tolerance, and one so
    // wide that its half width is past f32 altogether: refused, not drawn wrong.
    for width in [1e7, 1e300] {
        let mut wide = Shape {
            path: Path {
                subpaths: vec![polygon(&[[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])],
            },
            stroke: Some(Stroke {
                width,
                ..Default::default()
            }),
            ..Default::default()
        };
        wide.id = Some("wide".into());
        let err = renderer()
            .render_shapes(&[wide], &FillOptions::default())
            .unwrap_err();
        assert!(err.is_invalid_input(), "{err}");
        assert!(
            err.to_string()
                .starts_with("shapes[0] (#wide): stroke: it reaches "),
            "{err}"
        );
    }
}

/// A scene file's shapes (`tests/data/shapes_scene.json`: arcs, a gradient clipped by an
/// even-odd clip within another, an even-odd hole, a dashed cubic, a semi-transparent
/// fill and stroke under a non-uniform transform, in a group with an opacity)
/// draw as resvg draws the same picture written as SVG (`shapes_scene.svg`).
#[test]
fn a_scene_files_shapes_draw_as_resvg_draws_the_same_svg() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let scene = curvetess::Scene::from_file(&data.join("shapes_scene.json")).expect("the scene");
    let page = scene.shape_scene().expect("shapes");
    assert_eq!(page.size, [64.0, 64.0]);
    let svg = std::fs::read(data.join("shapes_scene.svg")).unwrap();
    for size in [64, 128] {
        let ours = {
            let mut r = renderer();
            let image = r
                .render_shapes(
                    &page.shapes,
                    &FillOptions {
                        width: size,
                        height: size,
                        view: page.fit(size, size),
                        ..Default::default()
                    },
                )
                .expect("render_shapes");
            r.check_validation()
                .unwrap_or_else(|e| panic!("validation layer: {e}"));
            image.pixels
        };
        let theirs = pictures::resvg_picture(&svg, size, size);
        let c = pictures::compare(&ours, &theirs, size as usize, size as usize);
        assert!(c.passes(), "at {size}×{size}: {c:?}");
        // Not an empty match: the picture has ink where each shape is.
        let alpha_at = |x: u32, y: u32| ours[((y * size + x) * 4 + 3) as usize];
        let s = size / 64;
        for (x, y) in [(10, 12), (38, 8)] {
            assert!(
                alpha_at(x * s, y * s) > 200,
                "no ink at ({x}, {y}) at {size}"
            );
        }
        // The wedge's stroke over its fill, composited once at the group's 0.6: alpha
        // 0.6 × (0.753 + 0.502 × 0.247) = 0.526 (each at 0.6 on its own would be 0.617).
        let wedge = alpha_at(48 * s, 50 * s);
        assert!(
            wedge.abs_diff(134) <= 4,
            "the group's alpha {wedge} at {size}"
        );
        // The even-odd hole.
        assert_eq!(alpha_at(48 * s, 15 * s), 0, "the hole is filled at {size}");
        // The disc's clip: its even-odd hole, and the clip it lies within.
        assert_eq!(alpha_at(10 * s, 22 * s), 0, "the clip's hole at {size}");
        assert_eq!(
            alpha_at(34 * s, 12 * s),
            0,
            "outside the outer clip at {size}"
        );
    }
}

/// The embedding API on its own: [`FillPipelines`] made for a render pass of the test's
/// (BGRA colour, one sample, its own stencil image), a [`FillGeometry`] from a
/// Tessellator of the test's, recorded into the test's command buffer. With one sample a
/// pixel is covered exactly when its centre is inside, so every pixel is known.
#[test]
fn the_fill_geometry_draws_into_a_render_pass_of_the_callers() {
    use curvetess::ash::vk;
    use curvetess::gpu::Tessellator;
    use curvetess::gpu::memory::{GpuBuffer, memory_barrier};
    use curvetess::gpu::tessellator::VERTEX_INPUT_BARRIER;
    use curvetess::gpu_allocator::MemoryLocation;
    use curvetess::render::fill::{FillPipelines, stencil_format};
    use curvetess::render::fill_geometry::FillGeometry;

    let ctx = renderer().context().clone();
    let device = ctx.device().clone();
    let (width, height) = (32u32, 24u32);
    let samples = vk::SampleCountFlags::TYPE_1;
    let colour_format = vk::Format::B8G8R8A8_UNORM;
    let stencil = stencil_format(&ctx, samples).expect("a stencil format");

    /// Everything the test makes, destroyed at the end or when an assertion fails.
    #[derive(Default)]
    struct Objects {
        pass: vk::RenderPass,
        images: Vec<vk::Image>,
        views: Vec<vk::ImageView>,
        framebuffer: vk::Framebuffer,
        pool: vk::CommandPool,
        fence: vk::Fence,
        memory: Vec<curvetess::gpu_allocator::vulkan::Allocation>,
        ctx: Option<std::sync::Arc<curvetess::gpu::GpuContext>>,
    }
    impl Drop for Objects {
        fn drop(&mut self) {
            let Some(ctx) = self.ctx.take() else { return };
            ctx.wait_idle();
            let d = ctx.device();
            // SAFETY: the device is idle; each handle is this test's (or null).
            unsafe {
                d.destroy_fence(self.fence, None);
                d.destroy_command_pool(self.pool, None);
                d.destroy_framebuffer(self.framebuffer, None);
                for &v in &self.views {
                    d.destroy_image_view(v, None);
                }
                for &i in &self.images {
                    d.destroy_image(i, None);
                }
                d.destroy_render_pass(self.pass, None);
            }
            for a in self.memory.drain(..) {
                ctx.free(a);
            }
        }
    }
    let mut objects = Objects::default();
    objects.ctx = Some(ctx.clone());

    // The caller's render pass: colour cleared and kept for a copy, stencil cleared.
    let attachments = [
        vk::AttachmentDescription::default()
            .format(colour_format)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        vk::AttachmentDescription::default()
            .format(stencil)
            .samples(samples)
            .load_op(vk::AttachmentLoadOp::DONT_CARE)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .stencil_load_op(vk::AttachmentLoadOp::CLEAR)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
    ];
    let colour_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let stencil_ref = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)
        .depth_stencil_attachment(&stencil_ref)];
    let dependencies = [vk::SubpassDependency {
        src_subpass: 0,
        dst_subpass: vk::SUBPASS_EXTERNAL,
        src_stage_mask: vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
        dst_stage_mask: vk::PipelineStageFlags::TRANSFER,
        src_access_mask: vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
        dst_access_mask: vk::AccessFlags::TRANSFER_READ,
        dependency_flags: vk::DependencyFlags::empty(),
    }];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: a valid create info on the context's device.
    objects.pass = unsafe { device.create_render_pass(&info, None) }.unwrap();

    for (format, usage, aspect) in [
        (
            colour_format,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
        ),
        (
            stencil,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            if stencil == vk::Format::S8_UINT {
                vk::ImageAspectFlags::STENCIL
            } else {
                vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
            },
        ),
    ] {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage);
        // SAFETY: valid create infos; memory from the context's allocator, bound once.
        unsafe {
            let image = device.create_image(&info, None).unwrap();
            objects.images.push(image);
            let requirements = device.get_image_memory_requirements(image);
            let memory = ctx
                .allocate("test image", requirements, MemoryLocation::GpuOnly, false)
                .unwrap();
            device
                .bind_image_memory(image, memory.memory(), memory.offset())
                .unwrap();
            objects.memory.push(memory);
            let view = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: aspect,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            objects
                .views
                .push(device.create_image_view(&view, None).unwrap());
        }
    }
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(objects.pass)
        .attachments(&objects.views)
        .width(width)
        .height(height)
        .layers(1);
    // SAFETY: the views are of images of the framebuffer's size and the pass's formats.
    objects.framebuffer = unsafe { device.create_framebuffer(&info, None) }.unwrap();

    // SAFETY: the pass's subpass 0 has one colour and one stencil attachment, 1 sample.
    let pipes = unsafe { FillPipelines::new(&ctx, objects.pass, 0, samples, colour_format) }
        .expect("pipelines");
    let mut tess = Tessellator::new(ctx.clone()).expect("a tessellator");
    let group = Arc::new(Group {
        opacity: 0.5,
        within: None,
        mask: None,
    });
    let shapes = [
        // Opaque red, pixels 2..10 × 2..10.
        Shape::filled(
            Path {
                subpaths: vec![rectangle(2.0, 2.0, 10.0, 10.0)],
            },
            fill(FillRule::NonZero, Color([1.0, 0.0, 0.0, 1.0]), 1.0),
        ),
        // Half-transparent blue frame, even-odd: 12..28 × 4..20 less 16..24 × 8..16.
        Shape::filled(
            Path {
                subpaths: vec![
                    rectangle(12.0, 4.0, 28.0, 20.0),
                    rectangle(16.0, 8.0, 24.0, 16.0),
                ],
            },
            fill(FillRule::EvenOdd, Color([0.0, 0.0, 1.0, 1.0]), 0.5),
        ),
        // An opaque green stroke 2 wide with square caps, expanded on the device:
        // 1..11 × 20..22.
        Shape {
            path: Path {
                subpaths: vec![line([2.0, 21.0], [10.0, 21.0])],
            },
            stroke: Some(Stroke {
                paint: Color([0.0, 1.0, 0.0, 1.0]).into(),
                width: 2.0,
                cap: LineCap::Square,
                ..Default::default()
            }),
            ..Default::default()
        },
    ]
    .into_iter()
    // A group at half opacity, drawn into its layer by `record_groups`: red 28..31 × 2..8
    // under blue 29..32 × 4..10, the overlap blue alone.
    .chain(
        [(28.0, 2.0, 31.0, 8.0, 1.0), (29.0, 4.0, 32.0, 10.0, 0.0)].map(|(x0, y0, x1, y1, red)| {
            Shape {
                group: Some(group.clone()),
                ..Shape::filled(
                    Path {
                        subpaths: vec![rectangle(x0, y0, x1, y1)],
                    },
                    fill(FillRule::NonZero, Color([red, 0.0, 1.0 - red, 1.0]), 1.0),
                )
            }
        }),
    )
    .collect::<Vec<Shape>>();
    let options = FillOptions {
        width,
        height,
        ..Default::default()
    };
    let geometry = FillGeometry::prepare(&mut tess, &pipes, &shapes, &options).expect("prepare");
    assert_eq!(
        geometry.plan().layers.len(),
        4,
        "three layers and a composite"
    );
    assert_eq!(geometry.plan().groups.len(), 1);
    assert_eq!(geometry.plan().groups[0].region, [28, 2, 32, 10]);
    assert_eq!(geometry.plan().draws.len(), 5, "one fan per subpath");
    assert!(
        geometry.plan().layers[2].stroke.is_some(),
        "a device stroke"
    );
    assert_ne!(geometry.stroke_vertices(), vk::Buffer::null());
    assert!(geometry.triangles() >= 3 * 2, "{}", geometry.triangles());

    let readback = GpuBuffer::new(
        &ctx,
        "test readback",
        (width * height * 4) as u64,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )
    .unwrap();
    let (_, family) = ctx.queue();
    // SAFETY: every handle is this test's or the context's; the command buffer is
    // recorded, submitted and waited for here, while the geometry and pipelines live.
    unsafe {
        objects.pool = device
            .create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(family)
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )
            .unwrap();
        objects.fence = device
            .create_fence(&vk::FenceCreateInfo::default(), None)
            .unwrap();
        let cmd = device
            .allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(objects.pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1),
            )
            .unwrap()[0];
        ctx.begin_one_time(cmd).unwrap();
        let (src_stage, src_access, dst_stage, dst_access) = VERTEX_INPUT_BARRIER;
        memory_barrier(
            &device,
            cmd,
            (src_stage, src_access),
            (dst_stage, dst_access),
        );
        geometry.record_groups(&pipes, cmd);
        let clears = [
            vk::ClearValue {
                color: vk::ClearColorValue { float32: [0.0; 4] },
            },
            vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 0.0,
                    stencil: 0,
                },
            },
        ];
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D { width, height },
        };
        device.cmd_begin_render_pass(
            cmd,
            &vk::RenderPassBeginInfo::default()
                .render_pass(objects.pass)
                .framebuffer(objects.framebuffer)
                .render_area(area)
                .clear_values(&clears),
            vk::SubpassContents::INLINE,
        );
        device.cmd_set_viewport(
            cmd,
            0,
            &[vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: width as f32,
                height: height as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }],
        );
        device.cmd_set_scissor(cmd, 0, &[area]);
        geometry.record(&pipes, cmd);
        device.cmd_end_render_pass(cmd);
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            });
        device.cmd_copy_image_to_buffer(
            cmd,
            objects.images[0],
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            readback.buffer(),
            &[region],
        );
        memory_barrier(
            &device,
            cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
        ctx.end_submit_and_wait(cmd, objects.fence).unwrap();
    }
    let pixels = readback.mapped().unwrap();
    let bgra = |x: u32, y: u32| {
        let i = ((y * width + x) * 4) as usize;
        [pixels[i], pixels[i + 1], pixels[i + 2], pixels[i + 3]]
    };
    let blue_half = bgra(13, 5);
    assert!(
        blue_half[0].abs_diff(128) <= 1 && blue_half[1] == 0 && blue_half[2] == 0,
        "{blue_half:?}"
    );
    for y in 0..height {
        for x in 0..width {
            let inside = |x0, y0, x1, y1| (x0..x1).contains(&x) && (y0..y1).contains(&y);
            let want = if inside(2, 2, 10, 10) {
                [0, 0, 255, 255]
            } else if inside(12, 4, 28, 20) && !inside(16, 8, 24, 16) {
                blue_half
            } else if inside(1, 20, 11, 22) {
                [0, 255, 0, 255]
            } else if inside(29, 4, 32, 10) {
                [128, 0, 0, 128]
            } else if inside(28, 2, 31, 8) {
                [0, 0, 128, 128]
            } else {
                [0; 4]
            };
            assert_eq!(bgra(x, y), want, "pixel ({x}, {y})");
        }
    }
    drop(geometry);
    drop(readback);
    drop(pipes);
    drop(objects);
    renderer()
        .check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
}
