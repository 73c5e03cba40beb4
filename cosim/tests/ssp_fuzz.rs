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
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use cosim::model::ModelInfo;
use cosim::ssp;
use cosim::system::{Overrides, SystemError};
use proptest::prelude::*;

const ARM: &str = include_str!("../../modelDescription/ArmPlant.xml");
const PRC: &str = include_str!("../../modelDescription/PrcController.xml");

const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
    name="model" version="1.0">
  <ssd:System name="root">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="outer">
            <ssv:Parameters>
              <ssv:Parameter name="loop.ctrl.observer_weight"><ssv:Real value="2.0"/></ssv:Parameter>
              <ssv:Parameter name="loop.ArmPlant.gain1"><ssv:Real value="3"/></ssv:Parameter>
              <ssv:Parameter name="loop.nobody.x"><ssv:Real value="3"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
        <ssd:ParameterMapping>
          <ssm:ParameterMapping version="1.0">
            <ssm:MappingEntry source="loop.ctrl.observer_weight" target="loop.PrcController.rob">
              <ssc:LinearTransformation factor="5000" offset="1"/>
            </ssm:MappingEntry>
          </ssm:ParameterMapping>
        </ssd:ParameterMapping>
      </ssd:ParameterBinding>
      <ssd:ParameterBinding source="resources/ctrl%20set.ssv" prefix="loop.PrcController."/>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:System name="loop">
        <ssd:Connectors>
          <ssd:Connector name="y1_out" kind="output"><ssc:Real unit="deg"/></ssd:Connector>
          <ssd:Connector name="y1_in" kind="input"><ssc:Real unit="deg"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="ArmPlant" type="application/x-fmu-sharedlibrary" source="resources/ArmPlant.fmu">
            <ssd:Connectors>
              <ssd:Connector name="u1" kind="input"><ssc:Real/></ssd:Connector>
              <ssd:Connector name="u2" kind="input"><ssc:Real/></ssd:Connector>
              <ssd:Connector name="y1" kind="output"><ssc:Real/><ssd:ConnectorGeometry x="1" y="0.5"/></ssd:Connector>
              <ssd:Connector name="y2" kind="output"/>
            </ssd:Connectors>
            <ssd:ElementGeometry x1="10" y1="-10" x2="30" y2="10"/>
          </ssd:Component>
          <ssd:Component name="PrcController" source="resources/PrcController.fmu">
            <ssd:Connectors>
              <ssd:Connector name="y1" kind="input"/>
              <ssd:Connector name="y2" kind="input"/>
              <ssd:Connector name="u1" kind="output"/>
              <ssd:Connector name="u2" kind="output"/>
            </ssd:Connectors>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startElement="ArmPlant" startConnector="y1" endConnector="y1_out"/>
          <ssd:Connection startConnector="y1_in" endElement="PrcController" endConnector="y1" suppressUnitConversion="true"/>
          <ssd:Connection startElement="ArmPlant" startConnector="y2" endElement="PrcController" endConnector="y2">
            <ssd:ConnectionGeometry pointsX="1 2" pointsY="3 4"/>
          </ssd:Connection>
          <ssd:Connection startElement="PrcController" startConnector="u1" endElement="ArmPlant" endConnector="u1"/>
          <ssd:Connection startElement="PrcController" startConnector="u2" endElement="ArmPlant" endConnector="u2"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="loop" startConnector="y1_out" endElement="loop" endConnector="y1_in"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="1.0" stopTime="3.0"/>
</ssd:SystemStructureDescription>
"#;

const SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="ctrl">
  <ssv:Parameters>
    <ssv:Parameter name="Np"><ssv:Integer value="25"/></ssv:Parameter>
    <ssv:Parameter name="harmonics"><ssv:Integer value="3"/></ssv:Parameter>
    <ssv:Parameter name="rc"><ssv:Real value="0.2" unit="s"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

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

/// The package folder: stub FMUs (empty files the stub loader knows by name) and the
/// `.ssv`; each case writes the files it mutates.
fn package() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let res = d.path().join("resources");
        std::fs::create_dir_all(&res).unwrap();
        for f in ["ArmPlant.fmu", "PrcController.fmu", "Gain.fmu"] {
            std::fs::write(res.join(f), b"").unwrap();
        }
        d
    })
    .path()
}

fn infos() -> &'static (ModelInfo, ModelInfo) {
    static I: OnceLock<(ModelInfo, ModelInfo)> = OnceLock::new();
    I.get_or_init(|| {
        (
            ModelInfo::from_xml(ARM).unwrap(),
            ModelInfo::from_xml(PRC).unwrap(),
        )
    })
}

fn stub(p: &Path) -> anyhow::Result<ModelInfo> {
    match p.file_name().and_then(|n| n.to_str()) {
        Some("ArmPlant.fmu") => Ok(infos().0.clone()),
        Some("PrcController.fmu") => Ok(infos().1.clone()),
        _ => anyhow::bail!("not a stub FMU"),
    }
}

fn ssd_path() -> PathBuf {
    package().join("SystemStructure.ssd")
}

fn load(ssd: &[u8], ssv: &[u8]) -> Result<ssp::SspSystem, SystemError> {
    let dir = package();
    std::fs::write(dir.join("resources/ctrl set.ssv"), ssv).unwrap();
    std::fs::write(ssd_path(), ssd).unwrap();
    ssp::load(&ssd_path(), None, &Overrides::default(), &stub)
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
fn names_a_place(p: &str) -> bool {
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
    let whole = ssd_path().display().to_string();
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

/// A mutation: (kind, position, length, token).
type Op = (u8, usize, usize, usize);

fn line_starts(s: &[u8]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            s.iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i + 1),
        )
        .collect()
}

fn mutate(seed: &str, tokens: &[&str], ops: &[Op]) -> Vec<u8> {
    let mut s = seed.as_bytes().to_vec();
    for &(kind, pos, len, tok) in ops {
        let n = s.len().max(1);
        let at = (pos % n).min(s.len());
        let end = (at + len).min(s.len());
        match kind % 10 {
            0 | 1 => {
                let t = tokens[tok % tokens.len()].as_bytes();
                s.splice(at..at, t.iter().copied());
            }
            2 => {
                s.drain(at..end);
            }
            3 => {
                let t = s[at..end].to_vec();
                s.splice(end..end, t);
            }
            4 => {
                // Swap two lines.
                let mut lines: Vec<Vec<u8>> =
                    s.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let k = lines.len();
                lines.swap(at % k, tok % k);
                s = lines.join(&b'\n');
            }
            5 => {
                // Flip bits of a byte.
                if at < s.len() {
                    s[at] ^= (tok as u8) | 1;
                }
            }
            6 => s.truncate(at),
            7 | 8 => {
                // Remove or duplicate a line.
                let starts = line_starts(&s);
                let i = tok % starts.len();
                let a = starts[i];
                let b = starts.get(i + 1).copied().unwrap_or(s.len());
                if kind % 10 == 7 {
                    s.drain(a..b);
                } else {
                    let t = s[a..b].to_vec();
                    s.splice(b..b, t);
                }
            }
            _ => {
                // Deep nesting: up to 2 000 elements around nothing.
                let depth = 1 + len * 50;
                let mut t = "<ssd:Elements>".repeat(depth).into_bytes();
                t.extend("</ssd:Elements>".repeat(depth).into_bytes());
                s.splice(at..at, t);
            }
        }
    }
    s
}

fn soup(tokens: &[&str], picks: &[usize]) -> Vec<u8> {
    picks
        .iter()
        .flat_map(|&i| tokens[i % tokens.len()].bytes())
        .collect()
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec((0u8..10, any::<usize>(), 0usize..40, any::<usize>()), 1..5)
}

/// One case; `Ok(true)` if it loaded.
fn case(ssd: &[u8], ssv: &[u8]) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = load(ssd, ssv);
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
                prop_assert!(names_a_place(p), "no place in {p:?}\nfor {}", show());
            }
            Ok(false)
        }
    }
}

/// Run `cases` mutations of the SSD and of the SSV; (cases, accepted) per file.
fn fuzz(cases: u32) -> [(u32, u32); 2] {
    let mut counts = [(0, 0); 2];
    let ok = AtomicU32::new(0);
    let mut runner = fmi2_testkit::fuzz::runner(cases);
    runner
        .run(
            &prop_oneof![
                3 => ops().prop_map(|o| mutate(SSD, TOKENS, &o)),
                1 => prop::collection::vec(any::<usize>(), 0..60).prop_map(|p| soup(TOKENS, &p)),
            ],
            |ssd| {
                ok.fetch_add(u32::from(case(&ssd, SSV.as_bytes())?), Ordering::Relaxed);
                Ok(())
            },
        )
        .unwrap();
    counts[0] = (cases, ok.swap(0, Ordering::Relaxed));
    let mut runner = fmi2_testkit::fuzz::runner(cases);
    runner
        .run(
            &prop_oneof![
                3 => ops().prop_map(|o| mutate(SSV, TOKENS, &o)),
                1 => prop::collection::vec(any::<usize>(), 0..60).prop_map(|p| soup(TOKENS, &p)),
            ],
            |ssv| {
                ok.fetch_add(u32::from(case(SSD.as_bytes(), &ssv)?), Ordering::Relaxed);
                Ok(())
            },
        )
        .unwrap();
    counts[1] = (cases, ok.load(Ordering::Relaxed));
    counts
}

// One test runs the fuzzer at a time: the cases share the package folder.
static FOLDER: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn the_seeds_are_valid() {
    let _g = FOLDER.lock().unwrap_or_else(|e| e.into_inner());
    if let Err(e) = load(SSD.as_bytes(), SSV.as_bytes()) {
        panic!("{e}");
    }
}

#[test]
fn two_thousand_cases_per_file() {
    let _g = FOLDER.lock().unwrap_or_else(|e| e.into_inner());
    let [(n, ok_ssd), (_, ok_ssv)] = fuzz(2000);
    eprintln!("{n} cases per file: {ok_ssd} SSDs and {ok_ssv} SSVs accepted");
    // Mutations must also keep some inputs valid, or the fuzzer only tests the parser.
    assert!(ok_ssd > 10 && ok_ssv > 10, "{ok_ssd} {ok_ssv}");
}

#[test]
#[ignore = "100 000 cases per file, a few minutes in release"]
fn hundred_thousand_cases_per_file() {
    let _g = FOLDER.lock().unwrap_or_else(|e| e.into_inner());
    let t0 = Instant::now();
    let [(n, ok_ssd), (_, ok_ssv)] = fuzz(100_000);
    println!(
        "{n} cases per file in {:.1} s: {ok_ssd} SSDs and {ok_ssv} SSVs accepted, the rest refused with a located message",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let _g = FOLDER.lock().unwrap_or_else(|e| e.into_inner());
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
        let r = load(ssd.as_bytes(), SSV.as_bytes());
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
                    assert!(names_a_place(p), "{what}: {p}");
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
