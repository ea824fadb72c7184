//! The cpu-parallel backend against the kernels' CPU counterparts: the same packed batch
//! gives bit-identical vertices (so the backend inherits the GPU's error bound, asserted
//! against the f64 reference in tests/gpu.rs), for every kind and degree, both precisions,
//! derivatives 0 to 2, curves with different sample counts and batches cut into many tasks.

use curvetess::counterparts::{self as kernels, Outputs};
use curvetess::packing::batch::{self, PackedBatch};
use curvetess::parallel::VectorUnit;
use curvetess::real::Precision;
use curvetess::real::Real;
use curvetess::tessellate::{self, Request};
use curvetess::{Curve, parallel};

mod common;
use common::{Lcg, test_curves};

fn bits<R: Real>(v: &[[R; 4]]) -> Vec<[u64; 4]> {
    v.iter().map(|p| p.map(|c| c.to_f64().to_bits())).collect()
}

/// The vector units the tasks can be compiled for on this host: every one of them is
/// checked (AVX-512 and AVX2 on a recent x86-64, the baseline everywhere).
fn host_units() -> Vec<VectorUnit> {
    VectorUnit::ALL
        .into_iter()
        .filter(|u| u.is_available())
        .collect()
}

fn assert_identical<R: Real>(batch: &PackedBatch<R>, derivatives: u8, what: &str) {
    let expected = kernels::run_batch(batch, derivatives);
    for unit in host_units() {
        let mut got = Outputs::zeroed(batch.total_vertices as usize, derivatives);
        parallel::run_batch_into_with(batch, derivatives, &mut got, unit);
        let what = format!("{what}, {unit:?}");
        assert_eq!(
            bits(&got.positions),
            bits(&expected.positions),
            "{what}: positions"
        );
        assert_eq!(
            bits(&got.first_derivatives),
            bits(&expected.first_derivatives),
            "{what}: d1"
        );
        assert_eq!(
            bits(&got.second_derivatives),
            bits(&expected.second_derivatives),
            "{what}: d2"
        );
    }
}

#[test]
fn the_host_runs_the_widest_unit_it_has() {
    let units = host_units();
    assert_eq!(parallel::VectorUnit::of_host(), units[0]);
    assert!(units.contains(&VectorUnit::Baseline));
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        assert!(units.contains(&VectorUnit::Avx2));
    }
}

#[test]
fn bit_identical_to_the_kernel_counterparts_for_every_kind_and_degree() {
    let curves = test_curves(21);
    let samples: Vec<u32> = (0..curves.len()).map(|i| 2 + (i as u32 * 7) % 61).collect();
    for derivatives in 0..=2 {
        let b32 = batch::pack::<f32>(&curves, &samples).unwrap();
        assert_identical(
            &b32,
            derivatives,
            &format!("f32, derivatives {derivatives}"),
        );
        let b64 = batch::pack::<f64>(&curves, &samples).unwrap();
        assert_identical(
            &b64,
            derivatives,
            &format!("f64, derivatives {derivatives}"),
        );
    }
}

#[test]
fn many_tasks_and_long_curves_keep_every_vertex_in_place() {
    // Enough vertices for dozens of tasks, a curve far longer than one task, and pieces
    // found by the search across a many-piece curve.
    let mut r = Lcg(5);
    let mut curves = Vec::new();
    let mut samples = Vec::new();
    for i in 0..3000 {
        let degree = 1 + i % 4;
        curves.push(Curve::bezier(r.points(degree + 1, 3, 1.0)).unwrap());
        samples.push(2 + (i as u32 * 13) % 300);
    }
    curves.push(Curve::catmull_rom(r.points(40, 2, 5.0), 0.5).unwrap());
    samples.push(100_000);
    // And B-splines longer than the fraction table, clamped and not: one with many samples
    // a span (sampled one by one), one with several spans a block (in wide blocks).
    for (points, clamped) in [(40, true), (40_000, false)] {
        let knots = common::knots(&mut r, points, 3, clamped, false);
        curves.push(Curve::bspline(3, knots, r.points(points, 2, 5.0)).unwrap());
        samples.push(100_003);
    }
    let b = batch::pack::<f32>(&curves, &samples).unwrap();
    assert!(b.total_vertices as usize > 20 * parallel::TASK_VERTICES);
    assert_identical(&b, 0, "many tasks");
    // f64 too: the long curve has more samples than the fraction table takes.
    let b = batch::pack::<f64>(&curves, &samples).unwrap();
    assert_identical(&b, 0, "many tasks, f64");
}

#[test]
fn outputs_written_by_non_temporal_stores_are_identical() {
    // Above STREAM_MIN_BYTES the block paths store with non-temporal writes: cubics whose
    // sample counts are not multiples of a block (tail blocks start early, and curves
    // start at every vertex offset, so some blocks are 64-byte aligned and some not), then
    // every kind and degree (rational, many-piece, above the unrolled degrees).
    let mut r = Lcg(17);
    let mut curves: Vec<Curve> = (0..15_000)
        .map(|_| Curve::bezier(r.points(4, 3, 1.0)).unwrap())
        .collect();
    for seed in 0..4 {
        curves.extend(test_curves(100 + seed));
    }
    let samples: Vec<u32> = (0..curves.len() as u32).map(|i| 60 + i % 50).collect();
    let b = batch::pack::<f32>(&curves, &samples).unwrap();
    assert!(b.total_vertices as usize * 16 > parallel::STREAM_MIN_BYTES);
    assert_identical(&b, 0, "f32, streamed");
    let b = batch::pack::<f64>(&curves, &samples).unwrap();
    assert_identical(&b, 0, "f64, streamed");
}

#[test]
fn tessellate_matches_the_f64_reference() {
    let curves = test_curves(8);
    let samples: Vec<u32> = (0..curves.len()).map(|i| 3 + i as u32 % 17).collect();
    let reference = tessellate::tessellate(
        &curves,
        &Request {
            samples: samples.clone(),
            derivatives: 0,
            ..Default::default()
        },
    )
    .unwrap();
    let got = parallel::tessellate(&curves, &samples, Precision::F64, 0).unwrap();
    assert_eq!(got.first, reference.first);
    assert_eq!(got.count, reference.count);
    assert_eq!(got.dims, reference.dims);
    for (i, curve) in curves.iter().enumerate() {
        let scale = curve
            .control_points()
            .iter()
            .map(|p| p.abs().max_element())
            .fold(1e-300, f64::max);
        for v in reference.range(i) {
            // The same uniform parameters, and positions within f64 rounding of the scale
            // (κ of the worst-conditioned test curves is below 1e4).
            assert_eq!(
                got.params[v], reference.params[v],
                "curves[{i}] vertex {v}: t"
            );
            let d = (got.points[v] - reference.points[v]).abs().max_element();
            assert!(
                d <= 1e-9 * scale,
                "curves[{i}] vertex {v}: {d:e} off (scale {scale:e})"
            );
        }
    }
}

#[test]
fn bad_input_is_refused_as_the_gpu_refuses_it() {
    let c = Curve::bezier(vec![vec![0.0, 0.0], vec![1e100, 0.0]]).unwrap();
    let e = parallel::tessellate(&[c], &[4], Precision::F32, 0).unwrap_err();
    assert!(e.to_string().contains("curves[0]"), "{e}");
    let c = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 0.0]]).unwrap();
    let e = parallel::tessellate(&[c], &[1], Precision::F32, 0).unwrap_err();
    assert!(e.to_string().contains("samples = 1"), "{e}");
    let high = Curve::bezier((0..40).map(|i| vec![i as f64, 0.0]).collect()).unwrap();
    let e = parallel::tessellate(&[high], &[4], Precision::F64, 0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "curves[0] (bezier): degree 39 is above the limit of 31 of the gpu and cpu-parallel backends"
    );
}

#[test]
fn adaptive_matches_the_sequential_reference() {
    let mut r = Lcg(3);
    let curves: Vec<Curve> = (0..200)
        .map(|_| Curve::bezier(r.points(4, 2, 1.0)).unwrap())
        .collect();
    let seq = curvetess::adaptive::tessellate(&curves, 1e-3).unwrap();
    let par = parallel::tessellate_adaptive(&curves, 1e-3).unwrap();
    assert_eq!(seq.len(), par.len());
    for (a, b) in seq.iter().zip(&par) {
        assert_eq!(a.params, b.params);
        assert_eq!(a.points, b.points);
    }
    let e = parallel::tessellate_adaptive(&curves, -1.0).unwrap_err();
    assert!(e.to_string().contains("-1"), "{e}");
}
