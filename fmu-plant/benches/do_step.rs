//! `fmi2DoStep` of ArmPlant through the exported C function of the rlib (target:
//! ≤ 1 µs at h = 0.05), beside `prc::plant::Plant::step` (the math alone, for the FMI
//! layer's share), and the per-step value exchange of a master: `fmi2SetReal` of the two
//! inputs, `fmi2GetReal` of the two outputs.

#[macro_use]
#[path = "../../bench/short_criterion.rs"]
mod short_criterion;

use std::hint::black_box;

use armplant::{ArmPlant, vr};
use criterion::Criterion;
use fmi2_slave::Model;
use fmi2_testkit::Recorder;
use fmi2_testkit::slave::Slave;

const H: f64 = 0.05;

fn do_step(c: &mut Criterion) {
    let rec = Recorder::new();
    let guid = fmi2_slave::guid::guid(ArmPlant::info());
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "plant", &guid, None, &rec);
    s.initialize(0.0);
    // A moving input (the values do not change the cost: ZOH is linear).
    s.set_reals(&[vr::U1, vr::U2], &[10.0, -5.0]);
    let mut g = c.benchmark_group("plant");
    g.bench_function("fmi2DoStep_h0.05", |b| b.iter(|| s.do_step(black_box(H))));
    let mut u = [0.0, 0.0];
    g.bench_function("fmi2SetReal_2_inputs", |b| {
        b.iter(|| {
            u[0] += 1e-3;
            s.set_reals(&[vr::U1, vr::U2], black_box(&u))
        })
    });
    let mut y = [0.0; 2];
    g.bench_function("fmi2GetReal_2_outputs", |b| {
        b.iter(|| {
            s.get_reals(&[vr::Y1, vr::Y2], &mut y);
            black_box(y[0])
        })
    });
    let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let mut plant =
        prc::plant::Plant::new(&model, &prc::plant::PlantParams::arm(), &[0.0; 2]).unwrap();
    g.bench_function("Plant_step_math_only", |b| {
        b.iter(|| {
            plant
                .step(
                    black_box(H),
                    black_box(&[10.0, -5.0]),
                    black_box(&[0.0, 0.0]),
                )
                .unwrap()
        })
    });
    g.finish();
}

short_criterion_main!(do_step);
