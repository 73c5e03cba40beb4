//! The archive limits: entry count, declared and actual entry size, total size, a zip
//! bomb (a hand-made deflate stream of 200 MB of zeros), and duplicate entries.

mod support;

use std::time::{Duration, Instant};

use fmi2_host::archive::{ArchiveError, ArchiveLimits, FmuDir, extract_zip};
use support::{
    E, Sandbox, crc32, deflate_entry_archive, deflated_zeros, patch_central, refused, set_u32,
    zip_bytes,
};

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
