//! The curve renderer's strokes against the outline they stand for: a semi-transparent
//! stroke painted once where its own triangles overlap (a closed curve's seam, the round
//! joins of a zig-zag), joins only at the curve's corners (no mitres standing off a smooth
//! curve's tight turn, mitres at a polygon's corners), caps square to the curve's end
//! tangents, and closed curves joined rather than capped. Each check measures pixels
//! against the exact geometry: distances to the curve, sampled densely in pixels.

use curvetess::Curve;
mod pictures;

use curvetess::render::{
    Cap, CurveStyle, Join, RenderOptions, RenderedImage, Renderer, Rgba, Sampling, ViewRect,
};
use glam::DVec2;
use std::sync::{Mutex, MutexGuard, OnceLock};

/// One renderer on one validated context for the whole test binary; tests take turns.
fn renderer() -> MutexGuard<'static, Renderer> {
    static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();
    RENDERER
        .get_or_init(|| Mutex::new(pictures::renderer()))
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

fn render(curves: &[Curve], options: &RenderOptions) -> RenderedImage {
    let mut r = renderer();
    let image = r.render(curves, options).expect("render");
    r.check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    image
}

fn pts(points: &[[f64; 2]]) -> Vec<Vec<f64>> {
    points.iter().map(|p| p.to_vec()).collect()
}

/// Options drawing `view` onto `width × height` pixels in `colour` with a stroke of
/// `stroke` pixels.
fn options(view: ViewRect, width: u32, height: u32, colour: &str, stroke: f32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        view: Some(view),
        stroke,
        palette: vec![Rgba::parse(colour).unwrap()],
        ..Default::default()
    }
}

/// World to pixel centres' coordinates (x right, y down) for `view` on the image.
fn to_pixels(view: &ViewRect, width: u32, height: u32) -> impl Fn(DVec2) -> DVec2 {
    let v = *view;
    move |p: DVec2| {
        DVec2::new(
            (p.x - v.xmin) / (v.xmax - v.xmin) * width as f64,
            (v.ymax - p.y) / (v.ymax - v.ymin) * height as f64,
        )
    }
}

/// The curve's points at `n` + 1 parameters across its domain, in pixels.
fn dense(curve: &Curve, n: usize, px: &impl Fn(DVec2) -> DVec2) -> Vec<DVec2> {
    let (a, b) = curve.domain();
    (0..=n)
        .map(|i| {
            let p = curve.eval(a + (b - a) * i as f64 / n as f64);
            px(DVec2::new(p.x, p.y))
        })
        .collect()
}

/// Distance from `q` to the polyline `line`.
fn distance(line: &[DVec2], q: DVec2) -> f64 {
    line.windows(2)
        .map(|s| {
            let (a, b) = (s[0], s[1]);
            let ab = b - a;
            let t = if ab.length_squared() > 0.0 {
                ((q - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a + ab * t - q).length()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Pixel centres `(x + ½, y + ½)` with their red channel.
fn pixels(image: &RenderedImage) -> impl Iterator<Item = (DVec2, u8)> + '_ {
    (0..image.height).flat_map(move |y| {
        (0..image.width).map(move |x| {
            (
                DVec2::new(x as f64 + 0.5, y as f64 + 0.5),
                image.pixel(x, y)[0],
            )
        })
    })
}

/// Every pixel well inside the stroke (its centre within `half − 1.5` px of `line`) has
/// one value, that of a single coat of the paint: none is darker where the stroke's own
/// triangles overlap.
fn assert_painted_once(image: &RenderedImage, line: &[DVec2], half: f64, what: &str) {
    let inside: Vec<(DVec2, u8)> = pixels(image)
        .filter(|(q, _)| distance(line, *q) <= half - 1.5)
        .collect();
    assert!(inside.len() > 100, "{what}: {} pixels inside", inside.len());
    let (lo, hi) = inside
        .iter()
        .fold((255u8, 0u8), |(lo, hi), &(_, v)| (lo.min(v), hi.max(v)));
    // 50 % black over white, blended in linear light and stored as sRGB: 188.
    assert!(
        lo >= 186 && hi <= 190,
        "{what}: values {lo}..={hi} inside the stroke (one coat is 188)"
    );
}

fn circle() -> Curve {
    let w = std::f64::consts::FRAC_1_SQRT_2;
    let points = pts(&[
        [1.0, 0.0],
        [1.0, 1.0],
        [0.0, 1.0],
        [-1.0, 1.0],
        [-1.0, 0.0],
        [-1.0, -1.0],
        [0.0, -1.0],
        [1.0, -1.0],
        [1.0, 0.0],
    ]);
    let weights = vec![1.0, w, 1.0, w, 1.0, w, 1.0, w, 1.0];
    let knots = vec![
        0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0,
    ];
    Curve::nurbs(2, knots, points, weights).expect("a circle")
}

#[test]
fn a_semi_transparent_closed_circle_is_painted_once_and_joined_at_its_seam() {
    let view = ViewRect {
        xmin: -1.5,
        ymin: -1.5,
        xmax: 1.5,
        ymax: 1.5,
    };
    let curve = circle();
    let px = to_pixels(&view, 240, 240);
    let line = dense(&curve, 720, &px);
    for cap in [Cap::Round, Cap::Butt] {
        for join in [Join::Round, Join::Miter] {
            let image = render(
                std::slice::from_ref(&curve),
                &RenderOptions {
                    cap,
                    join,
                    ..options(view, 240, 240, "#00000080", 24.0)
                },
            );
            assert_painted_once(
                &image,
                &line,
                12.0,
                &format!("circle, {cap:?} caps, {join:?}"),
            );
        }
    }
}

#[test]
fn a_semi_transparent_zigzag_is_painted_once_at_its_joins() {
    let view = ViewRect {
        xmin: 0.0,
        ymin: -1.0,
        xmax: 6.0,
        ymax: 3.0,
    };
    let points = pts(&[
        [0.5, 0.0],
        [1.5, 2.0],
        [2.5, 0.0],
        [3.5, 2.0],
        [4.5, 0.0],
        [5.5, 2.0],
    ]);
    let knots = vec![0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.0];
    let zigzag = Curve::bspline(1, knots, points).expect("a zig-zag");
    let px = to_pixels(&view, 300, 200);
    let line = dense(&zigzag, 5, &px);
    for join in [Join::Round, Join::Miter] {
        let image = render(
            std::slice::from_ref(&zigzag),
            &RenderOptions {
                join,
                ..options(view, 300, 200, "#00000080", 20.0)
            },
        );
        assert_painted_once(&image, &line, 10.0, &format!("zig-zag, {join:?} joins"));
    }
}

/// Largest distance past the true outline (`half` from the curve) of any pixel with ink,
/// and whether every pixel well inside it is inked.
fn ink_beyond(image: &RenderedImage, line: &[DVec2], half: f64) -> (f64, bool) {
    let mut beyond: f64 = 0.0;
    let mut filled = true;
    for (q, v) in pixels(image) {
        let d = distance(line, q);
        if v < 250 {
            beyond = beyond.max(d - half);
        }
        if d <= half - 1.0 && v > 5 {
            filled = false;
        }
    }
    (beyond, filled)
}

#[test]
fn miter_joins_do_not_stand_off_a_smooth_curves_tight_turn() {
    // A cubic turning back within the stroke's half width: a mitre at each of its
    // vertices there stood 8 px past the outline.
    let view = ViewRect {
        xmin: -0.5,
        ymin: -1.5,
        xmax: 3.5,
        ymax: 1.5,
    };
    let cubic =
        Curve::bezier(pts(&[[0.0, 0.0], [3.0, 0.2], [3.0, -0.2], [0.0, 0.05]])).expect("a cubic");
    let px = to_pixels(&view, 200, 150);
    let line = dense(&cubic, 2000, &px);
    for join in [Join::Miter, Join::Round] {
        let image = render(
            std::slice::from_ref(&cubic),
            &RenderOptions {
                join,
                cap: Cap::Round,
                ..options(view, 200, 150, "#000000", 20.0)
            },
        );
        let (beyond, filled) = ink_beyond(&image, &line, 10.0);
        assert!(
            beyond <= 1.0,
            "{join:?}: ink {beyond:.2} px past the outline"
        );
        assert!(filled, "{join:?}: a pixel inside the outline has no ink");
    }
}

#[test]
fn miter_joins_do_not_stand_off_a_cusp_between_samples() {
    // A cubic with a cusp at t = ½, which no sample of an even count hits: the vertices
    // beside it turn by almost 180°, where a mitre (or its bevel) would stand off the
    // cusp; the stroke there is the union of discs, round.
    let view = ViewRect {
        xmin: -0.5,
        ymin: -0.5,
        xmax: 1.5,
        ymax: 1.25,
    };
    let cubic =
        Curve::bezier(pts(&[[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])).expect("a cusp");
    let px = to_pixels(&view, 240, 210);
    let line = dense(&cubic, 2000, &px);
    for samples in [64, 65, 200] {
        let image = render(
            std::slice::from_ref(&cubic),
            &RenderOptions {
                join: Join::Miter,
                miter_limit: 10.0,
                sampling: Sampling::Counts(vec![samples]),
                ..options(view, 240, 210, "#000000", 24.0)
            },
        );
        let (beyond, filled) = ink_beyond(&image, &line, 12.0);
        assert!(
            beyond <= 1.0,
            "{samples} samples: ink {beyond:.2} px past the outline"
        );
        assert!(
            filled,
            "{samples} samples: a pixel inside the outline has no ink"
        );
    }
}

#[test]
fn miter_joins_stand_at_a_polygons_corners() {
    // A degree-1 B-spline: its interior knots are corners, and with miter joins their
    // tips are drawn (a round join would leave them blank).
    let view = ViewRect {
        xmin: 0.0,
        ymin: 0.0,
        xmax: 4.0,
        ymax: 3.0,
    };
    let points = pts(&[[0.5, 0.5], [2.0, 2.5], [3.5, 0.5]]);
    // Evenly and unevenly spaced knots: uniform samples are put on a corner at 0.37 of
    // the domain (100 equal steps); for one on no such grid the frame is tessellated
    // adaptively, which samples every knot.
    for (knots, sampling) in [
        (vec![0.0, 0.0, 1.0, 2.0, 2.0], Sampling::Tolerance(0.25)),
        (vec![0.0, 0.0, 1.0, 2.0, 2.0], Sampling::Adaptive(0.25)),
        (vec![0.0, 0.0, 0.37, 1.0, 1.0], Sampling::Tolerance(0.25)),
        (vec![0.0, 0.0, 0.37, 1.0, 1.0], Sampling::Adaptive(0.25)),
        (
            vec![0.0, 0.0, 0.371234567, 1.0, 1.0],
            Sampling::Tolerance(0.25),
        ),
    ] {
        let what = format!("knots {knots:?}, {sampling:?}");
        let polygon = Curve::bspline(1, knots.clone(), points.clone()).expect("a polygon");
        // The width as the frame's, and as the curve's own in a frame of hairlines.
        let own_width = vec![CurveStyle {
            width: Some(30.0),
            ..Default::default()
        }];
        for (stroke, styles) in [(30.0, vec![]), (0.0, own_width)] {
            let image = render(
                std::slice::from_ref(&polygon),
                &RenderOptions {
                    join: Join::Miter,
                    sampling: sampling.clone(),
                    styles,
                    ..options(view, 400, 300, "#000000", stroke)
                },
            );
            // The corner (200, 50) in pixels turns by 2·atan(3/4): the mitre's tip stands
            // h / sin(θ/2) = 15 / 0.6 = 25 px above it, where a round join reaches 15 px.
            for y in [28, 32] {
                assert!(
                    image.pixel(200, y)[0] < 64,
                    "{what}, stroke {stroke}: row {y}: {:?}",
                    image.pixel(200, y)
                );
            }
            assert!(image.pixel(200, 22)[0] > 192, "{what}: above the tip");
            let off_grid = knots[2] == 0.371234567 && matches!(sampling, Sampling::Tolerance(_));
            assert_eq!(image.adaptive_for_corners, off_grid.then_some(0), "{what}");
        }
    }
}

#[test]
fn butt_caps_are_square_to_the_curves_end_tangents() {
    // Five samples of a strongly bending cubic: its first and last chords are far off its
    // end tangents, and a cap square to them would reach behind the ends.
    let view = ViewRect {
        xmin: -1.0,
        ymin: -1.0,
        xmax: 5.0,
        ymax: 4.0,
    };
    let cubic =
        Curve::bezier(pts(&[[0.0, 0.0], [2.0, 0.0], [4.0, 1.0], [4.0, 3.0]])).expect("a cubic");
    let px = to_pixels(&view, 300, 250);
    let image = render(
        std::slice::from_ref(&cubic),
        &RenderOptions {
            cap: Cap::Butt,
            sampling: Sampling::Counts(vec![5]),
            ..options(view, 300, 250, "#000000", 30.0)
        },
    );
    // In pixels (y down) the tangents are (1, 0) at the start and (0, −1) at the end.
    let (start, end) = (px(DVec2::new(0.0, 0.0)), px(DVec2::new(4.0, 3.0)));
    let mut behind: f64 = 0.0;
    for (q, v) in pixels(&image) {
        if v < 128 {
            behind = behind
                .max(-(q - start).dot(DVec2::new(1.0, 0.0)))
                .max((q - end).dot(DVec2::new(0.0, -1.0)));
        }
    }
    assert!(behind <= 1.0, "ink {behind:.2} px behind an end");
}
