//! The rows of an adaptive case: the GPU's adaptive passes against the uniform kernel
//! writing as many vertices, the reference walk and the peers' flattening.

use super::workloads::workload_curves;
use super::{
    BenchError, BenchOptions, BenchRow, Gpu, MIN_MEMSET_RUNS, RowShape, Timing, Workload,
    host_description, measure, vertex_bytes,
};
use crate::packing::interface::Mapping;
use crate::real::Precision;
use crate::{Curve, parallel};
use indicatif::ProgressBar;

/// Each curve's tolerance: `relative` × its control-box diagonal.
fn size_tolerances(curves: &[Curve], relative: f64) -> Vec<f64> {
    curves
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
            relative * (hi - lo).length().max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// The rows of one case of the `adaptive` workload (see the module docs of [`super`]).
pub(super) fn run_adaptive_case(
    options: &BenchOptions,
    shape: &RowShape,
    gpu: &mut Gpu,
    progress: &ProgressBar,
) -> Result<Vec<BenchRow>, BenchError> {
    let case = shape.case;
    let relative = case.tolerance.expect("adaptive cases have a tolerance");
    let step = |what: &str| {
        progress.set_message(format!(
            "adaptive {} curves at {relative:e}: {what}",
            case.curves
        ));
    };
    let curves = workload_curves(Workload::Adaptive, case.curves, 3, options.seed);
    let tols = size_tolerances(&curves, relative);
    let p = Some(options.precision);
    let single = host_description(1);
    let all = host_description(parallel::threads());
    let mut rows = Vec::new();
    let row = |backend: &str,
               m,
               p,
               t: &Timing,
               vertices: u64,
               bytes_per_vertex: u64,
               device: &str,
               note: Option<&str>| {
        shape.row(
            backend,
            m,
            p,
            t,
            vertices,
            vertices * bytes_per_vertex,
            device,
            note,
        )
    };
    let stride = vertex_bytes(options.precision);

    step("cpu");
    let (cpu, counts) = measure::bench_cpu_adaptive(&curves, &tols, options.runs, false)?;
    let cpu_vertices: u64 = counts.iter().map(|&c| c as u64).sum();
    progress.inc(1);
    if let Some(tess) = gpu.tess.as_mut() {
        step("gpu-adaptive");
        let timings =
            measure::bench_gpu_adaptive(tess, &curves, &tols, options.runs, options.precision)?;
        let vertices = timings.output.params.len() as u64;
        let call = format!(
            "whole call (packing, passes, read back) {:.2} ms",
            timings.call.median() * 1e3
        );
        let split = if timings.total.0.is_empty() {
            format!("{call} (median)")
        } else {
            format!(
                "counting pass with scan {:.2} ms, emitting pass {:.2} ms, {call} (medians)",
                timings.counting.median() * 1e3,
                timings.emitting.median() * 1e3
            )
        };
        rows.push(row(
            "gpu-adaptive",
            None,
            p,
            &timings.total,
            vertices,
            stride,
            &gpu.device,
            Some(split.as_str()),
        ));
        drop(timings);
        step("gpu (uniform, same vertices)");
        let samples = (vertices as f64 / curves.len() as f64).round().max(2.0) as u32;
        let g = measure::bench_gpu(
            tess,
            &curves,
            samples,
            options.runs,
            options.precision,
            Some(Mapping::PerCurve),
        )?;
        let uniform = curves.len() as u64 * samples as u64;
        let note = format!(
            "uniform samples, as many vertices as gpu-adaptive; whole call (packing, kernel, \
             read back) {:.2} ms (median)",
            g.wall.median() * 1e3
        );
        let note = Some(note.as_str());
        rows.push(row(
            "gpu",
            Some(Mapping::PerCurve),
            p,
            &g.kernel,
            uniform,
            stride,
            &gpu.device,
            note,
        ));
    }
    progress.inc(2);
    rows.push(row(
        "cpu",
        None,
        Some(Precision::F64),
        &cpu,
        cpu_vertices,
        32,
        &single,
        None,
    ));

    step("cpu-parallel");
    let (par, par_counts) = measure::bench_cpu_adaptive(&curves, &tols, options.runs, true)?;
    if par_counts != counts {
        return Err(BenchError::Mismatch(
            "the cpu-parallel adaptive vertex counts differ from the cpu reference's".into(),
        ));
    }
    rows.push(row(
        "cpu-parallel",
        None,
        Some(Precision::F64),
        &par,
        cpu_vertices,
        32,
        &all,
        None,
    ));
    progress.inc(1);

    if options.peers {
        let note = Some("2D flattening at the same tolerance, its own vertex count");
        step("kurbo");
        let (t, c) = measure::bench_kurbo_flatten(&curves, &tols, options.runs)?;
        let v = c.iter().map(|&c| c as u64).sum();
        rows.push(row(
            "kurbo",
            None,
            Some(Precision::F64),
            &t,
            v,
            16,
            &single,
            note,
        ));
        progress.inc(1);
        step("lyon");
        let (t, c) = measure::bench_lyon_flatten(&curves, &tols, options.runs)?;
        let v = c.iter().map(|&c| c as u64).sum();
        rows.push(row(
            "lyon",
            None,
            Some(Precision::F32),
            &t,
            v,
            8,
            &single,
            note,
        ));
        progress.inc(1);
    }

    step("memset");
    let gpu_vertices = rows
        .iter()
        .find(|r| r.backend == "gpu-adaptive")
        .map_or(cpu_vertices, |r| r.vertices);
    let memset = measure::bench_memset(gpu_vertices * stride, options.runs.max(MIN_MEMSET_RUNS));
    rows.push(row(
        "memset",
        None,
        None,
        &memset,
        gpu_vertices,
        stride,
        &single,
        None,
    ));
    progress.inc(1);
    Ok(rows)
}
