//! The cost of isolation per call: one `fmi2GetReal` of one value and one `fmi2DoStep`
//! of the FaultInjector test FMU (a unit delay, so the FMU's own work is negligible and
//! the numbers are the round trip), in this process and through the `fmi2-worker`
//! process. Needs `target/fmu/FaultInjector.fmu` (`cargo run --release -- package
//! --test-fixtures`); cargo builds the worker for the bench.
//!
//! `cargo bench -p fmi2-host --bench isolated_calls`

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use fmi2_host::isolated::{self, SpawnOptions};
use fmi2_host::{Fmu, Logger, OpenOptions};

fn fmu() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/FaultInjector.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo run --release -- package --test-fixtures` first",
        p.display()
    );
    p
}

fn calls(c: &mut Criterion) {
    let path = fmu();
    let f = Fmu::open(&path, &OpenOptions::default()).unwrap();
    let mut local = f.instantiate("local", false, false, Logger::new()).unwrap();
    let mut iso = isolated::Instance::spawn(
        &path,
        "isolated",
        false,
        false,
        Logger::new(),
        &SpawnOptions {
            worker: Some(PathBuf::from(env!("CARGO_BIN_EXE_fmi2-worker"))),
            ..SpawnOptions::default()
        },
    )
    .unwrap();
    local.setup_experiment(None, 0.0, None).unwrap();
    local.enter_initialization_mode().unwrap();
    local.exit_initialization_mode().unwrap();
    iso.setup_experiment(None, 0.0, None).unwrap();
    iso.enter_initialization_mode().unwrap();
    iso.exit_initialization_mode().unwrap();

    let vr = [1u32];
    let mut y = [0.0];
    let mut g = c.benchmark_group("get_real_1");
    g.bench_function("in_process", |b| {
        b.iter(|| local.get_real(&vr, &mut y).unwrap())
    });
    g.bench_function("isolated", |b| {
        b.iter(|| iso.get_real(&vr, &mut y).unwrap())
    });
    g.finish();

    let vr8: Vec<u32> = vec![0, 1, 2, 0, 1, 2, 0, 1];
    let mut y8 = [0.0; 8];
    let mut g = c.benchmark_group("get_real_8");
    g.bench_function("in_process", |b| {
        b.iter(|| local.get_real(&vr8, &mut y8).unwrap())
    });
    g.bench_function("isolated", |b| {
        b.iter(|| iso.get_real(&vr8, &mut y8).unwrap())
    });
    g.finish();

    let h = 1e-3;
    let mut g = c.benchmark_group("do_step");
    let mut t = 0.0;
    let mut k = 0u64;
    g.bench_function("in_process", |b| {
        b.iter(|| {
            local.do_step(t, h, true).unwrap();
            k += 1;
            t = k as f64 * h;
        })
    });
    let (mut t, mut k) = (0.0, 0u64);
    g.bench_function("isolated", |b| {
        b.iter(|| {
            iso.do_step(t, h, true).unwrap();
            k += 1;
            t = k as f64 * h;
        })
    });
    g.finish();
}

criterion_group!(benches, calls);
criterion_main!(benches);
