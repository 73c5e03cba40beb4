//! The non-binary files of an FMU archive, written from the model's [`ModelInfo`].

use std::fs;
use std::path::Path;

use crate::Model;

/// Write `modelDescription.xml`, `documentation/index.html` and `resources/*` of model
/// `M` into `dir` (created if needed).
pub fn write_fmu_files<M: Model>(dir: &Path) -> std::io::Result<()> {
    let info = M::info();
    info.validate()
        .map_err(|e| std::io::Error::other(format!("invalid variable table: {e}")))?;
    fs::create_dir_all(dir.join("documentation"))?;
    fs::write(
        dir.join("modelDescription.xml"),
        crate::xml::model_description(info),
    )?;
    fs::write(
        dir.join("documentation").join("index.html"),
        crate::html::documentation(info),
    )?;
    if !info.resources.is_empty() {
        fs::create_dir_all(dir.join("resources"))?;
        for (name, bytes) in info.resources {
            fs::write(dir.join("resources").join(name), bytes)?;
        }
    }
    Ok(())
}

/// Check the generated files that are kept in the repository against the variable table:
/// `modelDescription/<modelIdentifier>.xml` and the variable table in `docs/fmus.md`, both
/// under `workspace_root`. With `PRC_FMU_BLESS` set in the environment they are rewritten
/// instead. Each FMU crate runs this in a unit test.
pub fn check_committed_files<M: Model>(workspace_root: &Path) -> Result<(), String> {
    let info = M::info();
    let bless = std::env::var_os("PRC_FMU_BLESS").is_some();
    let path = workspace_root
        .join("modelDescription")
        .join(format!("{}.xml", info.model_identifier));
    let generated = crate::xml::model_description(info);
    if bless {
        fs::write(&path, &generated).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let committed = fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        return Err(format!(
            "{} differs from the variable table; regenerate with PRC_FMU_BLESS=1 cargo test --release",
            path.display()
        ));
    }
    crate::markdown::check_readme(info, &workspace_root.join("docs").join("fmus.md"), bless)
}
