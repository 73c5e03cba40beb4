//! Cost of the design at initialization: realization (ccf16), ZOH, internal
//! model, augmented model, filter DARE + Kob, MPC gain and the at-rest start, i.e. what
//! `fmi2ExitInitializationMode` of the controller FMU does with a built-in reference; and
//! the same with the periodic start (`start_periodic`: the lifted one-period map).

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use prc::controller::ControllerConfig;
use std::hint::black_box;
use std::time::Duration;

fn design(c: &mut Criterion) {
    let mut g = c.benchmark_group("design");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    g.bench_function("k2_companion_table1", |b| {
        b.iter(|| {
            black_box(common::design_from_scratch(black_box(
                &ControllerConfig::default(),
            )))
        })
    });
    g.measurement_time(Duration::from_secs(4));
    g.bench_function("k20_modal", |b| {
        b.iter(|| {
            black_box(common::design_from_scratch(black_box(
                &ControllerConfig::modal(20),
            )))
        })
    });
    g.bench_function("k40_robust", |b| {
        b.iter(|| {
            black_box(common::design_from_scratch(black_box(
                &ControllerConfig::robust(),
            )))
        })
    });
    let periodic = |base: ControllerConfig| ControllerConfig {
        start_periodic: true,
        ..base
    };
    g.bench_function("k2_companion_table1_periodic_start", |b| {
        let cfg = periodic(ControllerConfig::default());
        b.iter(|| black_box(common::design_with_reference_from_scratch(black_box(&cfg))))
    });
    g.bench_function("k40_robust_periodic_start", |b| {
        let cfg = periodic(ControllerConfig::robust());
        b.iter(|| black_box(common::design_with_reference_from_scratch(black_box(&cfg))))
    });
    g.finish();
}

criterion_group!(benches, design);
criterion_main!(benches);
