//! Fuzzing the two text readers of the master: the system file (`cosim::system::load`
//! with a stub model-description loader, as in `system_file.rs`) and the signal CSV
//! (`cosim::signal::SignalTable::parse`). Inputs are mutations of valid files (tokens of
//! the format inserted, ranges deleted, lines duplicated or swapped) and random token
//! soups. Every case must return (no panic, well under a second) and every error must
//! name a place: `sys.toml:<line>:<col>`, a command-line option, or — for a problem of
//! the file as a whole — the key in backquotes; a signal error names its line (or says
//! the file is empty or has no rows).
//!
//! `cargo test` runs 2 000 cases per reader (fixed seed); the `#[ignore]`d
//! `hundred_thousand_cases_per_reader` runs 100 000 each and prints counts and times:
//! `cargo test --release -p cosim --test reader_fuzz -- --ignored --nocapture`.
//! Also here: the size limit and deep nesting (the parser's recursion limit).

use std::path::Path;
use std::time::{Duration, Instant};

use cosim::signal::SignalTable;
use cosim::system::{self, Overrides, Source, SystemError};
use fmi2_testkit::fuzz;
use proptest::prelude::*;

mod common;
use common::SYSTEM_TOML as SEED;

const CSV_SEED: &str = "# comment\ntime,u1,u2,\"s,1\"\n0,0.1,0,a\n1,0.1,0,\"b \"\"q\"\"\"\n1,0.2,1e3,c\n\n2.5,-0,inf,d\n";

/// The format's keys and values after TOML's own tokens.
fn sys_tokens() -> Vec<&'static str> {
    fuzz::toml_tokens(&[
        "->",
        "\\x",
        "[[components]]",
        "[[signals]]",
        "[report]",
        "[components]",
        "name",
        "fmu",
        "stop",
        "step",
        "start",
        "parameters",
        "connections",
        "record",
        "isolate",
        "preload",
        "ArmPlant",
        "ArmPlant.y1",
        "C.n",
        "drive.u9",
        "drive.u1 -> C.x",
        "0x7fffffff",
        "2147483648",
        "period",
        "\"C.on\"",
        "tracking",
        "a.b.c",
    ])
}

const CSV_TOKENS: &[&str] = &[
    ",", "\"", "\n", "\r\n", "#", " ", "time", "0", "-1", "1e308", "nan", "inf", "1e999", "\"\"",
    "a", "é", "\u{0}", "\t", "u1", "true", ".", "-", "+", "0x10",
];

/// The folder the system files are read in: stub FMUs and a signal file. One per test,
/// removed when it ends (a folder in a static would never be).
fn stub_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for f in ["ArmPlant.fmu", "Counter.fmu"] {
        std::fs::write(d.path().join(f), b"").unwrap();
    }
    std::fs::write(d.path().join("drive.csv"), "time,u1,u2\n0,0.1,0\n1,0.2,0\n").unwrap();
    d
}

fn load(dir: &Path, text: &str) -> Result<system::System, SystemError> {
    let src = Source {
        name: "sys.toml".into(),
        text,
        base_dir: dir.to_path_buf(),
    };
    system::load(&src, &Overrides::default(), &common::loader)
}

/// Whether a rendered problem names where it is.
fn names_a_place(p: &str) -> bool {
    match p.strip_prefix("  sys.toml:") {
        Some(rest) => fuzz::names_toml_place(rest),
        None => p.starts_with("  --"),
    }
}

fn signal_error_named(e: &str) -> bool {
    e.starts_with("line ") || e.starts_with("empty file") || e.starts_with("no data rows")
}

/// One system-file case; `Ok(true)` if it loaded.
fn system_case(dir: &Path, text: &str) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = load(dir, text);
    let dt = t0.elapsed();
    prop_assert!(dt < Duration::from_secs(1), "{dt:?} for {text:?}");
    match r {
        Ok(_) => Ok(true),
        Err(e) => {
            for p in &e.problems {
                prop_assert!(names_a_place(p), "no place in {p:?}\nfor {text:?}");
            }
            prop_assert!(!e.problems.is_empty());
            Ok(false)
        }
    }
}

fn signal_case(text: &str) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = SignalTable::parse(text);
    prop_assert!(t0.elapsed() < Duration::from_secs(1));
    match r {
        Ok(t) => {
            prop_assert!(t.times.windows(2).all(|w| w[0] <= w[1]));
            prop_assert!(t.cells.iter().all(|c| c.len() == t.times.len()));
            Ok(true)
        }
        Err(e) => {
            let e = format!("{e:#}");
            prop_assert!(signal_error_named(&e), "no place in {e:?}\nfor {text:?}");
            Ok(false)
        }
    }
}

/// Run `cases` of each generator for both readers; (cases, accepted) per reader.
fn fuzz(cases: u32) -> [(u32, u32); 2] {
    let dir = stub_dir();
    let sys = fuzz::count_accepted(cases, fuzz::texts(SEED, sys_tokens(), 5), |t| {
        system_case(dir.path(), t)
    });
    let sig = fuzz::count_accepted(cases, fuzz::texts(CSV_SEED, CSV_TOKENS.to_vec(), 5), |t| {
        signal_case(t)
    });
    [(cases, sys), (cases, sig)]
}

#[test]
fn the_seeds_are_valid() {
    if let Err(e) = load(stub_dir().path(), SEED) {
        panic!("{e}");
    }
    let t = SignalTable::parse(CSV_SEED).unwrap();
    assert_eq!(t.columns, ["u1", "u2", "s,1"]);
    assert_eq!(t.times.len(), 4);
}

#[test]
fn two_thousand_cases_per_reader() {
    let [(n, ok_sys), (_, ok_sig)] = fuzz(2000);
    eprintln!("{n} cases per reader: {ok_sys} system files and {ok_sig} signal files accepted");
    // Mutations must also keep some inputs valid, or the fuzzer only tests the parser.
    assert!(ok_sys > 10 && ok_sig > 10, "{ok_sys} {ok_sig}");
}

#[test]
#[ignore = "100 000 cases per reader, about a minute in release"]
fn hundred_thousand_cases_per_reader() {
    let t0 = Instant::now();
    let [(n, ok_sys), (_, ok_sig)] = fuzz(100_000);
    println!(
        "{n} cases per reader in {:.1} s: {ok_sys} system files and {ok_sig} signal files accepted, the rest refused with a located message",
        t0.elapsed().as_secs_f64()
    );
}

fn assert_refused(dir: &Path, text: &str, what: &str) {
    let t0 = Instant::now();
    match load(dir, text) {
        Ok(_) => panic!("{what}: accepted"),
        Err(e) => {
            assert!(
                t0.elapsed() < Duration::from_secs(5),
                "{what}: {:?}",
                t0.elapsed()
            );
            for p in &e.problems {
                assert!(names_a_place(p), "{what}: {p}");
            }
        }
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 10_000;
    let [arrays, tables, dotted] = fuzz::deep_toml(n);
    let d = stub_dir();
    let dir = d.path();
    assert_refused(dir, &format!("x = {}\n", arrays.1), arrays.0);
    assert_refused(dir, &format!("x = {}\n", tables.1), tables.0);
    assert_refused(
        dir,
        &format!("[[{}]]\n", dotted.1),
        "a 10 000-deep [[a.a...]] header",
    );
    assert_refused(dir, &format!("{} = 1\n", dotted.1), dotted.0);
    let params = format!(
        "stop = 1.0\nstep = 0.1\n[[components]]\nname = \"C\"\nfmu = \"Counter.fmu\"\nparameters = {{ label = {} }}\n",
        arrays.1
    );
    assert_refused(dir, &params, "a deep parameter value");
}

#[test]
fn a_file_over_the_limit_is_refused_before_parsing() {
    // 50 MB of a comment: valid TOML, but over the limit.
    let big = format!("{SEED}#{}\n", "x".repeat(50 << 20));
    let stubs = stub_dir();
    let t0 = Instant::now();
    let e = load(stubs.path(), &big).expect_err("refused");
    assert!(
        t0.elapsed() < Duration::from_millis(500),
        "{:?}",
        t0.elapsed()
    );
    assert!(
        e.to_string().contains("system files are limited to 16 MiB"),
        "{e}"
    );
    // And `read_file` stops reading at the limit.
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("big.toml");
    std::fs::write(&p, &big).unwrap();
    let e = system::read_file(&p).unwrap_err().to_string();
    assert!(e.contains("larger than 16 MiB"), "{e}");
    // Just under the limit is parsed.
    let fits = format!(
        "{SEED}#{}\n",
        "x".repeat(system::MAX_FILE_SIZE - SEED.len() - 3)
    );
    assert!(load(stubs.path(), &fits).is_ok());
}
