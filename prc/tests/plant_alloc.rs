//! `Plant::step` must not allocate once warm (ARCHITECTURE.md: hot paths work on
//! preallocated buffers), checked with a counting global allocator.

use fmi2_testkit::alloc::allocations;
use prc::model::TfModel;
use prc::plant::{Plant, PlantParams, rest_drive};
use prc::realization::ccf16;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

#[test]
fn step_does_not_allocate_once_warm() {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let v = rest_drive(&ss, &PlantParams::arm().y_start).unwrap();
    // Dead times on, between and beyond the grid; noise on and off.
    for (dead_time, noise_std, h) in [
        (0.0, 0.0, 0.05),
        (0.12, 0.0, 0.05),
        (0.03, 0.2, 0.05),
        (0.1, 0.2, 0.05),
        (0.5, 0.0, 0.01),
    ] {
        let params = PlantParams {
            dead_time,
            noise_std,
            gain: vec![1.2, 0.9],
            ..PlantParams::arm()
        };
        let mut plant = Plant::new(&ss, &params, &[0.1, 0.0]).unwrap();
        let mut u = [0.0; 2];
        let d = [0.1, -0.05];
        let mut drive = |plant: &mut Plant, k: usize| {
            u[0] = v[0] + ((k / 13) % 4) as f64;
            u[1] = v[1] - ((k / 7) % 3) as f64;
            plant.step(h, &u, &d).unwrap();
        };
        // Warm-up: the delay line reaches its length, the sub-step lengths are cached.
        let warm = (dead_time / h).ceil() as usize + 3;
        for k in 0..warm {
            drive(&mut plant, k);
        }
        let before = allocations();
        let mut checksum = 0.0;
        for k in warm..warm + 2000 {
            drive(&mut plant, k);
            checksum += plant.outputs()[0];
        }
        let during = allocations() - before;
        assert!(checksum.is_finite());
        assert_eq!(
            during, 0,
            "dead_time {dead_time}, noise {noise_std}: {during} allocations in 2000 steps"
        );
    }
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert!(allocations() > before);
    drop(v);
}
