//! `curvetess bench` at tiny sizes: the library's rows (every backend present, finite,
//! positive, consistent byte and vertex counts) for every workload, the cases of sweeps,
//! plots, and the CLI's `--json` output and exit codes. Timings themselves are not
//! checked. No Vulkan device makes these tests fail, never skip.

use curvetess::CurveKind;
use curvetess::bench::{self, BenchOptions, BenchRow, Sweep, Workload};
use curvetess::packing::interface::Mapping;
use curvetess::real::Precision;
use serde_json::Value;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_curvetess");
const GPU: [&str; 4] = ["gpu", "gpu-first", "gpu-wall", "store-floor"];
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

/// The backends of a uniform case, in order.
fn uniform_backends(peers: &[&'static str]) -> Vec<&'static str> {
    let mut v = GPU.to_vec();
    v.extend(["cpu", "cpu-parallel"]);
    v.extend(peers);
    v.push("memset");
    v
}

fn check_rows(rows: &[BenchRow], workload: Workload, precision: Precision, mapping: Mapping) {
    let vertices = (CURVES as u64) * SAMPLES as u64;
    let stride = bench::vertex_bytes(precision);
    for r in rows {
        let what = &r.backend;
        assert_eq!(r.workload, workload.name(), "{what}");
        assert_eq!(r.curves, CURVES as u64, "{what}");
        assert_eq!(r.samples, SAMPLES, "{what}");
        assert_eq!(r.vertices, vertices, "{what}");
        assert!(r.tolerance.is_none(), "{what}");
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
        let per_vertex = match what.as_str() {
            "cpu" => 32,
            "kurbo" => 16,
            "lyon" => 8,
            "curvo" => 24,
            _ => stride,
        };
        assert_eq!(r.bytes_written, vertices * per_vertex, "{what}");
        let rate = vertices as f64 / r.median_s;
        assert!((r.vertices_per_s - rate).abs() <= 1e-9 * rate, "{what}");
        // The device's rows, the store floor among them, name their mapping.
        let gpu = what.starts_with("gpu") || what == "store-floor";
        assert_eq!(
            r.mapping.as_deref(),
            gpu.then(|| bench::mapping_name(mapping)),
            "{what}"
        );
        let expected_precision = match what.as_str() {
            "memset" => None,
            "cpu" | "kurbo" | "curvo" => Some("f64"),
            "lyon" => Some("f32"),
            _ => Some(if precision == Precision::F32 {
                "f32"
            } else {
                "f64"
            }),
        };
        assert_eq!(r.precision.as_deref(), expected_precision, "{what}");
        let threads = if what == "cpu-parallel" {
            let unit = curvetess::parallel::VectorUnit::of_host();
            format!("({} threads, {unit})", curvetess::parallel::threads())
        } else if what.starts_with("gpu") || what == "store-floor" {
            String::new()
        } else {
            "(1 thread)".into()
        };
        assert!(r.device.ends_with(&threads), "{what}: {}", r.device);
    }
}

fn backends(rows: &[BenchRow]) -> Vec<&str> {
    rows.iter().map(|r| r.backend.as_str()).collect()
}

#[test]
fn cubic_bezier_rows_with_the_2d_peers() {
    let rows = bench::run(&options(Workload::CubicBezier)).expect("bench runs");
    assert_eq!(backends(&rows), uniform_backends(&["kurbo", "lyon"]));
    check_rows(
        &rows,
        Workload::CubicBezier,
        Precision::F32,
        Mapping::PerCurve,
    );
    for r in rows
        .iter()
        .filter(|r| r.backend == "kurbo" || r.backend == "lyon")
    {
        assert!(r.note.as_deref().is_some_and(|n| n.contains("2D")), "{r:?}");
    }
    // 200 × 8 vertices × 16 bytes.
    assert_eq!(rows[0].bytes_written, 25_600);
    assert_eq!(rows[0].degree, 3);
}

#[test]
fn nurbs_family_rows_with_curvo() {
    for (workload, degree) in [
        (Workload::BSpline, 3),
        (Workload::Nurbs, 3),
        (Workload::Rational, 2),
    ] {
        let rows = bench::run(&options(workload)).expect("bench runs");
        assert_eq!(
            backends(&rows),
            uniform_backends(&["curvo"]),
            "{workload:?}"
        );
        check_rows(&rows, workload, Precision::F32, Mapping::PerCurve);
        assert!(rows.iter().all(|r| r.degree == degree), "{workload:?}");
    }
}

#[test]
fn mixed_rows_have_no_peer_and_high_degrees_curvo() {
    let rows = bench::run(&options(Workload::Mixed)).expect("bench runs");
    assert_eq!(backends(&rows), uniform_backends(&[]));
    check_rows(&rows, Workload::Mixed, Precision::F32, Mapping::PerCurve);
    // bezier-degree: one case per degree, 7, 15 and 31; curvo takes them as NURBS.
    let rows = bench::run(&options(Workload::BezierDegree)).expect("bench runs");
    let per_case = uniform_backends(&["curvo"]);
    assert_eq!(rows.len(), 3 * per_case.len());
    for (case, degree) in rows.chunks(per_case.len()).zip([7, 15, 31]) {
        assert_eq!(backends(case), per_case);
        assert!(case.iter().all(|r| r.degree == degree), "{case:?}");
        check_rows(
            case,
            Workload::BezierDegree,
            Precision::F32,
            Mapping::PerCurve,
        );
    }
}

#[test]
fn both_mappings_and_f64() {
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        for workload in [Workload::CubicBezier, Workload::BSpline] {
            let rows = bench::run(&BenchOptions {
                mapping: Some(mapping),
                precision: Precision::F64,
                peers: false,
                ..options(workload)
            })
            .expect("bench runs");
            assert_eq!(backends(&rows), uniform_backends(&[]));
            check_rows(&rows, workload, Precision::F64, mapping);
        }
    }
}

#[test]
fn adaptive_rows_per_tolerance() {
    let rows = bench::run(&options(Workload::Adaptive)).unwrap();
    let per_case = [
        "gpu-adaptive",
        "gpu",
        "cpu",
        "cpu-parallel",
        "kurbo",
        "lyon",
        "memset",
    ];
    assert_eq!(rows.len(), 3 * per_case.len());
    let mut last_vertices = 0;
    for (case, tol) in rows.chunks(per_case.len()).zip(bench::ADAPTIVE_TOLERANCES) {
        assert_eq!(backends(case), per_case);
        let adaptive = &case[0];
        for r in case {
            assert_eq!(r.workload, "adaptive");
            assert_eq!(r.tolerance, Some(tol), "{r:?}");
            assert!(r.median_s.is_finite() && r.median_s > 0.0, "{r:?}");
            assert!(r.min_s <= r.median_s && r.median_s <= r.max_s, "{r:?}");
            assert!(r.samples >= 2 && r.vertices >= 2 * CURVES as u64, "{r:?}");
        }
        // The uniform row writes (about) as many vertices, memset exactly as many bytes.
        let uniform = &case[1];
        assert!(
            uniform.vertices.abs_diff(adaptive.vertices) <= CURVES as u64,
            "{case:?}"
        );
        assert_eq!(case[6].bytes_written, adaptive.bytes_written);
        // The reference on one and on every core: the same vertices.
        assert_eq!(case[2].vertices, case[3].vertices);
        // A smaller tolerance, more vertices.
        assert!(adaptive.vertices > last_vertices);
        last_vertices = adaptive.vertices;
    }
}

#[test]
fn cases_of_sweeps_and_series() {
    let cases = |o: BenchOptions| bench::cases(&o).expect("valid options");
    let c = cases(BenchOptions {
        sweep: Some(Sweep::Curves),
        ..options(Workload::CubicBezier)
    });
    assert_eq!(
        c.iter().map(|c| c.curves).collect::<Vec<_>>(),
        bench::SWEEP_CURVES
    );
    assert!(c.iter().all(|c| c.samples == SAMPLES));
    let c = cases(BenchOptions {
        sweep: Some(Sweep::Samples),
        ..options(Workload::BSpline)
    });
    assert_eq!(
        c.iter().map(|c| c.samples).collect::<Vec<_>>(),
        bench::SWEEP_SAMPLES
    );
    let c = cases(BenchOptions {
        sweep: Some(Sweep::Degree),
        ..options(Workload::BSpline)
    });
    assert_eq!(
        c.iter().map(|c| c.degree).collect::<Vec<_>>(),
        [1, 2, 3, 5, 7, 10, 15]
    );
    let c = cases(BenchOptions {
        sweep: Some(Sweep::Degree),
        ..options(Workload::BezierDegree)
    });
    assert_eq!(
        c.iter().map(|c| c.degree).collect::<Vec<_>>(),
        bench::SWEEP_DEGREES
    );
    let c = cases(BenchOptions {
        degree: Some(15),
        ..options(Workload::BezierDegree)
    });
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].degree, 15);
    let c = cases(BenchOptions {
        tolerance: Some(1e-5),
        ..options(Workload::Adaptive)
    });
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].tolerance, Some(1e-5));
    let c = cases(BenchOptions {
        sweep: Some(Sweep::Curves),
        ..options(Workload::Adaptive)
    });
    assert!(c.iter().all(|c| c.tolerance == Some(1e-3)));

    for (bad, needle) in [
        (
            BenchOptions {
                sweep: Some(Sweep::Degree),
                ..options(Workload::CubicBezier)
            },
            "--sweep degree",
        ),
        (
            BenchOptions {
                sweep: Some(Sweep::Samples),
                ..options(Workload::Adaptive)
            },
            "--sweep samples",
        ),
        (
            BenchOptions {
                degree: Some(16),
                ..options(Workload::BSpline)
            },
            "--degree 16",
        ),
        (
            BenchOptions {
                tolerance: Some(1e-3),
                ..options(Workload::BSpline)
            },
            "--tolerance-rel",
        ),
        (
            BenchOptions {
                tolerance: Some(2.0),
                ..options(Workload::Adaptive)
            },
            "--tolerance-rel 2",
        ),
        (
            BenchOptions {
                sweep: Some(Sweep::Curves),
                samples: 100_000,
                ..options(Workload::CubicBezier)
            },
            "curves × 100000 samples",
        ),
    ] {
        let e = bench::cases(&bad).unwrap_err();
        assert!(e.is_invalid_input(), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
}

/// `--points` sets the B-spline workloads' control points, the rows say so, and a count
/// the degree cannot have is refused.
#[test]
fn bspline_rows_with_more_control_points() {
    for curve in bench::workload_curves_with_points(Workload::BSpline, 5, 3, 64, 7) {
        assert_eq!(curve.control_points().len(), 64);
        assert_eq!(curve.knots().unwrap().len(), 68);
    }
    let rows = bench::run(&BenchOptions {
        points: Some(24),
        ..options(Workload::BSpline)
    })
    .unwrap();
    assert!(!rows.is_empty() && rows.iter().all(|r| r.control_points == Some(24)));
    assert!(
        bench::render_table(&rows)
            .starts_with("bspline: 200 curves × 8 samples, degree 3, 24 control points")
    );
    let cubic = bench::run(&options(Workload::CubicBezier)).unwrap();
    assert!(cubic.iter().all(|r| r.control_points.is_none()));
    let refused = bench::run(&BenchOptions {
        points: Some(3),
        ..options(Workload::Nurbs)
    });
    assert!(
        matches!(refused, Err(bench::BenchError::Input(m)) if m.contains("at least 4 control points"))
    );
}

#[test]
fn workloads_are_deterministic_and_as_described() {
    let a = bench::workload_curves(Workload::BSpline, 50, 3, 7);
    let b = bench::workload_curves(Workload::BSpline, 50, 3, 7);
    let c = bench::workload_curves(Workload::BSpline, 50, 3, 8);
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
    for curve in bench::workload_curves(Workload::BSpline, 10, 7, 7) {
        assert_eq!(curve.degree(), 7);
        assert_eq!(
            curve.knots().unwrap().len(),
            bench::BSPLINE_CONTROL_POINTS + 8
        );
    }
    for curve in bench::workload_curves(Workload::Nurbs, 20, 3, 7) {
        assert_eq!(curve.kind(), CurveKind::Nurbs);
        let w = curve.weights().expect("NURBS have weights");
        assert!(w.iter().all(|&w| (0.1..=10.0).contains(&w)), "{w:?}");
    }
    for curve in bench::workload_curves(Workload::Rational, 20, 2, 7) {
        assert_eq!(curve.kind(), CurveKind::RationalBezier);
        let w = curve.weights().unwrap();
        assert_eq!((w.len(), w[0], w[2]), (3, 1.0, 1.0), "a conic: {w:?}");
    }
    for (d, curve) in [7, 15, 31]
        .into_iter()
        .map(|d| (d, bench::workload_curves(Workload::BezierDegree, 1, d, 7)))
    {
        assert_eq!(curve[0].degree(), d as usize);
        assert_eq!(curve[0].kind(), CurveKind::Bezier);
    }
    let bez = bench::workload_curves(Workload::CubicBezier, 50, 3, 7);
    for curve in &bez {
        assert_eq!(curve.degree(), 3);
        assert_eq!(curve.dim(), 3);
        let p = curve.control_points();
        assert!(p.iter().all(|q| q.abs().max_element() <= 1.0));
    }
    for curve in bench::workload_curves(Workload::Adaptive, 20, 3, 7) {
        assert_eq!(
            (curve.kind(), curve.degree(), curve.dim()),
            (CurveKind::Bezier, 3, 2)
        );
    }
    let mixed = bench::workload_curves(Workload::Mixed, 16, 3, 7);
    let mut kinds: Vec<CurveKind> = mixed.iter().map(|c| c.kind()).collect();
    kinds.sort_by_key(|k| format!("{k:?}"));
    kinds.dedup();
    assert_eq!(kinds.len(), 8, "every kind in the mixed batch: {kinds:?}");
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn cli_json_prints_one_array_of_rows() {
    for (workload, peers) in [
        ("cubic-bezier", &["kurbo", "lyon"][..]),
        ("bspline", &["curvo"][..]),
    ] {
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
        // No progress bar with --json.
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).expect("utf-8");
        let rows: Value = serde_json::from_str(&stdout).expect("stdout is one JSON value");
        let rows = rows.as_array().expect("a JSON array");
        let names: Vec<&str> = rows
            .iter()
            .map(|r| r["backend"].as_str().expect("backend is a string"))
            .collect();
        assert_eq!(names, uniform_backends(peers));
        for r in rows {
            assert_eq!(r["workload"], workload);
            assert_eq!(r["curves"], 200);
            assert_eq!(r["samples"], 8);
            assert_eq!(r["degree"], 3);
            assert_eq!(r["vertices"], 1600);
            assert!(r["device"].as_str().is_some_and(|d| !d.is_empty()));
            assert!(r["runs"].as_u64().is_some_and(|n| n >= 1));
            assert!(r["bytes_written"].as_u64().is_some_and(|b| b > 0));
            for f in ["median_s", "min_s", "max_s", "vertices_per_s"] {
                let v = r[f].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v > 0.0, "{f} = {v}");
            }
            let mapping = &r["mapping"];
            if r["backend"]
                .as_str()
                .is_some_and(|b| b.starts_with("gpu") || b == "store-floor")
            {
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
    assert!(stdout.lines().any(|l| l.contains("x_memset")), "{stdout}");
    for b in uniform_backends(&["curvo"]) {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("{b} ")) && l.ends_with('x')),
            "{b}: {stdout}"
        );
    }
    assert!(stdout.contains("per-sample"), "{stdout}");
}

#[test]
fn cli_plot_writes_one_png_per_run_of_several_cases() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    let out = run(&[
        "bench",
        "--workload",
        "bezier-degree",
        "--curves",
        "50",
        "--samples",
        "8",
        "--runs",
        "2",
        "--no-peers",
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    assert!(
        stdout.contains("median ms (x memset) by degree"),
        "{stdout}"
    );
    let files: Vec<_> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(files, ["bezier-degree-degree.png"]);
    let img = image::open(plots.join(&files[0])).expect("a PNG").to_rgb8();
    assert_eq!(img.dimensions(), (1000, 640));
    // Lines in several colours on white.
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 20, "{} colours", colours.len());

    // One case: nothing to plot, refused before measuring.
    let out = run(&[
        "bench",
        "--workload",
        "cubic-bezier",
        "--curves",
        "10",
        "--plot",
        dir.path().join("single").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(!dir.path().join("single").exists());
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
        &["--curves", "10", "--sweep", "degree"],
        &["--curves", "10", "--sweep", "colour"],
        &["--curves", "10", "--degree", "5"],
        &["--curves", "10", "--tolerance", "1e-3"],
        &["--curves", "10", "--points", "24"],
        // Counts whose product wraps 64 bits, or that no 32-bit index reaches.
        &["--curves", "288230376151711744", "--runs", "1"],
        &["--curves", "4294967296", "--samples", "4294967295"],
        &["--curves", "18446744073709551615", "--samples", "2"],
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    let out = run(&["bench", "--workload", "spiral", "--curves", "1"]);
    assert_eq!(out.status.code(), Some(2));
    // The adaptive workload has no sample count but the same limit on curves.
    let out = run(&[
        "bench",
        "--workload",
        "adaptive",
        "--curves",
        "288230376151711744",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--curves 288230376151711744"), "{err}");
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
