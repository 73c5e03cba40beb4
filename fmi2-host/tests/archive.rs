//! FMU archives built in the test with the `zip` writer (and patched byte by byte where
//! the writer would not produce the hostile form): escaping names, symlinks and special
//! files, garbage, folders, and that the temporary folder is gone after drop, error and
//! panic. Size and count limits are in `archive_limits.rs`.

mod support;

use std::path::Path;

use fmi2_host::archive::{ArchiveError, ArchiveLimits, FmuDir};
use support::{E, MD, Sandbox, patch_central, refused, set_u32, valid_fmu, zip_bytes};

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

/// Byte flips and truncations of a valid FMU: extraction never panics, every refusal
/// names the archive, and nothing is left in the temporary parent.
#[test]
fn mutated_archives_never_panic_nor_leak() {
    use proptest::sample::Index;
    use proptest::test_runner::{Config, RngSeed, TestRunner};

    let sb = Sandbox::new();
    let good = valid_fmu();
    let config = Config {
        cases: 400,
        rng_seed: RngSeed::Fixed(0xf3a1),
        failure_persistence: None,
        ..Config::default()
    };
    let strategy = (
        proptest::collection::vec(
            (
                proptest::prelude::any::<Index>(),
                proptest::prelude::any::<u8>(),
            ),
            1..8,
        ),
        proptest::option::of(proptest::prelude::any::<Index>()),
    );
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |(flips, cut)| {
        let mut bytes = good.clone();
        for (i, b) in flips {
            let at = i.index(bytes.len());
            bytes[at] = b;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        let p = sb.write("m.fmu", &bytes);
        match FmuDir::open_with(&p, &sb.limits()) {
            Ok(fmu) => drop(fmu),
            Err(e) => proptest::prop_assert!(e.to_string().contains("m.fmu"), "{}", e),
        }
        proptest::prop_assert!(sb.leftovers().is_empty());
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}
