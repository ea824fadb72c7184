//! `curvetess bench --workload svg --dir DIR` and `--workload glyphs --font FILE`: vector
//! content through the fill path, against resvg and lyon in the same run.
//!
//! - `svg`: every SVG file under DIR, each fitted into its cell of one square SVG
//!   document (`--size`, default 4096 pixels) as a nested `<svg>`, drawn as one frame.
//! - `glyphs`: every glyph with an outline of the font, at `--size` pixels per em
//!   (default 64), in a grid of cells of 1.5 em.
//! - `strokes`: a page of 1,500 random stroked paths ([`stroke_page`]), `--size` pixels
//!   square (default 2048).
//!
//! Rows (medians of `runs`; one thread where it says so):
//! - `parse`: reading the content into shapes (usvg for SVG, ttf-parser for glyphs), one
//!   thread;
//! - `tessellate`: what drawing needs before it draws (`FillGeometry::prepare`): the fill
//!   plan, the GPU's adaptive tessellation of every segment in device pixels within the
//!   tolerance, the strokes' expansion into triangles on the GPU, the vertices left in
//!   device buffers, the draws planned and uploaded;
//! - `render`: one whole frame, `Renderer::render_shapes`, tessellation included,
//!   pixels read back;
//! - `lyon`: lyon's `FillTessellator` (and `StrokeTessellator` for strokes) producing
//!   indexed triangles of the same paths in device pixels at the same tolerance, one
//!   thread;
//! - `resvg`: resvg rendering the same content into a picture of the same size, one
//!   thread (the trees parsed beforehand).

use crate::font::Font;
use crate::gpu::{ContextOptions, GpuContext, Tessellator};
use crate::path::{Fill, FillRule, LineCap, LineJoin, Path, Segment, Shape, Transform};
use crate::render::fill_geometry::FillGeometry;
use crate::render::{FillOptions, Renderer};
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeWorkload {
    /// Every SVG file under a folder, tiled into one picture.
    Svg(std::path::PathBuf),
    /// Every glyph of a font.
    Glyphs(std::path::PathBuf),
    /// A page of [`STROKE_PAGE_PATHS`] random stroked paths ([`stroke_page`]).
    Strokes,
}

/// Paths on the `strokes` workload's page.
pub const STROKE_PAGE_PATHS: usize = 1500;

/// An SVG page `side` pixels square of `paths` random (seeded) open and closed paths of 3
/// to 12 lines and cubics, stroked 1 to 10 pixels wide with every join and cap, a quarter
/// of them translucent and a tenth dashed: the strokes workload, plotting's kind of
/// content, where the fill path's work is in the strokes.
///
/// ```
/// let page = curvetess::bench::shapes::stroke_page(20, 256);
/// let scene = curvetess::svg::load(page.as_bytes()).unwrap();
/// assert_eq!(scene.shapes.len(), 20);
/// assert!(scene.shapes.iter().all(|s| s.stroke.is_some() && s.fill.is_none()));
/// ```
pub fn stroke_page(paths: usize, side: u32) -> String {
    let mut rng = super::workloads::Rng(0x5EED_0F57_0CE5);
    let mut doc = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{side}" height="{side}" viewBox="0 0 2048 2048">"#
    );
    let joins = ["miter", "round", "bevel"];
    let caps = ["butt", "round", "square"];
    let widths = [1.0, 2.0, 3.0, 6.0, 10.0];
    let pick = |rng: &mut super::workloads::Rng, n: usize| (rng.next_u64() % n as u64) as usize;
    for _ in 0..paths {
        let (mut x, mut y) = (rng.range(50.0, 2000.0), rng.range(50.0, 2000.0));
        let mut d = format!("M{x:.1} {y:.1}");
        for _ in 0..3 + pick(&mut rng, 10) {
            if rng.unit() < 0.5 {
                x += rng.range(-60.0, 60.0);
                y += rng.range(-60.0, 60.0);
                d += &format!(" L{x:.1} {y:.1}");
            } else {
                let c1 = (x + rng.range(-50.0, 50.0), y + rng.range(-50.0, 50.0));
                x += rng.range(-60.0, 60.0);
                y += rng.range(-60.0, 60.0);
                let c2 = (x + rng.range(-50.0, 50.0), y + rng.range(-50.0, 50.0));
                d += &format!(
                    " C{:.1} {:.1} {:.1} {:.1} {x:.1} {y:.1}",
                    c1.0, c1.1, c2.0, c2.1
                );
            }
        }
        if rng.unit() < 0.2 {
            d += " Z";
        }
        let width = widths[pick(&mut rng, widths.len())];
        let colour = rng.next_u64() & 0xff_ffff;
        let opacity = if rng.unit() < 0.25 { 0.6 } else { 1.0 };
        let dash = if rng.unit() < 0.1 {
            r#" stroke-dasharray="12 6""#
        } else {
            ""
        };
        doc += &format!(
            r##"<path d="{d}" fill="none" stroke="#{colour:06x}" stroke-width="{width}" stroke-opacity="{opacity}" stroke-linejoin="{}" stroke-linecap="{}"{dash}/>"##,
            joins[pick(&mut rng, 3)],
            caps[pick(&mut rng, 3)],
        );
    }
    doc += "</svg>";
    doc
}

fn load_stroke_page(side: u32, runs: usize) -> Result<Content, ShapeBenchError> {
    load_document(
        &stroke_page(STROKE_PAGE_PATHS, side),
        "the stroke page",
        side,
        runs,
    )
}

/// `doc`, a square SVG document `side` pixels wide, parsed `runs` times (timed) into
/// shapes and once into resvg's tree.
fn load_document(
    doc: &str,
    what: &str,
    side: u32,
    runs: usize,
) -> Result<Content, ShapeBenchError> {
    let (parse, scene) = timed(runs, || crate::svg::load(doc.as_bytes()));
    let scene = scene.map_err(|e| ShapeBenchError::Input(format!("{what}: {e}")))?;
    let tree = usvg::Tree::from_str(doc, &usvg::Options::default(), &usvg::Resolvers::default())
        .map_err(|e| ShapeBenchError::Input(e.to_string()))?;
    Ok(Content {
        shapes: scene.shapes,
        width: side,
        height: side,
        trees: vec![(tree, Transform::IDENTITY)],
        parse,
    })
}

/// How to run it.
#[derive(Clone, Debug)]
pub struct ShapeBenchOptions {
    /// The content.
    pub workload: ShapeWorkload,
    /// `svg`: the picture's side in pixels (default 4096); `glyphs`: pixels per em (64);
    /// `strokes`: the page's side (2048).
    pub size: Option<u32>,
    /// Runs per row (medians are reported).
    pub runs: usize,
    /// The tolerance in pixels (default [`FillOptions`]'s, 0.1, lyon's default too).
    pub tolerance_px: f64,
    /// The Vulkan device (a name substring or an index), or the best one.
    pub device: Option<String>,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
pub struct ShapeBenchRow {
    /// `parse`, `tessellate`, `render`, `lyon`, `resvg`.
    pub backend: String,
    /// Median seconds.
    pub median_s: f64,
    /// Fastest and slowest run.
    pub min_s: f64,
    /// Slowest run.
    pub max_s: f64,
    /// Runs.
    pub runs: usize,
    /// What it made: vertices (tessellate, render, lyon) or pixels (resvg).
    pub output: u64,
    /// The median over the lyon row's (tessellate, lyon) or the resvg row's (render,
    /// resvg).
    pub ratio: Option<f64>,
}

/// Why a shape benchmark did not run.
#[derive(Debug, Error)]
pub enum ShapeBenchError {
    /// The content could not be read, or is not what the workload takes.
    #[error("{0}")]
    Input(String),
    /// The device failed.
    #[error("{0}")]
    Device(String),
}

/// The content, in shapes on one picture.
struct Content {
    shapes: Vec<Shape>,
    width: u32,
    height: u32,
    /// resvg's trees and where each goes (SVG), or one document of the glyphs.
    trees: Vec<(usvg::Tree, Transform)>,
    parse: Vec<f64>,
}

fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn timed<T>(runs: usize, mut f: impl FnMut() -> T) -> (Vec<f64>, T) {
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    (times, last.expect("at least one run"))
}

fn svg_files(dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, ShapeBenchError> {
    let mut files = Vec::new();
    let mut dirs = vec![dir.to_path_buf()];
    while let Some(d) = dirs.pop() {
        let entries = std::fs::read_dir(&d)
            .map_err(|e| ShapeBenchError::Input(format!("{}: {e}", d.display())))?;
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
            {
                files.push(path);
            }
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(ShapeBenchError::Input(format!(
            "{}: no .svg files",
            dir.display()
        )));
    }
    Ok(files)
}

/// One SVG document of `side` × `side` pixels holding every file of `files` in a cell of
/// its own, as a nested `<svg>` with the file's viewBox (overflow visible: the icons stay
/// in their boxes, and neither renderer needs a clip), each file's ids prefixed so that
/// references stay within it.
fn tile_svgs(files: &[std::path::PathBuf], side: u32) -> Result<String, ShapeBenchError> {
    let per_row = (files.len() as f64).sqrt().ceil() as u32;
    let cell = side / per_row;
    let mut body = String::new();
    // Prefixed namespaces the files declare (inkscape:, sodipodi:), declared once outside.
    let mut namespaces = std::collections::BTreeMap::new();
    namespaces.insert(
        "xlink".to_string(),
        "http://www.w3.org/1999/xlink".to_string(),
    );
    for (i, file) in files.iter().enumerate() {
        let bad =
            |e: &dyn std::fmt::Display| ShapeBenchError::Input(format!("{}: {e}", file.display()));
        let text = std::fs::read_to_string(file).map_err(|e| bad(&e))?;
        let parsed = usvg::roxmltree::Document::parse(&text).map_err(|e| bad(&e))?;
        let root = parsed.root_element();
        for ns in root.namespaces() {
            if let Some(name) = ns.name() {
                namespaces
                    .entry(name.to_string())
                    .or_insert_with(|| ns.uri().to_string());
            }
        }
        let number = |name: &str| {
            root.attribute(name).map(|v| {
                v.trim_end_matches("px")
                    .trim()
                    .parse::<f64>()
                    .unwrap_or(16.0)
            })
        };
        let view_box = root
            .attribute("viewBox")
            .map(str::to_string)
            .unwrap_or_else(|| {
                format!(
                    "0 0 {} {}",
                    number("width").unwrap_or(16.0),
                    number("height").unwrap_or(16.0)
                )
            });
        let inner = match (root.first_child(), root.last_child()) {
            (Some(first), Some(last)) => &text[first.range().start..last.range().end],
            _ => "",
        };
        let prefix = format!("t{i}-");
        let inner = inner
            .replace("id=\"", &format!("id=\"{prefix}"))
            .replace("url(#", &format!("url(#{prefix}"))
            .replace("href=\"#", &format!("href=\"#{prefix}"));
        let (x, y) = ((i as u32 % per_row) * cell, (i as u32 / per_row) * cell);
        body += &format!(
            r#"<svg x="{x}" y="{y}" width="{cell}" height="{cell}" viewBox="{view_box}" overflow="visible">{inner}</svg>"#
        );
    }
    let mut doc = String::from(r#"<svg xmlns="http://www.w3.org/2000/svg""#);
    for (name, uri) in &namespaces {
        doc += &format!(r#" xmlns:{name}="{uri}""#);
    }
    doc += &format!(r#" width="{side}" height="{side}">{body}</svg>"#);
    Ok(doc)
}

fn load_svgs(dir: &std::path::Path, side: u32, runs: usize) -> Result<Content, ShapeBenchError> {
    let files = svg_files(dir)?;
    load_document(&tile_svgs(&files, side)?, "the tiled document", side, runs)
}

fn load_glyphs(file: &std::path::Path, em: u32, runs: usize) -> Result<Content, ShapeBenchError> {
    let data = crate::font::read_file(file).map_err(|e| ShapeBenchError::Input(e.to_string()))?;
    let font = Font::new(&data, 0)
        .map_err(|e| ShapeBenchError::Input(format!("{}: {e}", file.display())))?;
    let (parse, outlines) = timed(runs, || {
        (0..font.glyph_count())
            .filter_map(|id| font.glyph_outline(id))
            .collect::<Vec<Path>>()
    });
    let cell = em * 3 / 2;
    let per_row = (outlines.len() as f64).sqrt().ceil() as u32;
    let side = per_row * cell;
    let shapes: Vec<Shape> = outlines
        .into_iter()
        .enumerate()
        .map(|(i, path)| {
            let origin = [
                ((i as u32 % per_row) * cell) as f64 + em as f64 * 0.25,
                ((i as u32 / per_row) * cell) as f64 + em as f64 * 1.1,
            ];
            Shape {
                path,
                transform: font.units_to_pixels(em as f64, origin),
                fill: Some(Fill::default()),
                ..Default::default()
            }
        })
        .collect();
    // resvg draws the same outlines from one document of path elements.
    let mut svg =
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="{side}" height="{side}">"#);
    for shape in &shapes {
        let [a, b, c, d, e, f] = shape.transform.0;
        svg.push_str(&format!(
            r#"<path transform="matrix({a} {b} {c} {d} {e} {f})" d="{}"/>"#,
            path_data(&shape.path)
        ));
    }
    svg.push_str("</svg>");
    let tree = usvg::Tree::from_str(&svg, &usvg::Options::default(), &usvg::Resolvers::default())
        .map_err(|e| ShapeBenchError::Input(e.to_string()))?;
    Ok(Content {
        shapes,
        width: side,
        height: side,
        trees: vec![(tree, Transform::IDENTITY)],
        parse,
    })
}

/// SVG path data of `path`.
fn path_data(path: &Path) -> String {
    use std::fmt::Write;
    let mut d = String::new();
    for subpath in &path.subpaths {
        let _ = write!(d, "M{} {}", subpath.start[0], subpath.start[1]);
        for seg in &subpath.segments {
            let _ = match *seg {
                Segment::Line { to } => write!(d, "L{} {}", to[0], to[1]),
                Segment::Quad { ctrl, to } | Segment::Conic { ctrl, to, .. } => {
                    write!(d, "Q{} {} {} {}", ctrl[0], ctrl[1], to[0], to[1])
                }
                Segment::Cubic { ctrl1, ctrl2, to } => write!(
                    d,
                    "C{} {} {} {} {} {}",
                    ctrl1[0], ctrl1[1], ctrl2[0], ctrl2[1], to[0], to[1]
                ),
            };
        }
        if subpath.closed {
            d.push('Z');
        }
    }
    d
}

/// lyon's path of `path` mapped by `t` (conics, which neither input has, as quadratics).
fn lyon_path(path: &Path, t: &Transform) -> lyon_path::Path {
    let p = |q: [f64; 2]| {
        let [x, y] = t.apply(q);
        lyon_path::math::point(x as f32, y as f32)
    };
    let mut b = lyon_path::Path::builder();
    for subpath in &path.subpaths {
        b.begin(p(subpath.start));
        for seg in &subpath.segments {
            match *seg {
                Segment::Line { to } => {
                    b.line_to(p(to));
                }
                Segment::Quad { ctrl, to } | Segment::Conic { ctrl, to, .. } => {
                    b.quadratic_bezier_to(p(ctrl), p(to));
                }
                Segment::Cubic { ctrl1, ctrl2, to } => {
                    b.cubic_bezier_to(p(ctrl1), p(ctrl2), p(to));
                }
            }
        }
        b.end(subpath.closed);
    }
    b.build()
}

/// lyon's triangles of every fill and stroke; the vertex count.
fn lyon_tessellate(shapes: &[Shape], tolerance: f32) -> u64 {
    use lyon_tessellation::{
        BuffersBuilder, FillTessellator, FillVertex, StrokeTessellator, StrokeVertex, VertexBuffers,
    };
    let mut fill = FillTessellator::new();
    let mut stroke = StrokeTessellator::new();
    let mut out: VertexBuffers<[f32; 2], u32> = VertexBuffers::new();
    let mut vertices = 0;
    for shape in shapes {
        let path = lyon_path(&shape.path, &shape.transform);
        if let Some(f) = &shape.fill {
            let options =
                lyon_tessellation::FillOptions::tolerance(tolerance).with_fill_rule(match f.rule {
                    FillRule::NonZero => lyon_tessellation::FillRule::NonZero,
                    FillRule::EvenOdd => lyon_tessellation::FillRule::EvenOdd,
                });
            let _ = fill.tessellate_path(
                &path,
                &options,
                &mut BuffersBuilder::new(&mut out, |v: FillVertex| v.position().to_array()),
            );
        }
        if let Some(s) = &shape.stroke {
            let options = lyon_tessellation::StrokeOptions::tolerance(tolerance)
                .with_line_width((s.width * shape.transform.max_scale()) as f32)
                .with_miter_limit(s.miter_limit.max(1.0) as f32)
                .with_line_join(match s.join {
                    LineJoin::Miter => lyon_tessellation::LineJoin::Miter,
                    LineJoin::Round => lyon_tessellation::LineJoin::Round,
                    LineJoin::Bevel => lyon_tessellation::LineJoin::Bevel,
                })
                .with_line_cap(match s.cap {
                    LineCap::Butt => lyon_tessellation::LineCap::Butt,
                    LineCap::Round => lyon_tessellation::LineCap::Round,
                    LineCap::Square => lyon_tessellation::LineCap::Square,
                });
            let _ = stroke.tessellate_path(
                &path,
                &options,
                &mut BuffersBuilder::new(&mut out, |v: StrokeVertex| v.position().to_array()),
            );
        }
        vertices += out.vertices.len() as u64;
        out.vertices.clear();
        out.indices.clear();
    }
    vertices
}

fn row(backend: &str, mut times: Vec<f64>, output: u64) -> ShapeBenchRow {
    let runs = times.len();
    let min_s = times.iter().copied().fold(f64::INFINITY, f64::min);
    let max_s = times.iter().copied().fold(0.0, f64::max);
    ShapeBenchRow {
        backend: backend.into(),
        median_s: median(&mut times),
        min_s,
        max_s,
        runs,
        output,
        ratio: None,
    }
}

/// Runs the workload; rows in the order of the module's list.
pub fn run_shapes(options: &ShapeBenchOptions) -> Result<Vec<ShapeBenchRow>, ShapeBenchError> {
    let runs = options.runs.max(1);
    let content = match &options.workload {
        ShapeWorkload::Svg(dir) => load_svgs(dir, options.size.unwrap_or(4096), runs)?,
        ShapeWorkload::Glyphs(font) => load_glyphs(font, options.size.unwrap_or(64), runs)?,
        ShapeWorkload::Strokes => load_stroke_page(options.size.unwrap_or(2048), runs)?,
    };
    let device = |e: &dyn std::fmt::Display| ShapeBenchError::Device(e.to_string());
    let ctx = Arc::new(
        GpuContext::new(&ContextOptions {
            device: options.device.clone(),
            ..Default::default()
        })
        .map_err(|e| device(&e))?,
    );
    let mut rows = vec![row(
        "parse",
        content.parse.clone(),
        content.shapes.len() as u64,
    )];

    // tessellate: the frame's geometry in device buffers, as drawing needs it: the plan,
    // the adaptive passes, the strokes' expansion, the draws (the first run compiles the
    // kernels).
    let mut renderer = Renderer::new(ctx.clone()).map_err(|e| device(&e))?;
    let fill_options = FillOptions {
        width: content.width,
        height: content.height,
        tolerance_px: options.tolerance_px,
        ..Default::default()
    };
    let mut tess = Tessellator::new(ctx).map_err(|e| device(&e))?;
    let pipes = renderer.fill_pipelines().map_err(|e| device(&e))?;
    let mut tessellate_once = || -> Result<u64, ShapeBenchError> {
        let geometry = FillGeometry::prepare(&mut tess, pipes, &content.shapes, &fill_options)
            .map_err(|e| device(&e))?;
        Ok(geometry.vertices())
    };
    tessellate_once()?;
    let mut times = Vec::new();
    let mut vertices = 0;
    for _ in 0..runs {
        let t = Instant::now();
        vertices = tessellate_once()?;
        times.push(t.elapsed().as_secs_f64());
    }
    rows.push(row("tessellate", times, vertices));

    // render: one frame (the first run makes the target).
    let mut draw = || {
        renderer
            .render_shapes(&content.shapes, &fill_options)
            .map(|image| image.stats.curve_vertices)
            .map_err(|e| device(&e))
    };
    draw()?;
    let mut times = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        vertices = draw()?;
        times.push(t.elapsed().as_secs_f64());
    }
    rows.push(row("render", times, vertices));

    let (times, lyon_vertices) = timed(runs, || {
        lyon_tessellate(&content.shapes, options.tolerance_px as f32)
    });
    rows.push(row("lyon", times, lyon_vertices));

    let mut pixmap = resvg::tiny_skia::Pixmap::new(content.width, content.height)
        .ok_or_else(|| ShapeBenchError::Input("the picture is too large for resvg".into()))?;
    let (times, ()) = timed(runs, || {
        pixmap.fill(resvg::tiny_skia::Color::TRANSPARENT);
        for (tree, place) in &content.trees {
            let [a, b, c, d, e, f] = place.0.map(|v| v as f32);
            resvg::render(
                tree,
                resvg::tiny_skia::Transform::from_row(a, b, c, d, e, f),
                &mut pixmap.as_mut(),
            );
        }
    });
    rows.push(row(
        "resvg",
        times,
        content.width as u64 * content.height as u64,
    ));

    let median_of = |rows: &[ShapeBenchRow], name: &str| {
        rows.iter().find(|r| r.backend == name).map(|r| r.median_s)
    };
    let (lyon, resvg) = (median_of(&rows, "lyon"), median_of(&rows, "resvg"));
    for r in &mut rows {
        r.ratio = match r.backend.as_str() {
            "tessellate" | "lyon" => lyon.map(|l| r.median_s / l),
            "render" | "resvg" => resvg.map(|v| r.median_s / v),
            _ => None,
        };
    }
    Ok(rows)
}

/// The rows as a table.
pub fn shape_table(rows: &[ShapeBenchRow]) -> String {
    let mut out = format!(
        "{:<11} {:>11} {:>11} {:>11} {:>5} {:>12} {:>8}\n",
        "row", "median ms", "min ms", "max ms", "runs", "output", "ratio"
    );
    for r in rows {
        out += &format!(
            "{:<11} {:>11.2} {:>11.2} {:>11.2} {:>5} {:>12} {:>8}\n",
            r.backend,
            r.median_s * 1e3,
            r.min_s * 1e3,
            r.max_s * 1e3,
            r.runs,
            r.output,
            r.ratio.map_or("-".to_string(), |x| format!("{x:.2}×"))
        );
    }
    out
}
