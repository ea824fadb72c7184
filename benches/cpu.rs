//! Criterion benches of the CPU paths on the benchmark workloads: the f64 reference, the
//! cpu-parallel backend (f32, f64) and adaptive tessellation (reference walk, one thread
//! and every core). `cargo bench --bench cpu`. The GPU kernels are in benches/kernels.rs;
//! the comparison with memset and the peers is `curvetess bench` (BENCHMARKS.md).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use curvetess::bench::{Workload, workload_curves};
use curvetess::counterparts::Outputs;
use curvetess::packing::batch::pack;
use curvetess::parallel;
use curvetess::tessellate::{Request, tessellate};
use std::hint::black_box;

const SAMPLES: u32 = 64;

fn uniform(c: &mut Criterion) {
    let mut group = c.benchmark_group("uniform");
    group.sample_size(10);
    for (workload, curves) in [(Workload::CubicBezier, 20_000), (Workload::BSpline, 5_000)] {
        let list = workload_curves(workload, curves, 3, 1);
        let samples = vec![SAMPLES; list.len()];
        group.throughput(Throughput::Elements(curves as u64 * SAMPLES as u64));
        let request = Request {
            samples: samples.clone(),
            ..Default::default()
        };
        group.bench_function(
            BenchmarkId::new("cpu-f64-reference", workload.name()),
            |b| b.iter(|| black_box(tessellate(&list, &request).expect("valid workload"))),
        );
        let packed = pack::<f32>(&list, &samples).expect("packs");
        let mut out = Outputs::zeroed(packed.total_vertices as usize, 0);
        group.bench_function(BenchmarkId::new("cpu-parallel-f32", workload.name()), |b| {
            b.iter(|| parallel::run_batch_into(&packed, 0, &mut out))
        });
        let packed = pack::<f64>(&list, &samples).expect("packs");
        let mut out = Outputs::zeroed(packed.total_vertices as usize, 0);
        group.bench_function(BenchmarkId::new("cpu-parallel-f64", workload.name()), |b| {
            b.iter(|| parallel::run_batch_into(&packed, 0, &mut out))
        });
    }
    group.finish();
}

fn adaptive(c: &mut Criterion) {
    let mut group = c.benchmark_group("adaptive");
    group.sample_size(10);
    let list = workload_curves(Workload::Adaptive, 5_000, 3, 1);
    for tol in [1e-2, 1e-3] {
        let id = format!("{tol:e}");
        group.bench_function(BenchmarkId::new("cpu-f64-reference", &id), |b| {
            b.iter(|| black_box(curvetess::adaptive::tessellate(&list, tol).expect("valid")))
        });
        group.bench_function(BenchmarkId::new("cpu-parallel", &id), |b| {
            b.iter(|| black_box(parallel::tessellate_adaptive(&list, tol).expect("valid")))
        });
    }
    group.finish();
}

criterion_group!(benches, uniform, adaptive);
criterion_main!(benches);
