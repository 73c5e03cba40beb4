//! The default system (ArmPlant + PrcController, 1200 steps of 0.05 s) with both FMUs in
//! this process and with both isolated in worker processes: load, initialization
//! (the controller's design) and run, without writing files. The difference divided by
//! 1200 is the cost of isolation per step of this system (per step: 2 sets, 2 gets, the
//! recording's gets and 2 steps, each a round trip to a worker).
//!
//! `cargo bench -p prc-fmu --bench isolated_system` (after `cargo run --release --
//! package`, which also builds `target/release/fmi2-worker`).

use std::path::Path;

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::system::{self, Overrides, Source};
use criterion::{Criterion, criterion_group, criterion_main};
use prc_fmu::demo::DEFAULT_SYSTEM;

fn default_system(c: &mut Criterion) {
    let root = prc_fmu::package::workspace_root();
    let fmus = root.join("target").join("fmu");
    let worker = root.join("target").join("release").join("fmi2-worker");
    if !fmus.join("PrcController.fmu").exists() || !worker.is_file() {
        prc_fmu::package::package_all(&root, &fmus).expect("packaging the FMUs");
    }
    let src = Source {
        name: "default system".into(),
        text: DEFAULT_SYSTEM,
        base_dir: prc_fmu::demo::base_dir(&root),
    };
    let local = system::load(&src, &Overrides::default(), &|p: &Path| {
        ModelInfo::from_fmu(p)
    })
    .expect("default system");
    let mut isolated = local.clone();
    for comp in &mut isolated.components {
        comp.isolate = true;
    }
    let mut group = c.benchmark_group("default_system_1200_steps");
    group.sample_size(10);
    for (name, sys) in [("in_process", &local), ("isolated", &isolated)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let out = master::run(sys, &RunOptions::default()).expect("run");
                assert!(out.failure.is_none(), "{:?}", out.failure);
                assert_eq!(out.recording.time.len(), 1201);
                out.timings
            })
        });
    }
    group.finish();
}

criterion_group!(benches, default_system);
criterion_main!(benches);
