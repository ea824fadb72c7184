//! Fills and strokes of shapes by stencil-then-cover (`render::fill`), on the GPU
//! (lavapipe in CI) under the validation layer with synchronization validation, checked
//! against what the geometry says: areas, holes, winding rules, and strokes that overlap
//! themselves painted once.

mod pictures;

use curvetess::path::{
    Color, Dash, Fill, FillRule, LineCap, LineJoin, Path, Segment, Shape, Stroke, Subpath,
    Transform,
};
use curvetess::render::{FillOptions, RenderedImage, Renderer};
use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::sync::{Mutex, MutexGuard, OnceLock};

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
                Subpath {
                    start: [10.0, 10.0],
                    segments: vec![Segment::Line { to: [70.0, 70.0] }],
                    closed: false,
                },
                Subpath {
                    start: [70.0, 10.0],
                    segments: vec![Segment::Line { to: [10.0, 70.0] }],
                    closed: false,
                },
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
fn strokes_scale_with_non_uniform_transforms_and_dashes_leave_gaps() {
    let line = Path {
        subpaths: vec![Subpath {
            start: [0.0, 0.0],
            segments: vec![Segment::Line { to: [60.0, 0.0] }],
            closed: false,
        }],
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
}
