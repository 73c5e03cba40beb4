//! The master's stepping loop allocates nothing per step: the allocations a run makes on
//! the calling thread (fmi2_testkit's counting allocator counts per thread; the FMUs
//! allocate with their own allocator, the CSV writer on its thread) are the same for an
//! hour of 72 000 steps as for a minute of 1 200, up to the CSV chunks a writer that falls
//! behind may make the loop allocate (two vectors each, at most the writer's backlog).

use cosim::master::{self, Keep, RunOptions};
use cosim::model::ModelInfo;
use cosim::system::{self, Overrides, Source};

mod common;
use common::fmu_dir;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

/// Allocations on this thread of `master::run` of ArmPlant driven by a CSV signal for
/// `stop` seconds, streaming its CSV and keeping the last rows.
fn allocations_of_a_run(dir: &std::path::Path, stop: f64) -> usize {
    std::fs::write(
        dir.join("drive.csv"),
        "time,u1,u2\n0,0.1,0\n100,0.1,0\n100,-0.2,0.3\n",
    )
    .unwrap();
    let toml = format!(
        "stop = {stop:?}\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\", \"drive.u2 -> ArmPlant.u2\"]\n\
         record = [\"ArmPlant.y1\", \"ArmPlant.y2\", \"drive.u1\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"{}\"\n\
         [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
        fmu_dir().join("ArmPlant.fmu").display(),
        dir.join("drive.csv").display()
    );
    let src = Source {
        name: "alloc.toml".into(),
        text: &toml,
        base_dir: dir.to_path_buf(),
    };
    let sys = system::load(&src, &Overrides::default(), &ModelInfo::from_fmu).unwrap();
    let opts = RunOptions {
        csv: Some(dir.join("out.csv")),
        keep: Keep::Last(10),
        ..RunOptions::default()
    };
    let before = fmi2_testkit::alloc::allocations();
    let out = master::run(&sys, &opts).unwrap();
    let n = fmi2_testkit::alloc::allocations() - before;
    assert!(out.failure.is_none());
    assert_eq!(out.rows, sys.n_steps + 1);
    n
}

#[test]
fn the_loop_allocates_nothing_per_step() {
    let d = tempfile::tempdir().unwrap();
    // Once first: the test FMUs are packaged and every lazy table is made.
    allocations_of_a_run(d.path(), 1.0);
    let minute = allocations_of_a_run(d.path(), 60.0);
    let hour = allocations_of_a_run(d.path(), 3600.0);
    // One allocation per step would be 70 800 more; chunks for a lagging writer at most
    // 2 × 32 (stream.rs BACKLOG).
    assert!(
        hour <= minute + 64,
        "{minute} allocations in a minute's run, {hour} in an hour's"
    );
}
