//! Every glyph of DejaVu Sans and DejaVu Serif (Debian's `fonts-dejavu-core`: TrueType,
//! quadratic outlines) and of Cantarell Regular (`fonts-cantarell`: OpenType with CFF,
//! cubic outlines), installed by `./dev.sh` and `.ci/run`, filled by `render_shapes` on
//! the GPU (lavapipe in CI) and by resvg, at two sizes, and compared glyph by glyph with
//! `pictures::compare`.
//!
//! The glyphs are set in a grid, a tile of many per picture; resvg gets the same
//! outlines as SVG path data in font units under the same transforms, so the only
//! difference left is the rasterisation. Every glyph with an outline must pass: the
//! committed list of exceptions (`tests/data/glyphs_known.txt`) names each one that does
//! not, with the reason; the test fails for any other.

mod pictures;

use curvetess::font::Font;
use curvetess::path::{Fill, Path as ShapePath, Segment, Shape, Transform};
use curvetess::render::FillOptions;
use pictures::{Compared, Comparison, compare, renderer, resvg_picture, write_report};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

const FONTS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/dejavu/DejaVuSerif.ttf",
    "/usr/share/fonts/opentype/cantarell/Cantarell-Regular.otf",
];
/// Em sizes in pixels.
const SIZES: [u32; 2] = [16, 40];
/// Tiles are this many pixels wide and tall.
const TILE: u32 = 1024;

/// SVG path data of `path` (its own units).
fn path_data(path: &ShapePath) -> String {
    let mut d = String::new();
    for subpath in &path.subpaths {
        let [x, y] = subpath.start;
        write!(d, "M{x} {y}").unwrap();
        for seg in &subpath.segments {
            match *seg {
                Segment::Line { to } => write!(d, "L{} {}", to[0], to[1]),
                Segment::Quad { ctrl, to } => {
                    write!(d, "Q{} {} {} {}", ctrl[0], ctrl[1], to[0], to[1])
                }
                Segment::Cubic { ctrl1, ctrl2, to } => write!(
                    d,
                    "C{} {} {} {} {} {}",
                    ctrl1[0], ctrl1[1], ctrl2[0], ctrl2[1], to[0], to[1]
                ),
                Segment::Conic { .. } => unreachable!("fonts have no conics"),
            }
            .unwrap();
        }
        if subpath.closed {
            d.push('Z');
        }
    }
    d
}

/// One glyph placed in a tile.
struct Placed {
    glyph: u16,
    cell: (u32, u32),
    shape: Shape,
}

/// The known exceptions: `FONT-FILE-NAME GLYPH-ID SIZE reason`.
fn known() -> BTreeSet<(String, u16, u32)> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/glyphs_known.txt"),
    )
    .expect("tests/data/glyphs_known.txt");
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let mut words = l.split_whitespace();
            let font = words.next().unwrap_or_default().to_string();
            let glyph = words
                .next()
                .and_then(|w| w.parse().ok())
                .unwrap_or(u16::MAX);
            let size = words.next().and_then(|w| w.parse().ok()).unwrap_or(0);
            (font, glyph, size)
        })
        .collect()
}

#[test]
fn every_glyph_of_dejavu_and_cantarell_matches_resvg() {
    let known = known();
    let mut renderer = renderer();
    let mut failures: Vec<String> = Vec::new();
    let mut worst: Vec<Compared> = Vec::new();
    let mut checked = 0;
    for file in FONTS {
        let data = std::fs::read(file).unwrap_or_else(|e| {
            panic!(
                "{file}: {e}: install Debian's fonts-dejavu-core and fonts-cantarell \
                 (./dev.sh test does)"
            )
        });
        let font = Font::new(&data, 0).unwrap();
        // The CFF font's outlines are cubic, the TrueType fonts' quadratic: both readers
        // are exercised.
        let has = |cubic: bool| {
            (0..font.glyph_count()).any(|id| {
                font.glyph_outline(id).is_some_and(|p| {
                    p.subpaths.iter().flat_map(|s| &s.segments).any(|g| {
                        matches!(
                            (g, cubic),
                            (Segment::Cubic { .. }, true) | (Segment::Quad { .. }, false)
                        )
                    })
                })
            })
        };
        assert!(
            has(file.ends_with(".otf")),
            "{file}: outlines of the wrong kind"
        );
        let font_name = Path::new(file)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        for size in SIZES {
            // Cells of 1.5 em, the baseline at 1.1 em: DejaVu's glyphs stay inside
            // (the few that reach out draw the same in both pictures).
            let cell = size * 3 / 2;
            let per_row = TILE / cell;
            let per_tile = per_row * per_row;
            let glyphs: Vec<(u16, ShapePath)> = (0..font.glyph_count())
                .filter_map(|id| font.glyph_outline(id).map(|p| (id, p)))
                .collect();
            for tile in glyphs.chunks(per_tile as usize) {
                let placed: Vec<Placed> = tile
                    .iter()
                    .enumerate()
                    .map(|(i, (glyph, path))| {
                        let cell_xy = (i as u32 % per_row, i as u32 / per_row);
                        let origin = [
                            (cell_xy.0 * cell) as f64 + size as f64 * 0.25,
                            (cell_xy.1 * cell) as f64 + size as f64 * 1.1,
                        ];
                        Placed {
                            glyph: *glyph,
                            cell: cell_xy,
                            shape: Shape {
                                path: path.clone(),
                                transform: font.units_to_pixels(size as f64, origin),
                                fill: Some(Fill::default()),
                                ..Default::default()
                            },
                        }
                    })
                    .collect();
                let mut svg = format!(
                    r#"<svg xmlns="http://www.w3.org/2000/svg" width="{TILE}" height="{TILE}">"#
                );
                for p in &placed {
                    let [a, b, c, d, e, f] = p.shape.transform.0;
                    write!(
                        svg,
                        r#"<path transform="matrix({a} {b} {c} {d} {e} {f})" d="{}"/>"#,
                        path_data(&p.shape.path)
                    )
                    .unwrap();
                }
                svg.push_str("</svg>");
                let shapes: Vec<Shape> = placed.iter().map(|p| p.shape.clone()).collect();
                let ours = renderer
                    .render_shapes(
                        &shapes,
                        &FillOptions {
                            width: TILE,
                            height: TILE,
                            view: Transform::IDENTITY,
                            ..Default::default()
                        },
                    )
                    .expect("render_shapes")
                    .pixels;
                let theirs = resvg_picture(svg.as_bytes(), TILE, TILE);
                for p in &placed {
                    let crop = |img: &[u8]| -> Vec<u8> {
                        let mut out = Vec::with_capacity((cell * cell * 4) as usize);
                        for y in p.cell.1 * cell..(p.cell.1 + 1) * cell {
                            let row = ((y * TILE + p.cell.0 * cell) * 4) as usize;
                            out.extend_from_slice(&img[row..row + (cell * 4) as usize]);
                        }
                        out
                    };
                    let (mine, reference) = (crop(&ours), crop(&theirs));
                    let c: Comparison = compare(&mine, &reference, cell as usize, cell as usize);
                    checked += 1;
                    let name = format!("{font_name} glyph {} at {size} px", p.glyph);
                    if !c.passes() && !known.contains(&(font_name.clone(), p.glyph, size)) {
                        failures.push(format!("{name}: {c:?}"));
                    }
                    worst.push(Compared {
                        name,
                        size: cell,
                        comparison: c,
                        ours: mine,
                        theirs: reference,
                    });
                    worst.sort_by_key(|w| std::cmp::Reverse(w.comparison.badness()));
                    worst.truncate(8);
                }
            }
        }
    }
    renderer
        .check_validation()
        .unwrap_or_else(|e| panic!("validation layer: {e}"));
    let report = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/glyph-report");
    let _ = std::fs::remove_dir_all(&report);
    for w in &worst {
        println!("worst: {}: {:?}", w.name, w.comparison);
        write_report(
            &report,
            &w.name.replace(' ', "-"),
            w.size,
            &w.ours,
            &w.theirs,
        );
    }
    println!("{checked} glyph pictures compared, {} fail", failures.len());
    assert!(checked > 10_000, "only {checked} glyph pictures");
    assert!(
        failures.is_empty(),
        "{} glyphs differ from resvg and are not listed in tests/data/glyphs_known.txt:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
