//! `start_periodic` and `design_delay` through PrcController's exported FMI functions (the
//! rlib), in a closed loop with the arm plant simulated independently by its own math
//! (`prc::plant::Plant`: the continuous model, exact ZOH, exact dead time; the same code as
//! the ArmPlant FMU, which cannot be linked into the same binary), Jacobi order as a master
//! does it at h = Ts.

use fmi2_slave::Model;
use fmi2_slave::ffi::fmi2Status;
use fmi2_testkit::Recorder;
use fmi2_testkit::slave::Slave;
use prc::plant::{Plant, PlantParams};
use prccontroller::{PrcController, vr};

const TS: f64 = 0.05;
const N: usize = 400;

/// Parameters set before initialization.
#[derive(Default, Clone)]
struct Params {
    ints: Vec<(u32, i32)>,
    bools: Vec<(u32, bool)>,
}

fn robust() -> Params {
    Params {
        ints: vec![
            (vr::INTERNAL_MODEL, 1),
            (vr::HARMONICS, 40),
            (vr::OBSERVER_WEIGHTING, 1),
        ],
        bools: vec![],
    }
}

fn with(mut p: Params, ints: &[(u32, i32)], bools: &[(u32, bool)]) -> Params {
    p.ints.extend_from_slice(ints);
    p.bools.extend_from_slice(bools);
    p
}

fn instantiate<'a>(p: &Params, rec: &'a Recorder) -> Slave<'a> {
    let guid = fmi2_slave::guid::guid(PrcController::info());
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "ctrl", &guid, None, rec);
    for &(r, v) in &p.ints {
        s.set_integers(&[r], &[v]);
    }
    for &(r, v) in &p.bools {
        s.set_booleans(&[r], &[v]);
    }
    s
}

/// Per period: RMS and max |e| of e = y − r per joint, over `periods` periods of the loop
/// with the plant at rest at the pick posture with input dead time `dead_time`.
fn run(p: &Params, dead_time: f64, periods: usize) -> Vec<([f64; 2], [f64; 2])> {
    let rec = Recorder::new();
    let mut s = instantiate(p, &rec);
    s.initialize(0.0);
    let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let params = PlantParams {
        dead_time,
        ..PlantParams::arm()
    };
    let mut plant = Plant::new(&model, &params, &[0.0; 2]).unwrap();
    let mut out = [0.0; 4];
    let mut stats = Vec::new();
    let (mut sq, mut mx) = ([0.0f64; 2], [0.0f64; 2]);
    for k in 0..periods * N {
        let y = [plant.outputs()[0], plant.outputs()[1]];
        s.get_reals(&[vr::U1, vr::U2, vr::R1, vr::R2], &mut out);
        for i in 0..2 {
            let e = y[i] - out[2 + i];
            sq[i] += e * e;
            mx[i] = mx[i].max(e.abs());
        }
        if (k + 1) % N == 0 {
            stats.push((sq.map(|v| (v / N as f64).sqrt()), mx));
            (sq, mx) = ([0.0; 2], [0.0; 2]);
        }
        s.set_reals(&[vr::Y1, vr::Y2], &y);
        s.do_step(TS);
        if !out.iter().all(|v| v.is_finite()) || out[0].abs() > 1e9 {
            // Diverged: report it as an infinite error from here on.
            stats.push(([f64::INFINITY; 2], [f64::INFINITY; 2]));
            break;
        }
        plant.step(TS, &[out[0], out[1]], &[0.0; 2]).unwrap();
    }
    stats
}

#[test]
fn robust_mode_tracks_from_the_first_period_with_the_periodic_start() {
    let at_rest = run(&robust(), 0.0, 1);
    let periodic = run(&with(robust(), &[], &[(vr::START_PERIODIC, true)]), 0.0, 2);
    for (name, s) in [("at rest", &at_rest), ("periodic", &periodic)] {
        for (k, (rms, max)) in s.iter().enumerate() {
            eprintln!(
                "robust, {name}, period {}: RMS {:.5} / {:.5} deg, max |e| {:.5} / {:.5} deg",
                k + 1,
                rms[0],
                rms[1],
                max[0],
                max[1]
            );
        }
    }
    let (rms, max) = periodic[0];
    assert!(rms[0] <= 0.0061 && rms[1] <= 0.0088, "period 1 RMS {rms:?}");
    assert!(max[0] <= 0.03 && max[1] <= 0.05, "period 1 max {max:?}");
    // The at-rest start is far from that in period 1 (the robust loop converges slowly).
    assert!(at_rest[0].0[0] > 1.0, "{at_rest:?}");
}

#[test]
fn table_1_with_the_periodic_start_is_periodic_from_the_start() {
    let periodic = run(&Params::default().clone_with_periodic(), 0.0, 3);
    let at_rest = run(&Params::default(), 0.0, 3);
    for (k, ((rms, max), (rms0, _))) in periodic.iter().zip(&at_rest).enumerate() {
        eprintln!(
            "Table 1, periodic start, period {}: RMS {:.5} / {:.5} deg, max |e| {:.5} / {:.5} deg (at rest: RMS {:.5} / {:.5})",
            k + 1,
            rms[0],
            rms[1],
            max[0],
            max[1],
            rms0[0],
            rms0[1]
        );
    }
    // Period 1 within 1 % of the steady state (period 3), in RMS and max.
    let (last_rms, last_max) = periodic[2];
    let (rms, max) = periodic[0];
    for i in 0..2 {
        assert!((rms[i] / last_rms[i] - 1.0).abs() <= 0.01, "{periodic:?}");
        assert!((max[i] / last_max[i] - 1.0).abs() <= 0.01, "{periodic:?}");
    }
}

trait Periodic {
    fn clone_with_periodic(&self) -> Params;
}

impl Periodic for Params {
    fn clone_with_periodic(&self) -> Params {
        with(self.clone(), &[], &[(vr::START_PERIODIC, true)])
    }
}

#[test]
fn periodic_start_is_refused_with_an_external_reference_or_without_rest() {
    for (p, text) in [
        (
            with(
                Params::default(),
                &[(vr::REFERENCE_SOURCE, 1)],
                &[(vr::START_PERIODIC, true)],
            ),
            "`start_periodic` = true: must be false with reference_source = 1",
        ),
        (
            with(
                Params::default(),
                &[],
                &[(vr::START_PERIODIC, true), (vr::START_AT_REST, false)],
            ),
            "`start_periodic` = true: must be false while start_at_rest = false",
        ),
    ] {
        let rec = Recorder::new();
        let mut s = instantiate(&p, &rec);
        assert_eq!(s.try_initialize(0.0), fmi2Status::fmi2Error);
        assert!(rec.contains(text), "{text}:\n{}", rec.dump());
    }
}

#[test]
fn design_delay_is_validated_naming_the_variable() {
    // Beyond the variable's range (0..100) fmi2SetInteger refuses; the design checks it too.
    let cfg = prc::controller::ControllerConfig {
        design_delay: 101,
        ..Default::default()
    };
    assert_eq!(
        cfg.validate().unwrap_err().to_string(),
        "invalid parameter `design_delay` = 101: must be in 0..=100 [samples]"
    );
}

#[test]
fn design_for_the_plant_dead_time_keeps_the_nominal_tracking() {
    let nominal = run(&Params::default(), 0.0, 3);
    let designed = run(
        &with(Params::default(), &[(vr::DESIGN_DELAY, 1)], &[]),
        TS,
        3,
    );
    let ignored = run(&Params::default(), TS, 3);
    for (name, s) in [
        ("no delay, design_delay 0", &nominal),
        ("dead_time 0.05 s, design_delay 1", &designed),
        ("dead_time 0.05 s, design_delay 0", &ignored),
    ] {
        let (rms, max) = s.last().unwrap();
        eprintln!(
            "Table 1, {name}: {} periods, last RMS {:.5} / {:.5} deg, max |e| {:.5} / {:.5} deg",
            s.len(),
            rms[0],
            rms[1],
            max[0],
            max[1]
        );
    }
    // Stable and periodic, within twice the nominal error: measured 0.309 / 0.454 deg
    // against 0.184 / 0.286 deg. (Table 1's fixed weights give a slower loop on the delayed
    // model; the robust mode below recovers the nominal figures.)
    let (rms_nom, _) = nominal[2];
    let (rms, _) = designed[2];
    let (rms_before, _) = designed[1];
    for i in 0..2 {
        assert!(
            rms[i] <= 2.0 * rms_nom[i],
            "joint {}: {} vs nominal {}",
            i + 1,
            rms[i],
            rms_nom[i]
        );
        assert!((rms[i] / rms_before[i] - 1.0).abs() <= 1e-3, "{designed:?}");
    }
    // Without the delay in the design the same dead time is far worse or unstable.
    let (rms_bad, _) = *ignored.last().unwrap();
    assert!(
        rms_bad[0] > 10.0 * rms[0] || !rms_bad[0].is_finite(),
        "{ignored:?}"
    );
}

#[test]
fn robust_mode_designed_for_the_dead_time_tracks_like_the_nominal_loop() {
    // With the periodic start both are on their periodic orbit from the first period.
    let periodic = &[(vr::START_PERIODIC, true)];
    let nominal = run(&with(robust(), &[], periodic), 0.0, 2);
    let designed = run(
        &with(robust(), &[(vr::DESIGN_DELAY, 2)], periodic),
        2.0 * TS,
        2,
    );
    for (name, s) in [
        ("no delay", &nominal),
        ("dead_time 0.1 s, design_delay 2", &designed),
    ] {
        let (rms, max) = s[1];
        eprintln!(
            "robust, {name}, period 2: RMS {:.5} / {:.5} deg, max |e| {:.5} / {:.5} deg",
            rms[0], rms[1], max[0], max[1]
        );
    }
    for i in 0..2 {
        assert!(
            designed[1].0[i] <= 1.1 * nominal[1].0[i],
            "{designed:?} vs {nominal:?}"
        );
        assert!(designed[0].0[i] <= 1.1 * nominal[1].0[i], "{designed:?}");
    }
}
