//! The rows of a uniform case: every backend writing the same samples of the same curves.

use super::workloads::workload_curves_with_points;
use super::{
    BenchError, BenchOptions, BenchRow, Gpu, MIN_MEMSET_RUNS, RowShape, Timing, check,
    host_description, host_description_on, max_peer_error, max_position_error, measure, tolerance,
    vertex_bytes,
};
use crate::parallel;
use crate::real::Precision;
use crate::tessellate;
use indicatif::ProgressBar;

/// The rows of one uniform case (see the module docs of [`super`]).
pub(super) fn run_uniform_case(
    options: &BenchOptions,
    shape: &RowShape,
    gpu: &mut Gpu,
    progress: &ProgressBar,
) -> Result<Vec<BenchRow>, BenchError> {
    let case = shape.case;
    let step = |what: &str| {
        progress.set_message(format!(
            "{} {} curves × {} samples, degree {}: {what}",
            shape.workload.name(),
            case.curves,
            case.samples,
            case.degree
        ));
    };
    let points = options.points.unwrap_or(super::BSPLINE_CONTROL_POINTS);
    let curves = workload_curves_with_points(
        shape.workload,
        case.curves,
        case.degree,
        points,
        options.seed,
    );
    let vertices = case.curves as u64 * case.samples as u64;
    let gpu_bytes = vertices * vertex_bytes(options.precision);
    let p = Some(options.precision);
    let single = host_description(1);
    let unit = options
        .vector_unit
        .unwrap_or_else(parallel::VectorUnit::of_host);
    let all = host_description_on(parallel::threads(), unit);
    let row = |backend: &str, m, p, t: &Timing, bytes, device: &str, note| {
        shape.row(backend, m, p, t, vertices, bytes, device, note)
    };
    let mut rows = Vec::new();

    step("cpu");
    let (cpu, reference) = measure::bench_cpu(&curves, case.samples, options.runs)?;
    progress.inc(1);
    if let Some(tess) = gpu.tess.as_mut() {
        step("gpu");
        let g = measure::bench_gpu(
            tess,
            &curves,
            case.samples,
            options.runs,
            options.precision,
            options.mapping,
        )?;
        check(
            "gpu",
            max_position_error(&g.output, &reference),
            tolerance(options.precision),
        )?;
        let m = Some(g.mapping);
        let timer = if g.timestamps {
            None
        } else {
            Some("no timestamps: host submit-to-signal time")
        };
        rows.push(row("gpu", m, p, &g.kernel, gpu_bytes, &gpu.device, timer));
        rows.push(row(
            "gpu-first",
            m,
            p,
            &g.first,
            gpu_bytes,
            &gpu.device,
            timer,
        ));
        rows.push(row("gpu-wall", m, p, &g.wall, gpu_bytes, &gpu.device, None));
        step("store-floor");
        let floor = measure::bench_gpu_store_floor(
            tess,
            &curves,
            case.samples,
            options.runs,
            options.precision,
            g.mapping,
        )?;
        let note = Some("the gpu row's dispatches, loops and stores, nothing evaluated");
        rows.push(row(
            "store-floor",
            m,
            p,
            &floor,
            gpu_bytes,
            &gpu.device,
            note,
        ));
    }
    progress.inc(4);
    let cpu_bytes = vertices * tessellate::bytes_per_vertex(0);
    rows.push(row(
        "cpu",
        None,
        Some(Precision::F64),
        &cpu,
        cpu_bytes,
        &single,
        None,
    ));

    step("cpu-parallel");
    let (par, out) =
        measure::bench_cpu_parallel(&curves, case.samples, options.runs, options.precision, unit)?;
    check(
        "cpu-parallel",
        max_position_error(&out, &reference),
        tolerance(options.precision),
    )?;
    drop(out);
    rows.push(row("cpu-parallel", None, p, &par, gpu_bytes, &all, None));
    progress.inc(1);

    if options.peers {
        if measure::all_cubic_beziers(&curves) {
            let note = Some("2D: the curves' (x, y)");
            step("kurbo");
            let (t, pts) = measure::bench_kurbo_eval(&curves, case.samples, options.runs)?;
            check("kurbo", max_peer_error(&pts, &reference), 1e-12)?;
            rows.push(row(
                "kurbo",
                None,
                Some(Precision::F64),
                &t,
                vertices * 16,
                &single,
                note,
            ));
            progress.inc(1);
            step("lyon");
            let (t, pts) = measure::bench_lyon_eval(&curves, case.samples, options.runs)?;
            check("lyon", max_peer_error(&pts, &reference), 1e-5)?;
            rows.push(row(
                "lyon",
                None,
                Some(Precision::F32),
                &t,
                vertices * 8,
                &single,
                note,
            ));
            progress.inc(1);
        } else if measure::curvo_can_hold(&curves) {
            step("curvo");
            let (t, pts) = measure::bench_curvo_eval(&curves, case.samples, options.runs)?;
            check("curvo", max_peer_error(&pts, &reference), 1e-9)?;
            rows.push(row(
                "curvo",
                None,
                Some(Precision::F64),
                &t,
                vertices * 24,
                &single,
                None,
            ));
            progress.inc(2);
        } else {
            progress.inc(2);
        }
    }
    drop(reference);

    step("memset");
    let memset = measure::bench_memset(gpu_bytes, options.runs.max(MIN_MEMSET_RUNS));
    rows.push(row("memset", None, None, &memset, gpu_bytes, &single, None));
    progress.inc(1);
    Ok(rows)
}
