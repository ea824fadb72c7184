//! `curvetess bench` at tiny sizes: the library's rows (every backend present, finite,
//! positive, consistent byte counts) and the CLI's `--json` output and exit codes. Timings
//! themselves are not checked. No Vulkan device makes these tests fail, never skip.

use curvetess::bench::{self, BenchOptions, BenchRow, Workload};
use curvetess::gpu::interface::Mapping;
use curvetess::gpu::shaders::Precision;
use serde_json::Value;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_curvetess");
const BACKENDS: [&str; 5] = ["gpu", "gpu-first", "gpu-wall", "cpu", "memset"];
const CURVES: usize = 200;
const SAMPLES: u32 = 8;

fn options(workload: Workload) -> BenchOptions {
    BenchOptions {
        workload,
        curves: CURVES,
        samples: SAMPLES,
        runs: 2,
        validation: Some(true),
        ..Default::default()
    }
}

fn check_rows(rows: &[BenchRow], workload: Workload, precision: Precision, mapping: Mapping) {
    let backends: Vec<&str> = rows.iter().map(|r| r.backend.as_str()).collect();
    assert_eq!(backends, BACKENDS, "one row per backend, in order");
    let vertices = (CURVES as u64) * SAMPLES as u64;
    let stride = bench::vertex_bytes(precision);
    for r in rows {
        let what = &r.backend;
        assert_eq!(r.workload, workload.name(), "{what}");
        assert_eq!(r.curves, CURVES as u64, "{what}");
        assert_eq!(r.samples, SAMPLES, "{what}");
        assert_eq!(r.degree, 3, "{what}");
        assert!(!r.device.is_empty(), "{what}");
        for (name, v) in [
            ("median_s", r.median_s),
            ("min_s", r.min_s),
            ("max_s", r.max_s),
            ("vertices_per_s", r.vertices_per_s),
        ] {
            assert!(v.is_finite() && v > 0.0, "{what}: {name} = {v}");
        }
        assert!(
            r.min_s <= r.median_s && r.median_s <= r.max_s,
            "{what}: {r:?}"
        );
        let expected_runs = match what.as_str() {
            "gpu-first" => 1,
            "memset" => bench::MIN_MEMSET_RUNS,
            _ => 2,
        };
        assert_eq!(r.runs, expected_runs, "{what}");
        let per_vertex = if what == "cpu" { 32 } else { stride };
        assert_eq!(r.bytes_written, vertices * per_vertex, "{what}");
        let rate = vertices as f64 / r.median_s;
        assert!((r.vertices_per_s - rate).abs() <= 1e-9 * rate, "{what}");
        let gpu = what.starts_with("gpu");
        assert_eq!(
            r.mapping.as_deref(),
            gpu.then(|| bench::mapping_name(mapping)),
            "{what}"
        );
    }
}

#[test]
fn cubic_bezier_rows() {
    let rows = bench::run(&options(Workload::CubicBezier)).expect("bench runs");
    check_rows(
        &rows,
        Workload::CubicBezier,
        Precision::F32,
        Mapping::PerCurve,
    );
    // 200 × 8 vertices × 16 bytes.
    assert_eq!(rows[0].bytes_written, 25_600);
}

#[test]
fn bspline_rows() {
    let rows = bench::run(&options(Workload::BSpline)).expect("bench runs");
    check_rows(&rows, Workload::BSpline, Precision::F32, Mapping::PerCurve);
}

#[test]
fn both_mappings_and_f64() {
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        for workload in [Workload::CubicBezier, Workload::BSpline] {
            let rows = bench::run(&BenchOptions {
                mapping: Some(mapping),
                precision: Precision::F64,
                ..options(workload)
            })
            .expect("bench runs");
            check_rows(&rows, workload, Precision::F64, mapping);
        }
    }
}

#[test]
fn workloads_are_deterministic_and_as_described() {
    let a = bench::workload_curves(Workload::BSpline, 50, 7);
    let b = bench::workload_curves(Workload::BSpline, 50, 7);
    let c = bench::workload_curves(Workload::BSpline, 50, 8);
    let geometry = |cs: &[curvetess::Curve]| -> Vec<(Vec<glam::DVec3>, Vec<f64>)> {
        cs.iter()
            .map(|c| (c.control_points(), c.knots().unwrap_or_default().to_vec()))
            .collect()
    };
    assert_eq!(geometry(&a), geometry(&b));
    assert_ne!(geometry(&a), geometry(&c));
    for curve in &a {
        assert_eq!(curve.degree(), 3);
        assert_eq!(curve.dim(), 3);
        assert_eq!(curve.control_points().len(), bench::BSPLINE_CONTROL_POINTS);
        let k = curve.knots().expect("a B-spline has knots");
        assert_eq!(k.len(), bench::BSPLINE_CONTROL_POINTS + 4);
        assert!(k[..4].iter().all(|&x| x == 0.0) && k[16..].iter().all(|&x| x == 1.0));
        assert!(k[3..17].windows(2).all(|w| w[0] < w[1]), "{k:?}");
    }
    let bez = bench::workload_curves(Workload::CubicBezier, 50, 7);
    for curve in &bez {
        assert_eq!(curve.degree(), 3);
        assert_eq!(curve.dim(), 3);
        let p = curve.control_points();
        assert!(p.iter().all(|q| q.abs().max_element() <= 1.0));
    }
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn cli_json_prints_one_array_of_rows() {
    for workload in ["cubic-bezier", "bspline"] {
        let out = run(&[
            "bench",
            "--workload",
            workload,
            "--curves",
            "200",
            "--samples",
            "8",
            "--runs",
            "2",
            "--json",
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).expect("utf-8");
        let rows: Value = serde_json::from_str(&stdout).expect("stdout is one JSON value");
        let rows = rows.as_array().expect("a JSON array");
        let backends: Vec<&str> = rows
            .iter()
            .map(|r| r["backend"].as_str().expect("backend is a string"))
            .collect();
        assert_eq!(backends, BACKENDS);
        for r in rows {
            assert_eq!(r["workload"], workload);
            assert_eq!(r["curves"], 200);
            assert_eq!(r["samples"], 8);
            assert_eq!(r["degree"], 3);
            assert!(r["device"].as_str().is_some_and(|d| !d.is_empty()));
            assert!(r["runs"].as_u64().is_some_and(|n| n >= 1));
            assert!(r["bytes_written"].as_u64().is_some_and(|b| b > 0));
            for f in ["median_s", "min_s", "max_s", "vertices_per_s"] {
                let v = r[f].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v > 0.0, "{f} = {v}");
            }
            let mapping = &r["mapping"];
            if r["backend"].as_str().is_some_and(|b| b.starts_with("gpu")) {
                assert_eq!(mapping, "per-curve", "lavapipe's default mapping");
            } else {
                assert!(mapping.is_null());
            }
        }
    }
}

#[test]
fn cli_table_has_ratios_to_memset() {
    let out = run(&[
        "bench",
        "--workload",
        "bspline",
        "--curves",
        "50",
        "--samples",
        "4",
        "--runs",
        "2",
        "--mapping",
        "per-sample",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    for b in BACKENDS {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("{b}/memset = ")) && l.ends_with('x')),
            "{stdout}"
        );
    }
    assert!(stdout.contains("per-sample"), "{stdout}");
}

#[test]
fn cli_bad_arguments_exit_2() {
    let base = ["bench", "--workload", "cubic-bezier"];
    for extra in [
        &["--curves", "0", "--samples", "8"][..],
        &["--curves", "10", "--samples", "1"],
        &["--curves", "10", "--samples", "8", "--runs", "0"],
        &["--curves", "10", "--samples", "8", "--mapping", "diagonal"],
        &["--curves", "100000", "--samples", "100000"],
        &["--samples", "8"],
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    let out = run(&[
        "bench",
        "--workload",
        "spiral",
        "--curves",
        "1",
        "--samples",
        "2",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn cli_unknown_device_exits_1() {
    let out = run(&[
        "bench",
        "--workload",
        "cubic-bezier",
        "--curves",
        "10",
        "--samples",
        "8",
        "--device",
        "no such device",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error: "), "{stderr}");
}

#[test]
fn adaptive_rows_compare_with_the_uniform_kernel() {
    let rows = bench::run(&options(Workload::Adaptive)).unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r.backend.as_str()).collect();
    assert_eq!(names, ["gpu-adaptive", "gpu", "memset"]);
    for r in &rows {
        assert_eq!(r.workload, "adaptive");
        assert!(r.median_s.is_finite() && r.median_s > 0.0, "{r:?}");
        assert!(r.min_s <= r.median_s && r.median_s <= r.max_s, "{r:?}");
        // All three rows write the same vertices: the adaptive ones.
        assert_eq!(r.bytes_written, rows[0].bytes_written);
        assert!(r.samples >= 2);
    }
}
