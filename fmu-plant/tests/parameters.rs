//! ArmPlant's `freq_scale`, `u1_sat`, `u2_sat` through the exported FMI functions of the
//! rlib: validated at fmi2ExitInitializationMode with a message naming the variable, and a
//! run equal to the plant math (`prc::plant::Plant`) with the same parameters.

use armplant::{ArmPlant, vr};
use fmi2_slave::Model;
use fmi2_slave::ffi::fmi2Status;
use fmi2_testkit::Recorder;
use fmi2_testkit::slave::Slave;
use prc::plant::{Plant, PlantParams};

fn guid() -> String {
    fmi2_slave::guid::guid(ArmPlant::info())
}

#[test]
fn bad_values_are_refused_at_initialization_naming_the_variable() {
    for (var, value, text) in [
        (
            vr::FREQ_SCALE,
            0.0,
            "freq_scale = 0: must be finite and > 0",
        ),
        (
            vr::FREQ_SCALE,
            -2.0,
            "freq_scale = -2: must be finite and > 0",
        ),
        (
            vr::FREQ_SCALE,
            1e308 * 10.0,
            "freq_scale = inf: must be finite and > 0",
        ),
        (
            vr::U1_SAT,
            0.0,
            "u1_sat = 0: must be > 0 (>= 1e300: no saturation)",
        ),
        (
            vr::U2_SAT,
            -1.5,
            "u2_sat = -1.5: must be > 0 (>= 1e300: no saturation)",
        ),
    ] {
        let rec = Recorder::new();
        let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "plant", &guid(), None, &rec);
        s.set_reals(&[var], &[value]);
        assert_eq!(s.try_initialize(0.0), fmi2Status::fmi2Error, "{text}");
        assert!(rec.contains(text), "{text}:\n{}", rec.dump());
    }
}

#[test]
fn scaled_and_saturated_plant_equals_the_math() {
    let rec = Recorder::new();
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "plant", &guid(), None, &rec);
    s.set_reals(
        &[vr::FREQ_SCALE, vr::U1_SAT, vr::U2_SAT, vr::DEAD_TIME],
        &[0.85, 60.0, 120.0, 0.03],
    );
    s.initialize(0.0);
    let ss = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let params = PlantParams {
        freq_scale: 0.85,
        u_sat: vec![60.0, 120.0],
        dead_time: 0.03,
        ..PlantParams::arm()
    };
    let mut plant = Plant::new(&ss, &params, &[0.0; 2]).unwrap();
    let mut y = [0.0; 2];
    for k in 0..400 {
        s.get_reals(&[vr::Y1, vr::Y2], &mut y);
        assert_eq!(y, plant.outputs(), "k = {k}");
        // Beyond the limits at times: −40 ± 80, 95 ± 60.
        let u = [
            -40.0 + 80.0 * (k as f64 * 0.05).sin(),
            95.0 + 60.0 * (k as f64 * 0.03).cos(),
        ];
        s.set_reals(&[vr::U1, vr::U2], &u);
        s.do_step(0.05);
        plant.step(0.05, &u, &[0.0; 2]).unwrap();
    }
    // The defaults are the nominal plant without saturation.
    let rec = Recorder::new();
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "plant", &guid(), None, &rec);
    s.initialize(0.0);
    let mut d = [0.0; 3];
    s.get_reals(&[vr::FREQ_SCALE, vr::U1_SAT, vr::U2_SAT], &mut d);
    assert_eq!(d, [1.0, 1e300, 1e300]);
}
