//! How each backend of a benchmark row is timed. Every function times only the work of
//! producing the vertices into memory that is already allocated and touched (steady
//! state), except where its doc says otherwise, and returns what it produced so that the
//! caller can check it against the f64 reference before any number is reported.

use super::{BenchError, Timing};
use crate::Curve;
use crate::counterparts::Outputs;
use crate::gpu::{GpuError, TessellateOptions, Tessellator};
use crate::packing::batch;
use crate::packing::interface::Mapping;
use crate::parallel::VectorUnit;
use crate::real::Precision;
use crate::real::Real;
use crate::tessellate::{self, Request, Tessellation, uniform_param};
use crate::{CurveKind, parallel};
use std::hint::black_box;
use std::time::Instant;

/// Total time after which a single-threaded row (cpu, peers) stops, once it has
/// `min(3, runs)` runs.
pub const CPU_TIME_BUDGET_S: f64 = 3.0;

/// Seconds of `f`.
pub(crate) fn time<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let start = Instant::now();
    let out = f();
    (start.elapsed().as_secs_f64(), out)
}

/// Runs `f` until `runs` runs or, once it has `min(3, runs)`, the time budget; returns
/// the times and the first run's result.
fn repeat_within_budget<T>(
    runs: usize,
    mut f: impl FnMut() -> Result<T, BenchError>,
) -> Result<(Timing, T), BenchError> {
    let mut times = Vec::with_capacity(runs);
    let mut first = None;
    while times.len() < runs {
        let (s, out) = time(&mut f);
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

/// The f64 reference (one thread, allocating its output each run, as its API does).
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
    repeat_within_budget(runs, || Ok(tessellate::tessellate(curves, &request)?))
}

/// The cpu-parallel backend: packing once (as the GPU's `prepare` does), then `runs`
/// evaluations into the same output arrays after one untimed warm-up run, on `unit`.
pub fn bench_cpu_parallel(
    curves: &[Curve],
    samples: u32,
    runs: usize,
    precision: Precision,
    unit: VectorUnit,
) -> Result<(Timing, Tessellation), BenchError> {
    if !unit.is_available() {
        return Err(BenchError::Input(format!("this CPU has no {unit}")));
    }
    fn run<R: Real>(
        curves: &[Curve],
        samples: u32,
        runs: usize,
        unit: VectorUnit,
    ) -> Result<(Timing, Tessellation), BenchError> {
        let counts = vec![samples; curves.len()];
        let packed = batch::pack::<R>(curves, &counts).map_err(crate::gpu::Error::Pack)?;
        let mut out = Outputs::zeroed(packed.total_vertices as usize, 0);
        parallel::run_batch_into_with(&packed, 0, &mut out, unit);
        let times = (0..runs)
            .map(|_| {
                let (s, ()) = time(|| parallel::run_batch_into_with(&packed, 0, &mut out, unit));
                black_box(&out);
                s
            })
            .collect();
        let (first, count) = packed.curve_vertices();
        Ok((
            Timing(times),
            out.to_tessellation(&packed.dims, &first, &count),
        ))
    }
    match precision {
        Precision::F32 => run::<f32>(curves, samples, runs, unit),
        Precision::F64 => run::<f64>(curves, samples, runs, unit),
    }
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
    let (s, res) = time(|| -> Result<_, crate::gpu::Error> {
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

/// The store-floor twins of the kernels ([`Tessellator::prepare_store_floor`]) on the
/// gpu row's batch and mapping: the kernel time of `runs` runs after a first.
pub fn bench_gpu_store_floor(
    tess: &mut Tessellator,
    curves: &[Curve],
    samples: u32,
    runs: usize,
    precision: Precision,
    mapping: Mapping,
) -> Result<Timing, BenchError> {
    let options = TessellateOptions {
        precision,
        derivatives: 0,
        mapping: Some(mapping),
        ..Default::default()
    };
    let mut job = tess.prepare_store_floor(curves, &vec![samples; curves.len()], &options)?;
    kernel_run(tess, &mut job)?;
    let mut kernel = Vec::with_capacity(runs);
    for _ in 0..runs {
        kernel.push(kernel_run(tess, &mut job)?.0);
    }
    tess.check_validation()?;
    Ok(Timing(kernel))
}

/// Whether every curve is a polynomial cubic Bézier (what the peers' cubic types hold).
pub fn all_cubic_beziers(curves: &[Curve]) -> bool {
    curves
        .iter()
        .all(|c| c.kind() == CurveKind::Bezier && c.degree() == 3)
}

/// The (x, y) control points of a cubic Bézier (peers work in 2D).
fn xy(curve: &Curve) -> [(f64, f64); 4] {
    let p = curve.control_points();
    std::array::from_fn(|k| (p[k].x, p[k].y))
}

/// The curves' (x, y) as lyon's f32 cubics.
fn lyon_cubics(curves: &[Curve]) -> Vec<lyon_geom::CubicBezierSegment<f32>> {
    curves
        .iter()
        .map(|c| {
            let [from, ctrl1, ctrl2, to] = xy(c).map(|(x, y)| lyon_geom::point(x as f32, y as f32));
            lyon_geom::CubicBezierSegment {
                from,
                ctrl1,
                ctrl2,
                to,
            }
        })
        .collect()
}

/// The peers' uniform samples as the reference's, in (x, y), for checking.
pub type PeerPoints = Vec<[f64; 2]>;

/// kurbo's `CubicBez::eval` (f64, 2D, one thread) at the reference's parameters, into a
/// preallocated array.
pub fn bench_kurbo_eval(
    curves: &[Curve],
    samples: u32,
    runs: usize,
) -> Result<(Timing, PeerPoints), BenchError> {
    use kurbo::{CubicBez, ParamCurve, Point};
    let cubics: Vec<CubicBez> = curves
        .iter()
        .map(|c| {
            let [a, b, c, d] = xy(c).map(Point::from);
            CubicBez::new(a, b, c, d)
        })
        .collect();
    let n = samples as usize;
    let mut out = vec![Point::ZERO; cubics.len() * n];
    let (timing, ()) = repeat_within_budget(runs, || {
        for (c, dst) in cubics.iter().zip(out.chunks_exact_mut(n)) {
            for (i, p) in dst.iter_mut().enumerate() {
                *p = c.eval(uniform_param(0.0, 1.0, i, n));
            }
        }
        black_box(&out);
        Ok(())
    })?;
    Ok((timing, out.iter().map(|p| [p.x, p.y]).collect()))
}

/// lyon_geom's `CubicBezierSegment::<f32>::sample` (2D, one thread) at the reference's
/// parameters, into a preallocated array.
pub fn bench_lyon_eval(
    curves: &[Curve],
    samples: u32,
    runs: usize,
) -> Result<(Timing, PeerPoints), BenchError> {
    use lyon_geom::Point;
    let cubics = lyon_cubics(curves);
    let n = samples as usize;
    let mut out = vec![Point::new(0.0f32, 0.0); cubics.len() * n];
    let (timing, ()) = repeat_within_budget(runs, || {
        for (c, dst) in cubics.iter().zip(out.chunks_exact_mut(n)) {
            for (i, p) in dst.iter_mut().enumerate() {
                *p = c.sample(uniform_param(0.0, 1.0, i, n) as f32);
            }
        }
        black_box(&out);
        Ok(())
    })?;
    Ok((
        timing,
        out.iter().map(|p| [p.x as f64, p.y as f64]).collect(),
    ))
}

/// Whether curvo can hold every curve as one NURBS curve (Bézier, rational, B-spline and
/// NURBS kinds).
pub fn curvo_can_hold(curves: &[Curve]) -> bool {
    curves.iter().all(|c| {
        matches!(
            c.kind(),
            CurveKind::Bezier | CurveKind::RationalBezier | CurveKind::Bspline | CurveKind::Nurbs
        )
    })
}

/// curvo's `NurbsCurve3D::<f64>::point_at` (one thread) at the reference's parameters, into
/// a preallocated array; Béziers become NURBS with clamped knots `0…0 1…1`. Returns the
/// points in 3D.
pub fn bench_curvo_eval(
    curves: &[Curve],
    samples: u32,
    runs: usize,
) -> Result<(Timing, Vec<[f64; 3]>), BenchError> {
    use curvo::prelude::NurbsCurve3D;
    use nalgebra::{Point3, Point4};
    let nurbs: Vec<NurbsCurve3D<f64>> = curves
        .iter()
        .map(|c| {
            let weights = c.weights();
            let controls: Vec<Point4<f64>> = c
                .control_points()
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let w = weights.map_or(1.0, |w| w[i]);
                    Point4::new(p.x * w, p.y * w, p.z * w, w)
                })
                .collect();
            let knots = match c.knots() {
                Some(k) => k.to_vec(),
                None => {
                    let order = c.degree() + 1;
                    [vec![0.0; order], vec![1.0; order]].concat()
                }
            };
            NurbsCurve3D::try_new(c.degree(), controls, knots)
                .map_err(|e| BenchError::Input(format!("curvo refused a curve: {e}")))
        })
        .collect::<Result<_, _>>()?;
    let n = samples as usize;
    let mut out = vec![Point3::origin(); nurbs.len() * n];
    let (timing, ()) = repeat_within_budget(runs, || {
        for (c, dst) in nurbs.iter().zip(out.chunks_exact_mut(n)) {
            let (a, b) = c.knots_domain();
            for (i, p) in dst.iter_mut().enumerate() {
                *p = c.point_at(uniform_param(a, b, i, n));
            }
        }
        black_box(&out);
        Ok(())
    })?;
    Ok((timing, out.iter().map(|p| [p.x, p.y, p.z]).collect()))
}

/// Adaptive tessellation on the GPU in the steady state of a renderer re-tessellating every
/// frame: the same curves submitted `runs` times after one untimed run that pays pipeline
/// creation and allocates the buffers the Tessellator then keeps (so the timed runs touch
/// only mapped pages, as the uniform row's resubmitted job does). Times the counting pass
/// with the scan plus the emitting pass from the timestamps; the copy of the vertices to the
/// host is not timed, as the uniform row's kernels write no readback either. Also times each
/// whole call on the host clock (packing, uploads, both submissions, the read back), as a
/// caller waits for it.
pub fn bench_gpu_adaptive(
    tess: &mut Tessellator,
    curves: &[Curve],
    tolerances: &[f64],
    runs: usize,
    precision: Precision,
) -> Result<GpuAdaptiveTimings, BenchError> {
    use crate::packing::adaptive::{AdaptiveOptions, Tolerance};
    let options = AdaptiveOptions {
        precision,
        tolerance: Tolerance::PerCurve(tolerances.to_vec()),
    };
    let (mut total, mut counting, mut emitting) = (Vec::new(), Vec::new(), Vec::new());
    let mut call = Vec::new();
    let mut output = None;
    for run in 0..=runs {
        let (seconds, out) = time(|| tess.tessellate_adaptive(curves, &options));
        let out = out?;
        if run > 0 {
            call.push(seconds);
        }
        if let (Some((count, emit)), true) = (out.kernel_seconds, run > 0) {
            total.push(count + emit);
            counting.push(count);
            emitting.push(emit);
        }
        output = Some(out.tessellation);
    }
    tess.check_validation()?;
    Ok(GpuAdaptiveTimings {
        total: Timing(total),
        counting: Timing(counting),
        emitting: Timing(emitting),
        call: Timing(call),
        output: output.expect("runs ≥ 1"),
    })
}

/// What [`bench_gpu_adaptive`] measured: both submissions together and each alone (empty
/// where the device has no timestamps), and the last run's vertices.
pub struct GpuAdaptiveTimings {
    /// The counting pass with the scan plus the emitting pass.
    pub total: Timing,
    /// The counting pass with the scan.
    pub counting: Timing,
    /// The emitting pass.
    pub emitting: Timing,
    /// Whole calls on the host clock, read back included.
    pub call: Timing,
    /// The vertices of the last run.
    pub output: Tessellation,
}

/// The f64 adaptive reference, one thread (`parallel: false`) or every core; returns the
/// vertex count of every curve.
pub fn bench_cpu_adaptive(
    curves: &[Curve],
    tolerances: &[f64],
    runs: usize,
    parallel: bool,
) -> Result<(Timing, Vec<usize>), BenchError> {
    use rayon::prelude::*;
    let one = |(i, (c, &tol)): (usize, (&Curve, &f64))| {
        crate::adaptive::tessellate_curve(c, i, tol).map(|a| a.params.len())
    };
    let counts = || -> Result<Vec<usize>, BenchError> {
        let it = curves.iter().zip(tolerances);
        let counts: Result<Vec<usize>, _> = if parallel {
            it.collect::<Vec<_>>()
                .into_par_iter()
                .enumerate()
                .map(one)
                .collect()
        } else {
            it.enumerate().map(one).collect()
        };
        counts.map_err(|e| BenchError::Input(e.to_string()))
    };
    if parallel {
        // Warm the pool's threads.
        counts()?;
    }
    repeat_within_budget(runs, counts)
}

/// kurbo's `flatten` of each curve's (x, y) to its tolerance (one thread); returns the
/// vertex count of every curve.
pub fn bench_kurbo_flatten(
    curves: &[Curve],
    tolerances: &[f64],
    runs: usize,
) -> Result<(Timing, Vec<usize>), BenchError> {
    use kurbo::{PathEl, Point};
    let paths: Vec<[PathEl; 2]> = curves
        .iter()
        .map(|c| {
            let [a, b, c, d] = xy(c).map(Point::from);
            [PathEl::MoveTo(a), PathEl::CurveTo(b, c, d)]
        })
        .collect();
    let mut points: Vec<Point> = Vec::new();
    repeat_within_budget(runs, || {
        let mut counts = Vec::with_capacity(paths.len());
        points.clear();
        for (path, &tol) in paths.iter().zip(tolerances) {
            let before = points.len();
            kurbo::flatten(path.iter().copied(), tol, |el| match el {
                PathEl::MoveTo(p) | PathEl::LineTo(p) => points.push(p),
                _ => {}
            });
            counts.push(points.len() - before);
        }
        black_box(&points);
        Ok(counts)
    })
}

/// lyon_geom's `for_each_flattened` of each curve's (x, y) in f32 to its tolerance (one
/// thread); returns the vertex count of every curve.
pub fn bench_lyon_flatten(
    curves: &[Curve],
    tolerances: &[f64],
    runs: usize,
) -> Result<(Timing, Vec<usize>), BenchError> {
    use lyon_geom::Point;
    let cubics = lyon_cubics(curves);
    let mut points: Vec<Point<f32>> = Vec::new();
    repeat_within_budget(runs, || {
        let mut counts = Vec::with_capacity(cubics.len());
        points.clear();
        for (c, &tol) in cubics.iter().zip(tolerances) {
            let before = points.len();
            points.push(c.from);
            c.for_each_flattened(tol as f32, &mut |line| points.push(line.to));
            counts.push(points.len() - before);
        }
        black_box(&points);
        Ok(counts)
    })
}
