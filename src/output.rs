//! Output files for a [`Tessellation`], in the format their extension names (or one given),
//! always written atomically (to a temporary file in the same folder, renamed into place
//! when complete), so a failed run leaves no file behind; or written to a stream such as
//! standard output ([`write_stream`]).
//!
//! - `.json`: `{"curves": [{"params": [...], "points": [[x, y(, z)], ...], "d1": [...], "d2": [...]}]}`,
//!   points in each curve's own dimension, `d1`/`d2` only when computed.
//! - `.npy`: one float64 (or, with [`Dtype::F32`], float32) matrix, a row per vertex:
//!   `curve, t, x, y, z` then `d1x, d1y, d1z` and `d2x, d2y, d2z` when computed (`z = 0`
//!   for 2D curves).
//! - `.npz`: arrays `params` (V,), `points` (V, 3), `d1`, `d2` (V, 3) when computed (float64
//!   or float32), `curve_first`, `curve_count`, `curve_dim` (C,) as int64.
//! - `.svg`: the polylines (3D curves projected onto the xy plane), for looking at, each
//!   coordinate in its shortest decimal form.

use crate::tessellate::Tessellation;
use glam::DVec3;
use serde::ser::{Serialize, SerializeSeq, SerializeStruct, Serializer};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The file formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.json`
    Json,
    /// `.npy`
    Npy,
    /// `.npz`
    Npz,
    /// `.svg`
    Svg,
}

impl Format {
    /// The format's extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Json => "json",
            Format::Npy => "npy",
            Format::Npz => "npz",
            Format::Svg => "svg",
        }
    }
}

/// The element type of the `.npy` and `.npz` arrays of reals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dtype {
    /// float32: half the file, holds f32 kernels' output exactly.
    F32,
    /// float64 (the default).
    #[default]
    F64,
}

/// How to write a tessellation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteOptions {
    /// The format.
    pub format: Format,
    /// The element type of `.npy` and `.npz` arrays (other formats ignore it).
    pub dtype: Dtype,
}

/// Why an output could not be written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The extension names no known format.
    #[error("{}: unknown output format (use .json, .npy, .npz or .svg)", path.display())]
    UnknownFormat {
        /// The output path.
        path: PathBuf,
    },
    /// The format needs a feature this build of curvetess lacks.
    #[error("{}: this build of curvetess writes no .{extension} files (enable the `{feature}` feature)", path.display())]
    FormatDisabled {
        /// The output path.
        path: PathBuf,
        /// The format's extension, without the dot.
        extension: &'static str,
        /// The Cargo feature that enables it.
        feature: &'static str,
    },
    /// Writing failed; nothing was left at the destination.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
}

impl Format {
    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<Format, OutputError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("json") => Ok(Format::Json),
            Some("npy") => Ok(Format::Npy),
            Some("npz") => Ok(Format::Npz),
            Some("svg") => Ok(Format::Svg),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// Writes `tess` to `path` in the format its extension names, atomically, in float64.
pub fn write(tess: &Tessellation, path: &Path) -> Result<(), OutputError> {
    let options = WriteOptions {
        format: Format::from_path(path)?,
        dtype: Dtype::F64,
    };
    write_file(tess, path, &options)
}

/// Writes `tess` to `path` as `options` say, atomically.
pub fn write_file(
    tess: &Tessellation,
    path: &Path,
    options: &WriteOptions,
) -> Result<(), OutputError> {
    check_enabled(options.format, path)?;
    write_atomically(path, |w| match options.format {
        #[cfg(feature = "npy")]
        Format::Npz => write_npz_as(tess, w, options.dtype),
        _ => write_sequential(tess, w, options),
    })
}

/// Writes `tess` to a stream that need not seek (standard output, a pipe), as `options`
/// say; `.npz` entries then carry their sizes after their data (zip's streaming mode),
/// which numpy reads alike.
pub fn write_stream(
    tess: &Tessellation,
    w: &mut impl Write,
    options: &WriteOptions,
) -> Result<(), OutputError> {
    let path = Path::new("-");
    check_enabled(options.format, path)?;
    let io_err = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut buffered = BufWriter::new(w);
    write_sequential(tess, &mut buffered, options).map_err(io_err)?;
    buffered.flush().map_err(io_err)
}

/// Refuses the formats this build cannot write.
fn check_enabled(format: Format, path: &Path) -> Result<(), OutputError> {
    #[cfg(not(feature = "npy"))]
    if let Format::Npy | Format::Npz = format {
        return Err(OutputError::FormatDisabled {
            path: path.to_path_buf(),
            extension: format.extension(),
            feature: "npy",
        });
    }
    let _ = (format, path);
    Ok(())
}

/// Every format written front to back, `.npz` in zip's streaming mode (files take the
/// seekable form instead, in [`write_file`]).
fn write_sequential(
    tess: &Tessellation,
    w: &mut impl Write,
    options: &WriteOptions,
) -> io::Result<()> {
    match options.format {
        Format::Json => write_json(tess, w),
        #[cfg(feature = "npy")]
        Format::Npy => write_npy_as(tess, w, options.dtype),
        #[cfg(feature = "npy")]
        Format::Npz => write_npz_into(tess, zip::ZipWriter::new_stream(w), options.dtype),
        #[cfg(not(feature = "npy"))]
        Format::Npy | Format::Npz => unreachable!("refused by check_enabled"),
        Format::Svg => write_svg(tess, w),
    }
}

/// Runs `body` on a temporary file next to `path` and renames it to `path` only if `body`
/// succeeds. On any error the temporary file is removed.
pub fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<&std::fs::File>) -> io::Result<()>,
) -> Result<(), OutputError> {
    let io_err = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        let source = io::Error::new(
            io::ErrorKind::NotFound,
            format!("folder {} does not exist", dir.display()),
        );
        return Err(io_err(source));
    }
    let mut builder = tempfile::Builder::new();
    builder.prefix(".curvetess-");
    // tempfile creates 0600 files; ask for 0666 so the result gets the umask's permissions
    // like any other new file.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let tmp = builder.tempfile_in(dir).map_err(io_err)?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        body(&mut w).map_err(io_err)?;
        w.flush().map_err(io_err)?;
    }
    tmp.as_file().sync_all().map_err(io_err)?;
    tmp.persist(path).map_err(|e| io_err(e.error))?;
    Ok(())
}

struct Points<'a> {
    dim: usize,
    points: &'a [DVec3],
}

impl Serialize for Points<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.points.len()))?;
        for p in self.points {
            let a = p.to_array();
            seq.serialize_element(&a[..self.dim])?;
        }
        seq.end()
    }
}

struct CurveOut<'a> {
    tess: &'a Tessellation,
    index: usize,
}

impl Serialize for CurveOut<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let t = self.tess;
        let r = t.range(self.index);
        let dim = t.dims[self.index] as usize;
        let fields = 2 + usize::from(!t.d1.is_empty()) + usize::from(!t.d2.is_empty());
        let mut st = s.serialize_struct("Curve", fields)?;
        st.serialize_field("params", &t.params[r.clone()])?;
        st.serialize_field(
            "points",
            &Points {
                dim,
                points: &t.points[r.clone()],
            },
        )?;
        if !t.d1.is_empty() {
            st.serialize_field(
                "d1",
                &Points {
                    dim,
                    points: &t.d1[r.clone()],
                },
            )?;
        }
        if !t.d2.is_empty() {
            st.serialize_field(
                "d2",
                &Points {
                    dim,
                    points: &t.d2[r],
                },
            )?;
        }
        st.end()
    }
}

struct FileOut<'a>(&'a Tessellation);

impl Serialize for FileOut<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("Output", 1)?;
        let curves: Vec<CurveOut> = (0..self.0.first.len())
            .map(|index| CurveOut {
                tess: self.0,
                index,
            })
            .collect();
        st.serialize_field("curves", &curves)?;
        st.end()
    }
}

/// The JSON output.
pub fn write_json(tess: &Tessellation, w: &mut impl Write) -> io::Result<()> {
    serde_json::to_writer(&mut *w, &FileOut(tess)).map_err(io::Error::other)?;
    w.write_all(b"\n")
}

/// Columns of the `.npy` matrix.
pub fn npy_columns(tess: &Tessellation) -> usize {
    5 + if tess.d1.is_empty() { 0 } else { 3 } + if tess.d2.is_empty() { 0 } else { 3 }
}

#[cfg(feature = "npy")]
/// The `.npy` output in float64: one row per vertex (see the module docs), written as it
/// goes.
pub fn write_npy(tess: &Tessellation, w: &mut impl Write) -> io::Result<()> {
    write_npy_as(tess, w, Dtype::F64)
}

#[cfg(feature = "npy")]
/// The `.npy` output with elements of `dtype`.
pub fn write_npy_as(tess: &Tessellation, w: &mut impl Write, dtype: Dtype) -> io::Result<()> {
    match dtype {
        Dtype::F64 => write_npy_rows(tess, w, |x| x),
        Dtype::F32 => write_npy_rows(tess, w, |x| x as f32),
    }
}

#[cfg(feature = "npy")]
fn write_npy_rows<T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    tess: &Tessellation,
    w: &mut impl Write,
    element: impl Fn(f64) -> T,
) -> io::Result<()> {
    let cols = npy_columns(tess);
    use npyz::WriterBuilder;
    let mut out = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(&[tess.params.len() as u64, cols as u64])
        .writer(w)
        .begin_nd()?;
    let mut row = [0.0f64; 11];
    for c in 0..tess.first.len() {
        for v in tess.range(c) {
            row[0] = c as f64;
            row[1] = tess.params[v];
            row[2..5].copy_from_slice(&tess.points[v].to_array());
            let mut n = 5;
            for d in [&tess.d1, &tess.d2] {
                if !d.is_empty() {
                    row[n..n + 3].copy_from_slice(&d[v].to_array());
                    n += 3;
                }
            }
            out.extend(row[..n].iter().map(|&x| element(x)))?;
        }
    }
    out.finish()
}

#[cfg(feature = "npy")]
/// Writes one array as a `.npy` entry named `name` of `zip`, as it goes.
fn npz_entry<W: Write + io::Seek, T: npyz::Serialize + npyz::AutoSerialize + Copy>(
    zip: &mut zip::ZipWriter<W>,
    name: &str,
    shape: &[u64],
    data: impl IntoIterator<Item = T>,
) -> io::Result<()> {
    use npyz::WriterBuilder;
    // Entries of 4 GiB and more need zip64 records, which must be asked for up front.
    let bytes = shape.iter().product::<u64>() * std::mem::size_of::<T>() as u64;
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(1))
        .large_file(bytes >= u32::MAX as u64 - 1024);
    zip.start_file(name, options).map_err(io::Error::other)?;
    // npyz writes element by element; the compressor wants blocks.
    let mut buffered = io::BufWriter::with_capacity(1 << 16, &mut *zip);
    let mut w = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buffered)
        .begin_nd()?;
    w.extend(data)?;
    w.finish()?;
    buffered.flush()
}

#[cfg(feature = "npy")]
fn flat(v: &[DVec3]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flat_map(|p| p.to_array())
}

#[cfg(feature = "npy")]
/// The `.npz` output in float64: named arrays (see the module docs), each compressed into
/// the archive as it is written (the zip writer seeks back only to patch each entry's
/// header), so the archive is never held in memory.
pub fn write_npz<W: Write + io::Seek>(tess: &Tessellation, w: &mut W) -> io::Result<()> {
    write_npz_as(tess, w, Dtype::F64)
}

#[cfg(feature = "npy")]
/// [`write_npz`] with reals of `dtype`.
pub fn write_npz_as<W: Write + io::Seek>(
    tess: &Tessellation,
    w: &mut W,
    dtype: Dtype,
) -> io::Result<()> {
    write_npz_into(tess, zip::ZipWriter::new(w), dtype)
}

#[cfg(feature = "npy")]
/// The `.npz` entries into `zip` (seekable or in streaming mode), then its directory.
fn write_npz_into<W: Write + io::Seek>(
    tess: &Tessellation,
    mut zip: zip::ZipWriter<W>,
    dtype: Dtype,
) -> io::Result<()> {
    let v = tess.params.len() as u64;
    let c = tess.first.len() as u64;
    let reals =
        |zip: &mut zip::ZipWriter<W>, name, shape: &[u64], data: &mut dyn Iterator<Item = f64>| {
            match dtype {
                Dtype::F64 => npz_entry(zip, name, shape, data),
                Dtype::F32 => npz_entry(zip, name, shape, data.map(|x| x as f32)),
            }
        };
    reals(
        &mut zip,
        "params.npy",
        &[v],
        &mut tess.params.iter().copied(),
    )?;
    reals(&mut zip, "points.npy", &[v, 3], &mut flat(&tess.points))?;
    if !tess.d1.is_empty() {
        reals(&mut zip, "d1.npy", &[v, 3], &mut flat(&tess.d1))?;
    }
    if !tess.d2.is_empty() {
        reals(&mut zip, "d2.npy", &[v, 3], &mut flat(&tess.d2))?;
    }
    let counts = |x: &[usize]| x.iter().map(|&x| x as i64).collect::<Vec<_>>();
    npz_entry(&mut zip, "curve_first.npy", &[c], counts(&tess.first))?;
    npz_entry(&mut zip, "curve_count.npy", &[c], counts(&tess.count))?;
    npz_entry(
        &mut zip,
        "curve_dim.npy",
        &[c],
        tess.dims.iter().map(|&x| x as i64),
    )?;
    zip.finish().map_err(io::Error::other)?;
    Ok(())
}

const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
];

/// `v` in its shortest decimal form: that of the f32 it is when it is one (f32 kernels'
/// output, widened), else of the f64; with an exponent where that is shorter; never `-0`.
pub fn shortest_decimal(v: f64) -> String {
    // Adding zero turns −0 into +0 and leaves every other value alone.
    let v = v + 0.0;
    let (plain, exponent) = if (v as f32) as f64 == v {
        let f = v as f32;
        (format!("{f}"), format!("{f:e}"))
    } else {
        (format!("{v}"), format!("{v:e}"))
    };
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

/// The SVG output: one polyline per curve, the view fitted to all vertices, y up, every
/// number in its [`shortest_decimal`] form.
pub fn write_svg(tess: &Tessellation, w: &mut impl Write) -> io::Result<()> {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in &tess.points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    if tess.points.is_empty() {
        (lo, hi) = (DVec3::ZERO, DVec3::ONE);
    }
    let size = (hi - lo).truncate().max_element().max(1e-300);
    let margin = 0.05 * size;
    let (x0, y0) = (lo.x - margin, -(hi.y + margin));
    let (width, height) = (hi.x - lo.x + 2.0 * margin, hi.y - lo.y + 2.0 * margin);
    let d = shortest_decimal;
    let stroke = d(size / 300.0);
    let pixels_high = d((960.0 * height / width).round().max(1.0));
    let (x0, y0, width, height) = (d(x0), d(y0), d(width), d(height));
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="{x0} {y0} {width} {height}" width="960" height="{pixels_high}">"#,
    )?;
    writeln!(
        w,
        r#"<rect x="{x0}" y="{y0}" width="{width}" height="{height}" fill="white"/>"#
    )?;
    for c in 0..tess.first.len() {
        write!(
            w,
            r#"<polyline fill="none" stroke="{}" stroke-width="{stroke}" stroke-linejoin="round" points=""#,
            PALETTE[c % PALETTE.len()]
        )?;
        for v in tess.range(c) {
            let p = tess.points[v];
            write!(w, "{},{} ", d(p.x), d(-p.y))?;
        }
        writeln!(w, r#""/>"#)?;
    }
    writeln!(w, "</svg>")
}
