//! The periodic start (`start_periodic`) measured on the math crate: design time with and
//! without it (median of a few designs, as the FMU does it at initialization), the figures
//! of the start, and the tracking error per period of the loop with the exact arm plant
//! (`prc::plant::Plant`, at rest at the pick posture) and the FMUs' timing (h = Ts).
//!
//! Usage: `periodic_start [periods=3] [repeat=5]`

use std::time::Instant;

use prc::controller::{Controller, ControllerConfig, Reference};
use prc::model::TfModel;
use prc::plant::{Plant, PlantParams};
use prc::realization::ccf16;
use prc::trajectory::pick_and_place;

fn design(cfg: &ControllerConfig) -> (Controller, f64) {
    let started = Instant::now();
    let (ts, period) = (cfg.ts, cfg.period);
    let reference = move |k: u64, r: &mut [f64]| r.copy_from_slice(&pick_and_place(k, ts, period));
    let ctrl =
        Controller::design_for(&TfModel::arm(), cfg, Reference::Known(&reference)).expect("design");
    (ctrl, started.elapsed().as_secs_f64() * 1e3)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut periods = 3usize;
    let mut repeat = 5usize;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').expect("arguments are key=value");
        match key {
            "periods" => periods = value.parse().expect("periods"),
            "repeat" => repeat = value.parse().expect("repeat"),
            _ => panic!("unknown argument {key}"),
        }
    }
    for (name, base) in [
        ("Table 1", ControllerConfig::default()),
        ("robust", ControllerConfig::robust()),
    ] {
        for periodic in [false, true] {
            let cfg = ControllerConfig {
                start_periodic: periodic,
                ..base.clone()
            };
            let times: Vec<f64> = (0..repeat).map(|_| design(&cfg).1).collect();
            let (mut ctrl, _) = design(&cfg);
            println!(
                "{name}, start_periodic = {periodic}: design {:.1} ms (median of {repeat})",
                median(times)
            );
            if let Some(p) = ctrl.periodic_start() {
                println!(
                    "  rho(Am-BmK) {:.4}, rcond observer {:.2e}, plant {:.2e}, residual {:.1e}, rest offset {:.2e}, orbit RMS {:.5}/{:.5} max {:.5}/{:.5}",
                    p.spectral_radius,
                    p.rcond_observer,
                    p.rcond_plant,
                    p.residual,
                    p.rest_offset,
                    p.rms_error[0],
                    p.rms_error[1],
                    p.max_error[0],
                    p.max_error[1]
                );
            }
            let ss = ccf16(&TfModel::arm()).expect("arm model");
            let mut plant = Plant::new(&ss, &PlantParams::arm(), &[0.0, 0.0]).expect("plant");
            let n = ctrl.period_samples();
            let mut sq = [0.0f64; 2];
            let mut mx = [0.0f64; 2];
            for k in 0..(periods * n) as u64 {
                let y = plant.outputs().to_vec();
                let r = pick_and_place(k, cfg.ts, cfg.period);
                for i in 0..2 {
                    let e = y[i] - r[i];
                    sq[i] += e * e;
                    mx[i] = mx[i].max(e.abs());
                }
                let u = ctrl.u().to_vec();
                ctrl.step(&y, &r).expect("controller step");
                plant.step(cfg.ts, &u, &[0.0, 0.0]).expect("plant step");
                if (k + 1) % n as u64 == 0 {
                    println!(
                        "  period {}: RMS {:.5} / {:.5} deg, max |e| {:.5} / {:.5} deg",
                        (k + 1) / n as u64,
                        (sq[0] / n as f64).sqrt(),
                        (sq[1] / n as f64).sqrt(),
                        mx[0],
                        mx[1]
                    );
                    sq = [0.0; 2];
                    mx = [0.0; 2];
                }
            }
        }
    }
}
