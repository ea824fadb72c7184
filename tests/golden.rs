//! Golden images: the figures of the lecture notes (`tests/golden/*.json`), rendered
//! headlessly on the GPU (lavapipe in CI) under the validation layer with synchronization
//! validation, and compared with the committed references `tests/golden/NAME.png`.
//!
//! Comparison, two budgets:
//! - a pixel *differs* when any of its channels differs by more than [`CHANNEL_TOLERANCE`]
//!   (8 of 255); at most [`PIXEL_BUDGET`] (0.5 %) of the pixels may differ;
//! - a pixel *changed* when a channel differs by more than [`GROSS_TOLERANCE`] (128 of
//!   255: ink became paper or the reverse); at most [`GROSS_BUDGET`] (0.05 %) may.
//!
//! Lavapipe is deterministic on one machine, but other LLVM or Mesa versions may round
//! shader arithmetic differently, which moves an edge across a sample here and there: one
//! of four samples of a dark-on-white edge pixel is a difference of up to about 60, so the
//! first budget absorbs antialiasing noise along every edge (0.5 % of a 320×240 image is
//! 384 pixels), and the second catches what noise does not do, whole pixels flipping: a
//! miter instead of a round join, a missing marker or a moved curve (38 pixels of
//! 320×240). The tests below that check geometry do so exactly.
//!
//! A failing case writes `NAME.actual.png` and `NAME.diff.png` (differing pixels red, the
//! rest a faded copy of the reference) next to the reference. `CURVETESS_BLESS=1`
//! rewrites the references instead of comparing. No Vulkan device makes these tests fail,
//! never skip.

use curvetess::gpu::{ContextOptions, GpuContext, IndirectDrawFeatures};
use curvetess::render::{
    Cap, CurveStyle, Join, RenderError, RenderOptions, RenderedImage, Renderer, Rgba, Sampling,
    ViewRect,
};
use curvetess::{Curve, Scene};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// Largest difference of a channel (of 255) for a pixel to count as equal.
const CHANNEL_TOLERANCE: u8 = 8;
/// Largest fraction of pixels allowed to differ.
const PIXEL_BUDGET: f64 = 0.005;
/// Largest difference of a channel for a pixel not to count as changed.
const GROSS_TOLERANCE: u8 = 128;
/// Largest fraction of pixels allowed to change.
const GROSS_BUDGET: f64 = 0.0005;

/// One renderer on one validated context for the whole test binary; tests take turns.
fn renderer() -> MutexGuard<'static, Renderer> {
    static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();
    RENDERER
        .get_or_init(|| {
            let ctx = GpuContext::new(&ContextOptions {
                device: None,
                validation: Some(true),
                ..Default::default()
            })
            .unwrap_or_else(|e| {
                panic!("these tests need a Vulkan device (lavapipe: mesa-vulkan-drivers): {e}")
            });
            assert!(ctx.validation_enabled());
            let renderer = Renderer::new(Arc::new(ctx)).expect("a renderer");
            Mutex::new(renderer)
        })
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn scene(name: &str) -> Vec<Curve> {
    Scene::from_file(&golden_dir().join(format!("{name}.json")))
        .unwrap_or_else(|e| panic!("{name}.json: {e}"))
        .curve_list()
}

/// Renders under validation; any validation message fails the test.
fn render(curves: &[Curve], options: &RenderOptions) -> RenderedImage {
    let mut r = renderer();
    let image = r.render(curves, options).expect("render");
    r.check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    image
}

fn rgb(hex: &str) -> Rgba {
    Rgba::parse(hex).unwrap()
}

const BLACK: &str = "#202020";
const BLUE: &str = "#1f4ea8";
const RED: &str = "#c81e1e";
const GREEN: &str = "#1e8c3c";
const GREY: &str = "#a0a0a0";

fn style(color: &str) -> CurveStyle {
    CurveStyle {
        color: Some(rgb(color)),
        ..Default::default()
    }
}

fn with_control(color: &str, control: &str, points: &str) -> CurveStyle {
    CurveStyle {
        color: Some(rgb(color)),
        control_color: Some(rgb(control)),
        point_color: Some(rgb(points)),
        show_control: Some(true),
        ..Default::default()
    }
}

fn base(width: u32, height: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        ..Default::default()
    }
}

/// Compares with (or, with `CURVETESS_BLESS=1`, writes) `tests/golden/NAME.png`.
fn check_golden(name: &str, image: &RenderedImage) {
    let dir = golden_dir();
    let reference = dir.join(format!("{name}.png"));
    let actual_path = dir.join(format!("{name}.actual.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    if std::env::var("CURVETESS_BLESS").is_ok_and(|v| v == "1") {
        image.save_png(&reference).expect("writing the reference");
        let _ = std::fs::remove_file(&actual_path);
        let _ = std::fs::remove_file(&diff_path);
        return;
    }
    let expected = match image::open(&reference) {
        Ok(img) => img.to_rgba8(),
        Err(e) => {
            image
                .save_png(&actual_path)
                .expect("writing the actual image");
            panic!(
                "{name}: no reference {} ({e}); wrote {} (CURVETESS_BLESS=1 makes it the reference)",
                reference.display(),
                actual_path.display()
            );
        }
    };
    assert_eq!(
        (expected.width(), expected.height()),
        (image.width, image.height),
        "{name}: the reference has another size"
    );
    let total = (image.width * image.height) as usize;
    let Difference {
        differing,
        changed,
        worst,
        image: diff,
    } = difference(&image.pixels, expected.as_raw());
    let allowed = (total as f64 * PIXEL_BUDGET) as usize;
    let allowed_changes = (total as f64 * GROSS_BUDGET) as usize;
    if differing > allowed || changed > allowed_changes {
        image
            .save_png(&actual_path)
            .expect("writing the actual image");
        let diff_image = RenderedImage {
            pixels: diff,
            ..image.clone()
        };
        diff_image
            .save_png(&diff_path)
            .expect("writing the diff image");
        panic!(
            "{name}: {differing} of {total} pixels differ by more than {CHANNEL_TOLERANCE}/255 \
             (at most {allowed} may), {changed} by more than {GROSS_TOLERANCE}/255 (at most \
             {allowed_changes} may); largest difference {worst}; wrote {} and {}",
            actual_path.display(),
            diff_path.display()
        );
    }
    let _ = std::fs::remove_file(&actual_path);
    let _ = std::fs::remove_file(&diff_path);
}

/// How two RGBA8 images differ (see the module's documentation).
struct Difference {
    /// Pixels with a channel off by more than [`CHANNEL_TOLERANCE`].
    differing: usize,
    /// Pixels with a channel off by more than [`GROSS_TOLERANCE`].
    changed: usize,
    /// The largest channel difference.
    worst: u8,
    /// Differing pixels red, the rest a faded copy of `expected`.
    image: Vec<u8>,
}

fn difference(actual: &[u8], expected: &[u8]) -> Difference {
    let mut d = Difference {
        differing: 0,
        changed: 0,
        worst: 0,
        image: Vec::with_capacity(expected.len()),
    };
    for (a, e) in actual.chunks_exact(4).zip(expected.chunks_exact(4)) {
        let delta = a
            .iter()
            .zip(e)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        d.worst = d.worst.max(delta);
        if delta > GROSS_TOLERANCE {
            d.changed += 1;
        }
        if delta > CHANNEL_TOLERANCE {
            d.differing += 1;
            d.image.extend_from_slice(&[255, 0, 0, 255]);
        } else {
            let lum = (e[0] as u32 * 3 + e[1] as u32 * 6 + e[2] as u32) / 10;
            let faded = (255 - (255 - lum) / 4) as u8;
            d.image.extend_from_slice(&[faded, faded, faded, 255]);
        }
    }
    d
}

/// Whether `d` is within both budgets for an image of `total` pixels.
fn within_budgets(d: &Difference, total: usize) -> bool {
    d.differing <= (total as f64 * PIXEL_BUDGET) as usize
        && d.changed <= (total as f64 * GROSS_BUDGET) as usize
}

fn golden(name: &str, scene_name: &str, options: RenderOptions) {
    let image = render(&scene(scene_name), &options);
    check_golden(name, &image);
}

// ---------------------------------------------------------------------------------------
// The figures of the notes.

/// "Beispiel einer Bézierkurve": the curve lies in the convex hull of its control points.
#[test]
fn bezier_hull() {
    golden(
        "bezier_hull",
        "bezier_hull",
        RenderOptions {
            show_control: true,
            show_hull: true,
            ..base(320, 240)
        },
    );
}

/// "Unterteilung": de Casteljau at t = 1/2; the halves' control polygons are the edges
/// of the scheme (the level-1 polygon in grey between them).
#[test]
fn de_casteljau() {
    golden(
        "de_casteljau",
        "de_casteljau",
        RenderOptions {
            styles: vec![
                with_control(GREY, GREY, "#505050"),
                CurveStyle {
                    width: Some(1.0),
                    ..with_control(GREY, GREY, "#505050")
                },
                with_control(BLUE, "#7f9fd6", BLUE),
                with_control(RED, "#e08a8a", RED),
            ],
            ..base(320, 240)
        },
    );
}

/// "Graderhöhung": one curve, its cubic, quartic and quintic control polygons.
#[test]
fn degree_elevation() {
    golden(
        "degree_elevation",
        "degree_elevation",
        RenderOptions {
            styles: vec![
                with_control(BLACK, "#909090", "#404040"),
                with_control(BLACK, "#7f9fd6", BLUE),
                with_control(BLACK, "#e08a8a", RED),
            ],
            ..base(320, 240)
        },
    );
}

/// "Kegelschnitte": a quarter circle (rational quadratic Bézier, w = √2/2) and a full
/// circle (quadratic NURBS of nine points).
#[test]
fn rational_circle() {
    golden(
        "rational_circle",
        "rational_circle",
        RenderOptions {
            show_control: true,
            ..base(320, 240)
        },
    );
}

/// "Wirkung der Gewichte": the middle weight 1/4, 1/2 (ellipses), 1 (parabola), 2, 4
/// (hyperbolas) pulls the curve towards b1.
#[test]
fn conic_weights() {
    let mut styles = vec![CurveStyle::default(); 5];
    styles[4].show_control = Some(true);
    golden(
        "conic_weights",
        "conic_weights",
        RenderOptions {
            styles,
            ..base(320, 240)
        },
    );
}

/// "Beispiele für Hermite-Kurven": the same points with tangents of length 10, 5, 2 (the
/// shorter drawn over the longer), shown as arrows along the Bézier handles.
#[test]
fn hermite() {
    golden(
        "hermite",
        "hermite",
        RenderOptions {
            show_control: true,
            ..base(320, 240)
        },
    );
}

/// Catmull–Rom splines through the same points, uniform, centripetal and chordal.
#[test]
fn catmull_rom() {
    let mut styles = vec![CurveStyle::default(); 3];
    styles[1].show_control = Some(true);
    golden(
        "catmull_rom",
        "catmull_rom",
        RenderOptions {
            styles,
            ..base(320, 240)
        },
    );
}

/// "C0-, C1-, C2-stetiger Anschluss" of two cubic Bézier pieces, top to bottom.
#[test]
fn bezier_joints() {
    let pair = [
        with_control(BLUE, "#7f9fd6", BLUE),
        with_control(RED, "#e08a8a", RED),
    ];
    golden(
        "bezier_joints",
        "bezier_joints",
        RenderOptions {
            styles: pair.iter().cycle().take(6).cloned().collect(),
            ..base(240, 320)
        },
    );
}

/// "Der de Boor-Punkt d3 wurde verschoben und beeinflusst nur lokal die Kurve."
#[test]
fn bspline_local() {
    golden(
        "bspline_local",
        "bspline_local",
        RenderOptions {
            styles: vec![
                with_control(RED, "#e8a0a0", RED),
                with_control(GREEN, "#9fd0a8", GREEN),
                with_control(BLACK, "#909090", "#404040"),
            ],
            ..base(320, 240)
        },
    );
}

/// Multiple knots: the middle interior knot simple, double, triple (top to bottom); at
/// multiplicity 3 the cubic passes through d3, tangent to the polygon.
#[test]
fn multiple_knots() {
    golden(
        "multiple_knots",
        "multiple_knots",
        RenderOptions {
            show_control: true,
            ..base(240, 320)
        },
    );
}

/// Multiple control points: d3 once, twice, three times; the cubic passes through a
/// triple point.
#[test]
fn multiple_points() {
    golden(
        "multiple_points",
        "multiple_points",
        RenderOptions {
            show_control: true,
            ..base(240, 320)
        },
    );
}

/// "Knoten einfügen": one curve with its control polygon after inserting 1.5 (blue) and
/// then 0.5 and 2.5 (red), converging to the curve.
#[test]
fn knot_insertion() {
    golden(
        "knot_insertion",
        "knot_insertion",
        RenderOptions {
            styles: vec![
                with_control(BLACK, "#909090", "#404040"),
                with_control(BLACK, "#7f9fd6", BLUE),
                with_control(BLACK, "#e08a8a", RED),
            ],
            ..base(320, 240)
        },
    );
}

// ---------------------------------------------------------------------------------------
// Stroking, hairlines, framing.

/// Thick strokes with miter joins (bevelled past the limit) and butt caps.
#[test]
fn joins_miter_butt() {
    golden(
        "joins_miter_butt",
        "joins",
        RenderOptions {
            stroke: 10.0,
            join: Join::Miter,
            cap: Cap::Butt,
            ..base(320, 240)
        },
    );
}

/// Thick strokes with round joins and caps (the zero-length polyline is a dot).
#[test]
fn joins_round() {
    golden(
        "joins_round",
        "joins",
        RenderOptions {
            stroke: 10.0,
            ..base(320, 240)
        },
    );
}

/// A helix (Catmull–Rom through points of it) and a space Bézier curve with its control
/// polygon, through the perspective camera, with the axes x (red), y (green), z (blue).
#[test]
fn space_curve() {
    let axis = |c: &str| CurveStyle {
        width: Some(1.5),
        ..style(c)
    };
    golden(
        "space_curve",
        "space_curve",
        RenderOptions {
            styles: vec![
                axis(RED),
                axis(GREEN),
                axis(BLUE),
                style("#e07b00"),
                with_control("#7b3fa8", "#a0a0a0", "#404040"),
            ],
            ..base(320, 240)
        },
    );
}

/// The default scene (one curve of every kind) with its control structure.
#[test]
fn default_scene() {
    let image = render(
        &Scene::default_scene().curve_list(),
        &RenderOptions {
            show_control: true,
            ..base(320, 240)
        },
    );
    check_golden("default_scene", &image);
}

/// The default scene in hairlines: the tessellator's positions bound as the vertex buffer.
#[test]
fn default_hairline() {
    let image = render(
        &Scene::default_scene().curve_list(),
        &RenderOptions {
            stroke: 0.0,
            show_control: true,
            ..base(320, 240)
        },
    );
    check_golden("default_hairline", &image);
}

/// `--view`: a rectangle of the Bézier figure, everything outside clipped.
#[test]
fn view_rect() {
    golden(
        "view_rect",
        "bezier_hull",
        RenderOptions {
            view: Some(ViewRect {
                xmin: 1.5,
                ymin: 1.8,
                xmax: 3.5,
                ymax: 3.3,
            }),
            stroke: 3.0,
            show_control: true,
            show_hull: true,
            ..base(320, 240)
        },
    );
}

// ---------------------------------------------------------------------------------------
// Exact checks.

fn is_white(p: [u8; 4]) -> bool {
    p == [255, 255, 255, 255]
}

/// The view maps its rectangle exactly: at 10 pixels per unit, a horizontal line at y = 12
/// of a [0, 32] × [0, 24] view covers pixel rows 119 and 120 (centre 120, width 2), from
/// x = 50 to 270 with butt caps.
#[test]
fn view_maps_the_rectangle_exactly() {
    let line = Curve::bspline(
        1,
        vec![0.0, 0.0, 1.0, 1.0],
        vec![vec![5.0, 12.0], vec![27.0, 12.0]],
    )
    .unwrap();
    let image = render(
        &[line],
        &RenderOptions {
            view: Some(ViewRect {
                xmin: 0.0,
                ymin: 0.0,
                xmax: 32.0,
                ymax: 24.0,
            }),
            cap: Cap::Butt,
            palette: vec![Rgba::rgb(0, 0, 0)],
            sampling: Sampling::Counts(vec![2]),
            ..base(320, 240)
        },
    );
    for x in [51, 160, 268] {
        assert_eq!(image.pixel(x, 119), [0, 0, 0, 255], "x = {x}");
        assert_eq!(image.pixel(x, 120), [0, 0, 0, 255], "x = {x}");
        assert!(is_white(image.pixel(x, 118)), "x = {x}");
        assert!(is_white(image.pixel(x, 121)), "x = {x}");
    }
    assert!(is_white(image.pixel(48, 120)));
    assert!(is_white(image.pixel(271, 120)));
    let coloured = image.pixels.chunks_exact(4).filter(|p| p[0] < 128).count();
    assert_eq!(coloured, 2 * 220);
}

/// Drawing in several rounds (a tiny stroke arena) gives the same picture as one round,
/// as does profiling (a submission per phase), and repeated frames on one renderer give
/// the same pixels.
#[test]
fn rounds_and_repeated_frames_agree() {
    let curves = Scene::default_scene().curve_list();
    let options = RenderOptions {
        show_control: true,
        stroke: 3.0,
        ..base(200, 150)
    };
    let one = render(&curves, &options);
    let again = render(&curves, &options);
    assert_eq!(one.pixels, again.pixels, "the same frame twice");
    assert_eq!(one.stats.rounds, 1);
    let small = RenderOptions {
        arena_bytes: 16 << 10,
        ..options.clone()
    };
    let rounds = render(&curves, &small);
    assert!(rounds.stats.rounds > 2, "{:?}", rounds.stats);
    assert!(rounds.stats.chunks > one.stats.chunks);
    assert_eq!(one.pixels, rounds.pixels, "rounds change nothing");
    let profiled = render(
        &curves,
        &RenderOptions {
            profile: true,
            ..small
        },
    );
    assert_eq!(one.pixels, profiled.pixels, "profiling changes nothing");
    assert!(profiled.timings.raster_s.is_some_and(|t| t > 0.0));
}

/// A polyline of 200,000 vertices is stroked whole (lavapipe ends an invocation's loops
/// after 65535 iterations, so the expansion works in bounded runs): the picture matches the
/// same curve at its tolerance's sample count.
#[test]
fn long_polylines_are_drawn_whole() {
    let curve = Curve::bezier(vec![
        vec![0.0, 0.0],
        vec![0.2, 3.0],
        vec![4.0, -2.0],
        vec![4.0, 1.0],
    ])
    .unwrap();
    let curves = [curve];
    let fine = render(
        &curves,
        &RenderOptions {
            sampling: Sampling::Counts(vec![200_000]),
            ..base(320, 240)
        },
    );
    let usual = render(&curves, &base(320, 240));
    let d = difference(&fine.pixels, &usual.pixels);
    assert!(
        within_budgets(&d, 320 * 240),
        "{} pixels differ, {} changed",
        d.differing,
        d.changed
    );
    assert_eq!(fine.stats.curve_vertices, 200_000);
}

/// Adaptive sampling (the GPU's adaptive tessellation, drawn from its indirect draws) gives
/// the picture of uniform sampling at the same pixel tolerance, for 2D curves of every
/// kind and for space curves through the perspective camera, in hairlines (one
/// `vkCmdDrawIndirectCount`) and with some curves stroked (the hairline curves then drawn
/// by `vkCmdDrawIndirect` over their range): no ink of either is more than a pixel from
/// ink of the other. It draws exactly the vertices of `Tessellator::tessellate_adaptive` at the
/// model tolerances `model_tolerances` gives, fewer than the uniform sampling. A coarse
/// pixel tolerance breaks the picture, so the comparison can tell.
#[test]
fn adaptive_sampling_draws_the_curves() {
    use curvetess::packing::adaptive::{AdaptiveOptions, Tolerance};
    use curvetess::render::{image_projection, sampling::model_tolerances};
    let width = |w: f32| CurveStyle {
        width: Some(w),
        ..Default::default()
    };
    let cases = [
        (
            "default scene, hairlines",
            Scene::default_scene().curve_list(),
            0.0,
            vec![],
        ),
        (
            "default scene, mixed widths",
            Scene::default_scene().curve_list(),
            2.0,
            vec![width(2.0), width(0.0), width(0.0), width(0.0), width(2.0)],
        ),
        ("space curves, hairlines", scene("space_curve"), 0.0, vec![]),
        (
            "rational circle, strokes",
            scene("rational_circle"),
            2.0,
            vec![],
        ),
    ];
    let ctx = renderer().context().clone();
    let mut tess = curvetess::gpu::Tessellator::new(ctx).expect("a tessellator");
    for (name, curves, stroke, styles) in cases {
        let options = |sampling| RenderOptions {
            stroke,
            styles: styles.clone(),
            sampling,
            ..base(320, 240)
        };
        let adaptive = render(&curves, &options(Sampling::Adaptive(0.25)));
        let uniform = render(&curves, &options(Sampling::Tolerance(0.25)));
        assert_same_ink(&adaptive, &uniform, name);
        assert!(adaptive.clamped.is_empty(), "{name}");
        // The vertices drawn are those of the adaptive tessellation at the same tolerances.
        let proj = image_projection(&curves, &options(Sampling::Adaptive(0.25)));
        let tolerances = model_tolerances(&curves, &proj, 0.25).expect("tolerances");
        let adaptive_options = AdaptiveOptions {
            tolerance: Tolerance::PerCurve(tolerances),
            ..Default::default()
        };
        let out = tess
            .tessellate_adaptive(&curves, &adaptive_options)
            .expect("adaptive");
        assert_eq!(
            adaptive.stats.curve_vertices,
            out.tessellation.points.len() as u64,
            "{name}"
        );
        assert!(
            adaptive.stats.curve_vertices < uniform.stats.curve_vertices,
            "{name}: {:?} against {:?}",
            adaptive.stats,
            uniform.stats
        );
    }
    // 12 pixels off the curve shows.
    let curves = Scene::default_scene().curve_list();
    let coarse = |sampling| RenderOptions {
        stroke: 0.0,
        sampling,
        ..base(320, 240)
    };
    let rough = render(&curves, &coarse(Sampling::Adaptive(12.0)));
    let uniform = render(&curves, &coarse(Sampling::Tolerance(0.25)));
    assert!(stray_ink(&rough, &uniform) > 100);
}

/// The adaptive picture has ink where the uniform one has, within a pixel, both ways (at
/// most 2 pixels without a counterpart each way).
fn assert_same_ink(adaptive: &RenderedImage, uniform: &RenderedImage, what: &str) {
    let (stray, missing) = (stray_ink(adaptive, uniform), stray_ink(uniform, adaptive));
    assert!(
        stray <= 2 && missing <= 2,
        "{what}: {stray} stray, {missing} missing ink pixels"
    );
}

/// Pixels of ink (a channel 64 or more below white) in `a` with no ink of `b` within one
/// pixel (the eight neighbours).
fn stray_ink(a: &RenderedImage, b: &RenderedImage) -> usize {
    let ink = |img: &RenderedImage, x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < img.width as i64
            && y < img.height as i64
            && img.pixel(x as u32, y as u32)[..3].iter().any(|&c| c < 192)
    };
    let mut stray = 0;
    for y in 0..a.height as i64 {
        for x in 0..a.width as i64 {
            if ink(a, x, y) && !(-1..=1).any(|dy| (-1..=1).any(|dx| ink(b, x + dx, y + dy))) {
                stray += 1;
            }
        }
    }
    stray
}

/// Sizes beyond the device's limits are refused as invalid input.
#[test]
fn sizes_are_checked() {
    let curves = Scene::default_scene().curve_list();
    let mut r = renderer();
    let (max_w, _) = r.max_size();
    for (w, h) in [(0, 10), (10, 0), (max_w + 1, 10)] {
        let e = r.render(&curves, &base(w, h)).unwrap_err();
        assert!(e.is_invalid_input(), "{w}×{h}: {e}");
    }
    let e = r
        .render(
            &curves,
            &RenderOptions {
                sampling: Sampling::Counts(vec![2]),
                ..base(10, 10)
            },
        )
        .unwrap_err();
    assert!(e.is_invalid_input(), "{e}");
    r.check_validation().unwrap();
}

/// The figures show what they say: the scene files agree with the reference algorithms.
#[test]
fn scenes_match_the_algorithms() {
    use curvetess::cpu::{bezier, bspline::BSpline};
    use glam::DVec3;
    let same = |a: &Curve, b: &Curve| {
        for i in 0..=64 {
            let (lo, hi) = a.domain();
            let t = lo + (hi - lo) * i as f64 / 64.0;
            let (ta, tb) = (
                t,
                b.domain().0 + (t - lo) / (hi - lo) * (b.domain().1 - b.domain().0),
            );
            assert!((a.eval(ta) - b.eval(tb)).length() < 1e-12);
        }
    };
    let elev = scene("degree_elevation");
    same(&elev[0], &elev[1]);
    same(&elev[0], &elev[2]);
    let cp = elev[0].control_points();
    let e1 = bezier::elevate(&cp);
    for (a, b) in e1.iter().zip(elev[1].control_points()) {
        assert!((*a - b).length() < 1e-12);
    }
    let knots = scene("knot_insertion");
    same(&knots[0], &knots[1]);
    same(&knots[0], &knots[2]);
    let spline = BSpline::new(
        3,
        knots[0].knots().unwrap().to_vec(),
        knots[0].control_points(),
    )
    .unwrap();
    let once = spline.insert_knot(1.5).unwrap();
    for (a, b) in once.points().iter().zip(knots[1].control_points()) {
        assert!((*a - b).length() < 1e-12);
    }
    let dc = scene("de_casteljau");
    let (left, right) = bezier::subdivide(&dc[0].control_points(), 0.5);
    for (a, b) in left.iter().zip(dc[2].control_points()) {
        assert!((*a - b).length() < 1e-12);
    }
    for (a, b) in right.iter().zip(dc[3].control_points()) {
        assert!((*a - b).length() < 1e-12);
    }
    // The triple knot and the triple point put the curve through d3.
    let mk = scene("multiple_knots");
    let d3: DVec3 = mk[2].control_points()[3];
    assert!((mk[2].eval(2.0) - d3).length() < 1e-12);
    let mp = scene("multiple_points");
    let d3 = mp[2].control_points()[3];
    let (lo, hi) = mp[2].domain();
    let closest = (0..=4000)
        .map(|i| (mp[2].eval(lo + (hi - lo) * i as f64 / 4000.0) - d3).length())
        .fold(f64::INFINITY, f64::min);
    assert!(closest < 1e-9, "{closest}");
}

// ---------------------------------------------------------------------------------------
// Benchmark (not a test): `cargo test --release --test golden -- --ignored --nocapture
// benchmark`. CURVETESS_BENCH_CURVES (default 100000), CURVETESS_BENCH_STROKE (default 2),
// CURVETESS_BENCH_FRAMES (default 5), CURVETESS_BENCH_SAMPLES (default 64; 0: from the
// default tolerance of 0.25 px), CURVETESS_BENCH_ADAPTIVE=PX (adaptive sampling within PX
// pixels instead), CURVETESS_BENCH_ALPHA (default 255: opaque; below, the blended strokes'
// depth-tested pipeline) change the workload; CURVETESS_BENCH_PROFILE=0 times the phases by
// timestamps in one submission instead of one submission per phase. With adaptive sampling
// "tessellate" is the adaptive passes' GPU time (their own submissions, before the frame).

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Random cubic Béziers, each within a box of 160 pixels, over a 1920×1080 view.
fn random_cubics(n: usize) -> Vec<Curve> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (cx, cy) = (next() * 1920.0, next() * 1080.0);
            let pts = (0..4)
                .map(|_| vec![cx + (next() - 0.5) * 160.0, cy + (next() - 0.5) * 160.0])
                .collect();
            Curve::bezier(pts).unwrap()
        })
        .collect()
}

#[test]
#[ignore = "benchmark; run with --release --ignored --nocapture"]
fn benchmark() {
    let curves_n: usize = env_or("CURVETESS_BENCH_CURVES", 100_000);
    let stroke: f32 = env_or("CURVETESS_BENCH_STROKE", 2.0);
    let frames: usize = env_or("CURVETESS_BENCH_FRAMES", 5);
    let profile: bool = env_or("CURVETESS_BENCH_PROFILE", 1u8) == 1;
    let samples: u32 = env_or("CURVETESS_BENCH_SAMPLES", 64);
    let adaptive: f64 = env_or("CURVETESS_BENCH_ADAPTIVE", 0.0);
    let alpha: u8 = env_or("CURVETESS_BENCH_ALPHA", 255);
    let ctx = GpuContext::new(&ContextOptions {
        device: None,
        validation: Some(false),
        ..Default::default()
    })
    .expect("a Vulkan device");
    println!("device: {} ({})", ctx.info().name, ctx.info().driver);
    let mut renderer = Renderer::new(Arc::new(ctx)).expect("a renderer");
    let curves = random_cubics(curves_n);
    let options = RenderOptions {
        width: 1920,
        height: 1080,
        view: Some(ViewRect {
            xmin: 0.0,
            ymin: 0.0,
            xmax: 1920.0,
            ymax: 1080.0,
        }),
        stroke,
        sampling: if adaptive > 0.0 {
            Sampling::Adaptive(adaptive)
        } else if samples >= 2 {
            Sampling::Counts(vec![samples; curves_n])
        } else {
            Sampling::Tolerance(curvetess::render::DEFAULT_TOLERANCE_PX)
        },
        profile,
        palette: curvetess::render::PALETTE
            .iter()
            .map(|c| Rgba([c.0[0], c.0[1], c.0[2], alpha]))
            .collect(),
        ..Default::default()
    };
    println!(
        "{curves_n} cubic Béziers × {}, 1920×1080, stroke {stroke} px, alpha {alpha}/255, phases timed by {}",
        if adaptive > 0.0 {
            format!("adaptive within {adaptive} px")
        } else if samples >= 2 {
            format!("{samples} samples")
        } else {
            "samples for 0.25 px".into()
        },
        if profile {
            "separate submissions (host clock)"
        } else {
            "timestamps"
        }
    );
    let mut rows = Vec::new();
    for frame in 0..=frames {
        let t = std::time::Instant::now();
        let image = renderer.render(&curves, &options).expect("render");
        let wall = t.elapsed().as_secs_f64();
        let tm = image.timings;
        let ms = |s: Option<f64>| s.unwrap_or(f64::NAN) * 1e3;
        println!(
            "frame {frame}{}: tessellate {:.1} ms, expand {:.1} ms, raster {:.1} ms, resolve {:.1} ms | \
             host: setup {:.1} ms, tessellator prepare {:.1} ms, record {:.1} ms, submit→fence {:.1} ms, \
             readback {:.1} ms, whole render() {:.1} ms | {} vertices, {} primitives, {} chunks, {} rounds",
            if frame == 0 { " (cold)" } else { "" },
            ms(tm.tessellate_s),
            ms(tm.expand_s),
            ms(tm.raster_s),
            ms(tm.resolve_s),
            tm.setup_s * 1e3,
            tm.tessellator_prepare_s * 1e3,
            tm.record_s * 1e3,
            tm.gpu_wall_s * 1e3,
            tm.readback_s * 1e3,
            wall * 1e3,
            image.stats.curve_vertices,
            image.stats.primitives,
            image.stats.chunks,
            image.stats.rounds,
        );
        if frame > 0 {
            rows.push((tm, wall));
        }
        if frame == frames {
            let path = std::env::temp_dir().join("curvetess-benchmark.png");
            image.save_png(&path).expect("png");
            println!("last frame: {}", path.display());
        }
    }
    let median = |f: &dyn Fn(&(curvetess::render::FrameTimings, f64)) -> f64| {
        let mut v: Vec<f64> = rows.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2] * 1e3
    };
    println!(
        "median of {frames}: tessellate {:.1} ms | draw {:.1} ms (expand {:.1}, raster {:.1}, resolve {:.1}) | \
         gpu frame {:.1} ms | whole render() {:.1} ms",
        median(&|r| r.0.tessellate_s.unwrap_or(f64::NAN)),
        median(&|r| r.0.draw_s().unwrap_or(f64::NAN)),
        median(&|r| r.0.expand_s.unwrap_or(f64::NAN)),
        median(&|r| r.0.raster_s.unwrap_or(f64::NAN)),
        median(&|r| r.0.resolve_s.unwrap_or(f64::NAN)),
        median(&|r| r.0.tessellate_s.unwrap_or(f64::NAN) + r.0.draw_s().unwrap_or(f64::NAN)),
        median(&|r| r.1),
    );
}

/// The renderer on a device it does not own: a host application's instance, device and
/// queue lent through `GpuContext::from_external`, as an embedding renderer would. The
/// picture is the default scene's reference.
#[test]
fn renders_on_a_borrowed_device() {
    use ash::vk;
    use curvetess::gpu::context::ExternalHandles;
    // SAFETY: plain instance and device creation; everything is destroyed at the end,
    // after the renderer and its context, which borrow it.
    unsafe {
        let entry = ash::Entry::load().expect("the Vulkan loader");
        let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_2);
        let instance = entry
            .create_instance(
                &vk::InstanceCreateInfo::default().application_info(&app),
                None,
            )
            .expect("an instance");
        let physical = instance.enumerate_physical_devices().expect("devices")[0];
        let family = instance
            .get_physical_device_queue_family_properties(physical)
            .iter()
            .position(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::COMPUTE | vk::QueueFlags::GRAPHICS)
            })
            .expect("a graphics and compute queue") as u32;
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        // The features adaptive sampling draws with, but not drawIndirectCount.
        let features = vk::PhysicalDeviceFeatures::default()
            .multi_draw_indirect(true)
            .draw_indirect_first_instance(true);
        let device = instance
            .create_device(
                physical,
                &vk::DeviceCreateInfo::default()
                    .queue_create_infos(&queues)
                    .enabled_features(&features),
                None,
            )
            .expect("a device");
        let queue = device.get_device_queue(family, 0);
        let borrow = || {
            GpuContext::from_external(
                ExternalHandles {
                    entry: entry.clone(),
                    instance: instance.clone(),
                    physical_device: physical,
                    device: device.clone(),
                    queue_family: family,
                    queue,
                    allocator: None,
                },
                false,
            )
            .expect("a borrowed context")
        };
        let curves = Scene::default_scene().curve_list();
        let hairlines = |sampling| RenderOptions {
            stroke: 0.0,
            sampling,
            ..base(320, 240)
        };
        let mut renderer = Renderer::new(Arc::new(borrow())).expect("a renderer");
        let image = renderer
            .render(
                &curves,
                &RenderOptions {
                    show_control: true,
                    ..base(320, 240)
                },
            )
            .expect("render");
        // Undeclared features: adaptive sampling is refused, naming the feature.
        let refused = renderer.render(&curves, &hairlines(Sampling::Adaptive(0.25)));
        assert!(
            matches!(&refused, Err(RenderError::Unsupported { feature, .. }) if feature.contains("drawIndirectFirstInstance")),
            "{refused:?}"
        );
        drop(renderer);
        // Declared: the adaptive curves drawn by one vkCmdDrawIndirect (no draw count).
        let declared = borrow().with_indirect_draws(IndirectDrawFeatures {
            multi_draw: true,
            first_instance: true,
            count: false,
        });
        assert!(!declared.indirect_draws().count);
        let mut renderer = Renderer::new(Arc::new(declared)).expect("a renderer");
        let adaptive = renderer
            .render(&curves, &hairlines(Sampling::Adaptive(0.25)))
            .expect("adaptive render");
        let uniform = renderer
            .render(&curves, &hairlines(Sampling::Tolerance(0.25)))
            .expect("uniform render");
        drop(renderer);
        // Without multiDrawIndirect: one vkCmdDrawIndirect per curve, the same picture.
        let single = borrow().with_indirect_draws(IndirectDrawFeatures {
            first_instance: true,
            ..Default::default()
        });
        let mut renderer = Renderer::new(Arc::new(single)).expect("a renderer");
        let one_by_one = renderer
            .render(&curves, &hairlines(Sampling::Adaptive(0.25)))
            .expect("adaptive render");
        drop(renderer);
        assert_eq!(one_by_one.pixels, adaptive.pixels);
        device.destroy_device(None);
        instance.destroy_instance(None);
        check_golden("default_scene", &image);
        assert_same_ink(&adaptive, &uniform, "borrowed device");
    }
}

/// The resolve kernel against its CPU counterpart (`render::resolve::resolve_pixel`): an
/// opaque stroke on a background leaves each sample either the stroke's or the
/// background's colour, so every resolved pixel is the counterpart's resolve of k stroke
/// samples and 4 − k background samples for some k, to within the one unit by which the
/// device's sRGB conversions may round differently; and the edges show every k. A resolve
/// that averaged the encoded bytes instead of linear light misses the half-covered level
/// by about 60 here.
#[test]
fn the_resolve_kernel_matches_its_counterpart() {
    use curvetess::render::resolve::{decode_srgb, resolve_pixel};
    let ink = rgb("#1f4ea8");
    let paper = rgb("#f0d020");
    let samples = |rgba: Rgba| -> [f32; 4] {
        let [r, g, b, a] = rgba.0;
        [
            decode_srgb(r),
            decode_srgb(g),
            decode_srgb(b),
            a as f32 / 255.0,
        ]
    };
    let levels: Vec<[u8; 4]> = (0..=4)
        .map(|k| {
            let mut s = vec![samples(ink); k];
            s.extend(vec![samples(paper); 4 - k]);
            resolve_pixel(&s).to_le_bytes()
        })
        .collect();
    let curve = Curve::bezier(vec![
        vec![0.0, 0.0],
        vec![1.0, 3.0],
        vec![3.0, -2.0],
        vec![4.0, 1.0],
    ])
    .unwrap();
    let image = render(
        &[curve],
        &RenderOptions {
            stroke: 9.0,
            background: paper,
            styles: vec![style("#1f4ea8")],
            ..base(200, 120)
        },
    );
    let mut seen = [0usize; 5];
    for (i, px) in image.pixels.chunks_exact(4).enumerate() {
        let near = |level: &[u8; 4]| px.iter().zip(level).all(|(a, b)| a.abs_diff(*b) <= 1);
        let k = levels.iter().position(near).unwrap_or_else(|| {
            panic!(
                "pixel {i} is {px:?}, none of the coverage levels {levels:?} (ink {:?}, paper {:?})",
                ink.0, paper.0
            )
        });
        seen[k] += 1;
    }
    assert!(
        seen.iter().all(|&n| n > 0),
        "coverage levels seen: {seen:?}"
    );
    // Most of the picture is paper, a good part ink.
    assert!(
        seen[4] > 200 * 120 / 20 && seen[0] > 200 * 120 / 2,
        "{seen:?}"
    );
}
