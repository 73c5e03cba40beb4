//! `observer = 1` (the reduced-order disturbance observer in the form that tracks) through
//! PrcController's exported FMI functions (the rlib), in a closed loop with the arm plant
//! simulated independently by its own math (`prc::plant::Plant`: the continuous model,
//! exact ZOH), Jacobi order at h = Ts, with an external reference made only of the modes
//! of the internal model.

use fmi2_slave::Model;
use fmi2_testkit::Recorder;
use fmi2_testkit::slave::Slave;
use prc::plant::{Plant, PlantParams};
use prccontroller::{PrcController, vr};

const TS: f64 = 0.05;
const N: usize = 400;

/// r(k) in D: a constant and harmonics 1 and 2 of the period N·Ts (Table 1: K = 2).
fn reference(k: usize) -> [f64; 2] {
    let w = 2.0 * std::f64::consts::PI / N as f64;
    let t = k as f64;
    [
        10.0 + 20.0 * (w * t + 0.3).cos() + 5.0 * (2.0 * w * t).sin(),
        -5.0 + 15.0 * (w * t).sin() - 8.0 * (2.0 * w * t + 1.0).cos(),
    ]
}

/// Amplitude of each channel of [`reference`] (sum of the mode amplitudes).
const AMPLITUDE: [f64; 2] = [35.0, 28.0];

fn instantiate<'a>(ints: &[(u32, i32)], rec: &'a Recorder) -> Slave<'a> {
    let guid = fmi2_slave::guid::guid(PrcController::info());
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "ctrl", &guid, None, rec);
    s.set_integers(&[vr::REFERENCE_SOURCE], &[1]);
    for &(r, v) in ints {
        s.set_integers(&[r], &[v]);
    }
    s
}

/// Max |y − r| per channel in each of `periods` periods.
fn run(ints: &[(u32, i32)], periods: usize) -> Vec<[f64; 2]> {
    let rec = Recorder::new();
    let mut s = instantiate(ints, &rec);
    s.set_reals(&[vr::R1_EXT, vr::R2_EXT], &reference(0));
    s.initialize(0.0);
    let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let mut plant = Plant::new(&model, &PlantParams::arm(), &[0.0; 2]).unwrap();
    let mut out = [0.0; 2];
    let mut stats = Vec::new();
    let mut mx = [0.0f64; 2];
    for k in 0..periods * N {
        let y = [plant.outputs()[0], plant.outputs()[1]];
        let r = reference(k);
        s.get_reals(&[vr::U1, vr::U2], &mut out);
        for i in 0..2 {
            mx[i] = mx[i].max((y[i] - r[i]).abs());
        }
        if (k + 1) % N == 0 {
            stats.push(mx);
            mx = [0.0; 2];
        }
        s.set_reals(
            &[vr::Y1, vr::Y2, vr::R1_EXT, vr::R2_EXT],
            &[y[0], y[1], r[0], r[1]],
        );
        s.do_step(TS);
        assert!(out.iter().all(|v| v.is_finite()), "diverged at {k}");
        plant.step(TS, &out, &[0.0; 2]).unwrap();
    }
    stats
}

#[test]
fn reduced_observer_tracks_a_reference_in_the_internal_model_exactly() {
    let periods = 8;
    let reduced = run(&[(vr::OBSERVER, 1)], periods);
    let full = run(&[], periods);
    for (k, (r, f)) in reduced.iter().zip(&full).enumerate() {
        eprintln!(
            "period {}: max |e| reduced {:.3e} / {:.3e}, full {:.3e} / {:.3e} deg",
            k + 1,
            r[0],
            r[1],
            f[0],
            f[1]
        );
    }
    let last = reduced[periods - 1];
    for i in 0..2 {
        assert!(
            last[i] < 1e-6 * AMPLITUDE[i],
            "channel {}: last-period max |e| = {:e}",
            i + 1,
            last[i]
        );
        // The error at the start is not small (the test can fail).
        assert!(reduced[0][i] > 1e-3 * AMPLITUDE[i], "{reduced:?}");
    }
}
