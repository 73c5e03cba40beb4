//! What the test crates share: archive builders (the `zip` writer for ordinary entries,
//! byte patches for the forms it will not write, a hand-made deflate bomb), a sandbox
//! whose temporary-folder parent the tests inspect, and the hostile test library.

// Each test crate uses a different subset of these helpers.
#![allow(dead_code)]

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi2_host::archive::{ArchiveError, ArchiveLimits, FmuDir};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

/// The Feedthrough modelDescription.xml.
pub const MD: &str = include_str!("../data/Feedthrough.xml");

pub enum E<'a> {
    File(&'a [u8]),
    Dir,
    Symlink(&'a str),
}

pub fn zip_bytes(entries: &[(&str, E<'_>)]) -> Vec<u8> {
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
pub struct Sandbox {
    pub dir: tempfile::TempDir,
}

impl Sandbox {
    pub fn new() -> Sandbox {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::create_dir(dir.path().join("tmp parent #1")).expect("mkdir");
        Sandbox { dir }
    }
    pub fn temp_parent(&self) -> PathBuf {
        self.dir.path().join("tmp parent #1")
    }
    pub fn limits(&self) -> ArchiveLimits {
        ArchiveLimits {
            temp_parent: Some(self.temp_parent()),
            ..ArchiveLimits::default()
        }
    }
    pub fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, bytes).expect("write archive");
        p
    }
    pub fn leftovers(&self) -> Vec<PathBuf> {
        std::fs::read_dir(self.temp_parent())
            .expect("read")
            .map(|e| e.expect("entry").path())
            .collect()
    }
}

pub fn valid_fmu() -> Vec<u8> {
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
pub fn patch_central(bytes: &mut [u8], name: &str, f: impl Fn(&mut [u8])) {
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

pub fn set_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[track_caller]
pub fn refused(sb: &Sandbox, bytes: &[u8], limits: &ArchiveLimits) -> ArchiveError {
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

/// A raw deflate stream of `1 + 258 * matches` zeros, written by hand with the fixed
/// Huffman code (a literal 0, then `matches` copies of length 258 at distance 1, 13 bits
/// each): 200 MB in 1.3 MB, built in milliseconds even in a debug build.
pub fn deflated_zeros(matches: usize) -> Vec<u8> {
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

pub fn crc32(data: &[u8]) -> u32 {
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
pub fn deflate_entry_archive(stream: &[u8], declared: u32, crc: u32) -> Vec<u8> {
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

/// The hostile library (`hostile/hostile.c`), compiled once per test binary with the
/// system C compiler into cargo's scratch folder for integration tests (`target/tmp`):
/// a static is never dropped, so a file in the temporary folder would outlive the run.
/// Written under a name of this process and renamed into place, so test binaries
/// running at the same time never load a half-written library.
pub fn hostile_so() -> &'static Path {
    static SO: OnceLock<PathBuf> = OnceLock::new();
    SO.get_or_init(|| {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile/hostile.c");
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        let part = dir.join(format!("fmi2-host-hostile-{}.so.part", std::process::id()));
        let out = dir.join("fmi2-host-hostile.so");
        let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
        let st = std::process::Command::new(cc)
            .args(["-shared", "-fPIC", "-O1", "-o"])
            .arg(&part)
            .arg(&src)
            .status()
            .expect("a C compiler (cc) to build the hostile test library");
        assert!(st.success(), "compiling {}", src.display());
        std::fs::rename(&part, &out).expect("renaming the hostile library into place");
        out
    })
}
