//! SSP 1.0/1.1 (System Structure and Parameterization) systems: `cosim run FILE.ssp`, or
//! `FILE.ssd` in an unpacked folder.
//!
//! An `.ssp` is extracted with `fmi2_host::archive::extract_zip` (bounded, no entry can
//! leave the folder) into a temporary folder that lives as long as the returned
//! [`SspSystem`]. `SystemStructure.ssd` is read with `roxmltree`, and the result is the
//! same [`System`] a TOML system file gives, through the same validation: components are
//! FMUs, connections are traced through the connectors of (nested) systems to the FMU
//! variables at both ends, parameter bindings (`.ssv` files or inline sets, with an
//! optional parameter mapping) become the components' start values.
//!
//! - Parameter bindings apply from the top-level system inwards, each element's in
//!   document order; a later value of the same variable wins. `--parameter-set NAME`
//!   replaces the top-level system's bindings with the `.ssv` in `resources/` whose
//!   `ssv:ParameterSet name` (or file stem) is NAME; `--set` applies on top of all.
//! - The run goes from `ssd:DefaultExperiment` startTime (default 0) to stopTime
//!   (`--stop-time` overrides; one of them is needed). SSP 1.0 has no communication step:
//!   it is `--step`, else the smallest DefaultExperiment stepSize of the FMUs.
//! - Every FMU output is recorded (as in a system file without `record`).
//! - Refused, with the element and line: signal dictionaries, non-FMU components
//!   (nested SSP/SSD files), Model Exchange implementations, transformations on
//!   connections, unit conversion (connected variables or parameters in different units,
//!   unless `suppressUnitConversion="true"`), Enumeration and Binary parameter values,
//!   mapping transformations other than `ssc:LinearTransformation`, sources outside the
//!   package, system inputs nothing drives, unknown SSP elements. Parameters whose names
//!   reach no variable are ignored, as the standard says, with a warning.
//!
//! See `docs/master.md` for the user's view.

mod params;
mod ssd;
mod translate;
mod xml;

use std::ops::Deref;
use std::path::{Path, PathBuf};

use fmi2_host::archive::{ArchiveLimits, extract_zip};
use tempfile::TempDir;

use crate::model::Loader;
use crate::system::{Overrides, System, SystemError};
use xml::{SspProblem, XmlFile};

/// A validated system read from an SSP, with the folder its FMUs are in.
#[derive(Debug)]
pub struct SspSystem {
    /// The system.
    pub system: System,
    /// The SSD's folder (the temporary extraction of an `.ssp`).
    pub folder: PathBuf,
    extraction: Extraction,
}

/// The temporary extraction of an `.ssp`, removed when this is dropped (nothing for an
/// `.ssd` in a folder).
#[derive(Debug)]
pub struct Extraction(
    // Held for its Drop.
    #[allow(dead_code)] Option<TempDir>,
);

impl SspSystem {
    /// The system and the guard of its folder (keep the guard while the system runs).
    pub fn into_parts(self) -> (System, Extraction) {
        (self.system, self.extraction)
    }
}

impl Deref for SspSystem {
    type Target = System;

    fn deref(&self) -> &System {
        &self.system
    }
}

/// Whether `path` names an SSP system (`.ssp` archive or `.ssd` file).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp") || e.eq_ignore_ascii_case("ssd"))
}

/// Reads and validates the SSP at `path` (`.ssp` or `.ssd`). `parameter_set` is
/// `--parameter-set`; `load` reads an FMU's model description (normally
/// [`crate::model::ModelInfo::from_fmu`], see [`Loader`]).
pub fn load(
    path: &Path,
    parameter_set: Option<&str>,
    overrides: &Overrides,
    load: &dyn Loader,
) -> Result<SspSystem, SystemError> {
    let name = path.display().to_string();
    let fail = |problems: Vec<String>| SystemError {
        file: name.clone(),
        problems,
    };
    let whole = |m: String| fail(vec![format!("  {name}: {m}")]);
    let archive = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
    let (extraction, dir, ssd_path) = if archive {
        let tmp = tempfile::Builder::new()
            .prefix("ssp-")
            .tempdir()
            .map_err(|e| whole(format!("cannot create a temporary folder: {e}")))?;
        extract_zip(path, tmp.path(), &ArchiveLimits::DEFAULT).map_err(|e| whole(e.to_string()))?;
        let dir = tmp.path().to_path_buf();
        let ssd = dir.join("SystemStructure.ssd");
        if !ssd.is_file() {
            return Err(whole(
                "the archive has no SystemStructure.ssd at its root".into(),
            ));
        }
        (Some(tmp), dir, ssd)
    } else {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        (None, dir, path.to_path_buf())
    };
    let label = if archive {
        "SystemStructure.ssd".to_owned()
    } else {
        ssd_path
            .file_name()
            .map_or_else(|| name.clone(), |f| f.to_string_lossy().into_owned())
    };
    let file = XmlFile::read(&ssd_path, &label).map_err(|p| fail(render(&[p], &[])))?;
    let ssd = ssd::read(&file).map_err(|ps| fail(render(&ps, &[&file])))?;
    let pkg = translate::Package {
        dir: &dir,
        archive,
        ssd_file: &file,
        parameter_set,
    };
    let system = translate::build(&pkg, ssd, overrides, load).map_err(fail)?;
    Ok(SspSystem {
        system,
        folder: dir,
        extraction: Extraction(extraction),
    })
}

/// `  file:line: <element>: message` and the line of the file, for each problem.
pub(crate) fn render(problems: &[SspProblem], files: &[&XmlFile]) -> Vec<String> {
    problems
        .iter()
        .map(|p| {
            let o = &p.origin;
            match files.iter().find(|f| f.name == o.file) {
                Some(f) if o.line > 0 => format!(
                    "  {o}: {}\n   {:>4} | {}",
                    p.message,
                    o.line,
                    f.line_text(o.line).trim()
                ),
                _ => format!("  {o}: {}", p.message),
            }
        })
        .collect()
}
