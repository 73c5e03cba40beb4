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
