//! What `curvetess bench` shows: an aligned table per case (with each row's time as a
//! multiple of memset's), a matrix across cases, and PNG plots of throughput against the
//! varied quantity.

use super::{BenchRow, Sweep};
use image::ImageEncoder;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A quantity of the rows: its name and its value in a row.
type Quantity = (&'static str, fn(&BenchRow) -> f64);

/// The quantity that tells the cases of a run apart.
fn varied(rows: &[BenchRow]) -> Option<Quantity> {
    let first = rows.first()?;
    let differs = |f: fn(&BenchRow) -> f64| rows.iter().any(|r| f(r) != f(first));
    let candidates: [Quantity; 4] = [
        ("curves", |r| r.curves as f64),
        ("degree", |r| r.degree as f64),
        ("tolerance", |r| r.tolerance.unwrap_or(0.0)),
        ("samples", |r| r.samples as f64),
    ];
    // Adaptive rows' samples follow from the tolerance: look at the tolerance first.
    candidates.into_iter().find(|&(_, f)| differs(f))
}

/// Rows of one case: consecutive rows up to the next memset row.
fn split_cases(rows: &[BenchRow]) -> Vec<&[BenchRow]> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, r) in rows.iter().enumerate() {
        if r.backend == "memset" || i + 1 == rows.len() {
            out.push(&rows[start..=i]);
            start = i + 1;
        }
    }
    out
}

/// Left-aligns the first `left` columns, right-aligns the rest.
fn aligned(header: &[&str], cells: &[Vec<String>], left: usize) -> String {
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for c in cells {
        for (w, v) in widths.iter_mut().zip(c) {
            *w = (*w).max(v.chars().count());
        }
    }
    let mut s = String::new();
    let mut line = |vals: &[&str]| {
        let parts: Vec<String> = vals
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(k, (v, &w))| {
                if k < left {
                    format!("{v:<w$}")
                } else {
                    format!("{v:>w$}")
                }
            })
            .collect();
        let _ = writeln!(s, "{}", parts.join("  ").trim_end());
    };
    line(header);
    for c in cells {
        let vals: Vec<&str> = c.iter().map(String::as_str).collect();
        line(&vals);
    }
    s
}

fn case_table(rows: &[BenchRow]) -> String {
    let mut s = String::new();
    let Some(r) = rows.first() else {
        return s;
    };
    let tol = r
        .tolerance
        .map(|t| format!(", tolerance {t:e} of each curve's size"))
        .unwrap_or_default();
    let points = r
        .control_points
        .map(|n| format!(", {n} control points"))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "{}: {} curves × {} samples, degree {}{points}{tol}",
        r.workload, r.curves, r.samples, r.degree
    );
    let mut devices: Vec<&str> = Vec::new();
    for r in rows {
        if !devices.contains(&r.device.as_str()) {
            devices.push(&r.device);
        }
    }
    for d in devices {
        let backends: Vec<&str> = rows
            .iter()
            .filter(|r| r.device == d)
            .map(|r| r.backend.as_str())
            .collect();
        let _ = writeln!(s, "device ({}): {d}", backends.join(", "));
    }
    let header = [
        "backend",
        "mapping",
        "prec",
        "runs",
        "vertices",
        "median_ms",
        "min_ms",
        "max_ms",
        "Mvertices/s",
        "MB_written",
        "x_memset",
    ];
    let memset = rows
        .iter()
        .find(|r| r.backend == "memset")
        .map(|r| r.median_s);
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.backend.clone(),
                r.mapping.clone().unwrap_or_else(|| "-".into()),
                r.precision.clone().unwrap_or_else(|| "-".into()),
                r.runs.to_string(),
                r.vertices.to_string(),
                format!("{:.3}", r.median_s * 1e3),
                format!("{:.3}", r.min_s * 1e3),
                format!("{:.3}", r.max_s * 1e3),
                format!("{:.1}", r.vertices_per_s * 1e-6),
                format!("{:.1}", r.bytes_written as f64 * 1e-6),
                memset.map_or("-".into(), |m| format!("{:.1}x", r.median_s / m)),
            ]
        })
        .collect();
    s.push_str(&aligned(&header, &cells, 3));
    for r in rows.iter().filter(|r| r.note.is_some()) {
        let _ = writeln!(s, "  {}: {}", r.backend, r.note.as_deref().unwrap_or(""));
    }
    s
}

/// The rows as a table per case; with several cases, then a matrix of median
/// milliseconds (and multiples of memset) with one line per case and one column per
/// backend.
pub fn render_table(rows: &[BenchRow]) -> String {
    let cases = split_cases(rows);
    let mut s = String::new();
    for (k, c) in cases.iter().enumerate() {
        if k > 0 {
            s.push('\n');
        }
        s.push_str(&case_table(c));
    }
    if let (true, Some((name, value))) = (cases.len() > 1, varied(rows)) {
        let mut backends: Vec<&str> = Vec::new();
        for r in rows {
            if !backends.contains(&r.backend.as_str()) {
                backends.push(&r.backend);
            }
        }
        let _ = writeln!(s, "\nmedian ms (x memset) by {name}:");
        let mut header = vec![name];
        header.extend(&backends);
        let cells: Vec<Vec<String>> = cases
            .iter()
            .map(|c| {
                let memset = c.iter().find(|r| r.backend == "memset").map(|r| r.median_s);
                let mut line = vec![format!("{}", value(&c[0]))];
                for b in &backends {
                    line.push(match (c.iter().find(|r| r.backend == *b), memset) {
                        (Some(r), Some(m)) => {
                            format!("{:.2} ({:.1}x)", r.median_s * 1e3, r.median_s / m)
                        }
                        (Some(r), None) => format!("{:.2}", r.median_s * 1e3),
                        (None, _) => "-".into(),
                    });
                }
                line
            })
            .collect();
        s.push_str(&aligned(&header, &cells, 0));
    }
    s
}

/// Why plots could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The rows have one case: nothing to plot against.
    #[error(
        "--plot needs several cases (a sweep, the bezier-degree workload or the adaptive tolerances)"
    )]
    OneCase,
    /// The directory or a file could not be written.
    #[error("writing plots to {path}: {message}")]
    Write {
        /// The directory or file that could not be written.
        path: PathBuf,
        /// The error's message.
        message: String,
    },
}

/// Colours of the lines, in backend order.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn register_font() {
    use std::sync::Once;
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // DejaVu Sans is a valid TrueType font: registration cannot fail.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Writes `DIR/WORKLOAD-QUANTITY.png`: vertices per second (log) against the varied
/// quantity (log), one line per backend (gpu-first left out: one run). Returns the file.
pub fn write_plots(
    rows: &[BenchRow],
    dir: &Path,
    sweep: Option<Sweep>,
) -> Result<Vec<PathBuf>, PlotError> {
    let (name, value) = match (split_cases(rows).len() > 1, varied(rows)) {
        (true, Some(v)) => v,
        _ => return Err(PlotError::OneCase),
    };
    let name = sweep.map_or(name, Sweep::name);
    let write_err = |path: &Path, e: &dyn std::fmt::Display| PlotError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, &e))?;
    let workload = &rows[0].workload;
    let path = dir.join(format!("{workload}-{name}.png"));
    register_font();
    let mut backends: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.backend != "gpu-first") {
        if !backends.contains(&r.backend.as_str()) {
            backends.push(&r.backend);
        }
    }
    let xs = rows.iter().map(value);
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let ys = rows
        .iter()
        .map(|r| r.vertices_per_s)
        .filter(|y| y.is_finite() && *y > 0.0);
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    const SIZE: (u32, u32) = (1000, 640);
    let mut pixels = vec![0u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    let draw = |pixels: &mut [u8]| -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::with_buffer(pixels, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let title = format!(
            "{workload}: throughput against {name} ({})",
            rows[0].device.split(" — ").next().unwrap_or("")
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (x0 / 1.2..x1 * 1.2).log_scale(),
                (y0 / 2.0..y1 * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc(name)
            .y_desc("vertices per second")
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .x_label_formatter(&|x| {
                if x.fract() == 0.0 && x.abs() < 1e7 {
                    format!("{x}")
                } else {
                    format!("{x:e}")
                }
            })
            .label_style(("sans-serif", 14))
            .draw()?;
        for (k, b) in backends.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.backend == *b)
                .map(|r| (value(r), r.vertices_per_s))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(*b)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw(&mut pixels).map_err(|e| write_err(&path, &e))?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&pixels, SIZE.0, SIZE.1, image::ExtendedColorType::Rgb8)
        .map_err(|e| write_err(&path, &e))?;
    crate::output::write_atomically(&path, |w| std::io::Write::write_all(w, &png))
        .map_err(|e| write_err(&path, &e))?;
    Ok(vec![path])
}
