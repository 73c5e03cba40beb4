//! The arm + controller loop simulated directly on the math crate (no FMI): the same
//! plant (`prc::plant::Plant`), the same controller and the same timing as the FMUs in a
//! co-simulation with h = Ts. Prints a CSV (time,y1,y2,u1,u2,r1,r2) to stdout.
//!
//! Usage: `closed_loop [periods=5] [rob=1e4] [harmonics=2] [internal_model=0]
//!                    [observer_weighting=0] [weight_exponent=1] [gain=1] [u_max=1e300]`

use prc::controller::{Controller, ControllerConfig, Reference};
use prc::model::TfModel;
use prc::params::{form_from_code, weighting_from_code};
use prc::plant::{Plant, PlantParams};
use prc::realization::ccf16;
use prc::trajectory::pick_and_place;

fn main() {
    let mut periods = 5.0;
    let mut cfg = ControllerConfig::default();
    let mut form = 0;
    let mut weighting = 0;
    let mut exponent = 1.0;
    let mut gain = 1.0;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').expect("arguments are key=value");
        let x: f64 = value.parse().expect("numeric value");
        match key {
            "periods" => periods = x,
            "rob" => cfg.rob = x,
            "harmonics" => cfg.harmonics = x as usize,
            "internal_model" => form = x as i32,
            "observer_weighting" => weighting = x as i32,
            "weight_exponent" => exponent = x,
            "gain" => gain = x,
            _ => panic!("unknown argument {key}"),
        }
    }
    cfg.form = form_from_code(form).expect("internal_model");
    cfg.weighting = weighting_from_code(weighting, exponent).expect("observer_weighting");
    let r0 = pick_and_place(0, cfg.ts, cfg.period);
    let mut ctrl =
        Controller::design_for(&TfModel::arm(), &cfg, Reference::Initial(&r0)).expect("design");
    let ss = ccf16(&TfModel::arm()).expect("arm model");
    let params = PlantParams {
        gain: vec![gain, gain],
        ..PlantParams::arm()
    };
    let mut plant = Plant::new(&ss, &params, &[0.0, 0.0]).expect("plant");
    let steps = (periods * cfg.period / cfg.ts).round() as u64;
    println!("time,y1,y2,u1,u2,r1,r2");
    for k in 0..=steps {
        let y = plant.outputs().to_vec();
        let r = pick_and_place(k, cfg.ts, cfg.period);
        let u = ctrl.u().to_vec();
        println!(
            "{},{},{},{},{},{},{}",
            k as f64 * cfg.ts,
            y[0],
            y[1],
            u[0],
            u[1],
            r[0],
            r[1]
        );
        if k == steps {
            break;
        }
        ctrl.step(&y, &r).expect("controller step");
        plant.step(cfg.ts, &u, &[0.0, 0.0]).expect("plant step");
    }
}
