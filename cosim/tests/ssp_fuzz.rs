//! Fuzzing the SSP reader (`cosim::ssp::load`) with a stub model-description loader, as
//! in `ssp.rs`, so no FMU is needed: mutations of a valid `SystemStructure.ssd` (a
//! sub-system, connectors, inline and file parameter bindings, a parameter mapping) and
//! of the `.ssv` parameter set it binds — tokens of the format inserted, byte flips,
//! truncation, ranges deleted or duplicated, lines removed, duplicated or swapped,
//! elements nested deep — and random token soups. Every case must return (no panic,
//! well under a second) and every problem must name a place: `file:line` (with the
//! element), a command-line option, or — for the package as a whole — the element or
//! attribute it is about.
//!
//! `cargo test` runs 2 000 cases per file (fixed seed); the `#[ignore]`d
//! `hundred_thousand_cases_per_file` runs 100 000 each and prints counts and times:
//! `cargo test --release -p cosim --test ssp_fuzz -- --ignored --nocapture`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use cosim::ssp;
use cosim::system::{Overrides, SystemError};
use fmi2_testkit::fuzz;
use proptest::prelude::*;

mod common;
use common::{CTRL_SET as SSV, FOREIGN_SSD as SSD};

const TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "</",
    "\"",
    "'",
    "=",
    " ",
    "\n",
    "\t",
    "&amp;",
    "&lt;",
    "&#0;",
    "&#x110000;",
    "&e;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<?xml version=\"1.0\"?>",
    "<!DOCTYPE a [<!ENTITY e \"x\">]>",
    "ssd:",
    "ssv:",
    "ssm:",
    "ssc:",
    "xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\"",
    "xmlns=\"urn:x\"",
    " name=\"",
    " name=\"loop\"",
    " name=\"\"",
    " startElement=\"ArmPlant\"",
    " endElement=\"loop\"",
    " endConnector=\"y1\"",
    " kind=\"input\"",
    " kind=\"output\"",
    " kind=\"parameter\"",
    " source=\"resources/ArmPlant.fmu\"",
    " source=\"../x.fmu\"",
    " source=\"/etc/passwd\"",
    " source=\"resources/ctrl%20set.ssv\"",
    " source=\"resources/nothing.ssv\"",
    " source=\"%ZZ%\"",
    " prefix=\"loop.\"",
    " suppressUnitConversion=\"maybe\"",
    " stopTime=\"",
    " stepSize=\"0.1\"",
    " unit=\"rad\"",
    " factor=\"0\"",
    " value=\"",
    "<ssd:Component name=\"G\" source=\"resources/Gain.fmu\"/>",
    "<ssd:Component name=\"N\" type=\"application/x-ssp-definition\" source=\"x.ssd\"/>",
    "<ssd:Connection startElement=\"ArmPlant\" startConnector=\"y2\" endElement=\"ArmPlant\" endConnector=\"u2\"/>",
    "<ssd:Connector name=\"z\" kind=\"input\"/>",
    "<ssd:SignalDictionaries/>",
    "<ssv:Real value=\"1e999\"/>",
    "<ssv:Integer value=\"99999999999999999999\"/>",
    "<ssv:Boolean value=\"true\"/>",
    "<ssv:String value=\"s\"/>",
    "<ssv:Enumeration value=\"a\"/>",
    "<ssc:Annotation type=\"x\"><a/></ssc:Annotation>",
    "-1",
    "0",
    "NaN",
    "INF",
    "-0",
    "1e308",
    "é",
    "\u{0}",
    "\u{feff}",
    ".",
];

/// The SSD in `dir`, a test's own package folder (`common::stub_package`: stub FMUs,
/// empty files the stub loader knows by name, and the `.ssv`; removed when the test
/// ends, which a folder in a static never is). Each case writes the files it mutates.
fn ssd_path(dir: &Path) -> PathBuf {
    dir.join("SystemStructure.ssd")
}

fn load(dir: &Path, ssd: &[u8], ssv: &[u8]) -> Result<ssp::SspSystem, SystemError> {
    std::fs::write(dir.join("resources/ctrl set.ssv"), ssv).unwrap();
    std::fs::write(ssd_path(dir), ssd).unwrap();
    ssp::load(&ssd_path(dir), None, &Overrides::default(), &common::loader)
}

/// Whether `rest` starts with `file:<line>`.
fn file_line(rest: &str, file: &str) -> bool {
    rest.strip_prefix(file)
        .and_then(|r| r.strip_prefix(':'))
        .is_some_and(|r| {
            r.split(':')
                .next()
                .is_some_and(|l| l.parse::<u32>().is_ok())
        })
}

/// Whether a rendered problem names where it is.
fn names_a_place(dir: &Path, p: &str) -> bool {
    let Some(rest) = p.strip_prefix("  ") else {
        return false;
    };
    if file_line(rest, "SystemStructure.ssd") || file_line(rest, "resources/ctrl set.ssv") {
        return true;
    }
    if rest.starts_with("--") {
        return true;
    }
    // The package or one of its files as a whole: the message names the element or
    // attribute (`ssd:DefaultExperiment stopTime`) or the file.
    let whole = ssd_path(dir).display().to_string();
    let msg = rest
        .strip_prefix(whole.as_str())
        .or_else(|| rest.strip_prefix("SystemStructure.ssd"))
        .or_else(|| rest.strip_prefix("resources/ctrl set.ssv"))
        .and_then(|r| r.strip_prefix(": "));
    msg.is_some_and(|m| {
        ["ssd:", "ssv:", "ssm:", "ssc:", "\"", "`", "<"]
            .iter()
            .any(|k| m.contains(k))
    })
}

/// `depth` nested `ssd:Elements` around nothing (the mutator's kind 9).
fn nest(depth: usize, _: usize) -> String {
    format!(
        "{}{}",
        "<ssd:Elements>".repeat(depth),
        "</ssd:Elements>".repeat(depth)
    )
}

/// One case; `Ok(true)` if it loaded.
fn case(dir: &Path, ssd: &[u8], ssv: &[u8]) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = load(dir, ssd, ssv);
    let dt = t0.elapsed();
    let show = || {
        format!(
            "SSD {:?}\nSSV {:?}",
            String::from_utf8_lossy(ssd),
            String::from_utf8_lossy(ssv)
        )
    };
    prop_assert!(dt < Duration::from_secs(1), "{dt:?} for {}", show());
    match r {
        Ok(_) => Ok(true),
        Err(e) => {
            prop_assert!(!e.problems.is_empty());
            for p in &e.problems {
                prop_assert!(names_a_place(dir, p), "no place in {p:?}\nfor {}", show());
            }
            Ok(false)
        }
    }
}

/// Run `cases` mutations of the SSD and of the SSV; (cases, accepted) per file.
fn fuzz(cases: u32) -> [(u32, u32); 2] {
    let package = common::stub_package();
    let dir = package.path();
    let ssd = fuzz::count_accepted(cases, fuzz::byte_texts(SSD.into(), TOKENS, nest), |ssd| {
        case(dir, ssd, SSV.as_bytes())
    });
    let ssv = fuzz::count_accepted(cases, fuzz::byte_texts(SSV.into(), TOKENS, nest), |ssv| {
        case(dir, SSD.as_bytes(), ssv)
    });
    [(cases, ssd), (cases, ssv)]
}

#[test]
fn the_seeds_are_valid() {
    let package = common::stub_package();
    if let Err(e) = load(package.path(), SSD.as_bytes(), SSV.as_bytes()) {
        panic!("{e}");
    }
}

#[test]
fn two_thousand_cases_per_file() {
    let [(n, ok_ssd), (_, ok_ssv)] = fuzz(2000);
    eprintln!("{n} cases per file: {ok_ssd} SSDs and {ok_ssv} SSVs accepted");
    // Mutations must also keep some inputs valid, or the fuzzer only tests the parser.
    assert!(ok_ssd > 10 && ok_ssv > 10, "{ok_ssd} {ok_ssv}");
}

#[test]
#[ignore = "100 000 cases per file, a few minutes in release"]
fn hundred_thousand_cases_per_file() {
    let t0 = Instant::now();
    let [(n, ok_ssd), (_, ok_ssv)] = fuzz(100_000);
    println!(
        "{n} cases per file in {:.1} s: {ok_ssd} SSDs and {ok_ssv} SSVs accepted, the rest refused with a located message",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let package = common::stub_package();
    let n = 100_000;
    let deep = |open: &str, close: &str| {
        SSD.replace(
            "<ssd:Elements>\n      <ssd:System name=\"loop\">",
            &format!(
                "<ssd:Elements>{}{}\n      <ssd:System name=\"loop\">",
                open.repeat(n),
                close.repeat(n)
            ),
        )
    };
    for (what, ssd) in [
        (
            "100 000 nested ssd:Elements",
            deep("<ssd:Elements>", "</ssd:Elements>"),
        ),
        (
            "100 000 nested ssd:System",
            deep(
                "<ssd:System name=\"s\"><ssd:Elements>",
                "</ssd:Elements></ssd:System>",
            ),
        ),
        ("100 000 nested foreign elements", deep("<a>", "</a>")),
    ] {
        let t0 = Instant::now();
        let r = load(package.path(), ssd.as_bytes(), SSV.as_bytes());
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "{what}: {:?}",
            t0.elapsed()
        );
        // Foreign elements are ignored; SSP ones nested this deep are refused.
        match r {
            Ok(_) => assert!(what.contains("foreign"), "{what}: accepted"),
            Err(e) => {
                for p in &e.problems {
                    assert!(names_a_place(package.path(), p), "{what}: {p}");
                }
                if what.contains("ssd:System") {
                    assert!(
                        e.to_string()
                            .contains("<ssd:System>: systems nest more than 64 levels deep"),
                        "{e}"
                    );
                }
            }
        }
    }
}
