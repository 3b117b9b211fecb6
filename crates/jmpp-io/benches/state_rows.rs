//! Writing `jmpp track`'s state rows (`track_id,t,observed` and 12 numbers) into memory, one
//! thread: [`jmpp_io::states::write_state_row`] against the same bytes through `write!` and
//! `Display`, as the writer did before `jmpp_io::float_text`.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use jmpp_core::filter::kalman::Gaussian;
use jmpp_io::csv_text::report_field;
use jmpp_io::states::write_state_row;
use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use std::io::Write;

/// The row as `write!` writes it.
fn write_state_row_display(
    w: &mut impl Write,
    track_id: &str,
    t: f64,
    observed: bool,
    g: &Gaussian,
) -> std::io::Result<()> {
    write!(w, "{},{t},{}", report_field(track_id), u8::from(observed))?;
    for i in 0..6 {
        write!(w, ",{}", g.mean[i])?;
    }
    for i in 0..6 {
        write!(w, ",{}", g.cov[(i, i)])?;
    }
    writeln!(w)
}

fn bench(c: &mut Criterion) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    // States as a filter gives them: positions of kilometres, velocities of tens of m/s,
    // variances of a few m² (every digit significant).
    let states: Vec<(f64, Gaussian)> = (0..10_000)
        .map(|k| {
            let mean =
                Vector6::from_fn(|i, _| rng.gen_range(-1.0..1.0) * if i < 3 { 5e3 } else { 30.0 });
            let cov = Matrix6::from_diagonal(&Vector6::from_fn(|_, _| rng.gen_range(0.5..20.0)));
            (k as f64, Gaussian { mean, cov })
        })
        .collect();
    let mut same = (Vec::new(), Vec::new());
    for (t, g) in &states {
        write_state_row(&mut same.0, "a4b2c1", *t, true, g).unwrap();
        write_state_row_display(&mut same.1, "a4b2c1", *t, true, g).unwrap();
    }
    assert_eq!(same.0, same.1, "the two writers disagree");
    let mut out = Vec::with_capacity(same.0.len());
    let mut group = c.benchmark_group("state_rows_10000");
    group.throughput(Throughput::Elements(states.len() as u64));
    group.bench_function("float_text", |b| {
        b.iter(|| {
            out.clear();
            for (t, g) in &states {
                write_state_row(&mut out, "a4b2c1", *t, true, g).unwrap();
            }
            out.len()
        })
    });
    group.bench_function("display", |b| {
        b.iter(|| {
            out.clear();
            for (t, g) in &states {
                write_state_row_display(&mut out, "a4b2c1", *t, true, g).unwrap();
            }
            out.len()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
