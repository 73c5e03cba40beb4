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
//! `amp80_all` (the same on all moves), `ylim` (output limits, full QP with 26 rows),
//! `robust` (modal K = 40), `design_k2`,
//! `design_k20` (the count is then the number of designs), `plant`, `plant_delay` (the
//! ArmPlant math at h = 0.05, without / with a 0.12 s dead time; the count is steps).
//!
//! With a third argument `hash`, it prints an FNV-1a hash of the bits of ẑ, u and µ̂
//! after every step: equal hashes before and after a change prove that the change is
//! bit-identical on that case. With `PROBE_DUMP=<file>` it writes u after every step (one
//! line per step) to compare runs numerically.

#[path = "../benches/common/mod.rs"]
mod common;

use prc::controller::ControllerConfig;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("k2");
    let count: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let cfg = match case {
        "k2" | "design_k2" | "plant" | "plant_delay" => ControllerConfig::default(),
        "amp80" => ControllerConfig {
            limits: common::limits_80(false),
            ..ControllerConfig::default()
        },
        "amp80_all" => ControllerConfig {
            limits: common::limits_80(true),
            ..ControllerConfig::default()
        },
        "robust" => prc::controller::ControllerConfig::robust(),
        "ylim" => ControllerConfig {
            limits: prc::constraints::Limits {
                y_min: vec![-39.0, -44.0],
                y_max: vec![59.0, 94.0],
                ..prc::constraints::Limits::none()
            },
            ..ControllerConfig::default()
        },
        "design_k20" => prc::controller::ControllerConfig::modal(20),
        other => panic!("unknown case {other}"),
    };
    let hash = args.get(3).is_some_and(|s| s == "hash");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut fnv = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    if let Some(dead_time) = match case {
        "plant" => Some(0.0),
        "plant_delay" => Some(0.12),
        _ => None,
    } {
        // The ArmPlant math at h = 0.05 (with a dead time between grid points: two ZOH
        // pieces per step) under a moving input.
        let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
        let params = prc::plant::PlantParams {
            dead_time,
            ..prc::plant::PlantParams::arm()
        };
        let mut plant = prc::plant::Plant::new(&model, &params, &[0.0; 2]).unwrap();
        for k in 0..count {
            let u = [
                (k as f64 * 0.01).sin() * 5.0,
                (k as f64 * 0.013).cos() * 3.0,
            ];
            plant.step(0.05, black_box(&u), &[0.0, 0.0]).unwrap();
            if hash {
                plant.outputs().iter().for_each(|&v| fnv(v));
            }
        }
        if hash {
            plant.state().x().iter().for_each(|&v| fnv(v));
            println!("{case}: hash {h:016x}");
        }
        return;
    }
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
    let mut dump = std::env::var("PROBE_DUMP")
        .ok()
        .map(|p| std::fs::File::create(p).unwrap());
    let (mut qp, mut solves) = (0, 0);
    for _ in 0..count {
        let (wrap, y, r) = replay.next();
        if wrap {
            ctrl.restore(&replay.rec.start).unwrap();
        }
        let res = black_box(ctrl.step(black_box(&y), black_box(&r)).unwrap());
        qp += res.qp_iterations;
        solves += usize::from(res.qp_status == prc::constraints::QpStatus::Solved);
        if let Some(f) = dump.as_mut() {
            use std::io::Write;
            writeln!(f, "{:e} {:e}", ctrl.u()[0], ctrl.u()[1]).unwrap();
        }
        if hash {
            for &v in ctrl.z_hat().iter().chain(ctrl.u()).chain(ctrl.mu()) {
                fnv(v);
            }
        }
    }
    eprintln!(
        "{case}: {count} steps, {solves} QP solves, {qp} QP iterations, u = {:?}",
        ctrl.u()
    );
    if hash {
        println!("{case}: hash {h:016x}");
    }
}
