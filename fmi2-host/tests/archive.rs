//! FMU archives built in the test with the `zip` writer (and patched byte by byte where
//! the writer would not produce the hostile form): escapes, symlinks, entry and size
//! limits, a zip bomb, duplicates, garbage, and that the temporary folder is gone after
//! drop, error and panic.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fmi2_host::archive::{ArchiveError, ArchiveLimits, FmuDir, extract_zip};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

const MD: &str = include_str!("data/Feedthrough.xml");

enum E<'a> {
    File(&'a [u8]),
    Dir,
    Symlink(&'a str),
}

fn zip_bytes(entries: &[(&str, E<'_>)]) -> Vec<u8> {
    let mut w = ZipWriter::new(Cursor::new(Vec::new()));
    let opts = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    for (name, e) in entries {
        match e {
            E::File(data) => {
                w.start_file(*name, opts).expect("start");
                w.write_all(data).expect("write");
            }
            E::Dir => w.add_directory(*name, opts).expect("dir"),
            E::Symlink(target) => w.add_symlink(*name, *target, opts).expect("link"),
        }
    }
    w.finish().expect("finish").into_inner()
}

/// A test folder holding the archive and a separate parent for the temporary folder,
/// so that the test can see whether anything is left behind.
struct Sandbox {
    dir: tempfile::TempDir,
}

impl Sandbox {
    fn new() -> Sandbox {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::create_dir(dir.path().join("tmp parent #1")).expect("mkdir");
        Sandbox { dir }
    }
    fn temp_parent(&self) -> PathBuf {
        self.dir.path().join("tmp parent #1")
    }
    fn limits(&self) -> ArchiveLimits {
        ArchiveLimits {
            temp_parent: Some(self.temp_parent()),
            ..ArchiveLimits::default()
        }
    }
    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, bytes).expect("write archive");
        p
    }
    fn leftovers(&self) -> Vec<PathBuf> {
        std::fs::read_dir(self.temp_parent())
            .expect("read")
            .map(|e| e.expect("entry").path())
            .collect()
    }
}

fn valid_fmu() -> Vec<u8> {
    zip_bytes(&[
        ("modelDescription.xml", E::File(MD.as_bytes())),
        ("binaries/", E::Dir),
        (
            "binaries/linux64/Feedthrough.so",
            E::File(b"\x7fELF not really"),
        ),
        ("resources/a b#?%é.txt", E::File(b"data")),
        ("documentation/index.html", E::File(b"<html/>")),
    ])
}

/// Applies `f` to the central directory header (46 bytes and the name) of `name`.
fn patch_central(bytes: &mut [u8], name: &str, f: impl Fn(&mut [u8])) {
    let mut i = 0;
    while i + 46 <= bytes.len() {
        if bytes[i..].starts_with(&[0x50, 0x4b, 0x01, 0x02]) {
            let n = u16::from_le_bytes([bytes[i + 28], bytes[i + 29]]) as usize;
            if &bytes[i + 46..i + 46 + n] == name.as_bytes() {
                f(&mut bytes[i..i + 46 + n]);
                return;
            }
        }
        i += 1;
    }
    panic!("no central record for {name}");
}

fn set_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[track_caller]
fn refused(sb: &Sandbox, bytes: &[u8], limits: &ArchiveLimits) -> ArchiveError {
    let p = sb.write("x.fmu", bytes);
    let e = FmuDir::open_with(&p, limits).expect_err("must be refused");
    assert!(e.to_string().contains("x.fmu"), "names the archive: {e}");
    assert!(
        sb.leftovers().is_empty(),
        "temporary folder removed: {:?}",
        sb.leftovers()
    );
    e
}

#[test]
fn a_valid_fmu_is_extracted_privately_and_removed_on_drop() {
    let sb = Sandbox::new();
    let p = sb.write("Feedthrough.fmu", &valid_fmu());
    let fmu = FmuDir::open_with(&p, &sb.limits()).expect("valid");
    let root = fmu.root().to_path_buf();
    assert!(fmu.is_extracted());
    assert!(root.is_absolute());
    assert!(
        root.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with("fmu-"))
    );
    assert_eq!(
        root.parent(),
        Some(sb.temp_parent().canonicalize().expect("canon").as_path())
    );
    assert!(fmu.model_description_path().is_file());
    assert!(fmu.resources_dir().join("a b#?%é.txt").is_file());
    let bin = fmu.binary_path("Feedthrough");
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        assert!(bin.is_file(), "{}", bin.display());
        assert!(bin.ends_with("binaries/linux64/Feedthrough.so"));
    }
    let _ = bin;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).expect("meta").permissions().mode() & 0o7777;
        assert_eq!(mode(&root), 0o700, "private folder");
        assert_eq!(
            mode(&fmu.model_description_path()) & 0o111,
            0,
            "not executable"
        );
        assert_eq!(
            mode(&fmu.model_description_path()) & 0o022,
            0,
            "not writable by others"
        );
        assert_eq!(
            mode(&root.join("binaries/linux64/Feedthrough.so")) & 0o100,
            0o100
        );
    }
    let uri = fmu.resources_uri();
    assert!(uri.starts_with("file:///"), "{uri}");
    assert!(uri.ends_with("/resources/"), "{uri}");
    assert!(uri.contains("tmp%20parent%20%231"), "{uri}");
    assert!(!uri[7..].contains([' ', '#', '?']), "{uri}");
    let md = fmu.read_model_description().expect("modelDescription");
    assert_eq!(md.model_name, "Feedthrough");
    assert_eq!(fmu.source(), p.as_path());
    drop(fmu);
    assert!(!root.exists(), "removed on drop");
    assert!(sb.leftovers().is_empty());
}

#[test]
fn escaping_names_are_refused() {
    let sb = Sandbox::new();
    for name in [
        "../../x",
        "/etc/x",
        "C:/x",
        "a/../../x",
        "a\\..\\..\\x",
        "\\x",
        "ok/..",
        "a\0b",
    ] {
        let bytes = zip_bytes(&[
            ("modelDescription.xml", E::File(b"<x/>")),
            (name, E::File(b"evil")),
        ]);
        let e = refused(&sb, &bytes, &sb.limits());
        assert!(
            matches!(&e, ArchiveError::UnsafeEntry { entry, .. } if entry == name),
            "{name:?}: {e}"
        );
        assert!(e.to_string().contains(&format!("{name:?}")), "{e}");
    }
    assert!(!sb.dir.path().join("x").exists());
    assert!(!sb.temp_parent().join("x").exists());
}

#[test]
fn symlinks_are_refused() {
    let sb = Sandbox::new();
    let bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("resources/link", E::Symlink("/etc/passwd")),
    ]);
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(
        e.to_string()
            .contains("\"resources/link\" is a symbolic link"),
        "{e}"
    );
}

#[test]
fn special_files_are_refused_and_setuid_is_dropped() {
    let sb = Sandbox::new();
    let mut bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("fifo", E::File(b"")),
    ]);
    patch_central(&mut bytes, "fifo", |r| set_u32(r, 38, 0o010_644 << 16));
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(e.to_string().contains("special file"), "{e}");

    let mut bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("binaries/linux64/M.so", E::File(b"x")),
    ]);
    patch_central(&mut bytes, "binaries/linux64/M.so", |r| {
        set_u32(r, 38, 0o104_777 << 16)
    });
    let fmu = FmuDir::open_with(&sb.write("s.fmu", &bytes), &sb.limits()).expect("valid");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let m = std::fs::metadata(fmu.root().join("binaries/linux64/M.so"))
            .expect("meta")
            .permissions()
            .mode();
        assert_eq!(m & 0o7000, 0, "no setuid: {m:o}");
        assert_eq!(m & 0o022, 0, "not writable by others: {m:o}");
    }
}

#[test]
fn too_many_entries() {
    let sb = Sandbox::new();
    let names: Vec<String> = (0..10_000).map(|i| format!("resources/{i}")).collect();
    let mut entries: Vec<(&str, E<'_>)> = vec![("modelDescription.xml", E::File(b"<x/>"))];
    entries.extend(names.iter().map(|n| (n.as_str(), E::File(b""))));
    let bytes = zip_bytes(&entries);
    let t = Instant::now();
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(
        matches!(
            e,
            ArchiveError::TooManyEntries {
                count: 10_001,
                limit: 10_000,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "refused before extracting: {:?}",
        t.elapsed()
    );
    let small = ArchiveLimits {
        max_entries: 3,
        ..sb.limits()
    };
    let bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("a", E::File(b"")),
        ("b", E::Dir),
    ]);
    FmuDir::open_with(&sb.write("ok.fmu", &bytes), &small).expect("exactly at the limit");
}

#[test]
fn declared_entry_size_is_checked_first() {
    let sb = Sandbox::new();
    let big = vec![7u8; 2048];
    let bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("resources/big", E::File(&big)),
    ]);
    let limits = ArchiveLimits {
        max_entry_size: 1024,
        ..sb.limits()
    };
    let e = refused(&sb, &bytes, &limits);
    assert!(
        matches!(&e, ArchiveError::EntryTooLarge { entry, declared: true, size: 2048, .. } if entry == "resources/big"),
        "{e}"
    );
}

#[test]
fn actual_size_is_counted_when_the_header_lies() {
    let sb = Sandbox::new();
    let big = vec![0u8; 2 << 20];
    let mut bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("resources/liar", E::File(&big)),
    ]);
    patch_central(&mut bytes, "resources/liar", |r| set_u32(r, 24, 10));
    let arc = sb.write("liar.zip", &bytes);
    let dest = sb.dir.path().join("out");
    let limits = ArchiveLimits {
        max_entry_size: 1 << 20,
        ..sb.limits()
    };
    let e = extract_zip(&arc, &dest, &limits).expect_err("refused by counting");
    assert!(
        matches!(&e, ArchiveError::EntryTooLarge { entry, declared: false, .. } if entry == "resources/liar"),
        "{e}"
    );
    let written = std::fs::metadata(dest.join("resources/liar"))
        .map(|m| m.len())
        .unwrap_or(0);
    assert!(written <= 1 << 20, "wrote {written} bytes, over the limit");
}

#[test]
fn total_size_is_bounded() {
    let sb = Sandbox::new();
    let k = vec![1u8; 1024];
    let bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("a", E::File(&k)),
        ("b", E::File(&k)),
        ("c", E::File(&k)),
    ]);
    let limits = ArchiveLimits {
        max_total_size: 2500,
        ..sb.limits()
    };
    let e = refused(&sb, &bytes, &limits);
    assert!(
        matches!(&e, ArchiveError::TotalTooLarge { entry, .. } if entry == "c"),
        "{e}"
    );
}

/// A raw deflate stream of `1 + 258 * matches` zeros, written by hand with the fixed
/// Huffman code (a literal 0, then `matches` copies of length 258 at distance 1, 13 bits
/// each): 200 MB in 1.3 MB, built in milliseconds even in a debug build.
fn deflated_zeros(matches: usize) -> Vec<u8> {
    struct Bits {
        out: Vec<u8>,
        acc: u64,
        n: u32,
    }
    impl Bits {
        fn put(&mut self, value: u32, len: u32) {
            self.acc |= u64::from(value) << self.n;
            self.n += len;
            while self.n >= 8 {
                self.out.push(self.acc as u8);
                self.acc >>= 8;
                self.n -= 8;
            }
        }
        // Huffman codes go most significant bit first.
        fn code(&mut self, code: u32, len: u32) {
            self.put(code.reverse_bits() >> (32 - len), len);
        }
    }
    let mut b = Bits {
        out: Vec::new(),
        acc: 0,
        n: 0,
    };
    b.put(1, 1); // BFINAL
    b.put(1, 2); // BTYPE 01: fixed Huffman
    b.code(0x30, 8); // literal 0
    for _ in 0..matches {
        b.code(0xC5, 8); // length symbol 285: 258
        b.code(0, 5); // distance symbol 0: 1
    }
    b.code(0, 7); // end of block
    b.put(0, 7); // flush
    b.out
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &byte in data {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// An archive whose `resources/zeros` is the given deflate stream, declaring `declared`
/// bytes (honest or not) and the given CRC: the entry is stored, then its method is
/// patched to deflate.
fn deflate_entry_archive(stream: &[u8], declared: u32, crc: u32) -> Vec<u8> {
    let mut w = ZipWriter::new(Cursor::new(Vec::new()));
    let stored = SimpleFileOptions::default().compression_method(CompressionMethod::Stored);
    w.start_file("modelDescription.xml", stored).expect("start");
    w.write_all(b"<x/>").expect("write");
    w.start_file("resources/zeros", stored).expect("start");
    w.write_all(stream).expect("write");
    let mut bytes = w.finish().expect("finish").into_inner();
    let local = (0..bytes.len())
        .find(|&i| {
            bytes[i..].starts_with(&[0x50, 0x4b, 0x03, 0x04])
                && bytes[i + 30..].starts_with(b"resources/zeros")
        })
        .expect("local header");
    bytes[local + 8..local + 10].copy_from_slice(&8u16.to_le_bytes());
    set_u32(&mut bytes, local + 14, crc);
    set_u32(&mut bytes, local + 22, declared);
    patch_central(&mut bytes, "resources/zeros", |r| {
        r[10..12].copy_from_slice(&8u16.to_le_bytes());
        set_u32(r, 16, crc);
        set_u32(r, 24, declared);
    });
    bytes
}

#[test]
fn the_hand_made_deflate_stream_is_valid() {
    let sb = Sandbox::new();
    let zeros = vec![0u8; 1 + 258 * 10];
    let bytes = deflate_entry_archive(&deflated_zeros(10), zeros.len() as u32, crc32(&zeros));
    let fmu = FmuDir::open_with(&sb.write("z.fmu", &bytes), &sb.limits()).expect("valid");
    assert_eq!(
        std::fs::read(fmu.root().join("resources/zeros")).expect("read"),
        zeros
    );
}

#[test]
fn a_zip_bomb_is_refused_quickly_without_writing_past_the_limit() {
    let sb = Sandbox::new();
    let matches = 200_000_000 / 258;
    let stream = deflated_zeros(matches);
    assert!(
        stream.len() < 2 << 20,
        "highly compressed: {} bytes",
        stream.len()
    );
    let size = (1 + 258 * matches) as u32;
    let limits = ArchiveLimits {
        max_entry_size: 1 << 20,
        ..sb.limits()
    };
    for (declared, by_header) in [(size, true), (1000, false)] {
        // The CRC is wrong, but extraction must stop long before it is checked.
        let bytes = deflate_entry_archive(&stream, declared, 0);
        let arc = sb.write("bomb.fmu", &bytes);
        let t = Instant::now();
        let e = FmuDir::open_with(&arc, &limits).expect_err("bomb refused");
        assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
        assert!(
            matches!(&e, ArchiveError::EntryTooLarge { entry, declared, .. } if entry == "resources/zeros" && *declared == by_header),
            "{e}"
        );
        assert!(sb.leftovers().is_empty());
        let dest = sb.dir.path().join(format!("bomb-out-{declared}"));
        extract_zip(&arc, &dest, &limits).expect_err("bomb refused");
        let written = std::fs::metadata(dest.join("resources/zeros"))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(written <= 1 << 20, "wrote {written} bytes");
        if !by_header {
            assert!(
                written > 0,
                "the lying header is caught by counting while writing"
            );
        }
    }
}

#[test]
fn duplicate_entries_are_refused() {
    let sb = Sandbox::new();
    // The writer refuses duplicate names, so write "a" and "b" and rename "b".
    let mut bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("resources/a", E::File(b"1")),
        ("resources/b", E::File(b"2")),
    ]);
    let at: Vec<usize> = (0..bytes.len())
        .filter(|&i| bytes[i..].starts_with(b"resources/b"))
        .collect();
    assert_eq!(at.len(), 2, "local and central names");
    for i in at {
        bytes[i + 10] = b'a';
    }
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(
        matches!(&e, ArchiveError::Duplicate { entry, .. } if entry == "resources/a"),
        "{e}"
    );
    // The same path spelled twice.
    let bytes = zip_bytes(&[
        ("modelDescription.xml", E::File(b"<x/>")),
        ("x/y", E::File(b"1")),
        ("x//./y", E::File(b"2")),
    ]);
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(
        matches!(&e, ArchiveError::Duplicate { entry, .. } if entry == "x//./y"),
        "{e}"
    );
}

#[test]
fn garbage_and_truncated_archives() {
    let sb = Sandbox::new();
    let e = refused(&sb, b"this is not a zip archive at all", &sb.limits());
    assert!(matches!(e, ArchiveError::NotZip { .. }), "{e}");
    let e = refused(&sb, b"", &sb.limits());
    assert!(matches!(e, ArchiveError::NotZip { .. }), "{e}");
    let good = valid_fmu();
    for cut in [good.len() / 3, good.len() / 2, good.len() - 10] {
        refused(&sb, &good[..cut], &sb.limits());
    }
    // Corrupt compressed data with an intact directory: the CRC or inflate fails.
    let mut bytes = zip_bytes(&[("modelDescription.xml", E::File(MD.as_bytes()))]);
    for b in &mut bytes[60..200] {
        *b ^= 0x5a;
    }
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(e.to_string().contains("modelDescription.xml"), "{e}");
}

#[test]
fn an_archive_without_model_description() {
    let sb = Sandbox::new();
    let bytes = zip_bytes(&[("resources/a", E::File(b"1"))]);
    let e = refused(&sb, &bytes, &sb.limits());
    assert!(matches!(e, ArchiveError::NoModelDescription { .. }), "{e}");
}

#[test]
fn folders_are_used_in_place() {
    let sb = Sandbox::new();
    let folder = sb.dir.path().join("unpacked");
    std::fs::create_dir(&folder).expect("mkdir");
    let e = FmuDir::open(&folder).expect_err("no modelDescription.xml");
    assert!(matches!(e, ArchiveError::NoModelDescription { .. }), "{e}");
    assert!(e.to_string().contains("unpacked"), "{e}");
    std::fs::write(folder.join("modelDescription.xml"), MD).expect("write");
    let fmu = FmuDir::open(&folder).expect("valid");
    assert!(!fmu.is_extracted());
    assert_eq!(fmu.root(), folder.canonicalize().expect("canon"));
    assert!(fmu.read_model_description().is_ok());
    drop(fmu);
    assert!(folder.join("modelDescription.xml").is_file(), "left alone");
}

#[test]
fn a_missing_path_is_named() {
    let e = FmuDir::open(Path::new("/nonexistent/x.fmu")).expect_err("missing");
    assert!(matches!(e, ArchiveError::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/x.fmu"), "{e}");
}

#[test]
fn a_bad_model_description_names_the_file() {
    let sb = Sandbox::new();
    let bytes = zip_bytes(&[(
        "modelDescription.xml",
        E::File(b"<fmiModelDescription fmiVersion=\"1.0\"/>"),
    )]);
    let fmu = FmuDir::open_with(&sb.write("v1.fmu", &bytes), &sb.limits()).expect("extracts");
    let e = fmu.read_model_description().expect_err("FMI 1.0");
    assert!(
        e.to_string().contains("modelDescription.xml") && e.to_string().contains("fmiVersion"),
        "{e}"
    );
}

#[test]
fn the_temporary_folder_is_removed_when_unwinding() {
    let sb = Sandbox::new();
    let p = sb.write("ok.fmu", &valid_fmu());
    let limits = sb.limits();
    let result = std::panic::catch_unwind(|| {
        let fmu = FmuDir::open_with(&p, &limits).expect("valid");
        assert_eq!(
            std::fs::read_dir(fmu.root().parent().expect("parent"))
                .expect("read")
                .count(),
            1
        );
        panic!("the caller fails while holding the FMU");
    });
    assert!(result.is_err());
    assert!(sb.leftovers().is_empty(), "{:?}", sb.leftovers());
}

#[test]
fn the_defaults_are_documented_values() {
    let d = ArchiveLimits::default();
    assert_eq!(d.max_entries, 10_000);
    assert_eq!(d.max_entry_size, 1 << 30);
    assert_eq!(d.max_total_size, 4 << 30);
    assert_eq!(d.temp_parent, None);
}
