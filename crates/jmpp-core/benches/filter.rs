//! Filter throughput on the CV-3D workload (dt 1, Q = I6, R = I3, 20% missing):
//! the axis-separated filter against the dense textbook filter, one thread.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use jmpp_core::filter::kalman::{AxisKalman, DenseKalman};
use jmpp_core::sim::cv3d::{cv3d_model, cv3d_workload, filter_final_states};

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let w = cv3d_workload(2_000, 100, 0.2, 1);
    let model = cv3d_model();
    let axis = AxisKalman::new(model).unwrap();
    let dense = DenseKalman::new(model);
    let mut g = c.benchmark_group("cv3d_filter_1_thread");
    g.throughput(Throughput::Elements((w.tracks * w.steps) as u64));
    g.bench_function("axis_separated", |b| {
        b.iter(|| pool.install(|| filter_final_states(&axis, &w)))
    });
    g.bench_function("dense_textbook", |b| {
        b.iter(|| pool.install(|| filter_final_states(&dense, &w)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
