//! Real SVG files against resvg: every icon of Debian's `adwaita-icon-theme` (its
//! scalable set, installed by `./dev.sh` and `.ci/run`) drawn by `render_shapes` on the
//! GPU (lavapipe in CI) and by resvg, at several sizes, and compared.
//!
//! The metric (`compare`): a pixel is *wrong* when some channel of its premultiplied RGBA
//! differs by more than [`CHANNEL_TOLERANCE`] from every pixel of resvg's picture in
//! its 3 × 3 neighbourhood. Anti-aliasing alone never does that: 4× multisampling and
//! resvg's analytic coverage disagree by at most about a quarter of full coverage on
//! an edge pixel, and an edge that moves by under a pixel finds its match next door. A
//! missing, extra or misplaced shape does: its pixels differ fully from all around them.
//! A picture passes when at most [`WRONG_SHARE`] of its pixels are wrong and no
//! 8-connected region of wrong pixels is larger than [`LARGEST_REGION`] pixels.
//! `a_missing_shape_fails_the_metric` shows the thresholds catch one left out.
//!
//! Files that do not pass are listed, with the reason, in `tests/data/svg_known.txt`;
//! the test fails when any other file fails. The pictures of the worst files are written
//! side by side with resvg's to `target/svg-report/` (BENCHMARKS.md shows some).

use curvetess::gpu::{ContextOptions, GpuContext};
use curvetess::path::Shape;
use curvetess::render::{FillOptions, Renderer};
use curvetess::svg::SvgScene;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where Debian puts the icons.
const CORPUS: &str = "/usr/share/icons/Adwaita/scalable";
/// The sizes every icon is drawn at (the symbolic icons are drawn at 16 by design).
const SIZES: [u32; 3] = [16, 32, 64];
/// A channel difference (of 255) that anti-aliasing alone stays within.
const CHANNEL_TOLERANCE: u8 = 96;
/// The share of wrong pixels a picture may have.
const WRONG_SHARE: f64 = 0.01;
/// The largest 8-connected region of wrong pixels a picture may have.
const LARGEST_REGION: usize = 4;

/// How one picture compares with resvg's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Comparison {
    /// Wrong pixels (see the module's doc).
    wrong: usize,
    /// Pixels of the picture.
    pixels: usize,
    /// The largest 8-connected region of wrong pixels.
    largest_region: usize,
    /// Pixels with a channel more than 32 off resvg's at the same place (reported, not
    /// judged: anti-aliasing alone makes many).
    differing: usize,
    /// The largest channel difference at the same place.
    max_difference: u8,
}

impl Comparison {
    fn passes(&self) -> bool {
        (self.wrong as f64) <= WRONG_SHARE * self.pixels as f64
            && self.largest_region <= LARGEST_REGION
    }

    /// How bad it is, for ordering the report.
    fn badness(&self) -> usize {
        (self.largest_region * 1000 + self.wrong) * 1000 + self.differing
    }
}

/// Compares premultiplied RGBA pictures of `width` × `height`.
fn compare(ours: &[u8], theirs: &[u8], width: usize, height: usize) -> Comparison {
    compare_within(ours, theirs, width, height, CHANNEL_TOLERANCE)
}

/// [`compare`] with another channel tolerance.
fn compare_within(
    ours: &[u8],
    theirs: &[u8],
    width: usize,
    height: usize,
    tolerance: u8,
) -> Comparison {
    let at = |img: &[u8], x: usize, y: usize| -> [u8; 4] {
        let i = (y * width + x) * 4;
        [img[i], img[i + 1], img[i + 2], img[i + 3]]
    };
    // Whether pixel (x, y) of `a` has a match in `b`'s 3 × 3 neighbourhood of it.
    let matched = |a: &[u8], b: &[u8], x: usize, y: usize| {
        let mine = at(a, x, y);
        (-1..=1isize).any(|dy| {
            (-1..=1isize).any(|dx| {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                (0..width as isize).contains(&nx) && (0..height as isize).contains(&ny) && {
                    let other = at(b, nx as usize, ny as usize);
                    mine.iter()
                        .zip(other)
                        .all(|(&p, q)| p.abs_diff(q) <= tolerance)
                }
            })
        })
    };
    // Both ways: a pixel ours has that resvg's lacks nearby, or the other way round (a
    // thin line one of them left out).
    let mut wrong = vec![false; width * height];
    for y in 0..height {
        for x in 0..width {
            wrong[y * width + x] = !matched(ours, theirs, x, y) || !matched(theirs, ours, x, y);
        }
    }
    // The largest 8-connected region, by flood fill.
    let mut seen = vec![false; width * height];
    let mut largest = 0;
    for start in 0..width * height {
        if !wrong[start] || seen[start] {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % width) as isize, (i / width) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if (0..width as isize).contains(&nx) && (0..height as isize).contains(&ny) {
                        let j = ny as usize * width + nx as usize;
                        if wrong[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        largest = largest.max(size);
    }
    let same_place = ours.chunks(4).zip(theirs.chunks(4)).map(|(a, b)| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0)
    });
    Comparison {
        wrong: wrong.iter().filter(|&&w| w).count(),
        pixels: width * height,
        largest_region: largest,
        differing: same_place.clone().filter(|&d| d > 32).count(),
        max_difference: same_place.max().unwrap_or(0),
    }
}

/// resvg's picture of `data` at `width` × `height`, fitted as `SvgScene::fit` fits it,
/// premultiplied RGBA.
fn resvg_picture(data: &[u8], width: u32, height: u32) -> Vec<u8> {
    let tree = resvg::usvg::Tree::from_data(data, &Default::default(), &Default::default())
        .expect("resvg parses what curvetess parsed");
    let size = tree.size();
    let scale = (width as f32 / size.width()).min(height as f32 / size.height());
    let transform = resvg::tiny_skia::Transform::from_row(
        scale,
        0.0,
        0.0,
        scale,
        (width as f32 - size.width() * scale) / 2.0,
        (height as f32 - size.height() * scale) / 2.0,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height).expect("a pixmap");
    resvg::render(&tree, transform, &mut pixmap.as_mut());
    pixmap.data().to_vec()
}

/// Our picture of `shapes`, premultiplied RGBA (as the target holds it).
fn our_picture(renderer: &mut Renderer, scene: &SvgScene, shapes: &[Shape], size: u32) -> Vec<u8> {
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

fn renderer() -> Renderer {
    let ctx = GpuContext::new(&ContextOptions {
        device: None,
        validation: Some(true),
        ..Default::default()
    })
    .unwrap_or_else(|e| {
        panic!("these tests need a Vulkan device (lavapipe: mesa-vulkan-drivers): {e}")
    });
    Renderer::new(Arc::new(ctx)).expect("a renderer")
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

/// Writes ours | resvg's side by side, 4× enlarged, unpremultiplied over white.
fn write_report(dir: &Path, name: &str, size: u32, ours: &[u8], theirs: &[u8]) {
    let zoom = 4;
    let (w, h) = (size * 2 * zoom + zoom, size * zoom);
    let mut img = image::RgbImage::new(w, h);
    for (panel, pixels) in [ours, theirs].into_iter().enumerate() {
        for y in 0..size {
            for x in 0..size {
                let i = ((y * size + x) * 4) as usize;
                // Premultiplied over white: c + (1 - a)·255.
                let over = |c: u8| (c as u32 + 255 - pixels[i + 3] as u32).min(255) as u8;
                let rgb = image::Rgb([over(pixels[i]), over(pixels[i + 1]), over(pixels[i + 2])]);
                for dy in 0..zoom {
                    for dx in 0..zoom {
                        let px = panel as u32 * (size * zoom + zoom) + x * zoom + dx;
                        img.put_pixel(px, y * zoom + dy, rgb);
                    }
                }
            }
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    img.save(dir.join(format!("{}-{size}.png", name.replace('/', "_"))))
        .unwrap();
}

/// One icon at one size, both pictures and how they compare.
struct Picture {
    name: String,
    size: u32,
    comparison: Comparison,
    ours: Vec<u8>,
    theirs: Vec<u8>,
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
    let mut results: Vec<Picture> = Vec::new();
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
            results.push(Picture {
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
