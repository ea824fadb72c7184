//! `curvetess bench`: every backend on the same curves in one process and run, against
//! `memset` of the same number of output bytes (the physical limit of producing them).
//!
//! A run is one or more *cases* (curve count, samples, degree, tolerance): one case, or
//! the workload's own series (`bezier-degree`: degrees 7, 15, 31; `adaptive`: tolerances
//! 1e-2, 1e-3, 1e-4 of each curve's size), or a sweep ([`Sweep`]) of one quantity. Each
//! case gives one row per backend ([`measure`] says how each is timed):
//!
//! Uniform workloads (see [`workloads`]):
//! - `gpu`: steady-state kernel time from the job's timestamp queries of one job submitted
//!   again and again (its output pages mapped already): median of `runs`;
//! - `gpu-first`: the same job's first submission (pays the fresh buffer's page faults);
//! - `gpu-wall`: a full round trip, `prepare` (packing, upload, fresh output buffers) +
//!   submit + wait + `read_back`: median of `runs`;
//! - `cpu`: the f64 reference, one thread, allocating its output (its API);
//! - `cpu-parallel`: the [`crate::parallel`] backend on every core, in the kernel precision,
//!   packed once, into preallocated outputs;
//! - `kurbo`, `lyon`: `CubicBez::eval` (f64) and `CubicBezierSegment::<f32>::sample`, one
//!   thread, into preallocated arrays, on the (x, y) of the curves (both are 2D) — only
//!   where every curve is a cubic Bézier;
//! - `curvo`: `NurbsCurve3D::<f64>::point_at`, one thread, where every curve is a
//!   (rational) Bézier, B-spline or NURBS;
//! - `memset`: `fill` of the bytes the gpu row writes into a preallocated, touched buffer.
//!
//! The `adaptive` workload (2D cubic Béziers, tolerance relative to each curve's control
//! box diagonal): `gpu-adaptive` (counting pass + scan + emitting pass, timestamps),
//! `gpu` (the uniform kernel writing as many vertices: the adaptive count per curve on
//! average as every curve's sample count), `cpu` and `cpu-parallel` (the f64 adaptive
//! reference walk on one and on every core), `kurbo` and `lyon` (their flattening at the
//! same tolerance, one thread), `memset` of the adaptive output.
//!
//! Single-threaded rows run `runs` times or stop after [`measure::CPU_TIME_BUDGET_S`]
//! (with at least `min(3, runs)` runs); the `runs` field says how many. Before a case's
//! rows are returned, every backend's vertices are checked against the f64 reference (the
//! peers' in the coordinates they have), so a broken path cannot produce a fast number.

mod adaptive;
pub mod measure;
pub mod report;
pub mod shapes;
mod uniform;
pub mod workloads;

pub use measure::CPU_TIME_BUDGET_S;
pub use report::{render_table, write_plots};
pub use workloads::{
    BSPLINE_CONTROL_POINTS, DEFAULT_SEED, Workload, workload_curves, workload_curves_with_points,
};

use crate::gpu::{ContextOptions, GpuContext, GpuError, Tessellator};
use crate::packing::interface::Mapping;
use crate::real::Precision;
use crate::tessellate::{self, DEFAULT_MAX_OUTPUT_BYTES, TessellateError, Tessellation};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::str::FromStr;
use std::sync::Arc;
use thiserror::Error;

/// Fewest runs of the memset row.
pub const MIN_MEMSET_RUNS: usize = 10;
/// Tolerances of the `adaptive` workload unless one is given (relative to each curve's
/// control-box diagonal).
pub const ADAPTIVE_TOLERANCES: [f64; 3] = [1e-2, 1e-3, 1e-4];
/// Curve counts of `--sweep curves`.
pub const SWEEP_CURVES: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];
/// Sample counts of `--sweep samples`.
pub const SWEEP_SAMPLES: [u32; 6] = [8, 32, 64, 128, 512, 1024];
/// Degrees of `--sweep degree` (those within the workload's range).
pub const SWEEP_DEGREES: [u32; 10] = [1, 2, 3, 5, 7, 10, 15, 20, 25, 31];

/// The quantity a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sweep {
    /// [`SWEEP_CURVES`], at the given samples.
    Curves,
    /// [`SWEEP_SAMPLES`], at the given curve count.
    Samples,
    /// [`SWEEP_DEGREES`] within the workload's degrees (`bezier-degree`, `rational`,
    /// `bspline`, `nurbs`).
    Degree,
}

impl Sweep {
    /// The name used on the command line and in plot file names.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Curves => "curves",
            Sweep::Samples => "samples",
            Sweep::Degree => "degree",
        }
    }
}

impl FromStr for Sweep {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "curves" => Ok(Sweep::Curves),
            "samples" => Ok(Sweep::Samples),
            "degree" => Ok(Sweep::Degree),
            _ => Err(format!(
                "unknown sweep `{s}` (expected curves, samples or degree)"
            )),
        }
    }
}

/// The name of a mapping in the rows.
pub fn mapping_name(m: Mapping) -> &'static str {
    match m {
        Mapping::PerCurve => "per-curve",
        Mapping::PerSample => "per-sample",
    }
}

fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

/// Bytes per GPU output vertex (`vec4` of the precision).
pub fn vertex_bytes(p: Precision) -> u64 {
    match p {
        Precision::F32 => 16,
        Precision::F64 => 32,
    }
}

/// What [`run`] measures.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// The curves.
    pub workload: Workload,
    /// Number of curves (of every case but those of a curve sweep).
    pub curves: usize,
    /// Samples per curve (≥ 2; not used by `adaptive`).
    pub samples: u32,
    /// The one degree to run (`bezier-degree`, `rational`, `bspline`, `nurbs`); default:
    /// the workload's ([`Workload::default_degree`]; `bezier-degree`: 7, 15 and 31).
    pub degree: Option<u32>,
    /// The one relative tolerance to run (`adaptive`); default [`ADAPTIVE_TOLERANCES`].
    pub tolerance: Option<f64>,
    /// Control points of each curve of `bspline` and `nurbs` (more than the degree);
    /// default [`BSPLINE_CONTROL_POINTS`].
    pub points: Option<usize>,
    /// Vary one quantity instead.
    pub sweep: Option<Sweep>,
    /// Steady-state runs of the gpu rows (≥ 1; 10 by default, use at least 10 for numbers
    /// to report); the other rows derive theirs from it.
    pub runs: usize,
    /// Vulkan device (name substring or index); default: CURVETESS_DEVICE, else the best.
    pub device: Option<String>,
    /// Kernel precision of the gpu and cpu-parallel rows (the cpu reference is f64).
    pub precision: Precision,
    /// Work-to-invocation mapping; default: the tessellator's for the device.
    pub mapping: Option<Mapping>,
    /// Enable the validation layer (default: CURVETESS_VALIDATION = 1).
    pub validation: Option<bool>,
    /// Seed of the random curves.
    pub seed: u64,
    /// Also time the peer libraries (kurbo, lyon, curvo) where they do the same job.
    pub peers: bool,
    /// Vector unit of the cpu-parallel row (default: the host's widest).
    pub vector_unit: Option<crate::parallel::VectorUnit>,
    /// Draw a progress bar on stderr (when it is a terminal).
    pub progress: bool,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            workload: Workload::CubicBezier,
            curves: 100_000,
            samples: 64,
            degree: None,
            tolerance: None,
            points: None,
            sweep: None,
            runs: 10,
            device: None,
            precision: Precision::F32,
            mapping: None,
            validation: None,
            seed: DEFAULT_SEED,
            peers: true,
            vector_unit: None,
            progress: false,
        }
    }
}

/// One measured configuration of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    /// Number of curves.
    pub curves: usize,
    /// Samples per curve (uniform workloads).
    pub samples: u32,
    /// Degree of the curves.
    pub degree: u32,
    /// Relative tolerance (adaptive).
    pub tolerance: Option<f64>,
}

/// One measured row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchRow {
    /// The workload's name.
    pub workload: String,
    /// `gpu`, `gpu-first`, `gpu-wall`, `gpu-adaptive`, `cpu`, `cpu-parallel`, `kurbo`,
    /// `lyon`, `curvo` or `memset`.
    pub backend: String,
    /// `per-curve` or `per-sample` for the uniform gpu rows, else null.
    pub mapping: Option<String>,
    /// Arithmetic precision (`f32`, `f64`), null for memset.
    pub precision: Option<String>,
    /// Number of curves.
    pub curves: u64,
    /// Samples per curve (adaptive: the row's vertices per curve, rounded).
    pub samples: u32,
    /// Degree of the curves (mixed: the highest).
    pub degree: u32,
    /// Control points of each curve (`bspline`, `nurbs`), else null.
    pub control_points: Option<usize>,
    /// Relative tolerance of the adaptive rows, else null.
    pub tolerance: Option<f64>,
    /// Vertices one run produces.
    pub vertices: u64,
    /// Measured runs the statistics are over.
    pub runs: usize,
    /// Median seconds of a run.
    pub median_s: f64,
    /// Fastest run.
    pub min_s: f64,
    /// Slowest run.
    pub max_s: f64,
    /// Vertices per second of the median run.
    pub vertices_per_s: f64,
    /// Bytes one run writes.
    pub bytes_written: u64,
    /// What ran it: the Vulkan device for the gpu rows, the host CPU (and threads)
    /// otherwise.
    pub device: String,
    /// What differs from the other rows (2D only, …), else null.
    pub note: Option<String>,
}

/// Why a benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// Bad options.
    #[error("{0}")]
    Input(String),
    /// The GPU side failed (no device, packing, Vulkan).
    #[error(transparent)]
    Gpu(#[from] crate::gpu::Error),
    /// The CPU reference refused the request.
    #[error(transparent)]
    Tessellate(#[from] TessellateError),
    /// A backend's vertices disagree with the reference.
    #[error("{0}")]
    Mismatch(String),
}

impl From<GpuError> for BenchError {
    fn from(e: GpuError) -> Self {
        BenchError::Gpu(e.into())
    }
}

impl BenchError {
    /// Whether the options (not the machine) are at fault: exit code 2.
    pub fn is_invalid_input(&self) -> bool {
        matches!(
            self,
            BenchError::Input(_)
                | BenchError::Tessellate(_)
                | BenchError::Gpu(crate::gpu::Error::Pack(_) | crate::gpu::Error::Adaptive(_))
        )
    }
}

/// Times of the runs of one row.
#[derive(Clone, Debug, PartialEq)]
pub struct Timing(pub Vec<f64>);

impl Timing {
    /// Median (mean of the middle two for an even count).
    pub fn median(&self) -> f64 {
        let mut v = self.0.clone();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => v[n / 2],
            _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }

    /// Fastest run.
    pub fn min(&self) -> f64 {
        self.0.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Slowest run.
    pub fn max(&self) -> f64 {
        self.0.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The cases of a run, checked before anything is generated or allocated.
pub fn cases(options: &BenchOptions) -> Result<Vec<Case>, BenchError> {
    let w = options.workload;
    let input = |s: String| Err(BenchError::Input(s));
    if options.runs == 0 {
        return input("--runs 0: at least 1 run is needed".into());
    }
    if let Some(d) = options.degree
        && !w.degrees().contains(&d)
    {
        let r = w.degrees();
        return input(format!(
            "--degree {d}: the {} workload has degrees {} to {}",
            w.name(),
            r.start(),
            r.end()
        ));
    }
    if let Some(tol) = options.tolerance {
        if w != Workload::Adaptive {
            return input("--tolerance-rel: only the adaptive workload has a tolerance".into());
        }
        if !(tol > 0.0 && tol < 1.0) {
            return input(format!(
                "--tolerance-rel {tol}: expected a fraction of the curve size in (0, 1)"
            ));
        }
    }
    let degree = options.degree.unwrap_or(w.default_degree());
    if let Some(points) = options.points {
        if !w.has_points() {
            return input(format!(
                "--points {points}: only the bspline and nurbs workloads have a control-point count"
            ));
        }
        if points <= degree as usize {
            return input(format!(
                "--points {points}: a curve of degree {degree} needs at least {} control points",
                degree + 1
            ));
        }
    }
    let tolerance =
        (w == Workload::Adaptive).then(|| options.tolerance.unwrap_or(ADAPTIVE_TOLERANCES[1]));
    let base = Case {
        curves: options.curves,
        samples: options.samples,
        degree,
        tolerance,
    };
    let cases: Vec<Case> = match options.sweep {
        None => match w {
            Workload::BezierDegree if options.degree.is_none() => workloads::BEZIER_DEGREES
                .iter()
                .map(|&degree| Case { degree, ..base })
                .collect(),
            Workload::Adaptive if options.tolerance.is_none() => ADAPTIVE_TOLERANCES
                .iter()
                .map(|&t| Case {
                    tolerance: Some(t),
                    ..base
                })
                .collect(),
            _ => vec![base],
        },
        Some(Sweep::Curves) => SWEEP_CURVES
            .iter()
            .map(|&curves| Case { curves, ..base })
            .collect(),
        Some(Sweep::Samples) => {
            if w == Workload::Adaptive {
                return input(
                    "--sweep samples: the adaptive workload's samples follow from the tolerance"
                        .into(),
                );
            }
            SWEEP_SAMPLES
                .iter()
                .map(|&samples| Case { samples, ..base })
                .collect()
        }
        Some(Sweep::Degree) => {
            let range = w.degrees();
            if range.start() == range.end() {
                return input(format!(
                    "--sweep degree: the {} workload has one degree (use bezier-degree, rational, bspline or nurbs)",
                    w.name()
                ));
            }
            // Only degrees the curves' control points allow.
            let most_points = options.points.unwrap_or(BSPLINE_CONTROL_POINTS);
            SWEEP_DEGREES
                .iter()
                .filter(|&&d| range.contains(&d) && (!w.has_points() || (d as usize) < most_points))
                .map(|&degree| Case { degree, ..base })
                .collect()
        }
    };
    for c in &cases {
        check_case(w, c)?;
    }
    Ok(cases)
}

fn check_case(w: Workload, c: &Case) -> Result<(), BenchError> {
    let input = |s: String| Err(BenchError::Input(s));
    if c.curves == 0 {
        return input("--curves 0: at least 1 curve is needed".into());
    }
    if c.curves as u64 > u32::MAX as u64 {
        return input(format!(
            "--curves {}: more curves than the GPU's 32-bit indices allow ({})",
            c.curves,
            u32::MAX
        ));
    }
    if w == Workload::Adaptive {
        return Ok(());
    }
    if c.samples < 2 {
        return input(format!(
            "--samples {}: at least 2 samples are needed",
            c.samples
        ));
    }
    let vertices = (c.curves as u64).checked_mul(c.samples as u64);
    let Some(vertices) = vertices.filter(|&v| v <= u32::MAX as u64) else {
        return input(format!(
            "{} curves × {} samples: more vertices than the GPU's 32-bit indices allow ({})",
            c.curves,
            c.samples,
            u32::MAX
        ));
    };
    let cpu_bytes = vertices * tessellate::bytes_per_vertex(0);
    if cpu_bytes > DEFAULT_MAX_OUTPUT_BYTES {
        return input(format!(
            "{} curves × {} samples: the cpu reference would hold {cpu_bytes} bytes, more than {DEFAULT_MAX_OUTPUT_BYTES}",
            c.curves, c.samples
        ));
    }
    Ok(())
}

/// The host CPU, for the device field of the CPU rows.
pub fn host_description(threads: usize) -> String {
    describe_host(threads, None)
}

/// [`host_description`] with the vector unit the row's code ran on.
pub fn host_description_on(threads: usize, vector_unit: crate::parallel::VectorUnit) -> String {
    describe_host(threads, Some(vector_unit))
}

fn describe_host(threads: usize, vector_unit: Option<crate::parallel::VectorUnit>) -> String {
    let noun = if threads == 1 { "thread" } else { "threads" };
    let unit = vector_unit.map(|u| format!(", {u}")).unwrap_or_default();
    format!("{} ({threads} {noun}{unit})", host_model())
}

/// The CPU's model name (`/proc/cpuinfo`), else the architecture.
fn host_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Largest coordinate difference between two tessellations of the same curves (NaN when
/// any coordinate is NaN).
pub fn max_position_error(a: &Tessellation, b: &Tessellation) -> f64 {
    let mut err = 0.0f64;
    for i in 0..a.first.len() {
        for (p, q) in a.points[a.range(i)].iter().zip(&b.points[b.range(i)]) {
            let d = (*p - *q).abs();
            if d.is_nan() {
                return f64::NAN;
            }
            err = err.max(d.max_element());
        }
    }
    err
}

/// Largest difference of the first `D` coordinates between a peer's points (curve after
/// curve, the same samples) and the reference (NaN when any is NaN).
fn max_peer_error<const D: usize>(points: &[[f64; D]], reference: &Tessellation) -> f64 {
    let mut err = 0.0f64;
    for (p, q) in points.iter().zip(&reference.points) {
        let q = q.to_array();
        for k in 0..D {
            let d = (p[k] - q[k]).abs();
            if d.is_nan() {
                return f64::NAN;
            }
            err = err.max(d);
        }
    }
    err
}

/// Tolerance of a backend's check against the reference: the workloads' coordinates are
/// in [-1, 1], weights in [0.1, 10] and knot spans at least 1/40 of the domain, so
/// rounding errors stay far below (degree 31 in f32 included).
fn tolerance(p: Precision) -> f64 {
    match p {
        Precision::F32 => 1e-3,
        Precision::F64 => 1e-9,
    }
}

fn check(backend: &str, error: f64, tol: f64) -> Result<(), BenchError> {
    // NaN fails too.
    if error.is_nan() || error > tol {
        return Err(BenchError::Mismatch(format!(
            "the {backend} vertices differ from the cpu reference by up to {error:e} (tolerance {tol:e})"
        )));
    }
    Ok(())
}

/// What the rows of one case share.
struct RowShape<'a> {
    workload: Workload,
    case: &'a Case,
    /// Control points of the B-spline workloads' curves.
    points: Option<usize>,
}

impl RowShape<'_> {
    /// A row of `backend` with the statistics of `t`.
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        backend: &str,
        mapping: Option<Mapping>,
        precision: Option<Precision>,
        t: &Timing,
        vertices: u64,
        bytes: u64,
        device: &str,
        note: Option<&str>,
    ) -> BenchRow {
        let median = t.median();
        let samples = match self.case.tolerance {
            Some(_) => (vertices as f64 / self.case.curves as f64).round() as u32,
            None => self.case.samples,
        };
        BenchRow {
            workload: self.workload.name().into(),
            backend: backend.into(),
            mapping: mapping.map(|m| mapping_name(m).into()),
            precision: precision.map(|p| precision_name(p).into()),
            curves: self.case.curves as u64,
            samples,
            degree: self.case.degree,
            control_points: self.points,
            tolerance: self.case.tolerance,
            vertices,
            runs: t.0.len(),
            median_s: median,
            min_s: t.min(),
            max_s: t.max(),
            vertices_per_s: vertices as f64 / median,
            bytes_written: bytes,
            device: device.into(),
            note: note.map(Into::into),
        }
    }
}

/// The GPU of a run, or why there is none.
struct Gpu {
    tess: Option<Tessellator>,
    device: String,
}

/// Rows (backends) a case of `workload` produces, for the progress bar.
fn backends_per_case(workload: Workload, peers: bool) -> u64 {
    match workload {
        Workload::Adaptive => 5 + 2 * peers as u64,
        _ => 7 + 2 * peers as u64,
    }
}

/// Runs every case of the options (see the module docs) and returns their rows, case
/// after case. Without a Vulkan device the gpu rows are left out and a note says so on
/// stderr.
pub fn run(options: &BenchOptions) -> Result<Vec<BenchRow>, BenchError> {
    let cases = cases(options)?;
    let ctx = GpuContext::new(&ContextOptions {
        device: options.device.clone(),
        validation: options.validation,
        ..Default::default()
    });
    let mut gpu = match ctx {
        Ok(ctx) => Gpu {
            device: format!("{} — {}", ctx.info().name, ctx.info().driver),
            tess: Some(Tessellator::new(Arc::new(ctx))?),
        },
        // A device that was asked for by name must exist.
        Err(e) if options.device.is_some() => return Err(e.into()),
        Err(e) => {
            eprintln!("note: {e}; the gpu rows are left out");
            Gpu {
                tess: None,
                device: String::new(),
            }
        }
    };
    let progress = if options.progress {
        let bar = ProgressBar::new(
            cases.len() as u64 * backends_per_case(options.workload, options.peers),
        );
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} rows, {elapsed} {msg}")
                .expect("a valid template"),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut rows = Vec::new();
    for case in &cases {
        let shape = RowShape {
            workload: options.workload,
            case,
            points: options
                .workload
                .has_points()
                .then(|| options.points.unwrap_or(BSPLINE_CONTROL_POINTS)),
        };
        let case_rows = match options.workload {
            Workload::Adaptive => {
                adaptive::run_adaptive_case(options, &shape, &mut gpu, &progress)?
            }
            _ => uniform::run_uniform_case(options, &shape, &mut gpu, &progress)?,
        };
        rows.extend(case_rows);
    }
    progress.finish_and_clear();
    Ok(rows)
}
