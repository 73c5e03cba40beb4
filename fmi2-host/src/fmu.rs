//! An FMU ready to instantiate: the unpacked archive, its model description and its
//! loaded binary, checked to be an FMI 2.0 co-simulation FMU for this platform.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::archive::{ArchiveError, ArchiveLimits, FmuDir};
use crate::description::{DescriptionError, ModelDescription};
use crate::instance::{Instance, InstantiateError, InstantiateOptions};
use crate::library::{Library, LoadError, Preloaded};
use crate::logger::Logger;

/// Largest modelDescription.xml read from an archive without extracting it.
const MAX_DESCRIPTION: u64 = 64 << 20;

/// Why an FMU cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The archive or folder.
    #[error(transparent)]
    Archive(#[from] ArchiveError),
    /// The model description.
    #[error("{path}: {source}")]
    Description {
        /// The FMU.
        path: PathBuf,
        /// What is wrong.
        source: DescriptionError,
    },
    /// It has no co-simulation interface.
    #[error(
        "{path}: \"{model}\" has no <CoSimulation> element: this host runs co-simulation FMUs only"
    )]
    NotCoSimulation {
        /// The FMU.
        path: PathBuf,
        /// modelName.
        model: String,
    },
    /// No binary for this platform.
    #[error("{path}: no binary for this platform: {binary} is missing")]
    NoBinary {
        /// The FMU.
        path: PathBuf,
        /// The expected file.
        binary: PathBuf,
    },
    /// The binary (or a preloaded library) cannot be loaded.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// Reading failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

/// How to open an FMU.
#[derive(Clone, Debug, Default)]
pub struct OpenOptions {
    /// Libraries to load with `RTLD_GLOBAL` before the FMU's binary (e.g. the Python
    /// runtime a Python-based FMU expects in its host).
    pub preload: Vec<PathBuf>,
    /// Bounds on the archive.
    pub limits: ArchiveLimits,
}

/// An opened FMU.
pub struct Fmu {
    // Field order is drop order: the library (after its instances, which hold an Arc) is
    // unloaded before its folder is removed.
    library: Arc<Library>,
    description: ModelDescription,
    dir: FmuDir,
    _preloaded: Vec<Preloaded>,
    path: PathBuf,
}

impl Fmu {
    /// Open an `.fmu` archive or an unpacked FMU folder, read its model description and
    /// load its co-simulation binary.
    pub fn open(path: &Path, opts: &OpenOptions) -> Result<Fmu, FmuError> {
        Fmu::from_dir(FmuDir::open_with(path, &opts.limits)?, opts)
    }

    /// The FMU in `dir`, unpacked already (e.g. by [`FmuDir::open_with`] on another
    /// thread while the caller did something else): read its model description and load
    /// its binary, as [`Fmu::open`] does after unpacking. `opts.limits` is not used (the
    /// archive was read with the limits `dir` was opened with). Errors name
    /// [`FmuDir::source`], the archive or folder as given.
    pub fn from_dir(dir: FmuDir, opts: &OpenOptions) -> Result<Fmu, FmuError> {
        let path = dir.source().to_path_buf();
        let preloaded = opts
            .preload
            .iter()
            .map(|p| Preloaded::load(p))
            .collect::<Result<Vec<_>, _>>()?;
        let xml_path = dir.model_description_path();
        let description =
            ModelDescription::from_file(&xml_path).map_err(|source| FmuError::Description {
                path: path.clone(),
                source,
            })?;
        let Some(cs) = &description.co_simulation else {
            return Err(FmuError::NotCoSimulation {
                path: path.clone(),
                model: description.model_name.clone(),
            });
        };
        let binary = dir.binary_path(&cs.model_identifier);
        if !binary.is_file() {
            return Err(FmuError::NoBinary {
                path: path.clone(),
                binary,
            });
        }
        let library = Arc::new(Library::load(&binary)?);
        Ok(Fmu {
            library,
            description,
            dir,
            _preloaded: preloaded,
            path: path.clone(),
        })
    }

    /// The model description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// The loaded binary.
    pub fn library(&self) -> &Arc<Library> {
        &self.library
    }

    /// The unpacked folder.
    pub fn dir(&self) -> &FmuDir {
        &self.dir
    }

    /// The path it was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A new co-simulation instance named `name`, with the FMU's GUID and resources.
    pub fn instantiate(
        &self,
        name: &str,
        visible: bool,
        logging_on: bool,
        logger: Logger,
    ) -> Result<Instance, InstantiateError> {
        let uri = self.dir.resources_uri();
        Instance::instantiate(
            Arc::clone(&self.library),
            &InstantiateOptions {
                name,
                guid: &self.description.guid,
                resource_uri: Some(&uri),
                visible,
                logging_on,
            },
            logger,
        )
    }
}

/// The model description of an `.fmu` archive (read from the archive without extracting
/// it) or of an unpacked FMU folder.
pub fn read_description(path: &Path) -> Result<ModelDescription, FmuError> {
    let io = |message: String| FmuError::Io {
        path: path.to_path_buf(),
        message,
    };
    let xml = if path.is_dir() {
        let p = path.join("modelDescription.xml");
        let f =
            std::fs::File::open(&p).map_err(|e| io(format!("cannot open {}: {e}", p.display())))?;
        read_bounded(f).map_err(|e| io(format!("cannot read modelDescription.xml: {e}")))?
    } else {
        let file = std::fs::File::open(path).map_err(|e| io(format!("cannot open: {e}")))?;
        let mut zip = zip::ZipArchive::new(file)
            .map_err(|e| io(format!("not an FMU (not a zip archive): {e}")))?;
        let entry = zip
            .by_name("modelDescription.xml")
            .map_err(|_| io("the archive has no modelDescription.xml".into()))?;
        read_bounded(entry).map_err(|e| io(format!("cannot read modelDescription.xml: {e}")))?
    };
    ModelDescription::parse(&xml).map_err(|source| FmuError::Description {
        path: path.to_path_buf(),
        source,
    })
}

fn read_bounded(r: impl Read) -> std::io::Result<String> {
    let mut s = String::new();
    let n = r.take(MAX_DESCRIPTION + 1).read_to_string(&mut s)?;
    if n as u64 > MAX_DESCRIPTION {
        return Err(std::io::Error::other(format!(
            "larger than {} MiB",
            MAX_DESCRIPTION >> 20
        )));
    }
    Ok(s)
}
