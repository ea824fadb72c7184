//! Adaptive tessellation: the maximum deviation of the polyline from its curve, measured by
//! dense sampling with refinement, stays within the tolerance for every curve of a hard set,
//! at tolerances from 1e-1 to 1e-6 of the curve's size, on the CPU reference and on the GPU
//! (lavapipe, under the validation layer); every vertex lies on the curve; and cubic Béziers
//! get at most 1.3× the vertices of kurbo's flattening.

use curvetess::Curve;
use curvetess::adaptive::{self, max_deviation};
use curvetess::counterparts;
use curvetess::gpu::adaptive as gpu_adaptive;
use curvetess::gpu::{ContextOptions, GpuContext, Tessellator};
use curvetess::packing::adaptive as packing_adaptive;
use curvetess::real::Precision;
use glam::DVec3;
use std::sync::Arc;

mod common;
use common::Lcg;

fn p2(x: f64, y: f64) -> Vec<f64> {
    vec![x, y]
}

/// The hard cases of the specification, plus random curves of every kind.
fn hard_curves() -> Vec<(&'static str, Curve)> {
    let mut r = Lcg(42);
    let mut v: Vec<(&'static str, Curve)> = vec![
        (
            "cusp",
            Curve::bezier(vec![p2(0.0, 0.0), p2(1.0, 1.0), p2(0.0, 1.0), p2(1.0, 0.0)]).unwrap(),
        ),
        (
            "near cusp",
            Curve::bezier(vec![
                p2(0.0, 0.0),
                p2(1.0, 1.0),
                p2(0.01, 1.0),
                p2(1.0, 0.0),
            ])
            .unwrap(),
        ),
        (
            "inflection",
            Curve::bezier(vec![
                p2(0.0, 0.0),
                p2(1.0, 1.0),
                p2(2.0, -1.0),
                p2(3.0, 0.0),
            ])
            .unwrap(),
        ),
        (
            "coincident controls",
            Curve::bezier(vec![p2(0.0, 0.0), p2(0.0, 0.0), p2(1.0, 1.0), p2(1.0, 1.0)]).unwrap(),
        ),
        (
            "single point",
            Curve::bezier(vec![p2(0.5, 0.5); 4]).unwrap(),
        ),
        (
            "collinear turning back",
            Curve::bezier(vec![
                p2(0.0, 0.0),
                p2(2.0, 0.0),
                p2(-1.0, 0.0),
                p2(1.0, 0.0),
            ])
            .unwrap(),
        ),
        ("degree 9", Curve::bezier(r.points(10, 2, 1.0)).unwrap()),
        (
            "degree 15, 3D",
            Curve::bezier(r.points(16, 3, 1.0)).unwrap(),
        ),
        (
            "rational, weights 1e-2 to 50",
            Curve::rational_bezier(r.points(5, 2, 1.0), vec![1.0, 50.0, 0.01, 20.0, 1.0]).unwrap(),
        ),
        (
            "quarter circle",
            Curve::rational_bezier(
                vec![p2(1.0, 0.0), p2(1.0, 1.0), p2(0.0, 1.0)],
                vec![1.0, std::f64::consts::FRAC_1_SQRT_2, 1.0],
            )
            .unwrap(),
        ),
        (
            "bspline, clustered knots",
            Curve::bspline(
                3,
                vec![
                    0.0, 0.0, 0.0, 0.0, 0.3, 0.301, 0.302, 0.7, 1.0, 1.0, 1.0, 1.0,
                ],
                r.points(8, 2, 1.0),
            )
            .unwrap(),
        ),
        (
            "nurbs circle",
            Curve::nurbs(
                2,
                vec![
                    0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0,
                ],
                vec![
                    p2(1.0, 0.0),
                    p2(1.0, 1.0),
                    p2(0.0, 1.0),
                    p2(-1.0, 1.0),
                    p2(-1.0, 0.0),
                    p2(-1.0, -1.0),
                    p2(0.0, -1.0),
                    p2(1.0, -1.0),
                    p2(1.0, 0.0),
                ],
                vec![
                    1.0,
                    0.5f64.sqrt(),
                    1.0,
                    0.5f64.sqrt(),
                    1.0,
                    0.5f64.sqrt(),
                    1.0,
                    0.5f64.sqrt(),
                    1.0,
                ],
            )
            .unwrap(),
        ),
        (
            "nurbs, weights 1e-2 to 50",
            Curve::nurbs(
                3,
                vec![0.0, 0.0, 0.0, 0.0, 0.4, 0.5, 1.0, 1.0, 1.0, 1.0],
                r.points(6, 3, 1.0),
                vec![1.0, 0.01, 50.0, 3.0, 0.2, 1.0],
            )
            .unwrap(),
        ),
        (
            "hermite, uneven params",
            Curve::hermite(
                vec![0.0, 0.001, 1.0, 100.0],
                r.points(4, 2, 1.0),
                r.points(4, 2, 1.0),
            )
            .unwrap(),
        ),
        (
            "catmull-rom",
            Curve::catmull_rom(r.points(7, 2, 1.0), 0.5).unwrap(),
        ),
        (
            "polynomial",
            Curve::polynomial(r.points(6, 2, 1.0), [-1.0, 1.5]).unwrap(),
        ),
        (
            "lagrange",
            Curve::lagrange(vec![0.0, 0.2, 0.5, 0.6, 1.0], r.points(5, 3, 1.0)).unwrap(),
        ),
        (
            "bspline, jump",
            Curve::bspline(
                2,
                vec![0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
                vec![
                    p2(0.0, 0.0),
                    p2(1.0, 0.0),
                    p2(2.0, 0.0),
                    p2(3.0, 1.0),
                    p2(4.0, 1.0),
                    p2(5.0, 1.0),
                ],
            )
            .unwrap(),
        ),
        (
            "bspline, knot of multiplicity p + 1, no jump",
            Curve::bspline(
                2,
                vec![0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0],
                vec![
                    p2(0.0, 0.0),
                    p2(1.0, 1.0),
                    p2(2.0, 0.0),
                    p2(2.0, 0.0),
                    p2(3.0, 1.0),
                    p2(4.0, 0.0),
                ],
            )
            .unwrap(),
        ),
        (
            "polyline, jump",
            Curve::bspline(
                1,
                vec![0.0, 0.0, 0.5, 0.5, 1.0, 1.0],
                vec![p2(0.0, 0.0), p2(1.0, 1.0), p2(2.0, 0.0), p2(3.0, 1.0)],
            )
            .unwrap(),
        ),
        (
            "nurbs, two jumps",
            Curve::nurbs(
                3,
                vec![
                    0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.3, 0.3, 0.6, 0.6, 0.6, 0.6, 1.0, 1.0, 1.0, 1.0,
                ],
                r.points(12, 3, 1.0),
                vec![1.0, 0.5, 2.0, 1.0, 3.0, 0.7, 0.7, 1.0, 1.0, 4.0, 0.25, 1.0],
            )
            .unwrap(),
        ),
    ];
    for _ in 0..5 {
        v.push(("random cubic", Curve::bezier(r.points(4, 2, 1.0)).unwrap()));
    }
    v
}

/// The curve's size: the diagonal of its control points' bounding box; 1 for a curve that
/// is a single point (whose size gives no scale).
fn size(c: &Curve) -> f64 {
    let pts = c.control_points();
    let (lo, hi) = pts.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let d = (hi - lo).length();
    if d > 0.0 { d } else { 1.0 }
}

const TOLERANCES: [f64; 6] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

/// `param_slack`: how far the end parameters may be from the domain ends, relative to
/// their magnitude (their rounding to the kernel's precision).
fn check_polyline(
    name: &str,
    c: &Curve,
    tol: f64,
    params: &[f64],
    points: &[DVec3],
    on_curve: f64,
    param_slack: f64,
) {
    assert!(params.len() >= 2, "{name}: {} vertices", params.len());
    let (a, b) = c.domain();
    let slack = param_slack * a.abs().max(b.abs());
    assert!(
        (params[0] - a).abs() <= slack,
        "{name}: first vertex at {} not at the domain start {a}",
        params[0]
    );
    let last = params[params.len() - 1];
    assert!(
        (last - b).abs() <= slack,
        "{name}: last vertex at {last} not at the domain end {b}"
    );
    // Parameters increase but at a jump, whose two limits share one: the jump's knot in
    // the output's precision (taken as the knot itself below).
    let pw = c.to_bezier_pieces();
    let jump_knots: Vec<f64> = (0..pw.pieces.len())
        .filter(|&k| pw.jumps_after(k))
        .map(|k| pw.breaks[k + 1])
        .collect();
    let mut params = params.to_vec();
    for j in 0..params.len() - 1 {
        let (t0, t1) = (params[j], params[j + 1]);
        if t0 == t1 {
            let knot = jump_knots.iter().find(|&&k| (k - t0).abs() <= slack);
            let knot = *knot.unwrap_or_else(|| panic!("{name}: two vertices at {t0}, no jump"));
            params[j] = knot;
            params[j + 1] = knot;
        } else {
            assert!(t0 < t1, "{name}: parameters increase");
        }
    }
    for (j, (&t, p)) in params.iter().zip(points).enumerate() {
        let left = params.get(j + 1) == Some(&t);
        let exact = if left { c.eval_left(t) } else { c.eval(t) };
        assert!(
            (exact - *p).length() <= on_curve,
            "{name}: vertex at t = {t} is {} off the curve",
            (exact - *p).length()
        );
    }
    // Every jump has both its limits as vertices.
    for &t in &jump_knots {
        assert!(
            params.windows(2).any(|w| w == [t, t]),
            "{name}: the jump at t = {t} is not two vertices"
        );
    }
    let dev = max_deviation(c, &params, points);
    assert!(
        dev <= tol,
        "{name}: deviation {dev:e} > tolerance {tol:e} ({} vertices)",
        params.len()
    );
}

#[test]
fn cpu_reference_stays_within_tolerance() {
    for (name, c) in hard_curves() {
        let s = size(&c);
        for rel in TOLERANCES {
            let tol = rel * s;
            let out = adaptive::tessellate_curve(&c, 0, tol).unwrap();
            check_polyline(name, &c, tol, &out.params, &out.points, 1e-12 * s, 0.0);
        }
    }
}

#[test]
fn gpu_stays_within_tolerance_f32_and_f64() {
    let ctx = Arc::new(
        GpuContext::new(&ContextOptions {
            device: None,
            validation: Some(true),
            ..Default::default()
        })
        .expect("a Vulkan device (lavapipe)"),
    );
    let mut tess = Tessellator::new(ctx).unwrap();
    let every = hard_curves();
    for precision in [Precision::F32, Precision::F64] {
        for &rel in &TOLERANCES {
            // The GPU certifies a tolerance only above its rounding margin (f32 coordinates,
            // weight ratios); a curve below it must be refused with a typed error naming it,
            // and the rest of the batch must meet the tolerance.
            let margin_of = |c: &Curve| match precision {
                Precision::F32 => adaptive::margin::<f32>(&c.to_bezier_pieces().pieces),
                Precision::F64 => adaptive::margin::<f64>(&c.to_bezier_pieces().pieces),
            };
            let (all, refused): (Vec<_>, Vec<_>) = every
                .iter()
                .cloned()
                .partition(|(_, c)| 2.0 * margin_of(c) < rel * size(c));
            for (name, c) in &refused {
                let options = packing_adaptive::AdaptiveOptions {
                    precision,
                    tolerance: packing_adaptive::Tolerance::Uniform(rel * size(c)),
                };
                let e = tess
                    .tessellate_adaptive(std::slice::from_ref(c), &options)
                    .err();
                assert!(
                    matches!(
                        e,
                        Some(curvetess::gpu::Error::Adaptive(
                            adaptive::AdaptiveError::BelowPrecision { curve: 0, .. }
                        ))
                    ),
                    "{name} at {rel:e} in {precision:?}: {e:?}"
                );
            }
            if precision == Precision::F64 {
                assert!(
                    refused.is_empty(),
                    "f64 refuses {:?} at {rel:e}",
                    refused.iter().map(|r| r.0).collect::<Vec<_>>()
                );
            }
            if rel >= 1e-3 && precision == Precision::F32 {
                // The polynomial curves all fit f32 at these tolerances.
                assert!(
                    refused.iter().all(|(name, _)| name.contains("rational")
                        || name.contains("nurbs")
                        || name.contains("hermite")),
                    "{:?}",
                    refused.iter().map(|r| r.0).collect::<Vec<_>>()
                );
            }
            println!(
                "{precision:?} {rel:e}: {} curves checked, {} refused as below the rounding margin",
                all.len(),
                refused.len()
            );
            let curves: Vec<Curve> = all.iter().map(|(_, c)| c.clone()).collect();
            let tols: Vec<f64> = curves.iter().map(|c| rel * size(c)).collect();
            let options = packing_adaptive::AdaptiveOptions {
                precision,
                tolerance: packing_adaptive::Tolerance::PerCurve(tols.clone()),
            };
            let out = tess.tessellate_adaptive(&curves, &options).unwrap();
            tess.check_validation().unwrap();
            assert!(out.clamped.is_empty());
            let (on_curve, slack) = if precision == Precision::F32 {
                (1e-6, 2f64.powi(-23))
            } else {
                (1e-13, 2f64.powi(-52))
            };
            for (i, (name, c)) in all.iter().enumerate() {
                let r = out.tessellation.range(i);
                check_polyline(
                    name,
                    c,
                    tols[i],
                    &out.tessellation.params[r.clone()],
                    &out.tessellation.points[r],
                    on_curve * size(c).max(1.0) * 8.0,
                    slack,
                );
            }
            // The indirect draws describe exactly the written vertices, and their count
            // follows them.
            assert_eq!(out.draws.len(), curves.len());
            assert_eq!(out.draw_count as usize, curves.len());
            for (i, d) in out.draws.iter().enumerate() {
                assert_eq!(
                    (
                        d.first_vertex as usize,
                        d.vertex_count as usize,
                        d.first_instance as usize
                    ),
                    (out.tessellation.first[i], out.tessellation.count[i], i)
                );
            }
        }
    }
}

#[test]
fn cubic_vertex_counts_are_close_to_kurbo() {
    let mut r = Lcg(7);
    for rel in [1e-2, 1e-3, 1e-4] {
        let (mut ours, mut theirs) = (0usize, 0usize);
        for _ in 0..300 {
            let p = r.points(4, 2, 1.0);
            let c = Curve::bezier(p.clone()).unwrap();
            let tol = rel * size(&c);
            ours += adaptive::tessellate_curve(&c, 0, tol).unwrap().params.len() - 1;
            let pt = |q: &Vec<f64>| kurbo::Point::new(q[0], q[1]);
            let mut path = kurbo::BezPath::new();
            path.move_to(pt(&p[0]));
            path.curve_to(pt(&p[1]), pt(&p[2]), pt(&p[3]));
            kurbo::flatten(path.iter(), tol, |el| {
                if let kurbo::PathEl::LineTo(_) = el {
                    theirs += 1;
                }
            });
        }
        let ratio = ours as f64 / theirs as f64;
        println!("tolerance {rel:e} of size: {ours} segments, kurbo {theirs}: {ratio:.3}x");
        assert!(ratio <= 1.3, "{ratio}");
    }
}

#[test]
fn tolerance_errors_are_typed() {
    use adaptive::AdaptiveError as E;
    let c = Curve::bezier(vec![p2(0.0, 0.0), p2(1.0, 1.0), p2(2.0, 0.0)]).unwrap();
    assert_eq!(
        adaptive::tessellate_curve(&c, 4, 0.0)
            .unwrap_err()
            .to_string(),
        "curves[4]: tolerance = 0 must be a positive number"
    );
    assert!(matches!(
        adaptive::tessellate_curve(&c, 0, f64::NAN),
        Err(E::BadCurveTolerance { curve: 0, .. })
    ));
    let three = vec![c.clone(), c.clone(), c.clone()];
    assert_eq!(
        adaptive::tessellate(&three, -1.0).unwrap_err().to_string(),
        "tolerance = -1 must be a positive number"
    );
    assert_eq!(
        curvetess::parallel::tessellate_adaptive(&three, f64::INFINITY).unwrap_err(),
        E::BadTolerance(f64::INFINITY)
    );
    // Per-curve tolerances: one per curve, each named where it is bad, on every backend.
    let count = E::ToleranceCount {
        tolerances: 2,
        curves: 3,
    };
    assert_eq!(
        count.to_string(),
        "2 tolerances for 3 curves: give one per curve"
    );
    let bad_second = E::BadCurveTolerance { curve: 1, tol: 0.0 };
    for (tolerances, expected) in [
        (vec![1e-3, 1e-3], &count),
        (vec![1e-3, 0.0, 1e-3], &bad_second),
    ] {
        assert_eq!(
            adaptive::tessellate_per_curve(&three, &tolerances)
                .as_ref()
                .unwrap_err(),
            expected
        );
        assert_eq!(
            curvetess::parallel::tessellate_adaptive_per_curve(&three, &tolerances)
                .as_ref()
                .unwrap_err(),
            expected
        );
    }
    let mut tess = Tessellator::new(Arc::new(
        GpuContext::new(&ContextOptions::default()).expect("a Vulkan device (lavapipe)"),
    ))
    .unwrap();
    for (tolerance, expected) in [
        (
            packing_adaptive::Tolerance::Uniform(0.0),
            E::BadTolerance(0.0),
        ),
        (
            packing_adaptive::Tolerance::PerCurve(vec![1e-3; 4]),
            E::ToleranceCount {
                tolerances: 4,
                curves: 3,
            },
        ),
        (
            packing_adaptive::Tolerance::PerCurve(vec![1e-3, 0.0, 1e-3]),
            bad_second.clone(),
        ),
    ] {
        let options = packing_adaptive::AdaptiveOptions {
            precision: Precision::F32,
            tolerance,
        };
        match tess.tessellate_adaptive(&three, &options) {
            Err(curvetess::gpu::Error::Adaptive(e)) => assert_eq!(e, expected),
            other => panic!("{:?}", other.err()),
        }
    }
    let far = Curve::bezier(vec![p2(1e6, 0.0), p2(1e6 + 1.0, 1.0), p2(1e6 + 2.0, 0.0)]).unwrap();
    let e = adaptive::tessellate_curve(&far, 3, 1e-12).unwrap_err();
    assert!(
        matches!(e, adaptive::AdaptiveError::BelowPrecision { curve: 3, .. }),
        "{e}"
    );
}

/// The kernel and its CPU counterpart (`counterparts::adaptive::emit_cpu`) take the same steps and
/// write the same vertices, bit for bit, in both precisions.
#[test]
fn gpu_matches_its_cpu_counterpart() {
    let ctx = Arc::new(
        GpuContext::new(&ContextOptions {
            device: None,
            validation: Some(true),
            ..Default::default()
        })
        .expect("a Vulkan device (lavapipe)"),
    );
    let mut tess = Tessellator::new(ctx).unwrap();
    let mut r = Lcg(11);
    let mut curves: Vec<Curve> = hard_curves().into_iter().map(|(_, c)| c).collect();
    for _ in 0..300 {
        curves.push(Curve::bezier(r.points(4, 3, 1.0)).unwrap());
    }
    // Every degree of the low-degree kernel, polynomial and rational, 2D and 3D.
    for k in 0..60 {
        let dim = 2 + k % 2;
        curves.push(Curve::bezier(r.points(2, dim, 1.0)).unwrap());
        curves.push(Curve::bezier(r.points(3, dim, 1.0)).unwrap());
        let w: Vec<f64> = (0..3).map(|_| r.range(0.1, 5.0)).collect();
        curves.push(Curve::rational_bezier(r.points(3, dim, 1.0), w).unwrap());
        let w: Vec<f64> = (0..4).map(|_| r.range(0.1, 5.0)).collect();
        curves.push(Curve::rational_bezier(r.points(4, dim, 1.0), w).unwrap());
    }
    // The general kernel's points written out for every degree: a few of its low ones,
    // polynomial and rational (the hard set has degrees 9 and 15).
    for k in 0..12 {
        let (dim, points) = (2 + k % 2, [5, 6, 8][k % 3]);
        curves.push(Curve::bezier(r.points(points, dim, 1.0)).unwrap());
        let w: Vec<f64> = (0..points).map(|_| r.range(0.1, 5.0)).collect();
        curves.push(Curve::rational_bezier(r.points(points, dim, 1.0), w).unwrap());
    }
    for precision in [Precision::F32, Precision::F64] {
        for rel in [1e-2, 1e-3] {
            let fits = |c: &Curve| {
                let m = match precision {
                    Precision::F32 => adaptive::margin::<f32>(&c.to_bezier_pieces().pieces),
                    Precision::F64 => adaptive::margin::<f64>(&c.to_bezier_pieces().pieces),
                };
                2.0 * m < rel * size(c)
            };
            let batch: Vec<Curve> = curves.iter().filter(|c| fits(c)).cloned().collect();
            let tolerance = packing_adaptive::Tolerance::PerCurve(
                batch.iter().map(|c| rel * size(c)).collect(),
            );
            let options = packing_adaptive::AdaptiveOptions {
                precision,
                tolerance: tolerance.clone(),
            };
            let out = tess.tessellate_adaptive(&batch, &options).unwrap();
            let cpu: Vec<[f64; 4]> = match precision {
                Precision::F32 => counterparts::adaptive::emit_cpu::<f32>(&batch, &tolerance)
                    .unwrap()
                    .iter()
                    .map(|v| v.map(f64::from))
                    .collect(),
                Precision::F64 => {
                    counterparts::adaptive::emit_cpu::<f64>(&batch, &tolerance).unwrap()
                }
            };
            let t = &out.tessellation;
            assert_eq!(
                t.params.len(),
                cpu.len(),
                "{precision:?} {rel:e}: vertex count"
            );
            for (k, v) in cpu.iter().enumerate() {
                let gpu = [t.points[k].x, t.points[k].y, t.points[k].z, t.params[k]];
                assert_eq!(gpu, *v, "{precision:?} {rel:e}: vertex {k}");
            }
        }
    }
}

/// Random cubics (some 3D), quintics and conics, for every kernel, for the reuse and
/// stored-parameter tests.
fn mixed_batch(seed: u64, n: usize) -> Vec<Curve> {
    let mut r = Lcg(seed);
    (0..n)
        .map(|k| match k % 7 {
            5 => Curve::bezier(r.points(6, 2, 1.0)).unwrap(),
            6 => {
                Curve::rational_bezier(r.points(3, 2, 1.0), vec![1.0, 0.5 + r.next(), 1.0]).unwrap()
            }
            _ => Curve::bezier(r.points(4, 2 + k % 2, 1.0)).unwrap(),
        })
        .collect()
}

fn uniform_options(rel: f64, curves: &[Curve]) -> packing_adaptive::AdaptiveOptions {
    packing_adaptive::AdaptiveOptions {
        precision: Precision::F32,
        tolerance: packing_adaptive::Tolerance::PerCurve(
            curves.iter().map(|c| rel * size(c)).collect(),
        ),
    }
}

fn validated_tessellator() -> Tessellator {
    let ctx = Arc::new(
        GpuContext::new(&ContextOptions {
            device: None,
            validation: Some(true),
            ..Default::default()
        })
        .expect("a Vulkan device (lavapipe)"),
    );
    Tessellator::new(ctx).unwrap()
}

/// The buffers kept in the Tessellator between calls give the same vertices and draws as
/// fresh ones, for batches growing, shrinking and growing past what was kept.
#[test]
fn reused_buffers_give_what_fresh_ones_give() {
    let mut kept = validated_tessellator();
    let mut bytes = Vec::new();
    for (seed, n, rel) in [
        (1u64, 200usize, 1e-3),
        (2, 30, 1e-2),
        (3, 200, 1e-4),
        (1, 200, 1e-3),
        (4, 700, 1e-3),
        (5, 1, 1e-3),
    ] {
        let curves = mixed_batch(seed, n);
        let options = uniform_options(rel, &curves);
        let reused = kept.tessellate_adaptive(&curves, &options).unwrap();
        bytes.push(kept.adaptive_buffer_bytes());
        let mut fresh_tess = validated_tessellator();
        let fresh = fresh_tess.tessellate_adaptive(&curves, &options).unwrap();
        let t = (&reused.tessellation, &fresh.tessellation);
        assert_eq!(
            t.0.first, t.1.first,
            "{n} curves at {rel:e}: first vertices"
        );
        assert_eq!(t.0.count, t.1.count, "{n} curves at {rel:e}: counts");
        assert_eq!(t.0.params, t.1.params, "{n} curves at {rel:e}: parameters");
        assert_eq!(t.0.points, t.1.points, "{n} curves at {rel:e}: points");
        assert_eq!(reused.draws, fresh.draws, "{n} curves at {rel:e}: draws");
        let cpu = counterparts::adaptive::emit_cpu::<f32>(&curves, &options.tolerance).unwrap();
        assert_eq!(cpu.len(), t.0.params.len());
    }
    kept.check_validation().unwrap();
    // Kept buffers only grow, and only when a batch needs more.
    assert!(bytes.windows(2).all(|w| w[0] <= w[1]), "{bytes:?}");
    assert_eq!(bytes[3], bytes[2], "a batch that fits allocates nothing");
    kept.release_adaptive_buffers();
    assert_eq!(kept.adaptive_buffer_bytes(), 0);
    let curves = mixed_batch(6, 50);
    let out = kept.tessellate_adaptive(&curves, &uniform_options(1e-3, &curves));
    assert!(out.is_ok() && kept.adaptive_buffer_bytes() > 0);
}

/// `tessellate_adaptive_on_device` runs the same passes without the read back: the same
/// per-curve layout as `tessellate_adaptive`, the output where `adaptive_device_output` says, for batches of
/// both kernels and for none.
#[test]
fn on_device_runs_lay_out_what_read_back_runs_do() {
    let mut tess = validated_tessellator();
    for (seed, n, rel) in [(7u64, 300usize, 1e-3), (8, 1, 1e-2)] {
        let curves = mixed_batch(seed, n);
        let options = uniform_options(rel, &curves);
        let read = tess.tessellate_adaptive(&curves, &options).unwrap();
        let run = tess
            .tessellate_adaptive_on_device(&curves, &options)
            .unwrap();
        let t = &read.tessellation;
        let widen = |v: &[u32]| v.iter().map(|&x| x as usize).collect::<Vec<_>>();
        assert_eq!(
            widen(&run.curve_first),
            t.first,
            "{n} curves: first vertices"
        );
        assert_eq!(widen(&run.curve_count), t.count, "{n} curves: counts");
        assert_eq!(run.device.vertices as usize, t.params.len());
        assert_eq!(run.device.draw_count as usize, n);
        assert_eq!(run.device.draw_count_offset, 16 * n as u64);
        assert_eq!(run.device.vertex_stride, 16);
        assert_eq!(run.clamped, read.clamped);
        let first_draws: Vec<(u32, u32, u32)> = read
            .draws
            .iter()
            .map(|d| (d.first_vertex, d.vertex_count, d.first_instance))
            .collect();
        let expected: Vec<(u32, u32, u32)> = (0..n)
            .map(|i| (run.curve_first[i], run.curve_count[i], i as u32))
            .collect();
        assert_eq!(
            first_draws, expected,
            "{n} curves: the draws name the same ranges"
        );
        // The run borrows `tess` until its last use: compare its handles after it.
        let handles = |d: &gpu_adaptive::AdaptiveDeviceOutput| {
            (
                d.positions,
                d.vertex_stride,
                d.vertices,
                d.draws,
                d.draw_count,
                d.draw_count_offset,
            )
        };
        let on_device = handles(&run.device);
        assert_eq!(
            tess.adaptive_device_output().as_ref().map(handles),
            Some(on_device)
        );
    }
    let none = tess.tessellate_adaptive_on_device(&[], &uniform_options(1e-3, &[]));
    let none = none.unwrap();
    assert_eq!((none.device.vertices, none.device.draw_count), (0, 0));
    assert!(none.curve_first.is_empty());
    assert_eq!(
        tess.adaptive_device_output(),
        None,
        "no output after an empty batch"
    );
    tess.check_validation().unwrap();
}

/// The scan kernel alone against its CPU counterpart, at sizes of one, two and three
/// levels and at the block edges.
#[test]
fn scan_matches_its_cpu_counterpart() {
    let mut tess = validated_tessellator();
    let block = packing_adaptive::SCAN_BLOCK as usize;
    let mut r = Lcg(3);
    for n in [1, 5, block - 1, block, block + 1, 70_000, block * block + 3] {
        let values: Vec<u32> = (0..n).map(|_| (r.next() * 60.0) as u32).collect();
        let gpu = tess.exclusive_scan(&values).unwrap();
        assert_eq!(
            gpu,
            counterparts::scan::exclusive_scan_cpu(&values),
            "{n} values"
        );
    }
    // Sums past 2³² wrap as the kernel's adds do.
    let values = vec![u32::MAX / 2; 5];
    let gpu = tess.exclusive_scan(&values).unwrap();
    assert_eq!(gpu, counterparts::scan::exclusive_scan_cpu(&values));
}

/// The emitting pass evaluates the vertices at the parameters the counting pass stored, or
/// walks again when a piece's walk outgrew its room; both give the counterpart's vertices
/// bit for bit, in both precisions.
#[test]
fn stored_parameters_and_second_walk_match_the_counterpart() {
    let mut tess = validated_tessellator();
    let curves = mixed_batch(9, 150);
    for precision in [Precision::F32, Precision::F64] {
        let mut options = uniform_options(1e-3, &curves);
        options.precision = precision;
        let full = tess.tessellate_adaptive(&curves, &options).unwrap();
        // No room, some room (a mix of both paths in one dispatch), and all of it.
        for most in [0u32, 5, 12, u32::MAX] {
            let out = tess
                .tessellate_adaptive_with_room(&curves, &options, most)
                .unwrap();
            let cpu: Vec<[f64; 4]> = match precision {
                Precision::F32 => counterparts::adaptive::emit_cpu_with_most::<f32>(
                    &curves,
                    &options.tolerance,
                    most,
                )
                .unwrap()
                .iter()
                .map(|v| v.map(f64::from))
                .collect(),
                Precision::F64 => counterparts::adaptive::emit_cpu_with_most::<f64>(
                    &curves,
                    &options.tolerance,
                    most,
                )
                .unwrap(),
            };
            let t = &out.tessellation;
            assert_eq!(t.params.len(), cpu.len(), "{precision:?}, room {most}");
            for (k, v) in cpu.iter().enumerate() {
                let gpu = [t.points[k].x, t.points[k].y, t.points[k].z, t.params[k]];
                assert_eq!(gpu, *v, "{precision:?}, room {most}: vertex {k}");
            }
            assert_eq!(
                t.params, full.tessellation.params,
                "{precision:?}, room {most}"
            );
            assert_eq!(
                t.points, full.tessellation.points,
                "{precision:?}, room {most}"
            );
            assert_eq!(out.draws, full.draws, "{precision:?}, room {most}");
        }
    }
    tess.check_validation().unwrap();
}

#[test]
fn weights_of_any_magnitude_tessellate_on_the_gpu() {
    // All weights 1e-300 (or 2^-1000) describe the curve that weights of 1 do; in f32 they
    // used to round to zero ("the device ended the adaptive kernel's loop early").
    let mut tess = validated_tessellator();
    let points = vec![p2(1.0, 0.0), p2(1.0, 1.0), p2(0.0, 1.0)];
    let knots = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    let curves_with = |s: f64| {
        let w = vec![s, s * std::f64::consts::FRAC_1_SQRT_2, s];
        vec![
            Curve::rational_bezier(points.clone(), w.clone()).unwrap(),
            Curve::nurbs(2, knots.clone(), points.clone(), w).unwrap(),
        ]
    };
    let options = |curves: &[Curve]| uniform_options(1e-4, curves);
    let unit = curves_with(1.0);
    let reference = tess.tessellate_adaptive(&unit, &options(&unit)).unwrap();
    for scale in [1e-300, 2f64.powi(-1000), 1e140] {
        let curves = curves_with(scale);
        let out = tess
            .tessellate_adaptive(&curves, &options(&curves))
            .unwrap();
        tess.check_validation().unwrap();
        if scale.log2().fract() == 0.0 {
            // A power of two changes no bit.
            assert_eq!(out.tessellation, reference.tessellation, "× {scale:e}");
        }
        for (i, c) in curves.iter().enumerate() {
            let r = out.tessellation.range(i);
            check_polyline(
                &format!("weights × {scale:e}, curve {i}"),
                c,
                1e-4 * size(c),
                &out.tessellation.params[r.clone()],
                &out.tessellation.points[r],
                1e-6,
                2f64.powi(-23),
            );
        }
    }
    // Weights whose ratio f32 cannot hold are refused, naming the curve and the weight.
    let wide = vec![Curve::rational_bezier(points.clone(), vec![1e30, 1.0, 1e-30]).unwrap()];
    let e = tess
        .tessellate_adaptive(&wide, &options(&wide))
        .unwrap_err();
    assert!(
        matches!(
            e,
            curvetess::gpu::Error::Pack(curvetess::packing::batch::PackError::WeightRange {
                curve: 0,
                index: 2,
                ..
            })
        ),
        "{e:?}"
    );
}

#[test]
fn f32_refuses_what_it_cannot_square_and_f64_meets_the_tolerance() {
    // A Hermite curve at 1e-30 with a tolerance of 1e-33: f32's squared lengths underflow
    // to zero there (3 vertices, the tolerance missed 32–179×), so f32 refuses it; f64
    // meets it. Coordinates of 3e30 overflow f32's squares: refused too.
    let mut tess = validated_tessellator();
    let tiny = Curve::hermite(
        vec![0.0, 1.0],
        vec![p2(0.0, 0.0), p2(1e-30, 1e-30)],
        vec![p2(3e-30, 0.0), p2(0.0, 3e-30)],
    )
    .unwrap();
    let huge = Curve::bezier(vec![p2(0.0, 0.0), p2(1e30, 2e30), p2(3e30, 0.0)]).unwrap();
    for (curve, tol, what) in [
        (&tiny, 1e-33, "the tolerance"),
        (&huge, 1e27, "the largest coordinate"),
    ] {
        let one = std::slice::from_ref(curve);
        let f32_options = packing_adaptive::AdaptiveOptions {
            precision: Precision::F32,
            tolerance: packing_adaptive::Tolerance::Uniform(tol),
        };
        let e = tess.tessellate_adaptive(one, &f32_options).unwrap_err();
        assert!(
            matches!(
                &e,
                curvetess::gpu::Error::Adaptive(adaptive::AdaptiveError::OutOfRange {
                    curve: 0,
                    what: w,
                    precision: "f32",
                    ..
                }) if *w == what
            ),
            "{e:?}"
        );
        let f64_options = packing_adaptive::AdaptiveOptions {
            precision: Precision::F64,
            tolerance: packing_adaptive::Tolerance::Uniform(tol),
        };
        let out = tess.tessellate_adaptive(one, &f64_options).unwrap();
        let t = &out.tessellation;
        check_polyline(
            what,
            curve,
            tol,
            &t.params,
            &t.points,
            1e-12 * size(curve),
            2f64.powi(-52),
        );
    }
}

#[test]
fn curves_of_a_hundred_thousand_pieces_meet_the_tolerance_on_the_gpu() {
    // One invocation walks one piece, so a curve's piece count only sizes the dispatch: a
    // cubic B-spline of 10^5 spans (x = i, y = sin(i/10)) meets the tolerance everywhere,
    // next to a short curve, in f64 and (with a tolerance above f32's margin at x = 10^5)
    // in f32.
    let mut tess = validated_tessellator();
    let n: usize = 100_003;
    let points: Vec<Vec<f64>> = (0..n)
        .map(|i| p2(i as f64, (i as f64 / 10.0).sin()))
        .collect();
    let knots: Vec<f64> = (0..n + 4)
        .map(|k: usize| k.saturating_sub(3).min(n - 3) as f64)
        .collect();
    let curves = vec![
        Curve::bspline(3, knots, points).unwrap(),
        Curve::bezier(vec![p2(0.0, 0.0), p2(1.0, 2.0), p2(3.0, 0.0)]).unwrap(),
    ];
    for (precision, tol, on_curve, slack) in [
        (Precision::F64, 1e-3, 1e-8, 2f64.powi(-52)),
        (Precision::F32, 1.0, 0.1, 2f64.powi(-23)),
    ] {
        let options = packing_adaptive::AdaptiveOptions {
            precision,
            tolerance: packing_adaptive::Tolerance::Uniform(tol),
        };
        let out = tess.tessellate_adaptive(&curves, &options).unwrap();
        tess.check_validation().unwrap();
        assert!(out.clamped.is_empty());
        let t = &out.tessellation;
        assert!(t.count[0] > n / 2, "{precision:?}: {} vertices", t.count[0]);
        for (i, c) in curves.iter().enumerate() {
            let r = t.range(i);
            check_polyline(
                &format!("{precision:?} curve {i}"),
                c,
                tol,
                &t.params[r.clone()],
                &t.points[r],
                on_curve,
                slack,
            );
        }
    }
}

/// A call whose output one storage-buffer binding cannot hold is split into halves and
/// appended: the same vertices, counts and clamp notes as one call, draws that point at
/// the appended vertices and name their curves; one curve alone too large is refused,
/// named by the typed error. The binding is made small here so a small batch needs it.
#[test]
fn calls_too_large_for_one_binding_are_split() {
    use curvetess::packing::batch::PackError;
    let mut tess = validated_tessellator();
    let curves = mixed_batch(11, 300);
    let options = uniform_options(1e-4, &curves);
    let whole = tess.tessellate_adaptive(&curves, &options).unwrap();
    let bytes = whole.tessellation.params.len() as u64 * 16;
    for parts in [2u64, 5, 33] {
        tess.limit_adaptive_output_range(Some(bytes / parts));
        let split = tess.tessellate_adaptive(&curves, &options).unwrap();
        let (a, b) = (&split.tessellation, &whole.tessellation);
        assert_eq!(a.first, b.first, "{parts}: first vertices");
        assert_eq!(a.count, b.count, "{parts}: counts");
        assert_eq!(a.params, b.params, "{parts}: parameters");
        assert_eq!(a.points, b.points, "{parts}: points");
        assert_eq!(a.dims, b.dims, "{parts}: dimensions");
        assert_eq!(split.draws, whole.draws, "{parts}: draws");
        assert_eq!(split.draw_count, whole.draw_count);
        assert_eq!(split.clamped, whole.clamped);
    }
    // The largest curve's vertices alone exceed the range: refused, typed.
    let most = *whole.tessellation.count.iter().max().unwrap() as u64;
    tess.limit_adaptive_output_range(Some(most * 16 - 16));
    match tess.tessellate_adaptive(&curves, &options) {
        Err(curvetess::gpu::Error::Pack(PackError::AdaptiveOutputTooLarge { bytes, max })) => {
            assert!(bytes > max, "{bytes} {max}");
        }
        other => panic!("{:?}", other.map(|o| o.tessellation.params.len())),
    }
    tess.limit_adaptive_output_range(None);
    tess.check_validation().unwrap();
}

/// `record_adaptive` records both passes into a command buffer of the caller's: with room
/// for all, the same vertices and draws as `tessellate_adaptive`; with room for half, every
/// curve that fits complete and in place, every other one an empty draw and no vertex, and
/// the status saying how many vertices the batch needs and how many curves did not fit;
/// recorded again with that capacity, complete.
#[test]
fn recorded_calls_fill_what_fits_and_say_what_is_needed() {
    use ash::vk;
    use curvetess::gpu::memory::GpuBuffer;
    use curvetess::packing::adaptive::DrawIndirect;
    let mut tess = validated_tessellator();
    let ctx = tess.context().clone();
    let curves = mixed_batch(11, 120);
    let options = uniform_options(1e-3, &curves);
    let read = tess.tessellate_adaptive(&curves, &options).unwrap();
    let total = read.tessellation.params.len() as u64;
    let device = ctx.device();
    let (_, family) = ctx.queue();
    // SAFETY: plain creation on the context's device; destroyed at the end of the test.
    let (pool, fence) = unsafe {
        let pool = device
            .create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(family)
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )
            .unwrap();
        (
            pool,
            device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .unwrap(),
        )
    };
    // SAFETY: as above.
    let cmd = unsafe {
        device
            .allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .command_buffer_count(1),
            )
            .unwrap()[0]
    };
    let draw_bytes = 16 * curves.len() as u64 + 4;
    let staging = GpuBuffer::new(
        &ctx,
        "copies",
        16 * total + draw_bytes,
        vk::BufferUsageFlags::TRANSFER_DST,
        gpu_allocator::MemoryLocation::GpuToCpu,
    )
    .unwrap();
    for capacity in [total, total / 2, total] {
        // SAFETY: `cmd` is reset and recorded here, submitted and waited for before the
        // recorded call is dropped; the staging buffer outlives the submission.
        let (status, vertices, draws) = unsafe {
            device.reset_fences(&[fence]).unwrap();
            ctx.begin_one_time(cmd).unwrap();
            let recorded = tess
                .record_adaptive(&curves, &options, capacity, cmd)
                .unwrap();
            let out = recorded.device();
            assert_eq!(
                (out.vertices, out.draw_count),
                (capacity, curves.len() as u32)
            );
            let (src_stage, src_access, _, _) = gpu_adaptive::INDIRECT_DRAW_BARRIER;
            device.cmd_pipeline_barrier(
                cmd,
                src_stage,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[vk::MemoryBarrier::default()
                    .src_access_mask(src_access)
                    .dst_access_mask(vk::AccessFlags::TRANSFER_READ)],
                &[],
                &[],
            );
            let copy = |dst_offset, size| vk::BufferCopy {
                src_offset: 0,
                dst_offset,
                size,
            };
            if capacity > 0 {
                device.cmd_copy_buffer(
                    cmd,
                    out.positions,
                    staging.buffer(),
                    &[copy(0, 16 * capacity)],
                );
            }
            let at = 16 * total;
            device.cmd_copy_buffer(cmd, out.draws, staging.buffer(), &[copy(at, draw_bytes)]);
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ)],
                &[],
                &[],
            );
            ctx.end_and_submit(cmd, fence).unwrap();
            device.wait_for_fences(&[fence], true, u64::MAX).unwrap();
            let status = recorded.status();
            drop(recorded);
            let bytes = staging.mapped().unwrap();
            let vertices: Vec<[f32; 4]> =
                bytemuck::pod_collect_to_vec(&bytes[..(16 * capacity) as usize]);
            let draws: Vec<DrawIndirect> =
                bytemuck::pod_collect_to_vec(&bytes[at as usize..(at + draw_bytes - 4) as usize]);
            let count =
                bytemuck::pod_read_unaligned::<u32>(&bytes[(at + draw_bytes - 4) as usize..]);
            assert_eq!(count as usize, curves.len(), "the draw count");
            (status, vertices, draws)
        };
        tess.check_validation().unwrap();
        let t = &read.tessellation;
        let fits: Vec<bool> = (0..curves.len())
            .map(|i| (t.first[i] + t.count[i]) as u64 <= capacity)
            .collect();
        let not_fitted = fits.iter().filter(|&&f| !f).count() as u32;
        assert_eq!(status.needed_vertices, total, "capacity {capacity}");
        assert_eq!(status.curves_not_fitted, not_fitted, "capacity {capacity}");
        assert_eq!(status.is_complete(), capacity == total);
        assert!(status.loop_limited.is_none() && status.clamped == read.clamped);
        if capacity < total {
            assert!(not_fitted > 0 && not_fitted < curves.len() as u32);
        }
        for (i, &fit) in fits.iter().enumerate() {
            if !fit {
                let empty = DrawIndirect {
                    vertex_count: 0,
                    instance_count: 1,
                    first_vertex: 0,
                    first_instance: i as u32,
                };
                assert_eq!(draws[i], empty, "curves[{i}] past capacity {capacity}");
                continue;
            }
            assert_eq!(
                draws[i], read.draws[i],
                "curves[{i}] at capacity {capacity}"
            );
            for v in t.range(i) {
                let p = t.points[v];
                let want = [p.x as f32, p.y as f32, p.z as f32, t.params[v] as f32];
                assert_eq!(
                    vertices[v], want,
                    "curves[{i}] vertex {v} at capacity {capacity}"
                );
            }
        }
    }
    // Room the device's bindings cannot hold is refused before anything is recorded.
    // SAFETY: the refused call records nothing; `cmd` is recording for it and ended below.
    unsafe {
        ctx.begin_one_time(cmd).unwrap();
        let huge = tess.record_adaptive(&curves, &options, u64::MAX / 64, cmd);
        assert!(matches!(
            huge,
            Err(curvetess::gpu::Error::Pack(
                curvetess::packing::batch::PackError::AdaptiveOutputTooLarge { .. }
            ))
        ));
        drop(huge);
        device.end_command_buffer(cmd).unwrap();
        device.destroy_fence(fence, None);
        device.destroy_command_pool(pool, None);
    }
}
