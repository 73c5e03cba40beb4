//! The default system of prc-fmu: ArmPlant + PrcController with Table 1 parameters, three
//! periods of the pick-and-place reference (`systems/arm_prc.toml`, embedded here; its
//! FMU paths are relative to `target/fmu/`).

use std::path::{Path, PathBuf};

/// The text of `systems/arm_prc.toml`.
pub const DEFAULT_SYSTEM: &str = include_str!("../../systems/arm_prc.toml");

/// Where the default system's FMUs are: `target/fmu/` of the workspace.
pub fn fmu_dir(root: &Path) -> PathBuf {
    root.join("target").join("fmu")
}
