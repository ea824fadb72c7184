//! Criterion benches of the GPU kernels on the benchmark workloads: uniform tessellation
//! (one prepared job submitted again and again, as the gpu row of `curvetess bench`; time
//! measured on the host from submit to fence) and adaptive tessellation (count, scan and
//! emit). `cargo bench --bench kernels`; CURVETESS_DEVICE picks the device. Needs a Vulkan
//! device (lavapipe: mesa-vulkan-drivers).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use curvetess::bench::{Workload, workload_curves};
use curvetess::gpu::{ContextOptions, GpuContext, TessellateOptions, Tessellator};
use curvetess::packing::adaptive::{AdaptiveOptions, Tolerance};
use curvetess::real::Precision;
use std::sync::Arc;

const SAMPLES: u32 = 64;

fn tessellator() -> Tessellator {
    let ctx = GpuContext::new(&ContextOptions::default())
        .expect("a Vulkan device (lavapipe: mesa-vulkan-drivers)");
    Tessellator::new(Arc::new(ctx)).expect("a tessellator")
}

fn uniform(c: &mut Criterion) {
    let mut tess = tessellator();
    let mut group = c.benchmark_group("gpu-uniform");
    group.sample_size(10);
    for (workload, curves) in [(Workload::CubicBezier, 20_000), (Workload::BSpline, 5_000)] {
        let list = workload_curves(workload, curves, 3, 1);
        let samples = vec![SAMPLES; list.len()];
        group.throughput(Throughput::Elements(curves as u64 * SAMPLES as u64));
        for precision in [Precision::F32, Precision::F64] {
            let options = TessellateOptions {
                precision,
                ..Default::default()
            };
            let mut job = tess.prepare(&list, &samples, &options).expect("prepares");
            let id = BenchmarkId::new(format!("{precision:?}"), workload.name());
            group.bench_function(id, |b| {
                b.iter(|| {
                    tess.submit(&mut job, false).expect("submits");
                    job.wait(u64::MAX).expect("completes");
                })
            });
        }
    }
    group.finish();
}

fn adaptive(c: &mut Criterion) {
    let mut tess = tessellator();
    let mut group = c.benchmark_group("gpu-adaptive");
    group.sample_size(10);
    let list = workload_curves(Workload::Adaptive, 5_000, 3, 1);
    for tol in [1e-2, 1e-3] {
        let options = AdaptiveOptions {
            precision: Precision::F32,
            tolerance: Tolerance::Uniform(tol),
        };
        group.bench_function(BenchmarkId::new("f32", format!("{tol:e}")), |b| {
            b.iter(|| tess.tessellate_adaptive(&list, &options).expect("runs"))
        });
    }
    // Each kernel's kinds: polynomial cubics (adaptive_cubic, above), quadratics, conics
    // and NURBS pieces (adaptive_low), quintics (adaptive, the general kernel). The
    // random NURBS weights put some curves' f32 rounding margin above half of 1e-3.
    for (name, workload, degree, curves, tol) in [
        ("quadratic", Workload::BezierDegree, 2, 5_000, 1e-3),
        ("conic", Workload::Rational, 2, 5_000, 1e-3),
        ("nurbs-cubic", Workload::Nurbs, 3, 1_000, 1e-2),
        ("quintic", Workload::BezierDegree, 5, 1_000, 1e-3),
    ] {
        let list = workload_curves(workload, curves, degree, 1);
        let options = AdaptiveOptions {
            precision: Precision::F32,
            tolerance: Tolerance::Uniform(tol),
        };
        group.bench_function(BenchmarkId::new(format!("f32/{tol:e}"), name), |b| {
            b.iter(|| tess.tessellate_adaptive(&list, &options).expect("runs"))
        });
    }
    group.finish();
}

criterion_group!(benches, uniform, adaptive);
criterion_main!(benches);
