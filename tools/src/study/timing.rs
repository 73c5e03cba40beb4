//! Step times of the controller (the Laguerre table).

use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use prc::controller::ControllerConfig;

use super::P;

/// Mean time per `Controller::step` [µs] over 3 periods of the nominal loop, unconstrained
/// and with rate limits |Δu| ≤ 2 (QP when binding); the best of 3 repetitions.
pub(crate) fn step_times(cfg: &ControllerConfig) -> Result<(f64, f64)> {
    // The plant simulated here is the design model itself (the step's cost does not
    // depend on it); the controller comes from the FMU's design path.
    let ss = prc::realization::ccf16(&prc::model::TfModel::arm())?;
    let dm = prc::discretize::DiscreteModel::new(&ss, cfg.ts)?;
    let plant = prc::closed_loop::DiscretePlant::new(dm.am.clone(), dm.bm.clone(), dm.cm.clone());
    let r0 = prc::trajectory::pick_and_place(0, cfg.ts, cfg.period);
    let x0 = plant
        .at_rest_state(&r0)
        .ok_or_else(|| anyhow!("no rest state"))?;
    let mut times = [f64::INFINITY; 2];
    for (i, limits) in [
        prc::constraints::Limits::none(),
        prc::constraints::Limits {
            du_max: vec![2.0, 2.0],
            ..prc::constraints::Limits::none()
        },
    ]
    .into_iter()
    .enumerate()
    {
        // Only the step is timed: the periodic start (which needs the whole reference) does
        // not change it.
        let c = ControllerConfig {
            limits,
            start_periodic: false,
            ..cfg.clone()
        };
        let ctrl0 = prc::controller::Controller::design_for(
            &prc::model::TfModel::arm(),
            &c,
            prc::controller::Reference::Initial(&r0),
        )?;
        for _ in 0..3 {
            let mut ctrl = ctrl0.clone();
            let mut x = x0.clone();
            let mut spent = Duration::ZERO;
            let steps = 3 * P;
            for k in 0..steps as u64 {
                let y = &plant.c * &x;
                let r = prc::trajectory::pick_and_place(k, cfg.ts, cfg.period);
                let u = nalgebra::DVector::from_column_slice(ctrl.u());
                let t = Instant::now();
                ctrl.step(y.as_slice(), &r)?;
                spent += t.elapsed();
                x = &plant.a * &x + &plant.b * u;
            }
            times[i] = times[i].min(spent.as_secs_f64() * 1e6 / steps as f64);
        }
    }
    Ok((times[0], times[1]))
}
