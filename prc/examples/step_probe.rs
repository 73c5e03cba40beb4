//! A fixed amount of controller work for instruction counting with callgrind (timings on
//! a shared machine are noisy; instruction counts are not):
//!
//! ```text
//! cargo build --release -p prc --example step_probe
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_probe k2 0
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_probe k2 4000
//! ```
//!
//! The difference of the two totals ("Collected") divided by 4000 is the cost of one step.
//! Cases: `k2` (Table 1), `amp80` (first-move amplitude limits at 80 % of the peaks),
//! `amp80_all` (the same on all moves), `robust` (modal K = 40), `design_k2`,
//! `design_k20` (the count is then the number of designs).

#[path = "../benches/common/mod.rs"]
mod common;

use prc::controller::ControllerConfig;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("k2");
    let count: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let cfg = match case {
        "k2" | "design_k2" => ControllerConfig::default(),
        "amp80" => ControllerConfig {
            limits: common::limits_80(false),
            ..ControllerConfig::default()
        },
        "amp80_all" => ControllerConfig {
            limits: common::limits_80(true),
            ..ControllerConfig::default()
        },
        "robust" => common::robust(),
        "design_k20" => common::modal(20),
        other => panic!("unknown case {other}"),
    };
    if case.starts_with("design") {
        for _ in 0..count {
            black_box(common::design_from_scratch(black_box(&cfg)));
        }
        return;
    }
    let mut ctrl = common::design_from_scratch(&cfg);
    let rec = common::record(&mut ctrl, 800);
    ctrl.restore(&rec.start).unwrap();
    let mut replay = common::Replay::new(rec);
    let mut qp = 0;
    for _ in 0..count {
        let (wrap, y, r) = replay.next();
        if wrap {
            ctrl.restore(&replay.rec.start).unwrap();
        }
        qp += black_box(ctrl.step(black_box(&y), black_box(&r)).unwrap()).qp_iterations;
    }
    eprintln!(
        "{case}: {count} steps, {qp} QP iterations, u = {:?}",
        ctrl.u()
    );
}
