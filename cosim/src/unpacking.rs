//! FMU archives unpacked ahead of the run. Unpacking is the largest part of opening an
//! FMU (the hour's controller library alone is 2 MB), and the paths are known as soon as
//! the system file names them: the CLI starts unpacking each archive then, on a thread of
//! its own, so the extraction runs while the rest of the system is read and checked, and
//! the run takes the unpacked folder ([`crate::component::instantiate`]) instead of
//! unpacking again. Only files are unpacked here — no FMU code is loaded — so this is
//! safe ahead of validation. The CLI's [`crate::model::Loader`] leaves the archives of
//! isolated components alone (their workers unpack their own); an unpacking the run does
//! not take (a system refused after its FMUs were read) is removed when the `Unpacking`
//! is dropped.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::thread::JoinHandle;

use fmi2_host::archive::{ArchiveError, ArchiveLimits, FmuDir};

use crate::lock;

type Pending = JoinHandle<Result<FmuDir, ArchiveError>>;

/// Archives being unpacked on threads of their own, by path. Dropping it waits for the
/// unpackings not taken and removes their folders, so nothing is left behind.
#[derive(Default)]
pub struct Unpacking {
    limits: ArchiveLimits,
    pending: Mutex<Vec<(PathBuf, Pending)>>,
}

impl Unpacking {
    /// Unpacking with `limits` instead of the default ones (which are those a run
    /// opens its FMUs with).
    pub fn with_limits(limits: ArchiveLimits) -> Unpacking {
        Unpacking {
            limits,
            pending: Mutex::default(),
        }
    }

    /// Start unpacking the archive at `path` (with this `Unpacking`'s limits,
    /// [`ArchiveLimits::DEFAULT`] unless given) on a thread of its own. Nothing happens for a
    /// folder, for a path already started, when as many unpackings as there are cores are
    /// under way, or when no thread can be started: the run then opens that FMU itself.
    pub fn start(&self, path: &Path) {
        if !path.is_file() {
            return;
        }
        let cores = crate::cores();
        let mut pending = lock(&self.pending);
        if pending.len() >= cores || pending.iter().any(|(p, _)| p == path) {
            return;
        }
        let (owned, limits) = (path.to_path_buf(), self.limits.clone());
        let thread = std::thread::Builder::new()
            .name("fmu-unpack".into())
            .spawn(move || FmuDir::open_with(&owned, &limits));
        if let Ok(h) = thread {
            pending.push((path.to_path_buf(), h));
        }
    }

    /// The unpacked folder of `path` (waiting until it is done), or why unpacking
    /// failed; None when it was not started here (or was taken already).
    pub fn take(&self, path: &Path) -> Option<Result<FmuDir, ArchiveError>> {
        let handle = {
            let mut pending = lock(&self.pending);
            let i = pending.iter().position(|(p, _)| p == path)?;
            pending.swap_remove(i).1
        };
        Some(match handle.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        })
    }
}

impl Drop for Unpacking {
    fn drop(&mut self) {
        for (_, h) in lock(&self.pending).drain(..) {
            // Joined for the folder's removal (its FmuDir drops here); a panic while
            // unpacking has nobody left to report to.
            let _ = h.join();
        }
    }
}

impl std::fmt::Debug for Unpacking {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pending = lock(&self.pending);
        f.debug_list()
            .entries(pending.iter().map(|(p, _)| p))
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An archive started is taken once, unpacked like `FmuDir::open` does it; a folder,
    /// a second start of the same path and a path never started give nothing to take;
    /// an unpacking not taken is removed when the `Unpacking` is dropped.
    #[test]
    fn archives_are_unpacked_ahead_and_cleaned_up() {
        let dir = tempfile::tempdir().unwrap();
        let fmu = dir.path().join("m.fmu");
        let folder = dir.path().join("unpacked");
        std::fs::create_dir(&folder).unwrap();
        std::fs::write(folder.join("modelDescription.xml"), "<x/>").unwrap();
        {
            let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
            let opts = zip::write::SimpleFileOptions::default();
            zip.start_file("modelDescription.xml", opts).unwrap();
            std::io::Write::write_all(&mut zip, b"<fmiModelDescription/>").unwrap();
            zip.add_directory("resources/", opts).unwrap();
            zip.finish().unwrap();
        }
        // A parent of our own for the unpacked folders, to see what is left in it.
        let parent = tempfile::tempdir().unwrap();
        let left = || std::fs::read_dir(parent.path()).unwrap().count();
        let limits = ArchiveLimits {
            temp_parent: Some(parent.path().to_path_buf()),
            ..ArchiveLimits::DEFAULT
        };
        let u = Unpacking::with_limits(limits.clone());
        u.start(&fmu);
        u.start(&fmu);
        u.start(&folder);
        let got = u.take(&fmu).expect("started").expect("unpacked");
        assert!(got.is_extracted());
        assert!(
            got.root()
                .starts_with(std::fs::canonicalize(parent.path()).unwrap())
        );
        assert_eq!(
            std::fs::read(got.model_description_path()).unwrap(),
            b"<fmiModelDescription/>"
        );
        assert!(got.resources_dir().is_dir());
        assert!(u.take(&fmu).is_none(), "taken once");
        assert!(u.take(&folder).is_none(), "a folder is used in place");
        assert!(u.take(&dir.path().join("other.fmu")).is_none());
        assert_eq!(left(), 1);
        drop(got);
        assert_eq!(left(), 0);

        // Not taken: removed when the Unpacking is dropped (after it is done).
        let u = Unpacking::with_limits(limits);
        u.start(&fmu);
        assert_eq!(format!("{u:?}"), format!("[{fmu:?}]"));
        drop(u);
        assert_eq!(left(), 0);
    }

    /// An archive that cannot be unpacked is an error at `take`, as `Fmu::open`'s.
    #[test]
    fn a_bad_archive_is_an_error_when_taken() {
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.fmu");
        std::fs::write(&bad, b"not a zip").unwrap();
        let u = Unpacking::default();
        u.start(&bad);
        let e = u.take(&bad).expect("started").unwrap_err();
        assert!(e.to_string().contains("bad.fmu"), "{e}");
    }
}
