//! Fuzzing the sweep-file reader (`prc_fmu::sweep::spec::parse`): mutations of a valid
//! sweep file (tokens of the format inserted, bytes flipped, the text truncated, ranges
//! deleted or duplicated, lines removed, duplicated or swapped, values nested deep) and
//! random token soups, read against a base system whose FMUs are stubs (folders with the
//! committed modelDescription/*.xml: an FMU folder is read like an archive), so no FMU
//! has to be built. Every case must return (no panic, well under a second) and every
//! problem must name a place: `sweep.toml:<line>:<col>`, or — for the file as a whole —
//! the key in quotes or backquotes.
//!
//! `cargo test` runs 2 000 cases (fixed seed); the `#[ignore]`d `hundred_thousand_cases`
//! runs 100 000 and prints counts and times:
//! `cargo test --release -p prc-fmu --test sweep_fuzz -- --ignored --nocapture`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fmi2_testkit::fuzz;
use prc_fmu::sweep::spec;
use proptest::prelude::*;

const ARM: &str = include_str!("../../modelDescription/ArmPlant.xml");
const PRC: &str = include_str!("../../modelDescription/PrcController.xml");

/// The base system of the sweep: ArmPlant and PrcController in a loop.
const BASE: &str = include_str!("data/base.toml");

/// A valid sweep file using every section.
const SEED: &str = include_str!("data/sweep.toml");

/// The format's keys and values after TOML's own tokens.
fn tokens() -> Vec<&'static str> {
    fuzz::toml_tokens(&[
        "9223372036854775807",
        "10000001",
        "[set]",
        "[axes]",
        "[monte_carlo]",
        "[divergence]",
        "[plot]",
        "[[axes]]",
        "system",
        "stop",
        "timeout_s",
        "runs",
        "seed",
        "from",
        "to",
        "num",
        "step",
        "log",
        "uniform",
        "normal",
        "log_uniform",
        "growth",
        "floor",
        "metric",
        "series",
        "\"max_last\"",
        "\"ArmPlant.gain1\"",
        "\"PrcController.Np\"",
        "\"PrcController.start_at_rest\"",
        "\"PrcController.model_file\"",
        "\"PrcController.n_states\"",
        "\"ArmPlant.y1\"",
        "\"Nobody.x\"",
        "\"nodot\"",
        "\"base.toml\"",
        "\"ArmPlant.fmu\"",
        "\"/\"",
    ])
}

/// The folder of the sweep file: the base system and its stub FMUs. One per test,
/// removed when it ends (a folder in a static would never be).
fn dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for (name, xml) in [("ArmPlant.fmu", ARM), ("PrcController.fmu", PRC)] {
        let f = d.path().join(name);
        std::fs::create_dir_all(&f).unwrap();
        std::fs::write(f.join("modelDescription.xml"), xml).unwrap();
    }
    std::fs::write(d.path().join("base.toml"), BASE).unwrap();
    d
}

fn sweep_path(dir: &Path) -> PathBuf {
    dir.join("sweep.toml")
}

fn parse(dir: &Path, text: &str) -> Result<spec::Sweep, cosim::system::SystemError> {
    spec::parse(&sweep_path(dir), text)
}

/// Whether a rendered problem names where it is.
fn names_a_place(dir: &Path, p: &str) -> bool {
    let file = sweep_path(dir).display().to_string();
    let Some(rest) = p
        .strip_prefix("  ")
        .and_then(|r| r.strip_prefix(file.as_str()))
    else {
        return false;
    };
    rest.strip_prefix(':').is_some_and(fuzz::names_toml_place)
}

/// One case; `Ok(true)` if it was accepted.
fn case(dir: &Path, text: &str) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = parse(dir, text);
    let dt = t0.elapsed();
    prop_assert!(dt < Duration::from_secs(1), "{dt:?} for {text:?}");
    match r {
        Ok(_) => Ok(true),
        Err(e) => {
            prop_assert!(!e.problems.is_empty());
            for p in &e.problems {
                prop_assert!(names_a_place(dir, p), "no place in {p:?}\nfor {text:?}");
            }
            Ok(false)
        }
    }
}

/// Run `cases`; (cases, accepted).
fn fuzz(cases: u32) -> (u32, u32) {
    let d = dir();
    (
        cases,
        fuzz::count_accepted(cases, fuzz::texts(SEED, tokens(), 10), |t| {
            case(d.path(), t)
        }),
    )
}

#[test]
fn the_seed_is_valid() {
    let s = parse(dir().path(), SEED).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.axes.len(), 3);
    assert_eq!(s.monte_carlo.map(|m| m.params.len()), Some(3));
}

#[test]
fn two_thousand_cases() {
    let (n, ok) = fuzz(2000);
    eprintln!("{n} cases: {ok} sweep files accepted");
    // Mutations must also keep some inputs valid, or the fuzzer only tests the parser.
    assert!(ok > 10, "{ok}");
}

#[test]
#[ignore = "100 000 cases, about a minute in release"]
fn hundred_thousand_cases() {
    let t0 = Instant::now();
    let (n, ok) = fuzz(100_000);
    println!(
        "{n} cases in {:.1} s: {ok} sweep files accepted, the rest refused with a located message",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let d = dir();
    for (what, deep) in fuzz::deep_toml(10_000) {
        // Values go to an axis, the key to [set].
        let text = if what.starts_with("a dotted key") {
            format!("system = \"base.toml\"\n[set]\n{deep} = 1\n")
        } else {
            format!("system = \"base.toml\"\n[axes]\n\"ArmPlant.gain1\" = {deep}\n")
        };
        let t0 = Instant::now();
        let e = parse(d.path(), &text).expect_err(what);
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "10 000 {what}: {:?}",
            t0.elapsed()
        );
        for p in &e.problems {
            assert!(names_a_place(d.path(), p), "10 000 {what}: {p}");
        }
    }
}
