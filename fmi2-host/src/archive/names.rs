//! Entry names: turning an archive's name into a relative path that cannot leave the
//! extraction folder, and the raw central directory scan that finds duplicate names
//! (the `zip` crate keeps only the last of two entries with the same name, so it
//! cannot report them).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::PathBuf;

/// The safe relative path of an entry, or why there is none.
///
/// Both `/` and `\` separate components (archives written on Windows use `\`, and
/// Windows would honour it when extracting), so neither can smuggle a `..` through.
/// Refused: NUL bytes, absolute names, drive letters and any other `:` (Windows
/// streams), `..` components. Empty and `.` components (`a//b`, `./a`) are dropped.
pub(crate) fn safe_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("contains a NUL byte");
    }
    if name.starts_with('/') || name.starts_with('\\') {
        return Err("is an absolute path");
    }
    let mut path = PathBuf::new();
    for (i, part) in name.split(['/', '\\']).enumerate() {
        if i == 0 && part.len() >= 2 && part.as_bytes()[1] == b':' {
            return Err("starts with a drive letter");
        }
        match part {
            "" | "." => {}
            ".." => return Err("has a '..' component"),
            p if p.contains(':') => return Err("contains ':' (a drive or stream on Windows)"),
            p => path.push(p),
        }
    }
    if path.as_os_str().is_empty() {
        return Err("names no file");
    }
    Ok(path)
}

/// What the raw central directory says.
pub(crate) struct CentralDirectory {
    /// The entry count of the end record.
    pub(crate) declared_entries: usize,
    /// The names of the first records (at most the `max_records` asked for).
    pub(crate) names: Vec<Vec<u8>>,
}

/// The entry count and raw names of the central directory, or `None` when the
/// archive's end record cannot be located simply (Zip64, data before the archive): then
/// only the checks on what the `zip` crate reads apply. At most `max_records` names are
/// read, so a huge directory is refused before the `zip` crate parses all of it.
pub(crate) fn central_directory(file: &mut File, max_records: usize) -> Option<CentralDirectory> {
    const EOCD: [u8; 4] = [0x50, 0x4b, 0x05, 0x06];
    const CDH: [u8; 4] = [0x50, 0x4b, 0x01, 0x02];
    let len = file.seek(SeekFrom::End(0)).ok()?;
    // The end record is 22 bytes plus a comment of at most 65 535.
    let tail_len = len.min(22 + 65_535);
    file.seek(SeekFrom::Start(len - tail_len)).ok()?;
    let mut tail = Vec::new();
    file.take(tail_len).read_to_end(&mut tail).ok()?;
    let at = (0..tail.len().checked_sub(21)?)
        .rev()
        .find(|&i| tail[i..].starts_with(&EOCD))?;
    let eocd = tail.get(at..at + 22)?;
    let u16_at = |b: &[u8], i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
    let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let total = u16_at(eocd, 10);
    let cd_size = u32_at(eocd, 12);
    let cd_offset = u32_at(eocd, 16);
    if total == u16::MAX || cd_size == u32::MAX || cd_offset == u32::MAX {
        return None; // Zip64: the zip crate's own checks suffice.
    }
    let (cd_size, cd_offset) = (u64::from(cd_size), u64::from(cd_offset));
    if cd_offset.checked_add(cd_size)? > len {
        return None;
    }
    let declared_entries = usize::from(total);
    if declared_entries > max_records {
        return Some(CentralDirectory {
            declared_entries,
            names: Vec::new(),
        });
    }
    file.seek(SeekFrom::Start(cd_offset)).ok()?;
    let mut cd = Vec::new();
    file.take(cd_size).read_to_end(&mut cd).ok()?;
    let mut names = Vec::new();
    let mut p = 0usize;
    while names.len() < declared_entries {
        let rec = cd.get(p..p + 46)?;
        if !rec.starts_with(&CDH) {
            return None;
        }
        let n = usize::from(u16_at(rec, 28));
        let extra = usize::from(u16_at(rec, 30));
        let comment = usize::from(u16_at(rec, 32));
        names.push(cd.get(p + 46..p + 46 + n)?.to_vec());
        p += 46 + n + extra + comment;
    }
    Some(CentralDirectory {
        declared_entries,
        names,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_names() {
        assert_eq!(safe_path("a/b.txt"), Ok(PathBuf::from("a/b.txt")));
        assert_eq!(safe_path("./a//b/"), Ok(PathBuf::from("a/b")));
        assert_eq!(safe_path("a\\b"), Ok(PathBuf::from("a/b")));
        assert_eq!(
            safe_path("binaries/linux64/M.so"),
            Ok(PathBuf::from("binaries/linux64/M.so"))
        );
    }

    #[test]
    fn unsafe_names() {
        for (name, why) in [
            ("../x", "'..'"),
            ("a/../../x", "'..'"),
            ("a/..", "'..'"),
            ("a\\..\\..\\x", "'..'"),
            ("/etc/x", "absolute"),
            ("\\x", "absolute"),
            ("C:/x", "drive"),
            ("c:x", "drive"),
            ("a/b:c", "':'"),
            ("a\0b", "NUL"),
            ("", "no file"),
            ("./", "no file"),
        ] {
            let e = safe_path(name).expect_err(name);
            assert!(e.contains(why), "{name:?}: {e}");
        }
    }
}
