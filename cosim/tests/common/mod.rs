//! What the master's reader tests share: the committed model descriptions of the two
//! FMUs, two small models and the foreign-style SSP in `tests/data/`, and a loader that
//! serves them by FMU file name, so no FMU has to be built.

// Each test binary uses a part of this module.
#![allow(dead_code)]

use std::path::Path;
use std::sync::OnceLock;

use cosim::model::ModelInfo;

/// The committed modelDescription.xml of ArmPlant.
pub const ARM: &str = include_str!("../../../modelDescription/ArmPlant.xml");
/// The committed modelDescription.xml of PrcController.
pub const PRC: &str = include_str!("../../../modelDescription/PrcController.xml");
/// A small model with an Integer output, a Boolean parameter, a String parameter and a
/// local variable.
pub const COUNTER: &str = include_str!("../data/counter.xml");
/// A gain with an input in rad and an output in deg.
pub const GAIN: &str = include_str!("../data/gain.xml");
/// A foreign-style SSD (OMSimulator-like): the components sit in the sub-system "loop",
/// whose connectors carry y1 out and back in; parameters come from an inline set mapped
/// by an inline ssm:ParameterMapping (a rename with a linear transformation) and from
/// `resources/ctrl set.ssv` ([`CTRL_SET`]) of bare names bound to the top-level system
/// with prefix="loop.PrcController."; one name reaches no element (ignored, as the
/// standard says).
pub const FOREIGN_SSD: &str = include_str!("../data/foreign.ssd");
/// The `.ssv` [`FOREIGN_SSD`] binds: Np = 25, harmonics = 3.
pub const CTRL_SET: &str = include_str!("../data/ctrl_set.ssv");
/// A valid system file using every section, on ArmPlant.fmu, Counter.fmu and drive.csv.
pub const SYSTEM_TOML: &str = include_str!("../data/system.toml");

/// The model description an FMU file stands for, by its name (`resources/0001_ArmPlant.fmu`
/// is ArmPlant); parsed once per test binary.
pub fn info(name: &str) -> Option<ModelInfo> {
    static INFOS: OnceLock<[(&str, ModelInfo); 4]> = OnceLock::new();
    let infos = INFOS.get_or_init(|| {
        [
            ("ArmPlant.fmu", ARM),
            ("PrcController.fmu", PRC),
            ("Gain.fmu", GAIN),
            ("Counter.fmu", COUNTER),
        ]
        .map(|(n, xml)| (n, ModelInfo::from_xml(xml).unwrap()))
    });
    infos
        .iter()
        .find(|(n, _)| name.ends_with(n))
        .map(|(_, i)| i.clone())
}

/// The model-description loader of the reader tests: [`info`] by file name.
pub fn loader(p: &Path) -> anyhow::Result<ModelInfo> {
    let name = p.file_name().unwrap_or_default().to_string_lossy();
    info(&name).ok_or_else(|| anyhow::anyhow!("not an FMU: {name}"))
}

/// A package folder for the SSP tests: `resources/` with empty FMU files the [`loader`]
/// knows by name (as other tools number them, and plain) and `ctrl set.ssv`
/// ([`CTRL_SET`]); the test writes the SSD.
pub fn stub_package() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let res = dir.path().join("resources");
    std::fs::create_dir_all(&res).unwrap();
    for f in [
        "0001_ArmPlant.fmu",
        "0002_PrcController.fmu",
        "ArmPlant.fmu",
        "PrcController.fmu",
        "Gain.fmu",
    ] {
        std::fs::write(res.join(f), b"").unwrap();
    }
    std::fs::write(res.join("ctrl set.ssv"), CTRL_SET).unwrap();
    dir
}
