//! The default system of prc-fmu: ArmPlant + PrcController with Table 1 parameters, three
//! periods of the pick-and-place reference (`systems/arm_prc.toml`, embedded here; its
//! FMU paths point into `target/fmu/` from `systems/`).

use std::path::{Path, PathBuf};

/// The text of `systems/arm_prc.toml`.
pub const DEFAULT_SYSTEM: &str = include_str!("../../systems/arm_prc.toml");

/// The folder the default system's paths are relative to: `systems/` of the workspace.
pub fn base_dir(root: &Path) -> PathBuf {
    root.join("systems")
}
