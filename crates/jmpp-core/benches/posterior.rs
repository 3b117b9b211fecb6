//! The posterior-mean profile of one 300-sample channel (Fig. 11's per-object cost): one
//! logarithm per block of 64 samples (λ inner, 57 running products) against one per sample,
//! one thread.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use jmpp_core::profile::posterior::{posterior_mean_profile, posterior_mean_profile_exact};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let a: Vec<f64> = (0..300)
        .map(|_| {
            let pulse = if rng.gen::<f64>() < 0.1 {
                rng.gen::<f64>() - 0.5
            } else {
                0.0
            };
            pulse + 0.2 * (rng.gen::<f64>() - 0.5)
        })
        .collect();
    let noise = vec![0.04 / 3.0; a.len()];
    let mut g = c.benchmark_group("posterior_mean_300_samples");
    g.throughput(Throughput::Elements(a.len() as u64));
    g.bench_function("block_products", |b| {
        b.iter(|| posterior_mean_profile(&a, &noise))
    });
    g.bench_function("log_per_sample", |b| {
        b.iter(|| {
            posterior_mean_profile_exact(
                &a,
                &noise,
                jmpp_core::profile::posterior::SampleDensity::Gaussian,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
