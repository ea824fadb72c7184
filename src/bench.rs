//! `curvetess bench`: GPU kernel time against the f64 CPU reference and against `memset`
//! of the same number of output bytes (the physical limit of producing the vertices).
//!
//! Workloads (deterministic, seeded):
//! - `cubic-bezier`: N cubic Béziers in 3D, control-point coordinates uniform in [-1, 1];
//! - `bspline`: N degree-3 B-splines in 3D with 16 control points (coordinates uniform in
//!   [-1, 1]) and clamped non-uniform knots `0 0 0 0 k_1 … k_12 1 1 1 1`, the interior
//!   knots strictly increasing with random gaps (every gap between 1/3 and 3 times the
//!   average, so that no two knots coincide in f32).
//!
//! Rows, all measured in one process ([`run`]):
//! - `gpu`: steady-state kernel time from the job's timestamp queries
//!   ([`Job::kernel_seconds`]) of `submit(.., false)` + `wait` on one job that is
//!   submitted again and again (its output pages mapped already): median of `runs`;
//! - `gpu-first`: the same for the job's first submission (it pays the page faults of the
//!   fresh output buffer); one run. Pipelines are compiled by `prepare`, before it;
//! - `gpu-wall`: wall time of a full round trip, `prepare` (packing, upload, fresh output
//!   buffers) + `submit(.., true)` + `wait` + `read_back`: median of `runs`;
//! - `cpu`: [`tessellate::tessellate`] (the f64 reference, positions only, one thread);
//!   it runs `runs` times, or stops after at least `min(3, runs)` runs once its runs took
//!   [`CPU_TIME_BUDGET_S`] in total (the `runs` field says how many);
//! - `memset`: `fill` of the bytes the gpu row writes (`total_vertices × 16` for f32,
//!   `× 32` for f64) into a preallocated, already touched `Vec<u8>`: median of
//!   `max(runs, 10)`.
//!
//! `bytes_written` is what each row writes: the vertex buffer for the gpu rows and memset,
//! and for the cpu row its [`Tessellation`](crate::tessellate::Tessellation) (an f64
//! parameter and an f64 point per vertex, 32 bytes). Before returning, [`run`] checks the
//! read-back GPU positions against the CPU reference, so a broken kernel cannot produce a
//! fast number.

use crate::Curve;
use crate::gpu::interface::Mapping;
use crate::gpu::real::Real;
use crate::gpu::shaders::Precision;
use crate::gpu::{ContextOptions, GpuContext, GpuError, TessellateOptions, Tessellator};
use crate::tessellate::{self, DEFAULT_MAX_OUTPUT_BYTES, Request, TessellateError, Tessellation};
use serde::Serialize;
use std::fmt::Write as _;
use std::hint::black_box;
use std::str::FromStr;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// Total time after which the cpu row stops (once it has `min(3, runs)` runs).
pub const CPU_TIME_BUDGET_S: f64 = 3.0;
/// Fewest runs of the memset row.
pub const MIN_MEMSET_RUNS: usize = 10;
/// Control points of a `bspline` workload curve.
pub const BSPLINE_CONTROL_POINTS: usize = 16;
/// Seed of the workloads unless told otherwise.
pub const DEFAULT_SEED: u64 = 0x00C0_FFEE_2024;

/// What to tessellate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// Random cubic Béziers in 3D.
    CubicBezier,
    /// Random clamped non-uniform cubic B-splines in 3D with 16 control points.
    BSpline,
    /// The cubic-bezier curves tessellated adaptively to 1e-3 of each curve's size, against
    /// the uniform kernel producing the same number of vertices.
    Adaptive,
}

impl Workload {
    /// The name used on the command line and in the rows.
    pub fn name(self) -> &'static str {
        match self {
            Workload::CubicBezier => "cubic-bezier",
            Workload::BSpline => "bspline",
            Workload::Adaptive => "adaptive",
        }
    }

    /// Degree of every curve of the workload.
    pub fn degree(self) -> u32 {
        3
    }
}

impl FromStr for Workload {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cubic-bezier" => Ok(Workload::CubicBezier),
            "bspline" => Ok(Workload::BSpline),
            "adaptive" => Ok(Workload::Adaptive),
            _ => Err(format!(
                "unknown workload `{s}` (expected cubic-bezier, bspline or adaptive)"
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
    /// Number of curves.
    pub curves: usize,
    /// Samples per curve (≥ 2).
    pub samples: u32,
    /// Steady-state runs of the gpu rows (≥ 1; 10 by default, use at least 10 for numbers
    /// to report); the cpu and memset rows derive theirs from it.
    pub runs: usize,
    /// Vulkan device (name substring or index); default: CURVETESS_DEVICE, else the best.
    pub device: Option<String>,
    /// Kernel precision (the cpu reference is always f64).
    pub precision: Precision,
    /// Work-to-invocation mapping; default: the tessellator's for the device.
    pub mapping: Option<Mapping>,
    /// Enable the validation layer (default: CURVETESS_VALIDATION = 1).
    pub validation: Option<bool>,
    /// Seed of the random curves.
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            workload: Workload::CubicBezier,
            curves: 100_000,
            samples: 64,
            runs: 10,
            device: None,
            precision: Precision::F32,
            mapping: None,
            validation: None,
            seed: DEFAULT_SEED,
        }
    }
}

/// One measured row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchRow {
    /// `cubic-bezier` or `bspline`.
    pub workload: String,
    /// `gpu`, `gpu-wall`, `gpu-first`, `cpu` or `memset`.
    pub backend: String,
    /// `per-curve` or `per-sample` for the gpu rows, else null.
    pub mapping: Option<String>,
    /// Arithmetic precision (`f32`, `f64`), null for memset.
    pub precision: Option<String>,
    /// Number of curves.
    pub curves: u64,
    /// Samples per curve.
    pub samples: u32,
    /// Degree of the curves.
    pub degree: u32,
    /// Measured runs the statistics are over.
    pub runs: usize,
    /// Median seconds of a run.
    pub median_s: f64,
    /// Fastest run.
    pub min_s: f64,
    /// Slowest run.
    pub max_s: f64,
    /// Vertices (curves × samples) per second of the median run.
    pub vertices_per_s: f64,
    /// Bytes one run writes.
    pub bytes_written: u64,
    /// What ran it: the Vulkan device for the gpu rows, the host CPU otherwise.
    pub device: String,
}

/// Why a benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// Bad options.
    #[error("{0}")]
    Input(String),
    /// The GPU side failed (no device, packing, Vulkan).
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The CPU reference refused the request.
    #[error(transparent)]
    Tessellate(#[from] TessellateError),
    /// The GPU's vertices disagree with the reference.
    #[error("{0}")]
    Mismatch(String),
}

impl BenchError {
    /// Whether the options (not the machine) are at fault: exit code 2.
    pub fn is_invalid_input(&self) -> bool {
        matches!(
            self,
            BenchError::Input(_) | BenchError::Tessellate(_) | BenchError::Gpu(GpuError::Pack(_))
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

/// SplitMix64: small, deterministic, good enough for test geometry.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn point3(&mut self) -> Vec<f64> {
        (0..3).map(|_| self.range(-1.0, 1.0)).collect()
    }
}

/// The clamped knot vector of a cubic B-spline with `controls` control points: four 0s,
/// `controls − 4` strictly increasing interior knots with random gaps, four 1s.
fn random_clamped_knots(rng: &mut Rng, controls: usize, degree: usize) -> Vec<f64> {
    let interior = controls - degree - 1;
    // interior + 1 gaps, each in [0.5, 1.5): no gap below a third of the average.
    let gaps: Vec<f64> = (0..=interior).map(|_| rng.range(0.5, 1.5)).collect();
    let total: f64 = gaps.iter().sum();
    let mut knots = vec![0.0; degree + 1];
    let mut acc = 0.0;
    for g in &gaps[..interior] {
        acc += g;
        knots.push(acc / total);
    }
    knots.extend(std::iter::repeat_n(1.0, degree + 1));
    knots
}

/// The `n` curves of a workload, the same for the same seed.
pub fn workload_curves(workload: Workload, n: usize, seed: u64) -> Vec<Curve> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| match workload {
            Workload::CubicBezier | Workload::Adaptive => {
                let points = (0..4).map(|_| rng.point3()).collect();
                Curve::bezier(points).expect("random cubic Béziers are valid")
            }
            Workload::BSpline => {
                let degree = workload.degree() as usize;
                let knots = random_clamped_knots(&mut rng, BSPLINE_CONTROL_POINTS, degree);
                let points = (0..BSPLINE_CONTROL_POINTS).map(|_| rng.point3()).collect();
                Curve::bspline(degree, knots, points).expect("random clamped B-splines are valid")
            }
        })
        .collect()
}

/// Checks the options before anything is generated or allocated.
pub fn check_options(options: &BenchOptions) -> Result<(), BenchError> {
    if options.curves == 0 {
        return Err(BenchError::Input(
            "--curves 0: at least 1 curve is needed".into(),
        ));
    }
    if options.samples < 2 {
        return Err(BenchError::Input(format!(
            "--samples {}: at least 2 samples are needed",
            options.samples
        )));
    }
    if options.runs == 0 {
        return Err(BenchError::Input(
            "--runs 0: at least 1 run is needed".into(),
        ));
    }
    let vertices = options.curves as u64 * options.samples as u64;
    if vertices > u32::MAX as u64 {
        return Err(BenchError::Input(format!(
            "{} curves × {} samples = {vertices} vertices, more than the GPU's 32-bit indices allow ({})",
            options.curves,
            options.samples,
            u32::MAX
        )));
    }
    let cpu_bytes = vertices * tessellate::bytes_per_vertex(0);
    if cpu_bytes > DEFAULT_MAX_OUTPUT_BYTES {
        return Err(BenchError::Input(format!(
            "{} curves × {} samples: the cpu reference would hold {cpu_bytes} bytes, more than {DEFAULT_MAX_OUTPUT_BYTES}",
            options.curves, options.samples
        )));
    }
    Ok(())
}

/// The host CPU, for the device field of the cpu and memset rows.
pub fn host_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{model} (1 thread)")
}

/// Seconds of `f`.
fn time<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let start = Instant::now();
    let out = f();
    (start.elapsed().as_secs_f64(), out)
}

/// Fills a preallocated, touched buffer of `bytes` bytes `runs` times.
pub fn bench_memset(bytes: u64, runs: usize) -> Timing {
    let mut buf = vec![0u8; bytes as usize];
    // Touch every page first, as the gpu row's output pages are mapped already.
    buf.fill(0xA5);
    black_box(&mut buf);
    Timing(
        (0..runs)
            .map(|k| {
                let (s, ()) = time(|| {
                    buf.fill(k as u8);
                    black_box(&mut buf);
                });
                s
            })
            .collect(),
    )
}

/// Runs the f64 reference until `runs` runs or the time budget (with at least
/// `min(3, runs)` runs); returns the timing and the first run's output.
pub fn bench_cpu(
    curves: &[Curve],
    samples: u32,
    runs: usize,
) -> Result<(Timing, Tessellation), BenchError> {
    let request = Request {
        samples: vec![samples; curves.len()],
        derivatives: 0,
        ..Default::default()
    };
    let mut times = Vec::with_capacity(runs);
    let mut first = None;
    while times.len() < runs {
        let (s, out) = time(|| tessellate::tessellate(curves, &request));
        let out = out?;
        times.push(s);
        if first.is_none() {
            first = Some(out);
        } else {
            black_box(out);
        }
        if times.len() >= runs.min(3) && times.iter().sum::<f64>() >= CPU_TIME_BUDGET_S {
            break;
        }
    }
    Ok((Timing(times), first.expect("runs ≥ 1")))
}

/// The GPU measurements.
pub struct GpuTimings {
    /// The job's first submission (kernel time).
    pub first: Timing,
    /// Steady-state kernel times.
    pub kernel: Timing,
    /// Round trips (prepare, submit with readback, wait, read back).
    pub wall: Timing,
    /// The vertices of the last round trip.
    pub output: Tessellation,
    /// The mapping used.
    pub mapping: Mapping,
    /// Whether the kernel times come from timestamps (else from submit + wait on the host).
    pub timestamps: bool,
}

/// One submission without readback; kernel seconds from the timestamps, else the host's
/// submit-to-signal time.
fn kernel_run(tess: &Tessellator, job: &mut crate::gpu::Job) -> Result<(f64, bool), BenchError> {
    let (host, res) = time(|| -> Result<(), GpuError> {
        tess.submit(job, false)?;
        job.wait(u64::MAX)?;
        Ok(())
    });
    res?;
    Ok(match job.kernel_seconds()? {
        Some(s) => (s, true),
        None => (host, false),
    })
}

fn round_trip<R: Real>(
    tess: &mut Tessellator,
    curves: &[Curve],
    samples: &[u32],
    options: &TessellateOptions,
    keep: bool,
) -> Result<(f64, Option<Tessellation>), BenchError> {
    let (s, res) = time(|| -> Result<_, GpuError> {
        let mut job = tess.prepare(curves, samples, options)?;
        tess.submit(&mut job, true)?;
        job.wait(u64::MAX)?;
        let out = job.read_back::<R>()?;
        Ok((job, out))
    });
    let (job, out) = res?;
    black_box(&out);
    drop(out);
    let kept = if keep {
        Some(job.to_tessellation()?)
    } else {
        None
    };
    Ok((s, kept))
}

/// First, steady-state and round-trip GPU timings of `curves` on `tess`.
pub fn bench_gpu(
    tess: &mut Tessellator,
    curves: &[Curve],
    samples: u32,
    runs: usize,
    precision: Precision,
    mapping: Option<Mapping>,
) -> Result<GpuTimings, BenchError> {
    let mapping = mapping.unwrap_or_else(|| tess.default_mapping());
    let options = TessellateOptions {
        precision,
        derivatives: 0,
        mapping: Some(mapping),
        ..Default::default()
    };
    let sample_counts = vec![samples; curves.len()];
    // prepare compiles the pipelines; the first submission then pays only the page faults.
    let mut job = tess.prepare(curves, &sample_counts, &options)?;
    let (first, timestamps) = kernel_run(tess, &mut job)?;
    let mut kernel = Vec::with_capacity(runs);
    for _ in 0..runs {
        kernel.push(kernel_run(tess, &mut job)?.0);
    }
    drop(job);
    let mut wall = Vec::with_capacity(runs);
    let mut output = None;
    for k in 0..runs {
        let keep = k + 1 == runs;
        let (s, out) = match precision {
            Precision::F32 => round_trip::<f32>(tess, curves, &sample_counts, &options, keep)?,
            Precision::F64 => round_trip::<f64>(tess, curves, &sample_counts, &options, keep)?,
        };
        wall.push(s);
        if out.is_some() {
            output = out;
        }
    }
    tess.check_validation()?;
    Ok(GpuTimings {
        first: Timing(vec![first]),
        kernel: Timing(kernel),
        wall: Timing(wall),
        output: output.expect("runs ≥ 1"),
        mapping,
        timestamps,
    })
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

/// Tolerance of the GPU/CPU comparison: coordinates are in [-1, 1], the knot spans at
/// least 1/40 of the domain (see the module docs), so rounding errors stay far below.
fn tolerance(p: Precision) -> f64 {
    match p {
        Precision::F32 => 1e-3,
        Precision::F64 => 1e-9,
    }
}

/// Runs the whole benchmark of the module docs and returns its rows, in the order gpu,
/// gpu-first, gpu-wall, cpu, memset.
pub fn run(options: &BenchOptions) -> Result<Vec<BenchRow>, BenchError> {
    check_options(options)?;
    if options.workload == Workload::Adaptive {
        return run_adaptive(options);
    }
    let ctx = GpuContext::new(&ContextOptions {
        device: options.device.clone(),
        validation: options.validation,
    })?;
    let device = format!("{} — {}", ctx.info().name, ctx.info().driver);
    let mut tess = Tessellator::new(Arc::new(ctx))?;
    let curves = workload_curves(options.workload, options.curves, options.seed);
    let vertices = options.curves as u64 * options.samples as u64;
    let gpu_bytes = vertices * vertex_bytes(options.precision);

    let gpu = bench_gpu(
        &mut tess,
        &curves,
        options.samples,
        options.runs,
        options.precision,
        options.mapping,
    )?;
    drop(tess);
    let (cpu, reference) = bench_cpu(&curves, options.samples, options.runs)?;
    let error = max_position_error(&gpu.output, &reference);
    // NaN fails too.
    if error.is_nan() || error > tolerance(options.precision) {
        return Err(BenchError::Mismatch(format!(
            "the gpu's vertices differ from the cpu reference by up to {error:e} (tolerance {:e})",
            tolerance(options.precision)
        )));
    }
    drop((gpu.output, reference));
    let memset = bench_memset(gpu_bytes, options.runs.max(MIN_MEMSET_RUNS));

    let host = host_description();
    let shape = RowShape {
        workload: options.workload,
        curves: options.curves as u64,
        samples: options.samples,
        degree: options.workload.degree(),
        vertices,
    };
    let row = |backend: &str, mapping, precision, t: &Timing, bytes, device: &str| {
        shape.row(backend, mapping, precision, t, bytes, device)
    };
    let p = Some(options.precision);
    let m = Some(gpu.mapping);
    let cpu_bytes = vertices * tessellate::bytes_per_vertex(0);
    Ok(vec![
        row("gpu", m, p, &gpu.kernel, gpu_bytes, &device),
        row("gpu-first", m, p, &gpu.first, gpu_bytes, &device),
        row("gpu-wall", m, p, &gpu.wall, gpu_bytes, &device),
        row("cpu", None, Some(Precision::F64), &cpu, cpu_bytes, &host),
        row("memset", None, None, &memset, gpu_bytes, &host),
    ])
}

/// What the rows of one workload share.
struct RowShape {
    workload: Workload,
    curves: u64,
    samples: u32,
    degree: u32,
    vertices: u64,
}

impl RowShape {
    /// A row of `backend` with the statistics of `t`.
    fn row(
        &self,
        backend: &str,
        mapping: Option<Mapping>,
        precision: Option<Precision>,
        t: &Timing,
        bytes: u64,
        device: &str,
    ) -> BenchRow {
        let median = t.median();
        BenchRow {
            workload: self.workload.name().into(),
            backend: backend.into(),
            mapping: mapping.map(|m| mapping_name(m).into()),
            precision: precision.map(|p| precision_name(p).into()),
            curves: self.curves,
            samples: self.samples,
            degree: self.degree,
            runs: t.0.len(),
            median_s: median,
            min_s: t.min(),
            max_s: t.max(),
            vertices_per_s: self.vertices as f64 / median,
            bytes_written: bytes,
            device: device.into(),
        }
    }
}

/// Relative tolerance of the adaptive workload: of each curve's control-box diagonal.
pub const ADAPTIVE_RELATIVE_TOLERANCE: f64 = 1e-3;

/// The adaptive workload: GPU kernel time of adaptive tessellation (counting pass with the
/// scan, plus the emitting pass) against the uniform kernel writing as many vertices (the
/// average adaptive count per curve as every curve's sample count), and memset of the
/// adaptive output. `samples` in its rows is that average.
pub fn run_adaptive(options: &BenchOptions) -> Result<Vec<BenchRow>, BenchError> {
    use crate::gpu::adaptive::{AdaptiveOptions, Tolerance, tessellate as adaptive};
    let ctx = GpuContext::new(&ContextOptions {
        device: options.device.clone(),
        validation: options.validation,
    })?;
    let device = format!("{} — {}", ctx.info().name, ctx.info().driver);
    let mut tess = Tessellator::new(Arc::new(ctx))?;
    let curves = workload_curves(Workload::CubicBezier, options.curves, options.seed);
    let tols: Vec<f64> = curves
        .iter()
        .map(|c| {
            let pts = c.control_points();
            let (lo, hi) = pts.iter().fold(
                (
                    glam::DVec3::splat(f64::INFINITY),
                    glam::DVec3::splat(f64::NEG_INFINITY),
                ),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            );
            ADAPTIVE_RELATIVE_TOLERANCE * (hi - lo).length().max(f64::MIN_POSITIVE)
        })
        .collect();
    let adaptive_options = AdaptiveOptions {
        precision: options.precision,
        tolerance: Tolerance::PerCurve(tols),
    };
    let mut adaptive_times = Vec::with_capacity(options.runs);
    let mut vertices = 0u64;
    for run in 0..=options.runs {
        let out = adaptive(&mut tess, &curves, &adaptive_options)?;
        vertices = out.tessellation.params.len() as u64;
        // The first run pays pipeline creation and page faults; steady state after it.
        if let (Some((count, emit)), true) = (out.kernel_seconds, run > 0) {
            adaptive_times.push(count + emit);
        }
    }
    let samples = (vertices as f64 / curves.len() as f64).round().max(2.0) as u32;
    let uniform = bench_gpu(
        &mut tess,
        &curves,
        samples,
        options.runs,
        options.precision,
        Some(Mapping::PerCurve),
    )?;
    let bytes = vertices * vertex_bytes(options.precision);
    let memset = bench_memset(bytes, options.runs.max(MIN_MEMSET_RUNS));
    let host = host_description();
    let shape = RowShape {
        workload: Workload::Adaptive,
        curves: options.curves as u64,
        samples,
        degree: 3,
        vertices,
    };
    let row = |backend: &str, mapping, precision, t: &Timing, device: &str| {
        shape.row(backend, mapping, precision, t, bytes, device)
    };
    let p = Some(options.precision);
    Ok(vec![
        row("gpu-adaptive", None, p, &Timing(adaptive_times), &device),
        row("gpu", Some(Mapping::PerCurve), p, &uniform.kernel, &device),
        row("memset", None, None, &memset, &host),
    ])
}

/// The rows as an aligned table, then one line per row with its ratio to memset.
pub fn render_table(rows: &[BenchRow]) -> String {
    let mut s = String::new();
    if let Some(r) = rows.first() {
        let _ = writeln!(
            s,
            "{}: {} curves × {} samples, degree {}, {} vertices",
            r.workload,
            r.curves,
            r.samples,
            r.degree,
            r.curves * r.samples as u64
        );
    }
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
        "median_ms",
        "min_ms",
        "max_ms",
        "Mvertices/s",
        "MB_written",
    ];
    let cells: Vec<[String; 9]> = rows
        .iter()
        .map(|r| {
            [
                r.backend.clone(),
                r.mapping.clone().unwrap_or_else(|| "-".into()),
                r.precision.clone().unwrap_or_else(|| "-".into()),
                r.runs.to_string(),
                format!("{:.3}", r.median_s * 1e3),
                format!("{:.3}", r.min_s * 1e3),
                format!("{:.3}", r.max_s * 1e3),
                format!("{:.1}", r.vertices_per_s * 1e-6),
                format!("{:.1}", r.bytes_written as f64 * 1e-6),
            ]
        })
        .collect();
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for c in &cells {
        for (w, v) in widths.iter_mut().zip(c) {
            *w = (*w).max(v.chars().count());
        }
    }
    let line = |s: &mut String, vals: &[&str]| {
        let parts: Vec<String> = vals
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(k, (v, &w))| {
                if k < 3 {
                    format!("{v:<w$}")
                } else {
                    format!("{v:>w$}")
                }
            })
            .collect();
        let _ = writeln!(s, "{}", parts.join("  ").trim_end());
    };
    line(&mut s, &header);
    for c in &cells {
        let vals: Vec<&str> = c.iter().map(String::as_str).collect();
        line(&mut s, &vals);
    }
    if let Some(memset) = rows.iter().find(|r| r.backend == "memset") {
        s.push('\n');
        for r in rows {
            let _ = writeln!(
                s,
                "{}/memset = {:.1}x",
                r.backend,
                r.median_s / memset.median_s
            );
        }
    }
    s
}
