//! Per-sample cost of `Controller::step` with the full-order observer (`observer = 0`)
//! against the reduced-order one (`observer = 1`), for Table 1 and the robust mode
//! (modal, K = 40, harmonic weighting): each iteration is one step of a recorded nominal
//! closed loop, replayed from its start. The state count (ẑ) is printed per case.

#[macro_use]
#[path = "../../bench/short_criterion.rs"]
mod short_criterion;

mod common;

use common::Replay;
use criterion::Criterion;
use prc::controller::ControllerConfig;
use prc::observer::ObserverForm;
use std::hint::black_box;

fn observers(c: &mut Criterion) {
    for (name, base) in [
        ("table1", ControllerConfig::default()),
        ("robust_k40", ControllerConfig::robust()),
    ] {
        let mut g = c.benchmark_group(format!("observer_step/{name}"));
        for (label, form) in [
            ("full", ObserverForm::Full),
            ("reduced", ObserverForm::Reduced),
        ] {
            let cfg = ControllerConfig {
                observer: form,
                ..base.clone()
            };
            let mut ctrl = common::design_from_scratch(&cfg);
            let rec = common::record(&mut ctrl, 800);
            eprintln!(
                "observer_step/{name}/{label}: {} states (z^), DARE of size {}",
                ctrl.z_hat().len(),
                match form {
                    ObserverForm::Full => ctrl.z_hat().len(),
                    ObserverForm::Reduced => ctrl.internal_model().dim(),
                }
            );
            ctrl.restore(&rec.start).unwrap();
            let mut replay = Replay::new(rec);
            g.bench_function(label, |b| {
                b.iter(|| {
                    let (wrap, y, r) = replay.next();
                    if wrap {
                        ctrl.restore(&replay.rec.start).unwrap();
                    }
                    ctrl.step(black_box(&y), black_box(&r)).unwrap();
                    black_box(ctrl.u()[0])
                })
            });
        }
        g.finish();
    }
}

short_criterion_main!(observers);
