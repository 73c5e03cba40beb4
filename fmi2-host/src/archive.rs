//! Opening FMU archives and unpacked FMU folders. (Placeholder until the bounded,
//! traversal-safe extractor lands.)

use std::path::{Path, PathBuf};

/// Bounds on an archive.
#[derive(Clone, Debug, Default)]
pub struct ArchiveLimits {}

/// Why an archive cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ArchiveError(String);

/// An unpacked FMU.
pub struct FmuDir {
    root: PathBuf,
    _temp: Option<tempfile::TempDir>,
}

impl FmuDir {
    /// Open with limits.
    pub fn open_with(path: &Path, _limits: &ArchiveLimits) -> Result<FmuDir, ArchiveError> {
        if path.is_dir() {
            return Ok(FmuDir {
                root: path.to_path_buf(),
                _temp: None,
            });
        }
        let t = tempfile::Builder::new()
            .prefix("fmu-")
            .tempdir()
            .map_err(|e| ArchiveError(e.to_string()))?;
        let f = std::fs::File::open(path).map_err(|e| ArchiveError(e.to_string()))?;
        let mut z = zip::ZipArchive::new(f).map_err(|e| ArchiveError(e.to_string()))?;
        z.extract(t.path())
            .map_err(|e| ArchiveError(e.to_string()))?;
        Ok(FmuDir {
            root: t.path().to_path_buf(),
            _temp: Some(t),
        })
    }
    /// modelDescription.xml.
    pub fn model_description_path(&self) -> PathBuf {
        self.root.join("modelDescription.xml")
    }
    /// The binary.
    pub fn binary_path(&self, id: &str) -> PathBuf {
        self.root
            .join("binaries")
            .join(crate::library::platform())
            .join(format!("{id}.{}", crate::library::library_extension()))
    }
    /// resources URI.
    pub fn resources_uri(&self) -> String {
        format!("file://{}/resources/", self.root.display())
    }
}
