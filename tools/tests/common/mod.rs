//! What the tests of the master on real FMUs share: ArmPlant and the FaultInjector test
//! FMU, packaged once per test binary into `target/cosim-test-fmus` by the same code as
//! `prc-fmu package` (a nested `cargo build`).

// Each test binary uses a part of this module.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use prc_fmu::package;

/// The folder with ArmPlant.fmu and FaultInjector.fmu (packaged on first use).
pub fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = package::workspace_root();
        let dir = package::target_dir(&root).join("cosim-test-fmus");
        let plant = package::FMUS
            .iter()
            .copied()
            .filter(|f| f.model_identifier == "ArmPlant");
        let list: Vec<_> = plant.chain(package::FIXTURES.iter().copied()).collect();
        package::package(&list, &root, &dir).expect("packaging the test FMUs");
        dir
    })
}
