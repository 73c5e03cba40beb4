//! Opening FMU archives and unpacked FMU folders.
//!
//! An `.fmu` is a zip archive from a foreign source. [`FmuDir::open`] extracts it into a
//! fresh private temporary folder (`fmu-*`, mode 0700) that is removed when the
//! [`FmuDir`] is dropped, and on every error (and panic) before that. No entry may
//! escape the folder (`..`, absolute names, drive letters, symbolic links are refused),
//! and [`ArchiveLimits`] bound the entry count and the bytes actually decompressed, so a
//! zip bomb is refused after at most the limit is written. [`extract_zip`] is the same
//! extraction for other archives (SSP).

mod extract;
mod names;

use std::fs;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

use crate::description::{DescriptionError, ModelDescription};

pub use extract::extract_zip;

/// Bounds on what extracting an archive may cost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArchiveLimits {
    /// Most entries (files and folders). Default 10 000 (FMUs have tens).
    pub max_entries: usize,
    /// Largest entry, declared or actually decompressed, in bytes. Default 1 GiB.
    pub max_entry_size: u64,
    /// Most bytes decompressed in total. Default 4 GiB.
    pub max_total_size: u64,
    /// Folder the temporary `fmu-*` folder is created in. Default `None`: the system's
    /// temporary folder (`$TMPDIR`, `/tmp`).
    pub temp_parent: Option<PathBuf>,
}

impl ArchiveLimits {
    /// The documented defaults (also `Default`).
    pub const DEFAULT: ArchiveLimits = ArchiveLimits {
        max_entries: 10_000,
        max_entry_size: 1 << 30,
        max_total_size: 4 << 30,
        temp_parent: None,
    };
}

impl Default for ArchiveLimits {
    fn default() -> Self {
        ArchiveLimits::DEFAULT
    }
}

/// Why an archive or FMU folder was refused. Every refusal of an entry names the
/// archive and the entry.
#[derive(thiserror::Error, Debug)]
pub enum ArchiveError {
    /// A file or folder could not be opened or created.
    #[error("{}: {what}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was attempted.
        what: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a zip archive, or its central directory is damaged.
    #[error("{}: not a readable zip archive: {message}", archive.display())]
    NotZip {
        /// The archive.
        archive: PathBuf,
        /// The zip reader's complaint.
        message: String,
    },
    /// An entry whose name or type could escape or subvert the extraction folder.
    #[error("{}: entry {entry:?} {reason}; refused", archive.display())]
    UnsafeEntry {
        /// The archive.
        archive: PathBuf,
        /// The entry name as stored.
        entry: String,
        /// Why it is refused.
        reason: String,
    },
    /// More entries than [`ArchiveLimits::max_entries`].
    #[error("{}: {count} entries exceed the limit of {limit}", archive.display())]
    TooManyEntries {
        /// The archive.
        archive: PathBuf,
        /// Entries in its central directory.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// An entry larger than [`ArchiveLimits::max_entry_size`], by its header or by the
    /// bytes it actually decompressed to.
    #[error(
        "{}: entry {entry:?} {} {size} bytes, over the limit of {limit} bytes",
        archive.display(),
        if *declared { "declares" } else { "decompresses to at least" }
    )]
    EntryTooLarge {
        /// The archive.
        archive: PathBuf,
        /// The entry.
        entry: String,
        /// Declared size, or bytes decompressed when the limit was crossed.
        size: u64,
        /// The limit.
        limit: u64,
        /// Whether `size` is the header's (true) or counted (false).
        declared: bool,
    },
    /// The entries together decompress to more than [`ArchiveLimits::max_total_size`].
    #[error("{}: entry {entry:?} takes the archive over the total limit of {limit} bytes", archive.display())]
    TotalTooLarge {
        /// The archive.
        archive: PathBuf,
        /// The entry being extracted when the limit was crossed.
        entry: String,
        /// The limit.
        limit: u64,
    },
    /// Two entries with the same name (after normalizing separators and `.`).
    #[error("{}: entry {entry:?} appears more than once", archive.display())]
    Duplicate {
        /// The archive.
        archive: PathBuf,
        /// The repeated name.
        entry: String,
    },
    /// An entry's data cannot be read (bad compression, CRC mismatch, truncation).
    #[error("{}: entry {entry:?} is corrupt: {message}", archive.display())]
    Corrupt {
        /// The archive.
        archive: PathBuf,
        /// The entry.
        entry: String,
        /// The reader's complaint.
        message: String,
    },
    /// Writing an extracted entry failed.
    #[error("{}: entry {entry:?}: cannot write {}: {source}", archive.display(), path.display())]
    Write {
        /// The archive.
        archive: PathBuf,
        /// The entry (empty for the destination folder itself).
        entry: String,
        /// The file or folder being written.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The folder, or the extracted archive, has no `modelDescription.xml` at its root.
    #[error("{}: no modelDescription.xml at the FMU's root", path.display())]
    NoModelDescription {
        /// The folder or archive given.
        path: PathBuf,
    },
    /// The FMU's modelDescription.xml was refused.
    #[error("{}: {source}", path.display())]
    Description {
        /// The modelDescription.xml.
        path: PathBuf,
        /// Why.
        source: DescriptionError,
    },
}

/// An FMU's unpacked folder: a temporary extraction (removed on drop) or a folder given
/// by the caller (left alone).
#[derive(Debug)]
pub struct FmuDir {
    root: PathBuf,
    source: PathBuf,
    // Held for its Drop, which removes the extraction (also when unwinding).
    temp: Option<TempDir>,
}

/// The `binaries/` subfolder for this build's target (FMI 2.0 §2.1: win32, win64,
/// linux32, linux64, darwin32, darwin64).
pub const PLATFORM: &str = if cfg!(target_os = "windows") {
    if cfg!(target_pointer_width = "64") {
        "win64"
    } else {
        "win32"
    }
} else if cfg!(target_os = "macos") {
    if cfg!(target_pointer_width = "64") {
        "darwin64"
    } else {
        "darwin32"
    }
} else if cfg!(target_pointer_width = "64") {
    "linux64"
} else {
    "linux32"
};

/// The shared library extension for this build's target.
pub const LIBRARY_EXTENSION: &str = if cfg!(target_os = "windows") {
    "dll"
} else if cfg!(target_os = "macos") {
    "dylib"
} else {
    "so"
};

impl FmuDir {
    /// Opens an `.fmu` archive (extracted with the default [`ArchiveLimits`]) or an
    /// unpacked FMU folder (used in place).
    pub fn open(path: &Path) -> Result<FmuDir, ArchiveError> {
        FmuDir::open_with(path, &ArchiveLimits::DEFAULT)
    }

    /// Opens an archive or folder with the given limits.
    pub fn open_with(path: &Path, limits: &ArchiveLimits) -> Result<FmuDir, ArchiveError> {
        let io = |path: &Path, what: &'static str| {
            let path = path.to_path_buf();
            move |source| ArchiveError::Io { path, what, source }
        };
        let meta = fs::metadata(path).map_err(io(path, "cannot open the FMU"))?;
        if meta.is_dir() {
            let root = fs::canonicalize(path).map_err(io(path, "cannot resolve the folder"))?;
            if !root.join("modelDescription.xml").is_file() {
                return Err(ArchiveError::NoModelDescription {
                    path: path.to_path_buf(),
                });
            }
            return Ok(FmuDir {
                root,
                source: path.to_path_buf(),
                temp: None,
            });
        }
        let mut builder = tempfile::Builder::new();
        builder.prefix("fmu-");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(fs::Permissions::from_mode(0o700));
        }
        let parent = limits
            .temp_parent
            .clone()
            .unwrap_or_else(std::env::temp_dir);
        let temp = builder
            .tempdir_in(&parent)
            .map_err(io(&parent, "cannot create a temporary folder"))?;
        // Any `?` from here drops `temp`, which removes the partial extraction.
        extract_zip(path, temp.path(), limits)?;
        let root = fs::canonicalize(temp.path())
            .map_err(io(temp.path(), "cannot resolve the temporary folder"))?;
        if !root.join("modelDescription.xml").is_file() {
            return Err(ArchiveError::NoModelDescription {
                path: path.to_path_buf(),
            });
        }
        Ok(FmuDir {
            root,
            source: path.to_path_buf(),
            temp: Some(temp),
        })
    }

    /// The FMU's root folder (absolute).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The archive or folder it was opened from, as given.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Whether the root is a temporary extraction (removed on drop).
    pub fn is_extracted(&self) -> bool {
        self.temp.is_some()
    }

    /// `<root>/modelDescription.xml`.
    pub fn model_description_path(&self) -> PathBuf {
        self.root.join("modelDescription.xml")
    }

    /// `<root>/resources` (it may not exist: resources are optional).
    pub fn resources_dir(&self) -> PathBuf {
        self.root.join("resources")
    }

    /// The `fmuResourceLocation` for `fmi2Instantiate`: `file:///abs/path/resources/`,
    /// with every byte outside the URI's unreserved set and `/` percent-encoded (space,
    /// `%`, `#`, `?`, non-ASCII), as RFC 3986 requires.
    pub fn resources_uri(&self) -> String {
        file_uri(&self.resources_dir())
    }

    /// `<root>/binaries/<platform>/<model_identifier>.<so|dylib|dll>` for this target.
    pub fn binary_path(&self, model_identifier: &str) -> PathBuf {
        self.root
            .join("binaries")
            .join(PLATFORM)
            .join(format!("{model_identifier}.{LIBRARY_EXTENSION}"))
    }

    /// Reads and checks modelDescription.xml (default [`crate::description::ReaderLimits`]).
    pub fn read_model_description(&self) -> Result<ModelDescription, ArchiveError> {
        let path = self.model_description_path();
        ModelDescription::from_file(&path)
            .map_err(|source| ArchiveError::Description { path, source })
    }
}

/// A `file:` URI with a trailing slash for an absolute folder path.
fn file_uri(path: &Path) -> String {
    #[cfg(unix)]
    let text: Vec<u8> = {
        use std::os::unix::ffi::OsStrExt;
        path.as_os_str().as_bytes().to_vec()
    };
    #[cfg(not(unix))]
    let text: Vec<u8> = {
        // Windows: `\\?\C:\x` (canonicalized) or `C:\x` becomes `/C:/x`.
        let s = path.to_string_lossy().replace('\\', "/");
        let s = s.strip_prefix("//?/").unwrap_or(&s);
        format!("/{s}").into_bytes()
    };
    let mut uri = String::from("file://");
    uri.push_str(&percent_encode_path(&text, cfg!(windows)));
    if !uri.ends_with('/') {
        uri.push('/');
    }
    uri
}

/// Percent-encodes a path: unreserved characters, `/` and (on Windows) the `:` of a
/// leading `/C:/` stay.
fn percent_encode_path(bytes: &[u8], windows: bool) -> String {
    let drive = windows
        && bytes.len() >= 3
        && bytes[0] == b'/'
        && bytes[1].is_ascii_alphabetic()
        && bytes[2] == b':'
        && bytes.get(3).is_none_or(|&b| b == b'/');
    let mut s = String::with_capacity(bytes.len());
    for (i, &b) in bytes.iter().enumerate() {
        let keep = b.is_ascii_alphanumeric()
            || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/')
            || (drive && i == 2);
        if keep {
            s.push(char::from(b));
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_encoding_of_unsafe_bytes() {
        let unix = |b: &[u8]| percent_encode_path(b, false);
        assert_eq!(unix(b"/a b/%/#/?/x"), "/a%20b/%25/%23/%3F/x");
        assert_eq!(unix("/é".as_bytes()), "/%C3%A9");
        assert_eq!(unix(b"/a:b"), "/a%3Ab");
        assert_eq!(unix(b"/C:/x"), "/C%3A/x");
        assert_eq!(unix(b"/A-Z_a.z~0"), "/A-Z_a.z~0");
        assert_eq!(percent_encode_path(b"/C:/x y", true), "/C:/x%20y");
        assert_eq!(percent_encode_path(b"/a:b", true), "/a%3Ab");
    }

    #[test]
    fn platform_matches_the_target() {
        #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
        assert_eq!((PLATFORM, LIBRARY_EXTENSION), ("linux64", "so"));
        assert!(
            [
                "win32", "win64", "linux32", "linux64", "darwin32", "darwin64"
            ]
            .contains(&PLATFORM)
        );
    }
}
