//! The GPU kernels on a real Vulkan device (lavapipe in CI), under the validation layer,
//! against the f64 CPU reference evaluated at the kernel's own parameter t.
//!
//! Error bound asserted for every vertex and coordinate (u = 2⁻²⁴ for f32, 2⁻⁵³ for f64):
//!
//! `|p_gpu − p(t)| ≤ 8·(n+1)·u·S·κ`
//!
//! - `n` the degree, `S` the largest coordinate magnitude of the (projected) control
//!   points the kernel evaluates: de Casteljau and de Boor are backward stable with error
//!   about `2n·u·S`, and rounding the control points to f32 adds `u·S`;
//! - `κ = 1 + W·max|t| / h_min` the parameter conditioning: the kernel forms the local
//!   parameter `(t − t_i)/(t_{i+1} − t_i)` (or de Boor's ratios) from knots rounded to the
//!   kernel's precision, an error of about `u·max|t|/h_min` in the local parameter that the
//!   derivative (at most `2n·S` per unit, `W` times more for rational curves, `W` the weight
//!   ratio `max w / min w`) turns into position error. `h_min` is the shortest non-empty
//!   piece or knot span. A (rational) Bézier curve is one piece on [0, 1] whose local
//!   parameter is t itself: κ = 1, and the bound is the plain `8·(n+1)·u·max|P_i|`.
//!
//! Derivatives are checked with the same form, `S` then being the largest coordinate of the
//! derivative's control points (`n·|Δb|/h`, and for d2 `n(n−1)·|Δ²b|/h²`), times κ once more
//! for the extra rounded span they divide by, and rational curves by `W` (the quotient
//! rule).
//!
//! No Vulkan device makes these tests fail, never skip.

use curvetess::counterparts as kernels;
use curvetess::gpu::{ContextOptions, GpuContext, TessellateOptions, Tessellator};
use curvetess::packing::batch;
use curvetess::packing::interface::Mapping;
use curvetess::real::Precision;
use curvetess::{Curve, CurveKind};
use glam::{DVec3, DVec4};
use std::sync::{Arc, OnceLock};

mod common;
use common::{Lcg, knots, test_curves};

/// One validated context for the whole test binary (creating instances is slow).
fn context() -> Arc<GpuContext> {
    static CTX: OnceLock<Arc<GpuContext>> = OnceLock::new();
    CTX.get_or_init(|| {
        let ctx = GpuContext::new(&ContextOptions {
            device: None,
            validation: Some(true),
            ..Default::default()
        })
        .unwrap_or_else(|e| {
            panic!("these tests need a Vulkan device (lavapipe: mesa-vulkan-drivers): {e}")
        });
        assert!(ctx.validation_enabled());
        Arc::new(ctx)
    })
    .clone()
}

/// Bound data of one curve: (degree, S for positions, S for d1, S for d2, κ, weight ratio).
fn bound_data(curve: &Curve) -> (usize, f64, f64, f64, f64, f64) {
    let pieces = curve.to_bezier_pieces();
    let (mut s0, mut s1, mut s2) = (0.0f64, 0.0f64, 0.0f64);
    let project = |h: &DVec4| h.truncate() / h.w;
    let mut n = 1;
    let mut h_min = f64::INFINITY;
    for (piece, w) in pieces.pieces.iter().zip(pieces.breaks.windows(2)) {
        let h = w[1] - w[0];
        h_min = h_min.min(h);
        n = piece.len() - 1;
        let pts: Vec<DVec3> = piece.iter().map(project).collect();
        for p in &pts {
            s0 = s0.max(p.abs().max_element());
        }
        for d in pts.windows(2) {
            s1 = s1.max(((d[1] - d[0]) * n as f64 / h).abs().max_element());
        }
        for d in pts.windows(3) {
            s2 = s2.max(
                ((d[2] - d[1] * 2.0 + d[0]) * (n * n.saturating_sub(1)) as f64 / (h * h))
                    .abs()
                    .max_element(),
            );
        }
    }
    if let Some(k) = curve.knots() {
        // de Boor's ratios divide by knot spans.
        for w in k.windows(2) {
            if w[1] > w[0] {
                h_min = h_min.min(w[1] - w[0]);
            }
        }
    }
    let (a, b) = curve.domain();
    let ratio = curve.weights().map_or(1.0, |w| {
        let (lo, hi) = w.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        hi / lo
    });
    // A rational curve moves up to `ratio` times faster per unit of local parameter than its
    // control polygon (R'(0) = n·(w1/w0)·(b1 − b0)), so parameter rounding costs that much more.
    // A single piece on [0, 1] takes t itself as local parameter: no conditioning term.
    let single_unit_piece = pieces.breaks == [0.0, 1.0] && curve.knots().is_none();
    let kappa = if single_unit_piece {
        1.0
    } else {
        1.0 + ratio * a.abs().max(b.abs()).max(1.0) / h_min
    };
    (n, s0, s1, s2, kappa, ratio)
}

struct Worst {
    ratio: [f64; 3],
}

/// Tessellates on the GPU and checks every vertex against the reference; returns the worst
/// error / bound ratio for positions, d1, d2.
fn check(
    curves: &[Curve],
    samples: &[u32],
    precision: Precision,
    mapping: Mapping,
    derivatives: u8,
) -> Worst {
    let ctx = context();
    let mut tess = Tessellator::new(ctx).unwrap();
    let options = TessellateOptions {
        precision,
        derivatives,
        mapping: Some(mapping),
        max_binding_bytes: None,
        max_allocation_bytes: None,
    };
    let out = tess.tessellate(curves, samples, &options).unwrap();
    let u = match precision {
        Precision::F32 => 2f64.powi(-24),
        Precision::F64 => 2f64.powi(-53),
    };
    let mut worst = Worst { ratio: [0.0; 3] };
    for (i, c) in curves.iter().enumerate() {
        let (n, s0, s1, s2, kappa, weights) = bound_data(c);
        let base = 8.0 * (n as f64 + 1.0) * u * kappa;
        let bounds = [
            base * s0,
            base * kappa * weights * s1.max(s0),
            base * kappa * kappa * weights * weights * s2.max(s1).max(s0),
        ];
        assert_eq!(out.count[i], samples[i] as usize);
        for v in out.range(i) {
            let t = out.params[v];
            // t lies in the domain up to the rounding of its ends to the kernel's precision.
            let (a, b) = c.domain();
            let slack = 2.0 * u * a.abs().max(b.abs());
            assert!(
                t >= a - slack && t <= b + slack,
                "curves[{i}]: t = {t} outside [{a}, {b}]"
            );
            let d = c.eval_derivs(t);
            let got = [
                Some(out.points[v]),
                out.d1.get(v).copied(),
                out.d2.get(v).copied(),
            ];
            let want = [d.point, d.d1, d.d2];
            for k in 0..3 {
                let Some(g) = got[k] else { continue };
                let err = (g - want[k]).abs().max_element();
                let ratio = err / bounds[k];
                worst.ratio[k] = worst.ratio[k].max(ratio);
                assert!(
                    err <= bounds[k],
                    "curves[{i}] ({}, degree {n}) {precision:?} {mapping:?} {}: |{g:?} − {:?}| = {err:e} > bound {:e} at t = {t}",
                    c.kind(),
                    ["point", "d1", "d2"][k],
                    want[k],
                    bounds[k]
                );
            }
        }
    }
    worst
}

#[test]
fn every_kind_and_degree_within_the_f32_bound_both_mappings() {
    let curves = test_curves(1);
    let samples: Vec<u32> = (0..curves.len())
        .map(|i| 17 + (i as u32 * 7) % 50)
        .collect();
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        let w = check(&curves, &samples, Precision::F32, mapping, 2);
        println!(
            "f32 {mapping:?}: worst error/bound point {:.3} d1 {:.3} d2 {:.3}",
            w.ratio[0], w.ratio[1], w.ratio[2]
        );
    }
}

#[test]
fn every_kind_and_degree_within_the_f64_bound() {
    let curves = test_curves(2);
    let samples: Vec<u32> = (0..curves.len()).map(|i| 9 + (i as u32 * 5) % 40).collect();
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        let w = check(&curves, &samples, Precision::F64, mapping, 2);
        println!(
            "f64 {mapping:?}: worst error/bound point {:.3} d1 {:.3} d2 {:.3}",
            w.ratio[0], w.ratio[1], w.ratio[2]
        );
    }
}

#[test]
fn gpu_matches_its_cpu_counterpart() {
    // Same inputs, same arithmetic: the kernels and src/gpu/kernels.rs agree to a few ulps
    // (only fused multiply-adds may differ).
    let curves = test_curves(3);
    let samples: Vec<u32> = (0..curves.len()).map(|i| 5 + i as u32 % 30).collect();
    let packed = batch::pack::<f32>(&curves, &samples).unwrap();
    let cpu = kernels::run_batch(&packed, 2);
    let mut tess = Tessellator::new(context()).unwrap();
    let mut job = tess
        .prepare_packed(
            &packed,
            &TessellateOptions {
                derivatives: 2,
                ..Default::default()
            },
        )
        .unwrap();
    tess.submit(&mut job, true).unwrap();
    let gpu = job.read_back::<f32>().unwrap();
    tess.check_validation().unwrap();
    let ulps = |a: f32, b: f32| {
        let scale = a.abs().max(b.abs()).max(f32::MIN_POSITIVE);
        ((a - b).abs() / (scale * f32::EPSILON)) as f64
    };
    let mut worst = 0.0f64;
    for (c, g) in cpu.positions.iter().zip(&gpu.positions) {
        assert_eq!(c[3], g[3], "the parameter t is computed identically");
        for k in 0..3 {
            worst = worst.max(ulps(c[k], g[k]).min(1e9));
        }
    }
    println!("worst position difference: {worst} ulps");
    // Cancellation can make the relative difference of a small coordinate large; bound it
    // against the curve's scale instead.
    for (i, c) in curves.iter().enumerate() {
        let (_, s0, _, _, kappa, _) = bound_data(c);
        let r = packed.records[packed.record_of_curve[i] as usize];
        for v in r.first_vertex..r.first_vertex + r.samples {
            let (a, b) = (cpu.positions[v as usize], gpu.positions[v as usize]);
            for k in 0..3 {
                assert!(
                    ((a[k] - b[k]).abs() as f64) <= 16.0 * f32::EPSILON as f64 * s0 * kappa,
                    "curves[{i}] vertex {v}: cpu {a:?} gpu {b:?}"
                );
            }
        }
    }
}

#[test]
fn gpu_matches_its_cpu_counterpart_with_fewer_outputs() {
    // The kernels pick a loop without derivative code when none are requested: positions
    // (and first derivatives, when only those are requested) still agree with the CPU
    // counterpart, on both mappings.
    let curves = test_curves(4);
    let samples: Vec<u32> = (0..curves.len()).map(|i| 5 + i as u32 % 30).collect();
    let packed = batch::pack::<f32>(&curves, &samples).unwrap();
    let mut tess = Tessellator::new(context()).unwrap();
    let ulps = |a: f32, b: f32| {
        let scale = a.abs().max(b.abs()).max(f32::MIN_POSITIVE);
        ((a - b).abs() / (scale * f32::EPSILON)) as f64
    };
    for derivatives in [0u8, 1] {
        let cpu = kernels::run_batch(&packed, derivatives);
        for mapping in [Mapping::PerCurve, Mapping::PerSample] {
            let options = TessellateOptions {
                derivatives,
                mapping: Some(mapping),
                ..Default::default()
            };
            let mut job = tess.prepare_packed(&packed, &options).unwrap();
            tess.submit(&mut job, true).unwrap();
            let gpu = job.read_back::<f32>().unwrap();
            tess.check_validation().unwrap();
            assert_eq!(gpu.first_derivatives.len(), cpu.first_derivatives.len());
            let worst = (cpu.positions.iter().zip(&gpu.positions))
                .flat_map(|(c, g)| (0..3).map(move |k| ulps(c[k], g[k]).min(1e9)))
                .fold(0.0f64, f64::max);
            println!(
                "{mapping:?} derivatives {derivatives}: worst position difference {worst} ulps"
            );
            for (i, c) in curves.iter().enumerate() {
                let (_, s0, _, _, kappa, _) = bound_data(c);
                let r = packed.records[packed.record_of_curve[i] as usize];
                let range = r.first_vertex as usize..(r.first_vertex + r.samples) as usize;
                let d1_scale = cpu
                    .first_derivatives
                    .get(range.clone())
                    .unwrap_or_default()
                    .iter()
                    .flat_map(|d| d[..3].iter().map(|x| x.abs()))
                    .fold(0.0f32, f32::max) as f64;
                for v in range {
                    let (a, b) = (cpu.positions[v], gpu.positions[v]);
                    assert_eq!(a[3], b[3], "curves[{i}] vertex {v}: the same t");
                    for k in 0..3 {
                        assert!(
                            ((a[k] - b[k]).abs() as f64) <= 16.0 * f32::EPSILON as f64 * s0 * kappa,
                            "curves[{i}] {mapping:?} d{derivatives} vertex {v}: cpu {a:?} gpu {b:?}"
                        );
                    }
                    if derivatives >= 1 {
                        let (a, b) = (cpu.first_derivatives[v], gpu.first_derivatives[v]);
                        for k in 0..3 {
                            assert!(
                                ((a[k] - b[k]).abs() as f64)
                                    <= 16.0 * f32::EPSILON as f64 * d1_scale * kappa,
                                "curves[{i}] {mapping:?} d1 vertex {v}: cpu {a:?} gpu {b:?}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn chunked_output_above_256_mib() {
    // 2.2 M vertices of 16 bytes per output buffer: positions and both derivatives are
    // 3 × 35 MB here; binding ranges are limited to 8 MiB to force many chunks, and one run
    // without the limit writes more than 256 MiB of positions.
    let ctx = context();
    let mut r = Lcg(9);
    let curves: Vec<Curve> = (0..2000)
        .map(|i| match i % 3 {
            0 => Curve::bezier(r.points(4, 3, 1.0)).unwrap(),
            1 => Curve::bspline(3, knots(&mut r, 8, 3, true, false), r.points(8, 3, 1.0)).unwrap(),
            _ => Curve::catmull_rom(r.points(6, 2, 1.0), 0.5).unwrap(),
        })
        .collect();
    let samples = vec![1100u32; curves.len()];
    let mut tess = Tessellator::new(ctx.clone()).unwrap();
    let options = TessellateOptions {
        derivatives: 2,
        max_binding_bytes: Some(8 << 20),
        ..Default::default()
    };
    let mut job = tess.prepare(&curves, &samples, &options).unwrap();
    assert!(
        job.dispatch_count() >= 6,
        "only {} dispatches",
        job.dispatch_count()
    );
    tess.submit(&mut job, true).unwrap();
    let out = job.to_tessellation().unwrap();
    tess.check_validation().unwrap();
    for (i, c) in curves.iter().enumerate().step_by(97) {
        for v in out.range(i).step_by(101) {
            let d = c.eval_derivs(out.params[v]);
            assert!(
                (d.point - out.points[v]).abs().max_element() < 1e-5,
                "curves[{i}]"
            );
        }
    }

    // More than 256 MiB of positions through the device's own limit (128 MiB on lavapipe).
    let big_samples = vec![8500u32; curves.len()];
    let mut job = tess
        .prepare(&curves, &big_samples, &TessellateOptions::default())
        .unwrap();
    let bytes = job.total_vertices() * job.vertex_stride();
    assert!(bytes > 256 << 20, "{bytes} bytes");
    if ctx.info().max_storage_buffer_range < bytes {
        assert!(job.dispatch_count() > 3);
    }
    tess.submit(&mut job, true).unwrap();
    let out = job.read_back::<f32>().unwrap();
    tess.check_validation().unwrap();
    // Samples from every chunk: every curve, first, middle and last vertex.
    for (i, c) in curves.iter().enumerate() {
        let first = job.curve_first()[i] as usize;
        for k in [0, 4249, 8499] {
            let p = out.positions[first + k];
            let want = c.eval(p[3] as f64);
            let got = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            assert!(
                (got - want).abs().max_element() < 1e-5,
                "curves[{i}] vertex {k}: {got:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn kernels_reject_what_they_cannot_evaluate() {
    let mut tess = Tessellator::new(context()).unwrap();
    let huge = Curve::bezier((0..40).map(|i| vec![i as f64, 0.0]).collect()).unwrap();
    let e = tess
        .prepare(&[huge], &[8], &TessellateOptions::default())
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "curves[0] (bezier): degree 39 is above the limit of 31 of the gpu and cpu-parallel backends"
    );
    let far = Curve::bezier(vec![vec![0.0, 0.0], vec![1e39, 1.0]]).unwrap();
    let e = tess
        .prepare(
            std::slice::from_ref(&far),
            &[8],
            &TessellateOptions::default(),
        )
        .err()
        .unwrap();
    assert!(e.to_string().contains("does not fit in f32"), "{e}");
    assert!(
        tess.prepare(
            &[far],
            &[8],
            &TessellateOptions {
                precision: Precision::F64,
                ..Default::default()
            }
        )
        .is_ok()
    );
    let close_knots = Curve::bspline(
        1,
        vec![0.0, 0.0, 1.0, 1.0 + 1e-12, 2.0, 2.0],
        vec![vec![0.0, 0.0]; 4],
    )
    .unwrap();
    let e = tess
        .prepare(&[close_knots], &[8], &TessellateOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("coincide in f32"), "{e}");
    tess.check_validation().unwrap();
}

/// A refused batch (a curve whose output exceeds one binding's range) leaves nothing
/// allocated: the context's live allocations are the same before and after, call after
/// call; and a job frees its buffers when dropped.
#[test]
fn refused_and_dropped_jobs_free_their_buffers() {
    // A context of its own: the shared one's live allocations change with the tests that
    // run beside this one.
    let ctx = Arc::new(
        GpuContext::new(&ContextOptions {
            validation: Some(true),
            ..Default::default()
        })
        .expect("a Vulkan device (lavapipe in CI)"),
    );
    let mut tess = Tessellator::new(ctx.clone()).unwrap();
    let curve = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap();
    let narrow = TessellateOptions {
        max_binding_bytes: Some(1024),
        ..Default::default()
    };
    let before = ctx.allocated_bytes();
    for _ in 0..3 {
        let e = tess
            .prepare(std::slice::from_ref(&curve), &[1000], &narrow)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("in one buffer binding"), "{e}");
        assert_eq!(ctx.allocated_bytes(), before, "after: {e}");
    }
    let job = tess
        .prepare(
            std::slice::from_ref(&curve),
            &[1000],
            &TessellateOptions::default(),
        )
        .unwrap();
    assert!(ctx.allocated_bytes() > before);
    drop(job);
    assert_eq!(ctx.allocated_bytes(), before);
    tess.check_validation().unwrap();
}

/// The pipeline cache is written when a context is dropped and read by the next context
/// on the same device; a damaged file is ignored (and named), then rewritten.
#[test]
fn the_pipeline_cache_persists_across_contexts() {
    use curvetess::gpu::pipeline_cache::CacheStatus;
    let dir = tempfile::tempdir().unwrap();
    let open = || {
        GpuContext::new(&ContextOptions {
            pipeline_cache_dir: Some(Some(dir.path().to_path_buf())),
            ..Default::default()
        })
        .map(Arc::new)
        .expect("a Vulkan device (install mesa-vulkan-drivers for lavapipe)")
    };
    let curve = Curve::bezier(vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 0.0]]).unwrap();
    let run = |ctx: &Arc<GpuContext>| {
        let mut tess = Tessellator::new(ctx.clone()).unwrap();
        let out = tess
            .tessellate(
                std::slice::from_ref(&curve),
                &[5],
                &TessellateOptions::default(),
            )
            .unwrap();
        assert_eq!(out.points.len(), 5);
    };
    let first = open();
    let path = match first.pipeline_cache_status() {
        CacheStatus::Empty(p) => p.clone(),
        other => panic!("a fresh directory holds no cache: {other:?}"),
    };
    run(&first);
    drop(first);
    assert!(path.exists(), "written on drop: {}", path.display());
    let second = open();
    assert_eq!(
        second.pipeline_cache_status(),
        &CacheStatus::Loaded(path.clone())
    );
    run(&second);
    drop(second);
    let mut damaged = std::fs::read(&path).unwrap();
    let last = damaged.len() - 1;
    damaged[last] ^= 1;
    std::fs::write(&path, damaged).unwrap();
    let third = open();
    assert!(
        matches!(third.pipeline_cache_status(), CacheStatus::Ignored(p, why) if *p == path && why.contains("damaged")),
        "{:?}",
        third.pipeline_cache_status()
    );
    run(&third);
    drop(third);
    assert_eq!(open().pipeline_cache_status(), &CacheStatus::Loaded(path));
}

#[test]
fn kind_coverage_of_the_test_set() {
    let curves = test_curves(1);
    for kind in CurveKind::ALL {
        assert!(curves.iter().any(|c| c.kind() == kind), "{kind}");
    }
}

#[test]
fn the_validation_layer_reports_into_the_tests() {
    // A deliberately invalid call (a zero-sized buffer) must surface as a message, or the
    // clean runs above would prove nothing.
    let ctx = GpuContext::new(&ContextOptions {
        device: None,
        validation: Some(true),
        ..Default::default()
    })
    .unwrap();
    let info = ash::vk::BufferCreateInfo::default()
        .size(0)
        .usage(ash::vk::BufferUsageFlags::STORAGE_BUFFER);
    // SAFETY: the call is invalid on purpose; the layer reports it before the driver sees
    // it, and the buffer (if any) is destroyed right away.
    unsafe {
        if let Ok(b) = ctx.device().create_buffer(&info, None) {
            ctx.device().destroy_buffer(b, None);
        }
    }
    let messages = ctx.take_validation_messages();
    assert!(
        messages
            .iter()
            .any(|m| m.contains("VUID-VkBufferCreateInfo-size")),
        "{messages:?}"
    );
}

#[test]
fn long_curves_are_complete_on_every_mapping() {
    // lavapipe silently ends loops once an invocation has run 65535 loop iterations; a
    // curve of 200,000 samples must still be complete (every vertex on the curve, in
    // order), for low and high degrees, on both mappings.
    let mut r = Lcg(11);
    let curves = vec![
        Curve::bezier(r.points(4, 2, 1.0)).unwrap(),
        Curve::bezier(r.points(32, 3, 1.0)).unwrap(),
        Curve::bspline(3, knots(&mut r, 9, 3, true, false), r.points(9, 2, 1.0)).unwrap(),
        Curve::bspline(15, knots(&mut r, 20, 15, true, false), r.points(20, 3, 1.0)).unwrap(),
    ];
    let samples = vec![200_000u32; curves.len()];
    let mut tess = Tessellator::new(context()).unwrap();
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        let options = TessellateOptions {
            mapping: Some(mapping),
            ..Default::default()
        };
        let out = tess.tessellate(&curves, &samples, &options).unwrap();
        for (i, c) in curves.iter().enumerate() {
            let range = out.range(i);
            let (a, b) = c.domain();
            // Every 13th vertex and the last hundred: a truncated loop leaves long runs wrong.
            for v in range.clone().step_by(13).chain(range.end - 100..range.end) {
                let expected_t = a + (b - a) * (v - range.start) as f64 / 199_999.0;
                assert!(
                    (out.params[v] - expected_t).abs() <= 1e-6 * (1.0 + b.abs()),
                    "curves[{i}] {mapping:?} vertex {}: t = {}",
                    v - range.start,
                    out.params[v]
                );
                let err = (c.eval(out.params[v]) - out.points[v]).abs().max_element();
                assert!(
                    err < 1e-4,
                    "curves[{i}] {mapping:?} vertex {}: off by {err}",
                    v - range.start
                );
            }
        }
    }
}

/// Runs `curves` on the GPU as one batch in precision `R` with `mapping` and checks every
/// vertex against the kernels' CPU counterpart: the same parameter t, and positions equal
/// up to a few roundings of the curve's largest coordinate (fused multiply-adds are the only
/// freedom the device has). A sample evaluated on the wrong piece or span, or not at all,
/// is off by the size of the curve.
fn check_counterpart<R: curvetess::real::Real + std::fmt::Debug>(
    curves: &[Curve],
    samples: &[u32],
    mapping: Mapping,
    scales: &[(usize, f64)],
) {
    let packed = batch::pack::<R>(curves, samples).unwrap();
    let cpu = kernels::run_batch(&packed, 0);
    let mut tess = Tessellator::new(context()).unwrap();
    let options = TessellateOptions {
        precision: if std::mem::size_of::<R>() == 4 {
            Precision::F32
        } else {
            Precision::F64
        },
        mapping: Some(mapping),
        ..Default::default()
    };
    let mut job = tess.prepare_packed(&packed, &options).unwrap();
    tess.submit(&mut job, true).unwrap();
    let gpu = job.read_back::<R>().unwrap();
    tess.check_validation().unwrap();
    let eps = if std::mem::size_of::<R>() == 4 {
        f32::EPSILON as f64
    } else {
        f64::EPSILON
    };
    let mut wrong = Vec::new();
    for (i, &(n, s0)) in scales.iter().enumerate() {
        let tol = 8.0 * (n as f64 + 1.0) * eps * s0;
        let r = packed.records[packed.record_of_curve[i] as usize];
        for v in r.first_vertex..r.first_vertex + r.samples {
            let (a, b) = (cpu.positions[v as usize], gpu.positions[v as usize]);
            // `all` with `<=` counts a NaN on either side as wrong.
            let close = (0..3).all(|k| (a[k].to_f64() - b[k].to_f64()).abs() <= tol);
            if a[3] != b[3] || !close {
                wrong.push(format!(
                    "curves[{i}] vertex {}: cpu {a:?} gpu {b:?}",
                    v - r.first_vertex
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{mapping:?}, {} wrong vertices, the first: {:#?}",
        wrong.len(),
        &wrong[..wrong.len().min(5)]
    );
}

/// Both precisions, both mappings, against the counterpart; and f64 on the per-curve
/// mapping against the f64 reference within the documented bound.
fn check_everywhere(curves: &[Curve], samples: &[u32]) {
    let scales = degrees_and_scales(curves);
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        check_counterpart::<f32>(curves, samples, mapping, &scales);
        check_counterpart::<f64>(curves, samples, mapping, &scales);
    }
    check(curves, samples, Precision::F64, Mapping::PerCurve, 2);
}

/// Per curve the degree and the largest coordinate of its Bézier points ([`bound_data`]).
fn degrees_and_scales(curves: &[Curve]) -> Vec<(usize, f64)> {
    curves
        .iter()
        .map(|c| {
            let (n, s0, ..) = bound_data(c);
            (n, s0)
        })
        .collect()
}

/// A clamped uniform knot vector on [0, spans] for `n` points of degree `p`.
fn uniform_knots(n: usize, p: usize) -> Vec<f64> {
    let spans = n - p;
    (0..n + p + 1)
        .map(|k| k.saturating_sub(p).min(spans) as f64)
        .collect()
}

#[test]
fn many_curves_of_hundreds_of_pieces_with_few_samples() {
    // Each invocation of the per-curve mapping covers a run of consecutive samples across
    // many records; with 2 or 3 samples a curve and hundreds of pieces each, a search that
    // walked the pieces one by one added up past lavapipe's loop budget, and lavapipe
    // silently ended the loops (574 of these 1,000 curves were wrong).
    let mut r = Lcg(21);
    let curves: Vec<Curve> = (0..1000)
        .map(|_| Curve::bspline(3, uniform_knots(300, 3), r.points(300, 2, 1.0)).unwrap())
        .collect();
    check_everywhere(&curves, &vec![2; curves.len()]);

    // Mixed: B-splines, NURBS, Catmull–Rom and Hermite curves of 100 to 400 pieces with 2
    // or 3 samples, next to curves of 10^5 samples.
    let mut curves = Vec::new();
    let mut samples = Vec::new();
    for i in 0..600usize {
        let n = 100 + (i * 37) % 300;
        let curve = match i % 4 {
            0 => Curve::bspline(
                2 + i % 2,
                knots(&mut r, n, 2 + i % 2, i % 3 == 0, false),
                r.points(n, 2, 1.0),
            ),
            1 => {
                let w = (0..n).map(|_| r.range(0.5, 2.0)).collect();
                Curve::nurbs(2, knots(&mut r, n, 2, true, false), r.points(n, 3, 1.0), w)
            }
            2 => Curve::catmull_rom(r.points(n, 2, 1.0), 0.5),
            _ => Curve::hermite(
                r.increasing(n, 0.0, false),
                r.points(n, 2, 1.0),
                r.points(n, 2, 1.0),
            ),
        };
        curves.push(curve.unwrap());
        samples.push(2 + (i % 2) as u32);
        if i % 150 == 0 {
            curves.push(Curve::bezier(r.points(4, 2, 1.0)).unwrap());
            samples.push(100_000);
        }
    }
    check_everywhere(&curves, &samples);
}

#[test]
fn curves_of_up_to_a_million_pieces_with_few_samples() {
    // One curve of 10^5 to 10^6 pieces or spans, 2 to 5 samples: the search for a sample's
    // piece must not depend on the piece count (a walk from piece 0 ended early: x = 70016
    // for 70000, zeros, NaN).
    let mut r = Lcg(22);
    let points = |r: &mut Lcg, n: usize| r.points(n, 2, 1.0);
    let cases: Vec<(Curve, u32)> = vec![
        (
            Curve::bspline(1, uniform_knots(70_001, 1), points(&mut r, 70_001)).unwrap(),
            3,
        ),
        (
            Curve::bspline(1, uniform_knots(140_001, 1), points(&mut r, 140_001)).unwrap(),
            3,
        ),
        (
            Curve::bspline(1, uniform_knots(200_001, 1), points(&mut r, 200_001)).unwrap(),
            5,
        ),
        (
            Curve::bspline(3, uniform_knots(1_000_003, 3), points(&mut r, 1_000_003)).unwrap(),
            2,
        ),
        (
            Curve::bspline(5, uniform_knots(100_005, 5), points(&mut r, 100_005)).unwrap(),
            4,
        ),
        (
            Curve::nurbs(
                2,
                uniform_knots(300_002, 2),
                r.points(300_002, 3, 1.0),
                (0..300_002).map(|_| r.range(0.5, 2.0)).collect(),
            )
            .unwrap(),
            5,
        ),
        (
            Curve::hermite(
                (0..150_001).map(|i| i as f64).collect(),
                points(&mut r, 150_001),
                points(&mut r, 150_001),
            )
            .unwrap(),
            5,
        ),
        (Curve::catmull_rom(points(&mut r, 100_003), 0.5).unwrap(), 3),
    ];
    // Each alone (its samples in one invocation), then all of them in one batch, each next
    // to short curves, on both precisions and mappings.
    for (curve, samples) in &cases {
        let one = std::slice::from_ref(curve);
        check_counterpart::<f32>(
            one,
            &[*samples],
            Mapping::PerCurve,
            &degrees_and_scales(one),
        );
    }
    let mut curves = Vec::new();
    let mut samples = Vec::new();
    for (curve, s) in cases {
        curves.push(curve);
        samples.push(s);
        curves.push(Curve::bezier(r.points(3, 2, 1.0)).unwrap());
        samples.push(2);
    }
    check_everywhere(&curves, &samples);
}

#[test]
fn staggered_runs_of_many_pieces_stay_within_the_loop_budget() {
    // The worst case of masked loops: the eight lanes of a vector each meet their one busy
    // curve at a different record, so the vector's passes add up over all of them. Lane j
    // of a vector first evaluates j two-sample curves, then a curve of 2^16 spans with the
    // rest of its run, one sample a span, at the run length the plan picks for this batch.
    let lanes = context().info().subgroup_size;
    let shape = curvetess::packing::interface::RunShape {
        max_spans: 1 << 16,
        min_samples: 2,
    };
    let run = curvetess::packing::interface::samples_per_item(1, Mapping::PerCurve, shape, lanes);
    let mut r = Lcg(23);
    let n = (1 << 16) + 1;
    let mut curves = Vec::new();
    let mut samples = Vec::new();
    for _vector in 0..2 {
        for lane in 0..lanes {
            for _ in 0..lane {
                curves.push(Curve::bspline(1, uniform_knots(2, 1), r.points(2, 2, 1.0)).unwrap());
                samples.push(2);
            }
            curves.push(Curve::bspline(1, uniform_knots(n, 1), r.points(n, 2, 1.0)).unwrap());
            samples.push(run - 2 * lane);
        }
    }
    let scales = degrees_and_scales(&curves);
    check_counterpart::<f32>(&curves, &samples, Mapping::PerCurve, &scales);
    check_counterpart::<f64>(&curves, &samples, Mapping::PerCurve, &scales);
}

#[test]
fn derivatives_of_very_short_pieces_stay_finite() {
    // A Hermite piece of length 1e-20: its second derivative (6e10 at the ends) fits f32,
    // but 1/h² = 1e40 does not; the kernels scale by 1/h twice instead.
    let curve = Curve::hermite(
        vec![0.0, 1e-20, 1.0],
        vec![vec![0.0, 0.0], vec![0.0, 1e-30], vec![1.0, 1e-30]],
        vec![vec![0.0, 0.0]; 3],
    )
    .unwrap();
    let mut tess = Tessellator::new(context()).unwrap();
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        let options = TessellateOptions {
            derivatives: 2,
            mapping: Some(mapping),
            ..Default::default()
        };
        let out = tess
            .tessellate(std::slice::from_ref(&curve), &[5], &options)
            .unwrap();
        // t = 0 is on the short piece.
        let want = curve.eval_derivs(out.params[0]);
        assert!(want.d2.y.abs() > 1e10, "{:?}", want.d2);
        for v in out.range(0) {
            assert!(
                out.d1[v].is_finite() && out.d2[v].is_finite(),
                "{mapping:?} {v}"
            );
        }
        let got = out.d2[0];
        assert!(
            (got - want.d2).abs().max_element() <= 1e-4 * want.d2.abs().max_element(),
            "{mapping:?}: {got:?} against {:?}",
            want.d2
        );
    }
}

#[test]
fn outputs_larger_than_one_allocation_run_as_several_jobs() {
    // lavapipe allocates at most 2 GiB at once; an f64 output of 70 M vertices (2.24 GB)
    // failed with "allocating positions: Out of memory". Tessellator::tessellate now runs
    // consecutive curves as jobs whose outputs fit; forced here with a small limit, the
    // result is the one job's, bit for bit, and refusals still name the batch's curve.
    let curves = test_curves(6);
    let samples: Vec<u32> = (0..curves.len())
        .map(|i| 3 + (i as u32 * 11) % 200)
        .collect();
    let mut tess = Tessellator::new(context()).unwrap();
    for precision in [Precision::F32, Precision::F64] {
        let options = TessellateOptions {
            precision,
            derivatives: 2,
            ..Default::default()
        };
        let whole = tess.tessellate(&curves, &samples, &options).unwrap();
        let split = TessellateOptions {
            max_allocation_bytes: Some(8 << 10),
            ..options
        };
        let jobs = curvetess::gpu::tessellator::split_by_output(
            &samples,
            4 * precision.bytes() as u64,
            8 << 10,
        );
        assert!(jobs.len() > 10, "{} jobs", jobs.len());
        assert_eq!(tess.tessellate(&curves, &samples, &split).unwrap(), whole);
    }
    let mut bad = curves.clone();
    bad[40] = Curve::bezier(vec![vec![0.0, 0.0], vec![1e39, 0.0]]).unwrap();
    let options = TessellateOptions {
        max_allocation_bytes: Some(8 << 10),
        ..Default::default()
    };
    let e = tess.tessellate(&bad, &samples, &options).unwrap_err();
    assert!(e.to_string().starts_with("curves[40] (bezier)"), "{e}");
}

/// A job of `prepare_into` writes, in the caller's buffer and layout, exactly what the
/// same job writes into its own outputs (each value as the f32 it is, or rounded from
/// f64), at the caller's offset and stride, and nothing else: every byte outside the
/// layout's attributes keeps its sentinel. Misaligned offsets and runs split by a small
/// binding limit included.
#[test]
fn jobs_write_the_callers_buffer_in_its_layout() {
    use curvetess::gpu::memory::GpuBuffer;
    use curvetess::gpu::tessellator::CallerBuffer;
    use curvetess::packing::layout::{Position, VertexLayout};
    let ctx = context();
    // Every kind, in degrees up to 3 (each case specialises its own pipelines, which
    // lavapipe compiles slowly).
    let curves: Vec<Curve> = test_curves(3)
        .into_iter()
        .filter(|c| c.degree() <= 3)
        .collect();
    let mut kinds: Vec<CurveKind> = Vec::new();
    for c in &curves {
        if !kinds.contains(&c.kind()) {
            kinds.push(c.kind());
        }
    }
    assert_eq!(kinds.len(), 8, "every kind: {kinds:?}");
    let samples: Vec<u32> = (0..curves.len()).map(|i| 5 + i as u32 % 30).collect();
    let mut tess = Tessellator::new(ctx.clone()).unwrap();
    let vec2_t_tangent = VertexLayout {
        stride: 28,
        position: Position {
            offset: 0,
            components: 2,
        },
        param: Some(8),
        first_derivative: Some(12),
        second_derivative: None,
    };
    let vec4_and_both = VertexLayout {
        stride: 48,
        position: Position {
            offset: 16,
            components: 4,
        },
        param: None,
        first_derivative: Some(0),
        second_derivative: Some(32),
    };
    let mut cases = vec![
        (
            Precision::F32,
            vec2_t_tangent,
            100u64,
            None,
            Mapping::PerCurve,
        ),
        (
            Precision::F32,
            vec4_and_both,
            4,
            Some(4096),
            Mapping::PerCurve,
        ),
        (
            Precision::F32,
            VertexLayout::XYZT,
            0,
            None,
            Mapping::PerSample,
        ),
    ];
    if ctx.float64_enabled() {
        cases.push((
            Precision::F64,
            vec4_and_both,
            12,
            Some(8192),
            Mapping::PerCurve,
        ));
    }
    const SENTINEL: u8 = 0xA5;
    for (precision, layout, offset, max_binding_bytes, mapping) in cases {
        let what = format!("{precision:?} {layout:?} offset {offset} {mapping:?}");
        let options = TessellateOptions {
            precision,
            derivatives: layout.derivatives(),
            mapping: Some(mapping),
            max_binding_bytes,
            ..Default::default()
        };
        // What the job writes into its own outputs, in f64 for the layout's CPU store.
        let mut own = tess.prepare(&curves, &samples, &options).unwrap();
        tess.submit(&mut own, true).unwrap();
        let reference = own.to_tessellation().unwrap();
        let vertices = reference.params.len() as u64;
        let size = offset + layout.bytes_for(vertices) + 64;
        let mut buffer = GpuBuffer::new(
            &ctx,
            "caller's vertices",
            size,
            ash::vk::BufferUsageFlags::STORAGE_BUFFER | ash::vk::BufferUsageFlags::VERTEX_BUFFER,
            gpu_allocator::MemoryLocation::GpuToCpu,
        )
        .unwrap();
        buffer.mapped_mut().unwrap().fill(SENTINEL);
        let target = CallerBuffer {
            buffer: buffer.buffer(),
            size,
            offset,
            layout,
        };
        // SAFETY: the buffer is this device's, with storage usage and `size` bytes, and it
        // outlives the job (dropped after it below).
        let mut job = unsafe { tess.prepare_into(&curves, &samples, &options, &target) }.unwrap();
        if max_binding_bytes.is_some() {
            assert!(
                job.dispatch_count() > 3,
                "{what}: runs split by the binding limit"
            );
        }
        assert!(matches!(
            tess.submit(&mut job, true),
            Err(curvetess::gpu::GpuError::Misuse { .. })
        ));
        tess.submit(&mut job, false).unwrap();
        job.wait(u64::MAX).unwrap();
        tess.check_validation().unwrap();
        let got = buffer.mapped().unwrap();
        let mut want = vec![SENTINEL; size as usize];
        let stride = layout.stride as usize;
        for v in 0..vertices as usize {
            let p = reference.points[v];
            let d = |d: &[DVec3]| d.get(v).map_or([0.0; 3], |d| d.to_array());
            let at = offset as usize + v * stride;
            layout.write_vertex(
                &mut want[at..at + stride],
                [p.x, p.y, p.z, reference.params[v]],
                d(&reference.d1),
                d(&reference.d2),
            );
        }
        if let Some(first) = (0..size as usize).find(|&i| got[i] != want[i]) {
            let v = (first as i64 - offset as i64).div_euclid(stride as i64);
            panic!(
                "{what}: byte {first} (vertex {v}, byte {} of it) is {:#x}, expected {:#x}",
                (first as i64 - offset as i64).rem_euclid(stride as i64),
                got[first],
                want[first]
            );
        }
        drop(job);
    }
    // Refusals name what does not fit, before anything runs.
    let layout = vec2_t_tangent;
    let buffer = GpuBuffer::new(
        &ctx,
        "small",
        256,
        ash::vk::BufferUsageFlags::STORAGE_BUFFER,
        gpu_allocator::MemoryLocation::GpuOnly,
    )
    .unwrap();
    let target = CallerBuffer {
        buffer: buffer.buffer(),
        size: 256,
        offset: 0,
        layout,
    };
    let mut refused = |derivatives: u8, target: &CallerBuffer| {
        let options = TessellateOptions {
            derivatives,
            ..Default::default()
        };
        // SAFETY: as above; nothing is recorded for a refused job.
        match unsafe { tess.prepare_into(&curves, &samples, &options, target) } {
            Err(curvetess::gpu::Error::Pack(batch::PackError::Layout(e))) => e.to_string(),
            other => panic!("not refused: {:?}", other.map(|j| j.total_vertices())),
        }
    };
    assert!(
        refused(1, &target).starts_with("output buffer: "),
        "too small"
    );
    assert_eq!(
        refused(0, &target),
        "vertex layout: it holds derivatives up to order 1, the call asks for 0"
    );
    let unaligned = CallerBuffer {
        offset: 2,
        size: 1 << 20,
        ..target
    };
    assert_eq!(
        refused(1, &unaligned),
        "output buffer: offset 2 is not a multiple of 4"
    );
}

/// The store-floor kernels (the bench's floor) write every vertex the kernels write, as
/// `(t, t, t, t)` with the kernels' own t, on both mappings and in both families.
#[test]
fn store_floor_kernels_write_every_vertex_with_its_parameter() {
    let curves: Vec<Curve> = test_curves(3)
        .into_iter()
        .filter(|c| c.degree() <= 3)
        .collect();
    let samples: Vec<u32> = (0..curves.len()).map(|i| 5 + i as u32 % 30).collect();
    let mut tess = Tessellator::new(context()).unwrap();
    for mapping in [Mapping::PerCurve, Mapping::PerSample] {
        let options = TessellateOptions {
            mapping: Some(mapping),
            ..Default::default()
        };
        let mut real = tess.prepare(&curves, &samples, &options).unwrap();
        tess.submit(&mut real, true).unwrap();
        let real = real.read_back::<f32>().unwrap();
        let mut floor = tess
            .prepare_store_floor(&curves, &samples, &options)
            .unwrap();
        tess.submit(&mut floor, true).unwrap();
        let floor = floor.read_back::<f32>().unwrap();
        tess.check_validation().unwrap();
        assert_eq!(floor.positions.len(), real.positions.len());
        for (v, (f, r)) in floor
            .positions
            .iter()
            .zip(real.positions.iter())
            .enumerate()
        {
            assert_eq!(*f, [r[3]; 4], "{mapping:?} vertex {v}");
        }
    }
}
