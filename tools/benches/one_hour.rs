//! One hour of simulated time (72 000 steps of 0.05 s) of the default system, ArmPlant +
//! PrcController with Table 1 parameters, end to end through the FMI API: load both FMUs
//! (unzip, parse, dlopen), instantiate, design at initialization, run, write the CSV.
//! Packages the FMUs first when `target/fmu/` lacks them. The comparison with an
//! fmpy master on the same system is `bash bench/cosim_vs_fmpy.sh`.

use std::path::Path;

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::output;
use cosim::system::{self, Overrides, Source};
use criterion::{Criterion, criterion_group, criterion_main};
use prc_fmu::demo::DEFAULT_SYSTEM;

fn one_hour(c: &mut Criterion) {
    let root = prc_fmu::package::workspace_root();
    let fmus = root.join("target").join("fmu");
    if !fmus.join("PrcController.fmu").exists() || !fmus.join("ArmPlant.fmu").exists() {
        prc_fmu::package::package_all(&root, &fmus).expect("packaging the FMUs");
    }
    let src = Source {
        name: "default system".into(),
        text: DEFAULT_SYSTEM,
        base_dir: prc_fmu::demo::base_dir(&root),
    };
    let overrides = Overrides {
        stop: Some(3600.0),
        ..Overrides::default()
    };
    let csv = std::env::temp_dir().join(format!("prc-fmu-one-hour-{}.csv", std::process::id()));
    let mut group = c.benchmark_group("cosim");
    group.sample_size(10);
    group.bench_function("one_hour_default_system_end_to_end", |b| {
        b.iter(|| {
            let sys = system::load(&src, &overrides, &|p: &Path| ModelInfo::from_fmu(p))
                .expect("default system");
            let outcome = master::run(
                &sys,
                &RunOptions {
                    fmu_logging: false,
                    progress: false,
                    ..RunOptions::default()
                },
            )
            .expect("run");
            assert!(outcome.failure.is_none(), "the default system failed");
            assert_eq!(outcome.recording.time.len(), 72_001);
            output::write_csv(&outcome.recording, &csv).expect("CSV");
        })
    });
    group.finish();
    std::fs::remove_file(&csv).ok();
}

criterion_group!(benches, one_hour);
criterion_main!(benches);
