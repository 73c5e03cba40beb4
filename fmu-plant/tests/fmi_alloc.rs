//! Zero heap allocations per `fmi2DoStep` (and per `fmi2SetReal` / `fmi2GetReal` of a
//! master's step) of ArmPlant, through the exported C functions of the rlib, counted with
//! a global allocator (the allocation target). The math-level check is `prc/tests/plant_alloc.rs`.

use armplant::{ArmPlant, vr};
use fmi2_slave::Model;
use fmi2_testkit::Recorder;
use fmi2_testkit::alloc::allocations;
use fmi2_testkit::slave::Slave;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

#[test]
fn master_step_does_not_allocate_once_warm() {
    let guid = fmi2_slave::guid::guid(ArmPlant::info());
    // Default; dead time between grid points (two ZOH pieces per step); noise on; the
    // last with scaled frequencies and a saturation that binds.
    for (dead_time, noise_std, freq_scale, u_sat) in [
        (0.0, 0.0, 1.0, 1e300),
        (0.12, 0.0, 1.0, 1e300),
        (0.03, 0.2, 1.0, 1e300),
        (0.03, 0.0, 1.2, 2.0),
    ] {
        let rec = Recorder::new();
        let at_start = allocations();
        let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "plant", &guid, None, &rec);
        assert!(
            allocations() > at_start,
            "the counter sees the FMU's allocations"
        );
        s.set_reals(
            &[
                vr::DEAD_TIME,
                vr::NOISE_STD,
                vr::FREQ_SCALE,
                vr::U1_SAT,
                vr::U2_SAT,
            ],
            &[dead_time, noise_std, freq_scale, u_sat, u_sat],
        );
        s.initialize(0.0);
        let mut y = [0.0; 2];
        let mut step = |s: &mut Slave<'_>, k: usize| {
            let u = [
                (k as f64 * 0.01).sin() * 5.0,
                (k as f64 * 0.013).cos() * 3.0,
            ];
            s.set_reals(&[vr::U1, vr::U2], &u);
            s.do_step(0.05);
            s.get_reals(&[vr::Y1, vr::Y2], &mut y);
        };
        // Warm-up: the ZOH cache fills and the delay line reaches its length.
        for k in 0..20 {
            step(&mut s, k);
        }
        let before = allocations();
        for k in 20..5020 {
            step(&mut s, k);
        }
        let n = allocations() - before;
        assert_eq!(
            n, 0,
            "dead_time = {dead_time}, noise_std = {noise_std}, freq_scale = {freq_scale}, u_sat = {u_sat}: {n} allocations in 5000 steps"
        );
        assert!(y.iter().all(|v| v.is_finite()));
    }
}
