//! Bounded, escape-proof zip extraction.
//!
//! Two passes: the first checks every entry's name, type and declared size before a
//! byte is written, so a hostile archive is refused without work; the second copies
//! the data, counting the bytes actually decompressed (headers can lie) against the
//! per-entry and total limits, and never writes past them.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{BufReader, Read, Seek, Write};
use std::path::{Path, PathBuf};

use zip::ZipArchive;

use super::names::{central_directory, safe_path};
use super::{ArchiveError, ArchiveLimits};

const S_IFMT: u32 = 0o170_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;
const S_IFLNK: u32 = 0o120_000;

/// An entry that passed the first pass.
struct Planned {
    index: usize,
    name: String,
    path: PathBuf,
    dir: bool,
}

/// Extracts `archive` into `dest` (created if missing) within `limits`, refusing
/// anything that could escape `dest` or exhaust the disk. On error `dest` may hold part
/// of the archive: extract into a fresh folder and remove it on error (as
/// [`super::FmuDir`] does with its temporary folder).
///
/// Files get mode 0644, or 0755 under `binaries/` (the FMU's shared libraries); the
/// archive's own permission bits are ignored, so nothing becomes setuid or writable by
/// others. Symbolic links and special files are refused. Existing files in `dest` are
/// never overwritten (an entry clashing with one is an error).
pub fn extract_zip(
    archive: &Path,
    dest: &Path,
    limits: &ArchiveLimits,
) -> Result<(), ArchiveError> {
    let arc = || archive.to_path_buf();
    let io_err = |what: &'static str| {
        move |source| ArchiveError::Io {
            path: archive.to_path_buf(),
            what,
            source,
        }
    };
    let mut file = File::open(archive).map_err(io_err("cannot open"))?;
    // The raw directory first: its entry count is refused before the zip crate parses
    // every record, and it shows duplicate names the zip crate would merge.
    let raw = central_directory(&mut file, limits.max_entries);
    if let Some(cd) = &raw
        && cd.declared_entries > limits.max_entries
    {
        return Err(ArchiveError::TooManyEntries {
            archive: arc(),
            count: cd.declared_entries,
            limit: limits.max_entries,
        });
    }
    file.rewind().map_err(io_err("cannot read"))?;
    let mut zip = ZipArchive::new(BufReader::new(file)).map_err(|e| ArchiveError::NotZip {
        archive: arc(),
        message: e.to_string(),
    })?;
    if zip.len() > limits.max_entries {
        return Err(ArchiveError::TooManyEntries {
            archive: arc(),
            count: zip.len(),
            limit: limits.max_entries,
        });
    }
    if let Some(cd) = &raw {
        let mut seen = HashSet::new();
        if let Some(dup) = cd.names.iter().find(|n| !seen.insert(n.as_slice())) {
            return Err(ArchiveError::Duplicate {
                archive: arc(),
                entry: String::from_utf8_lossy(dup).into_owned(),
            });
        }
    }

    let plan = plan(&mut zip, archive, limits)?;

    fs::create_dir_all(dest).map_err(|source| ArchiveError::Write {
        archive: arc(),
        entry: String::new(),
        path: dest.to_path_buf(),
        source,
    })?;
    let mut copier = Copier::new(limits);
    for p in &plan {
        let target = dest.join(&p.path);
        let write_err = |source| ArchiveError::Write {
            archive: arc(),
            entry: p.name.clone(),
            path: target.clone(),
            source,
        };
        if p.dir {
            make_dirs(&target).map_err(write_err)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            make_dirs(parent).map_err(write_err)?;
        }
        let mut entry = zip.by_index(p.index).map_err(|e| ArchiveError::Corrupt {
            archive: arc(),
            entry: p.name.clone(),
            message: e.to_string(),
        })?;
        let executable = p.path.starts_with("binaries");
        let mut out = create_file(&target, executable).map_err(write_err)?;
        copier.copy(&mut entry, &mut out, archive, p, &target)?;
        out.flush().map_err(write_err)?;
    }
    Ok(())
}

/// The first pass: names, types, declared sizes, duplicates.
fn plan<R: Read + Seek>(
    zip: &mut ZipArchive<R>,
    archive: &Path,
    limits: &ArchiveLimits,
) -> Result<Vec<Planned>, ArchiveError> {
    let mut plan = Vec::with_capacity(zip.len());
    let mut paths = HashSet::new();
    for index in 0..zip.len() {
        let stored_name = zip.name_for_index(index).unwrap_or("?").to_string();
        let e = zip.by_index_raw(index).map_err(|e| ArchiveError::Corrupt {
            archive: archive.to_path_buf(),
            entry: stored_name,
            message: e.to_string(),
        })?;
        let name = String::from_utf8_lossy(e.name_raw()).into_owned();
        let refuse = |reason: String| ArchiveError::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            reason,
        };
        let path = safe_path(&name).map_err(|r| refuse(r.to_string()))?;
        let mode = e.unix_mode();
        let kind = mode.map(|m| m & S_IFMT).unwrap_or(0);
        if kind == S_IFLNK {
            return Err(refuse("is a symbolic link".to_string()));
        }
        if kind != 0 && kind != S_IFREG && kind != S_IFDIR {
            return Err(refuse(format!(
                "is a special file (mode {:o})",
                mode.unwrap_or(0)
            )));
        }
        if e.encrypted() {
            return Err(refuse("is encrypted".to_string()));
        }
        let dir = kind == S_IFDIR || name.ends_with('/') || name.ends_with('\\');
        if !dir && e.size() > limits.max_entry_size {
            return Err(ArchiveError::EntryTooLarge {
                archive: archive.to_path_buf(),
                entry: name,
                size: e.size(),
                limit: limits.max_entry_size,
                declared: true,
            });
        }
        if !paths.insert(path.clone()) {
            return Err(ArchiveError::Duplicate {
                archive: archive.to_path_buf(),
                entry: name,
            });
        }
        drop(e);
        plan.push(Planned {
            index,
            name,
            path,
            dir,
        });
    }
    Ok(plan)
}

/// Copies the entries of one archive within its limits, through one buffer (a fresh one
/// per entry cost 16 page faults each).
struct Copier<'l> {
    limits: &'l ArchiveLimits,
    /// Bytes written for the archive so far.
    total: u64,
    buf: Vec<u8>,
}

impl<'l> Copier<'l> {
    fn new(limits: &'l ArchiveLimits) -> Copier<'l> {
        Copier {
            limits,
            total: 0,
            buf: vec![0u8; 64 * 1024],
        }
    }

    /// Copies one entry, refusing before writing a byte beyond the entry or total limit.
    fn copy(
        &mut self,
        from: &mut impl Read,
        to: &mut File,
        archive: &Path,
        p: &Planned,
        target: &Path,
    ) -> Result<(), ArchiveError> {
        let mut written: u64 = 0;
        loop {
            let n = match from.read(&mut self.buf) {
                Ok(0) => return Ok(()),
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    return Err(ArchiveError::Corrupt {
                        archive: archive.to_path_buf(),
                        entry: p.name.clone(),
                        message: e.to_string(),
                    });
                }
            };
            let n64 = n as u64;
            if written + n64 > self.limits.max_entry_size {
                return Err(ArchiveError::EntryTooLarge {
                    archive: archive.to_path_buf(),
                    entry: p.name.clone(),
                    size: written + n64,
                    limit: self.limits.max_entry_size,
                    declared: false,
                });
            }
            if self.total + n64 > self.limits.max_total_size {
                return Err(ArchiveError::TotalTooLarge {
                    archive: archive.to_path_buf(),
                    entry: p.name.clone(),
                    limit: self.limits.max_total_size,
                });
            }
            to.write_all(&self.buf[..n])
                .map_err(|source| ArchiveError::Write {
                    archive: archive.to_path_buf(),
                    entry: p.name.clone(),
                    path: target.to_path_buf(),
                    source,
                })?;
            written += n64;
            self.total += n64;
        }
    }
}

fn make_dirs(path: &Path) -> std::io::Result<()> {
    let mut b = fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        b.mode(0o755);
    }
    b.create(path)
}

/// A new file (never an existing one, and never through a symlink at its place).
fn create_file(path: &Path, executable: bool) -> std::io::Result<File> {
    let mut o = OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(if executable { 0o755 } else { 0o644 });
    }
    #[cfg(not(unix))]
    let _ = executable;
    o.open(path)
}
