//! `resources/generated.toml`: the mark of a generated FMU. `prc-fmu generate` writes it
//! beside the model file (and the reference) it copies into the FMU's resources; the FMU
//! reads it at `fmi2Instantiate` and builds its variable table from the model it names.
//! A shipped FMU has no such file and serves its compiled table.
//!
//! ```toml
//! model_identifier = "ServoController"
//! model_name = "ServoController"
//! model_file = "servo.toml"
//! reference = "reference.csv"   # optional
//! ```

use std::path::{Path, PathBuf};

use fmi2_slave::Resources;
use prc::model::TfModel;
use serde::{Deserialize, Serialize};

/// The manifest's file name in `resources/`.
pub const FILE: &str = "generated.toml";

/// What a generated FMU was generated from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The modelIdentifier (and the archive's and binary's name).
    pub model_identifier: String,
    /// The modelName.
    pub model_name: String,
    /// The model file in `resources/` (the design model of the controller, the physics
    /// of the plant).
    pub model_file: String,
    /// The one-period reference file in `resources/`, if generated with one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
}

/// A manifest read from a resources folder, with what it names.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The manifest.
    pub manifest: Manifest,
    /// The resources folder.
    pub dir: PathBuf,
    /// The model it names.
    pub model: TfModel,
    /// The text of the manifest and the model file: what the table is built from.
    pub key: String,
}

impl Manifest {
    /// The TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a manifest serializes")
    }
}

/// The file `name` of the resources folder `dir`, refusing anything but a plain name.
pub fn resource(dir: &Path, name: &str) -> Result<PathBuf, String> {
    fmi2_slave::resource::resource_file(dir, name)
}

/// The manifest of the FMU whose resources are `resources`, with its model; `Ok(None)`
/// for a shipped FMU (no resources folder or no manifest in it).
pub fn read(resources: &Resources) -> Result<Option<Generated>, String> {
    let Resources::Dir(dir) = resources else {
        return Ok(None);
    };
    let path = dir.join(FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("resources/{FILE}: cannot read it: {e}"))?;
    let manifest: Manifest = toml::from_str(&text)
        .map_err(|e| format!("resources/{FILE}: {}", e.message().trim_end()))?;
    let model_path = resource(dir, &manifest.model_file)
        .map_err(|e| format!("resources/{FILE}: model_file: {e}"))?;
    let model_text = std::fs::read_to_string(&model_path)
        .map_err(|e| format!("resources/{}: cannot read it: {e}", manifest.model_file))?;
    let model = TfModel::from_toml_str(&model_text)
        .map_err(|e| format!("resources/{}: {e}", manifest.model_file))?;
    Ok(Some(Generated {
        key: format!("{text}\n{model_text}"),
        manifest,
        dir: dir.clone(),
        model,
    }))
}
