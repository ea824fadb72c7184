//! Real SVG files against resvg: every icon of Debian's `adwaita-icon-theme` (its
//! scalable set, installed by `./dev.sh` and `.ci/run`) drawn by `render_shapes` on the
//! GPU (lavapipe in CI) and by resvg, at several sizes, and compared.
//!
//! The metric is `pictures::compare` (its doc says why anti-aliasing alone cannot fail
//! it). `a_missing_shape_fails_the_metric` shows the thresholds catch a shape left out.
//!
//! Files that do not pass are listed, with the reason, in `tests/data/svg_known.txt`;
//! the test fails when any other file fails. The pictures of the worst files are written
//! side by side with resvg's to `target/svg-report/` (BENCHMARKS.md shows some).

mod pictures;

use curvetess::path::Shape;
use curvetess::path::ShapeScene;
use curvetess::render::{FillOptions, Renderer};
use pictures::{
    Compared, Comparison, compare, compare_within, renderer, resvg_picture, write_report,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where Debian puts the icons.
const CORPUS: &str = "/usr/share/icons/Adwaita/scalable";
/// The sizes every icon is drawn at (the symbolic icons are drawn at 16 by design).
const SIZES: [u32; 3] = [16, 32, 64];
/// Our picture of `shapes`, premultiplied RGBA (as the target holds it).
fn our_picture(
    renderer: &mut Renderer,
    scene: &ShapeScene,
    shapes: &[Shape],
    size: u32,
) -> Vec<u8> {
    let image = renderer
        .render_shapes(
            shapes,
            &FillOptions {
                width: size,
                height: size,
                view: scene.fit(size, size),
                ..Default::default()
            },
        )
        .expect("render_shapes");
    image.pixels
}

/// Every SVG under the corpus, sorted; fails (never skips) when it is not installed.
fn corpus() -> Vec<PathBuf> {
    let root = Path::new(CORPUS);
    assert!(
        root.is_dir(),
        "{CORPUS} is missing: install Debian's adwaita-icon-theme (./dev.sh test does)"
    );
    let mut files = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "svg") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// The committed list of files that do not pass: `relative/path.svg  reason`.
fn known_failures() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/svg_known.txt"),
    )
    .expect("tests/data/svg_known.txt");
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (file, reason) = l.split_once(char::is_whitespace).unwrap_or((l, ""));
            (file.to_string(), reason.trim().to_string())
        })
        .collect()
}

#[test]
fn every_icon_matches_resvg_or_is_listed_with_its_reason() {
    let files = corpus();
    assert!(
        files.len() > 500,
        "only {} icons under {CORPUS}",
        files.len()
    );
    let known = known_failures();
    let mut renderer = renderer();
    let mut failed: BTreeMap<String, (u32, Comparison)> = BTreeMap::new();
    let mut results: Vec<Compared> = Vec::new();
    for file in &files {
        let name = file
            .strip_prefix(CORPUS)
            .unwrap()
            .to_string_lossy()
            .trim_start_matches('/')
            .to_string();
        let data = std::fs::read(file).unwrap();
        let scene = curvetess::svg::load(&data).unwrap_or_else(|e| panic!("{name}: {e}"));
        for skipped in &scene.skipped {
            println!("{name}: {skipped}");
        }
        for size in SIZES {
            let ours = our_picture(&mut renderer, &scene, &scene.shapes, size);
            let theirs = resvg_picture(&data, size, size);
            let c = compare(&ours, &theirs, size as usize, size as usize);
            if !c.passes() {
                failed.entry(name.clone()).or_insert((size, c));
            }
            results.push(Compared {
                name: name.clone(),
                size,
                comparison: c,
                ours,
                theirs,
            });
        }
    }
    renderer
        .check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    // The report: the worst pictures of all, listed or not.
    results.sort_by_key(|r| std::cmp::Reverse(r.comparison.badness()));
    let report = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/svg-report");
    let _ = std::fs::remove_dir_all(&report);
    for p in results.iter().take(12) {
        println!("worst: {} at {} px: {:?}", p.name, p.size, p.comparison);
        write_report(&report, &p.name, p.size, &p.ours, &p.theirs);
    }
    // How much room the tolerance leaves: the pictures that would fail with a tighter one.
    for tolerance in [48, 64, 80] {
        let failing = results
            .iter()
            .filter(|p| {
                let n = p.size as usize;
                !compare_within(&p.ours, &p.theirs, n, n, tolerance).passes()
            })
            .count();
        println!(
            "with a channel tolerance of {tolerance}: {failing} of {} pictures fail",
            results.len()
        );
    }
    let passing = files.len() - failed.len();
    println!(
        "{passing} of {} icons pass at {SIZES:?} px; {} fail ({} listed)",
        files.len(),
        failed.len(),
        failed.keys().filter(|f| known.contains_key(*f)).count()
    );
    for file in known.keys().filter(|f| !failed.contains_key(*f)) {
        println!("note: {file} is listed in svg_known.txt but passes now");
    }
    let unexpected: Vec<String> = failed
        .iter()
        .filter(|(f, _)| !known.contains_key(*f))
        .map(|(f, (size, c))| format!("{f} at {size} px: {c:?}"))
        .collect();
    assert!(
        unexpected.is_empty(),
        "{} icons differ from resvg and are not listed in tests/data/svg_known.txt:\n{}",
        unexpected.len(),
        unexpected.join("\n")
    );
}

/// Our own scenes of the hard cases (`tests/data/svg/`, each file says what it tests):
/// every one matches resvg at every size, and nothing of them is skipped.
#[test]
fn own_scenes_of_fills_and_strokes_match_resvg() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/svg");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "{} scenes", files.len());
    let mut renderer = renderer();
    let report = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/svg-report/own");
    let mut failures = Vec::new();
    for file in &files {
        let name = file.file_name().unwrap().to_string_lossy().to_string();
        let data = std::fs::read(file).unwrap();
        let scene = curvetess::svg::load(&data).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(scene.skipped.is_empty(), "{name}: {:?}", scene.skipped);
        for size in [64, 200] {
            let ours = our_picture(&mut renderer, &scene, &scene.shapes, size);
            let theirs = resvg_picture(&data, size, size);
            let c = compare(&ours, &theirs, size as usize, size as usize);
            println!("{name} at {size} px: {c:?}");
            write_report(&report, &name, size, &ours, &theirs);
            if !c.passes() {
                failures.push(format!("{name} at {size} px: {c:?}"));
            }
        }
    }
    renderer
        .check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Groups with an opacity (`tests/data/svg/group-opacity.svg`) and masked groups
/// (`masks.svg`) match resvg within a channel tolerance of 24 and 32, which the corpus'
/// 96 is too loose to apply to them: the error of painting each shape at the group's
/// opacity instead (the lower shape showing through the upper, a stroke's fill under
/// it) is about 60 of 255. (Where a mask's edge lies on its content, 4× multisampling
/// and resvg's analytic coverage differ by up to 26: hence 32 for the masks.) The same
/// shapes with each group's opacity folded into its paints and its mask left out fail
/// this comparison, so it sees those errors.
#[test]
fn groups_are_composited_once_and_masked_by_their_masks() {
    for (file, least_grouped, tolerance) in [("group-opacity.svg", 12, 24), ("masks.svg", 6, 32)] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/svg")
            .join(file);
        let data = std::fs::read(path).unwrap();
        let scene = curvetess::svg::load(&data).unwrap();
        let grouped = scene.shapes.iter().filter(|s| s.group.is_some()).count();
        assert!(
            grouped >= least_grouped,
            "{file}: {grouped} shapes in groups"
        );
        // Each shape at its groups' opacity, unmasked, as before layers.
        let folded: Vec<Shape> = scene
            .shapes
            .iter()
            .map(|shape| {
                let mut shape = shape.clone();
                let opacity: f64 = shape
                    .group
                    .take()
                    .map_or(1.0, |g| g.chain().iter().map(|g| g.opacity).product());
                if let Some(fill) = &mut shape.fill {
                    fill.opacity *= opacity;
                }
                if let Some(stroke) = &mut shape.stroke {
                    stroke.opacity *= opacity;
                }
                shape
            })
            .collect();
        let mut renderer = renderer();
        for size in [64, 200] {
            let n = size as usize;
            let theirs = resvg_picture(&data, size, size);
            let ours = our_picture(&mut renderer, &scene, &scene.shapes, size);
            let c = compare_within(&ours, &theirs, n, n, tolerance);
            assert!(c.passes(), "{file} at {size} px: {c:?}");
            let each = our_picture(&mut renderer, &scene, &folded, size);
            let c = compare_within(&each, &theirs, n, n, tolerance);
            assert!(
                !c.passes(),
                "{file} without layers passes at {size} px: {c:?}"
            );
        }
        renderer
            .check_validation()
            .unwrap_or_else(|e| panic!("validation layer: {e}"));
    }
}

/// A path of a million segments (a spiral of lines and cubics) fills as resvg fills it.
#[test]
fn a_million_segment_path_fills_as_resvg_fills_it() {
    let mut d = String::from("M200 200");
    let n = 1_000_000;
    for i in 1..=n {
        let a = i as f64 * 0.0005;
        let r = 190.0 * (1.0 - i as f64 / n as f64) + 5.0;
        let (x, y) = (200.0 + r * a.cos(), 200.0 + r * a.sin());
        if i % 2 == 0 {
            d.push_str(&format!(" L{x:.3} {y:.3}"));
        } else {
            let (cx, cy) = (
                200.0 + r * (a - 0.00025).cos(),
                200.0 + r * (a - 0.00025).sin(),
            );
            d.push_str(&format!(" C{cx:.3} {cy:.3} {cx:.3} {cy:.3} {x:.3} {y:.3}"));
        }
    }
    let svg = format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="400" height="400"><path fill="#1f4ea8" fill-rule="evenodd" d="{d} Z"/></svg>"##
    );
    let scene = curvetess::svg::load(svg.as_bytes()).unwrap();
    assert_eq!(scene.shapes[0].path.segment_count(), n);
    let mut renderer = renderer();
    let ours = our_picture(&mut renderer, &scene, &scene.shapes, 400);
    let theirs = resvg_picture(svg.as_bytes(), 400, 400);
    let c = compare(&ours, &theirs, 400, 400);
    write_report(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("target/svg-report/own"),
        "million-segments",
        400,
        &ours,
        &theirs,
    );
    assert!(c.passes(), "{c:?}");
}

#[test]
fn a_missing_shape_fails_the_metric() {
    // For every icon of one folder with two shapes or more, leaving out the shape that
    // covers the most pixels fails the comparison at 32 px: the thresholds are tight
    // enough to see a shape go.
    let mut renderer = renderer();
    let mut checked = 0;
    for file in corpus()
        .iter()
        .filter(|f| f.to_string_lossy().contains("/places/"))
    {
        let data = std::fs::read(file).unwrap();
        let scene = curvetess::svg::load(&data).unwrap();
        if scene.shapes.len() < 2 || !scene.skipped.is_empty() {
            continue;
        }
        let theirs = resvg_picture(&data, 32, 32);
        let full = compare(
            &our_picture(&mut renderer, &scene, &scene.shapes, 32),
            &theirs,
            32,
            32,
        );
        if !full.passes() {
            continue;
        }
        // The shape whose absence changes the most alpha.
        let alpha = |pixels: &[u8]| -> u64 { pixels.chunks(4).map(|p| p[3] as u64).sum() };
        let whole = alpha(&our_picture(&mut renderer, &scene, &scene.shapes, 32));
        let (worst, _) = (0..scene.shapes.len())
            .map(|i| {
                let mut fewer = scene.shapes.clone();
                fewer.remove(i);
                (
                    i,
                    whole.abs_diff(alpha(&our_picture(&mut renderer, &scene, &fewer, 32))),
                )
            })
            .max_by_key(|&(_, d)| d)
            .unwrap();
        let mut fewer = scene.shapes.clone();
        fewer.remove(worst);
        let c = compare(
            &our_picture(&mut renderer, &scene, &fewer, 32),
            &theirs,
            32,
            32,
        );
        assert!(
            !c.passes(),
            "{}: without shape {worst}: {c:?}",
            file.display()
        );
        checked += 1;
    }
    assert!(
        checked >= 5,
        "only {checked} icons of places/ had two shapes"
    );
}

#[test]
fn the_metric_forgives_a_quarter_pixel_shift_but_not_a_missing_square_or_line() {
    let size = 32;
    let square = |x0: f64, present: bool| -> Vec<u8> {
        let mut img = vec![0u8; size * size * 4];
        if present {
            for y in 8..24 {
                for x in 0..size {
                    // Coverage of the pixel by [x0, x0 + 16).
                    let c = ((x as f64 + 1.0).min(x0 + 16.0) - (x as f64).max(x0)).clamp(0.0, 1.0);
                    let v = (c * 255.0).round() as u8;
                    img[(y * size + x) * 4 + 3] = v;
                }
            }
        }
        img
    };
    // 4× multisampling places an edge to a quarter of a pixel.
    let shifted = compare(&square(8.0, true), &square(8.25, true), size, size);
    assert!(shifted.passes(), "{shifted:?}");
    assert_eq!(shifted.wrong, 0);
    let missing = compare(&square(8.0, false), &square(8.0, true), size, size);
    assert!(!missing.passes(), "{missing:?}");
    assert_eq!(missing.largest_region, 16 * 16, "{missing:?}");
    // A one-pixel line that one picture lacks.
    let line = |present: bool| -> Vec<u8> {
        let mut img = vec![0u8; size * size * 4];
        if present {
            for x in 4..28 {
                img[(16 * size + x) * 4 + 3] = 255;
            }
        }
        img
    };
    let missing = compare(&line(false), &line(true), size, size);
    assert!(!missing.passes(), "{missing:?}");
    assert_eq!(missing.largest_region, 24, "{missing:?}");
}
