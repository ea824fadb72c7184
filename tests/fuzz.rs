//! A structured fuzzer on stable Rust: scene documents of every kind, with counts from 2 to
//! hundreds of pieces and numbers at the edges of f32 and f64 (tiny, subnormal, huge,
//! beyond f32, at the validation limit), fed through parsing, validation, the f64 reference,
//! cpu-parallel and the GPU (f32 and f64, both mappings, uniform and adaptive) and every
//! output format. It asserts:
//!
//! - nothing panics;
//! - a refusal is a typed error, and where it concerns a curve it names one of the scene's;
//! - the GPU writes what its CPU counterpart computes from the same packed batch (the same
//!   parameter t, positions within the rounding of fused multiply-adds): no wrong, missing
//!   or non-finite vertex where the counterpart has a finite one;
//! - the reference's output is finite, or refused as `TessellateError::NonFinite`;
//! - adaptive output on the GPU is finite and every curve has at least two vertices.
//!
//! The case count is `CURVETESS_FUZZ_CASES` (default 96), so CI runs it in a fixed budget,
//! and the seed `CURVETESS_FUZZ_SEED` (default fixed, so CI runs the same cases each time;
//! `random` or another number explores further). Cases it found are kept as
//! regression tests in `tests/bad_input.rs` and `tests/gpu.rs`.

use curvetess::counterparts as kernels;
use curvetess::gpu::{ContextOptions, GpuContext, TessellateOptions, Tessellator};
use curvetess::packing::adaptive::{AdaptiveOptions, Tolerance};
use curvetess::packing::batch::{self, PackError};
use curvetess::packing::interface::Mapping;
use curvetess::real::Precision;
use curvetess::real::Real;
use curvetess::tessellate::SampleError;
use curvetess::tessellate::{self, Request, TessellateError};
use curvetess::{Curve, Scene, output, parallel};
use proptest::prelude::*;
use serde_json::{Value, json};
use std::sync::{Arc, Mutex, OnceLock};

/// One tessellator for the whole binary, without the validation layer (tests/gpu.rs runs
/// the same kernels under it; here the point is the number of inputs).
fn tessellator() -> &'static Mutex<Tessellator> {
    static TESS: OnceLock<Mutex<Tessellator>> = OnceLock::new();
    TESS.get_or_init(|| {
        let ctx = GpuContext::new(&ContextOptions {
            device: None,
            validation: Some(false),
            ..Default::default()
        })
        .unwrap_or_else(|e| panic!("the fuzzer needs a Vulkan device (lavapipe): {e}"));
        Mutex::new(Tessellator::new(Arc::new(ctx)).unwrap())
    })
}

/// Numbers at the edges: ordinary, tiny, subnormal in f32 and f64, f32's limit and beyond,
/// the validation limit and beyond it.
const EDGES: &[f64] = &[
    0.0, -0.0, 1.0, -1.0, 0.5, 1e-7, -3e-5, 1e-20, 1e-30, 1.2e-38, 1e-40, 1e-45, 5e-324, 1e7,
    16777217.0, 1e15, 1e30, 3.4e38, -3.5e38, 1e39, 1e100, 1e150, -2e150,
];

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -10.0..10.0f64,
        2 => (0..EDGES.len()).prop_map(|i| EDGES[i]),
        1 => (-300i32..150, -1.0..1.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
    ]
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.1..10.0f64,
        1 => (0..EDGES.len()).prop_map(|i| EDGES[i].abs()),
        1 => (-300i32..150).prop_map(|e| 10f64.powi(e)),
    ]
}

/// A curve object of any kind in the scene schema: usually valid in shape, with numbers
/// from the edges.
fn curve_json() -> impl Strategy<Value = Value> {
    let dim = 2usize..=3;
    let count = prop_oneof![8 => 2usize..8, 1 => 8usize..40, 1 => 100usize..400];
    (0usize..8, dim, count, prop::collection::vec(number(), 3 * 400 * 2), prop::collection::vec(positive(), 400), 1usize..6, prop_oneof![3 => 2u32..6, 1 => Just(64u32)])
        .prop_map(|(kind, dim, n, nums, pos, degree, samples)| {
            let pts: Vec<Value> = (0..n).map(|i| json!(nums[i * dim..i * dim + dim].to_vec())).collect();
            let tangents: Vec<Value> =
                (0..n).map(|i| json!(nums[(n + i) * dim..(n + i) * dim + dim].to_vec())).collect();
            let increasing = |start: f64| {
                let mut acc = start;
                (0..n).map(|i| { let v = acc; acc += pos[i]; v }).collect::<Vec<f64>>()
            };
            let p = degree.min(n - 1);
            let knots = {
                let mut k = vec![0.0; p + 1];
                let inner = n - p - 1;
                let steps = increasing(0.0);
                k.extend_from_slice(&steps[1..=inner]);
                let end = steps[inner] + pos[inner].max(1e-3);
                k.extend(std::iter::repeat_n(end, p + 1));
                k
            };
            let weights: Vec<f64> = pos[..n].to_vec();
            let c = match kind {
                0 => json!({"kind": "bezier", "points": pts[..n.min(12)]}),
                1 => json!({"kind": "rational_bezier", "points": pts[..n.min(12)], "weights": weights[..n.min(12)]}),
                2 => json!({"kind": "bspline", "degree": p, "knots": knots, "points": pts}),
                3 => json!({"kind": "nurbs", "degree": p, "knots": knots, "points": pts, "weights": weights}),
                4 => json!({"kind": "hermite", "params": increasing(nums[0]), "points": pts, "tangents": tangents}),
                5 => {
                    let alpha = [0.0, 0.5, 1.0][n % 3];
                    json!({"kind": "catmull_rom", "points": pts, "alpha": alpha})
                }
                6 => {
                    let domain = [nums[1].min(nums[2]), nums[1].max(nums[2]) + pos[0]];
                    json!({"kind": "polynomial", "coefficients": pts[..n.min(8)], "domain": domain})
                }
                _ => {
                    let params = increasing(nums[3])[..n.min(8)].to_vec();
                    json!({"kind": "lagrange", "params": params, "points": pts[..n.min(8)]})
                }
            };
            let mut c = c;
            c["samples"] = json!(samples);
            c
        })
}

/// A scene of one to six curves, sometimes with one number or byte replaced afterwards.
fn scene_text() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(curve_json(), 1..6),
        0usize..4,
        any::<usize>(),
        any::<u8>(),
    )
        .prop_map(|(curves, mutate, at, byte)| {
            let mut text = json!({ "curves": curves }).to_string();
            if mutate == 0 && !text.is_empty() {
                // A random byte somewhere: most such scenes are refused by the parser.
                let mut b = text.into_bytes();
                let n = b.len();
                b[at % n] = byte;
                text = String::from_utf8_lossy(&b).into_owned();
            }
            text
        })
}

/// The curve a refusal names, if it names one.
fn pack_curve(e: &PackError) -> Option<usize> {
    match e {
        PackError::DegreeTooHigh { curve, .. }
        | PackError::OutOfRange { curve, .. }
        | PackError::CollapsedKnots { curve, .. }
        | PackError::WeightRange { curve, .. }
        | PackError::BelowRange { curve, .. }
        | PackError::DerivativeOutOfRange { curve, .. }
        | PackError::Samples(SampleError::TooFew { curve, .. }) => Some(*curve),
        _ => None,
    }
}

fn check_gpu_error(e: &curvetess::gpu::Error, curves: usize) {
    match e {
        curvetess::gpu::Error::Pack(p) => {
            if let Some(c) = pack_curve(p) {
                assert!(c < curves, "{e}");
            }
        }
        curvetess::gpu::Error::Adaptive(a) => {
            let _ = a.to_string();
        }
        // The batches here are small: any other failure is the device's or ours.
        e => panic!("unexpected GPU failure: {e}"),
    }
    assert!(!e.to_string().is_empty());
}

/// The GPU against its CPU counterpart on the same packed batch.
fn gpu_matches_counterpart<R: Real>(curves: &[Curve], samples: &[u32], mapping: Mapping) {
    let packed = match batch::pack::<R>(curves, samples) {
        Ok(p) => p,
        Err(e) => {
            if let Some(c) = pack_curve(&e) {
                assert!(c < curves.len(), "{e}");
            }
            return;
        }
    };
    let cpu = kernels::run_batch(&packed, 2);
    let mut tess = tessellator().lock().unwrap();
    let options = TessellateOptions {
        precision: if std::mem::size_of::<R>() == 4 {
            Precision::F32
        } else {
            Precision::F64
        },
        derivatives: 2,
        mapping: Some(mapping),
        ..Default::default()
    };
    let mut job = match tess.prepare_packed(&packed, &options) {
        Ok(j) => j,
        Err(e) => return check_gpu_error(&e, curves.len()),
    };
    tess.submit(&mut job, true).unwrap();
    let gpu = job.read_back::<R>().unwrap();
    let u = R::UNIT_ROUNDOFF;
    for g in &packed.groups {
        let recs =
            &packed.records[g.first_record as usize..(g.first_record + g.record_count) as usize];
        for rec in recs {
            let controls = match g.family {
                batch::Family::Bezier => rec.span_count * (g.degree + 1),
                batch::Family::BSpline => rec.span_count,
            } as usize;
            let first = rec.first_control as usize;
            // The largest projected coordinate of the curve's control points.
            let scale = packed.controls[first..first + controls]
                .iter()
                .map(|c| {
                    (0..3)
                        .map(|k| (c[k].to_f64() / c[3].to_f64()).abs())
                        .fold(0.0, f64::max)
                })
                .fold(f64::MIN_POSITIVE, f64::max);
            for v in rec.first_vertex..rec.first_vertex + rec.samples {
                let (a, b) = (cpu.positions[v as usize], gpu.positions[v as usize]);
                assert_eq!(
                    a[3].to_f64().to_bits(),
                    b[3].to_f64().to_bits(),
                    "t of curves[{}] vertex {v}",
                    rec.curve
                );
                for k in 0..3 {
                    let (x, y) = (a[k].to_f64(), b[k].to_f64());
                    if x.is_finite() {
                        assert!(
                            (x - y).abs() <= 300.0 * u * scale,
                            "{mapping:?} curves[{}] vertex {v}: counterpart {a:?}, gpu {b:?}",
                            rec.curve
                        );
                    }
                }
            }
        }
    }
}

/// A thousandth of the largest coordinate of the curve's Bézier points (which bound the
/// curve), so that vertex counts stay moderate whatever the coordinates.
fn tolerance_of(c: &Curve) -> f64 {
    let size =
        curvetess::cpu::rational::largest_coordinate(c.to_bezier_pieces().pieces.iter().flatten());
    (1e-3 * size).max(1e-12)
}

fn run_case(text: &str) {
    let scene = match Scene::from_json(text) {
        Err(e) => {
            assert!(e.is_invalid_input());
            assert!(!e.to_string().is_empty());
            return;
        }
        Ok(s) => s,
    };
    let curves = scene.curve_list();
    let samples = scene.sample_counts(None);
    if std::env::var_os("CURVETESS_FUZZ_VERBOSE").is_some() {
        eprintln!("accepted: {} curves", curves.len());
    }
    // The f64 reference, and every output format of what it gives.
    let request = Request {
        samples: samples.clone(),
        derivatives: 2,
        ..Default::default()
    };
    match tessellate::tessellate(&curves, &request) {
        Ok(t) => {
            assert!(t.params.iter().all(|x| x.is_finite()));
            assert!(
                t.points
                    .iter()
                    .chain(&t.d1)
                    .chain(&t.d2)
                    .all(|p| p.is_finite())
            );
            let mut sink = Vec::new();
            output::write_json(&t, &mut sink).unwrap();
            output::write_npy(&t, &mut sink).unwrap();
            output::write_npz(&t, &mut std::io::Cursor::new(Vec::new())).unwrap();
            output::write_svg(&t, &mut sink).unwrap();
        }
        Err(e) => assert!(matches!(e, TessellateError::NonFinite { .. }), "{e:?}"),
    }
    // cpu-parallel in both precisions: a typed refusal or output.
    for precision in [Precision::F32, Precision::F64] {
        if let Err(e) = parallel::tessellate(&curves, &samples, precision, 2)
            && let Some(c) = pack_curve(&e)
        {
            assert!(c < curves.len(), "{e}");
        }
    }
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        gpu_matches_counterpart::<f32>(&curves, &samples, mapping);
        gpu_matches_counterpart::<f64>(&curves, &samples, mapping);
    }
    // Adaptive on the GPU at a thousandth of each curve's size.
    let tolerances: Vec<f64> = curves.iter().map(tolerance_of).collect();
    for precision in [Precision::F32, Precision::F64] {
        let options = AdaptiveOptions {
            precision,
            tolerance: Tolerance::PerCurve(tolerances.clone()),
        };
        let mut tess = tessellator().lock().unwrap();
        match tess.tessellate_adaptive(&curves, &options) {
            Ok(out) => {
                let t = &out.tessellation;
                assert!(t.params.iter().all(|x| x.is_finite()), "{precision:?}");
                assert!(t.points.iter().all(|p| p.is_finite()), "{precision:?}");
                assert!(t.count.iter().all(|&c| c >= 2), "{precision:?}");
            }
            Err(e) => check_gpu_error(&e, curves.len()),
        }
    }
}

/// The seed: `CURVETESS_FUZZ_SEED` (a number, or `random`), else a fixed one, so that CI
/// runs the same cases every time and a failure there replays anywhere.
fn seed() -> proptest::test_runner::RngSeed {
    use proptest::test_runner::RngSeed;
    match std::env::var("CURVETESS_FUZZ_SEED").ok().as_deref() {
        Some("random") => RngSeed::Random,
        Some(s) => RngSeed::Fixed(s.parse().unwrap_or(0x6375_7276_6574)),
        None => RngSeed::Fixed(0x6375_7276_6574),
    }
}

fn cases() -> u32 {
    std::env::var("CURVETESS_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(96)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        rng_seed: seed(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn scenes_at_the_edges_never_panic_or_write_wrong_vertices(text in scene_text()) {
        run_case(&text);
    }
}
