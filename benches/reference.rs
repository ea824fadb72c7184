//! Throughput of the f64 CPU reference on the benchmark workloads (median of 7 runs):
//! `cargo bench --bench reference`. The GPU rows, memset and the comparisons are in
//! `curvetess bench` (see BENCHMARKS.md).

use curvetess::bench::{Workload, workload_curves};
use curvetess::tessellate::{Request, tessellate};
use std::time::Instant;

fn median_seconds(mut run: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            run();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    for (workload, curves) in [(Workload::CubicBezier, 20_000), (Workload::BSpline, 5_000)] {
        let list = workload_curves(workload, curves, 1);
        let request = Request {
            samples: vec![64; list.len()],
            ..Default::default()
        };
        let seconds = median_seconds(|| {
            std::hint::black_box(tessellate(&list, &request).expect("valid workload"));
        });
        let vertices = (curves * 64) as f64;
        println!(
            "{:14} {curves:>6} curves × 64: {:8.2} ms, {:6.2} M vertices/s",
            workload.name(),
            seconds * 1e3,
            vertices / seconds / 1e6
        );
    }
}
