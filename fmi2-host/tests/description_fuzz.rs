//! Mutation fuzzing of the reader: valid modelDescriptions with byte flips, truncation,
//! deletions, swapped and replaced attribute values, duplicated spans and deep nesting.
//! The reader must never panic, every error must have a message, and an error about a
//! well-formed document must have a line.
//!
//! `cargo test` runs 3000 cases with a fixed seed; the ignored `fuzz_100k` runs 100 000:
//! `cargo test -p fmi2-host --release --test description_fuzz -- --ignored --nocapture`.

use std::cell::Cell;
use std::time::Instant;

use fmi2_host::description::ModelDescription;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

const BASES: [&str; 4] = [
    include_str!("data/Feedthrough.xml"),
    include_str!("data/BouncingBall.xml"),
    include_str!("../../modelDescription/ArmPlant.xml"),
    include_str!("../../modelDescription/PrcController.xml"),
];

/// Values that hit the reader's rules: numbers out of range, the schema's specials,
/// enumerated values in the wrong place, index lists.
const VALUES: [&str; 20] = [
    "",
    "0",
    "1",
    "-1",
    "2147483648",
    "4294967296",
    "INF",
    "-INF",
    "NaN",
    "1e999",
    "abc",
    "true",
    "input",
    "output",
    "parameter",
    "calculated",
    "exact",
    "1 2 3",
    "0 99999",
    "&amp;",
];

#[derive(Clone, Debug)]
enum Mutation {
    Flip(Index, u8),
    Truncate(Index),
    Delete(Index, usize),
    SwapValues(Index, Index),
    SetValue(Index, usize),
    Duplicate(Index, usize),
    Nest(Index, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), 1usize..200).prop_map(|(i, n)| Mutation::Delete(i, n)),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapValues(a, b)),
        (any::<Index>(), 0..VALUES.len()).prop_map(|(i, v)| Mutation::SetValue(i, v)),
        (any::<Index>(), 1usize..400).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
        (any::<Index>(), 1usize..100).prop_map(|(i, n)| Mutation::Nest(i, n)),
    ]
}

/// Byte ranges of the attribute values (between the quotes of `="..."`).
fn value_spans(doc: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i + 1 < doc.len() {
        if doc[i] == b'=' && doc[i + 1] == b'"' {
            let start = i + 2;
            if let Some(len) = doc[start..].iter().position(|&b| b == b'"') {
                spans.push((start, start + len));
                i = start + len;
            }
        }
        i += 1;
    }
    spans
}

fn apply(doc: &mut Vec<u8>, m: &Mutation) {
    if doc.is_empty() {
        return;
    }
    match m {
        Mutation::Flip(i, b) => {
            let at = i.index(doc.len());
            doc[at] = *b;
        }
        Mutation::Truncate(i) => doc.truncate(i.index(doc.len())),
        Mutation::Delete(i, n) => {
            let at = i.index(doc.len());
            let end = (at + n).min(doc.len());
            doc.drain(at..end);
        }
        Mutation::SwapValues(a, b) => {
            let spans = value_spans(doc);
            if spans.len() < 2 {
                return;
            }
            let (x, y) = (spans[a.index(spans.len())], spans[b.index(spans.len())]);
            let (first, second) = if x.0 <= y.0 { (x, y) } else { (y, x) };
            if first == second {
                return;
            }
            let a_val = doc[first.0..first.1].to_vec();
            let b_val = doc[second.0..second.1].to_vec();
            doc.splice(second.0..second.1, a_val);
            doc.splice(first.0..first.1, b_val);
        }
        Mutation::SetValue(i, v) => {
            let spans = value_spans(doc);
            if spans.is_empty() {
                return;
            }
            let s = spans[i.index(spans.len())];
            doc.splice(s.0..s.1, VALUES[*v].bytes());
        }
        Mutation::Duplicate(i, n) => {
            let at = i.index(doc.len());
            let end = (at + n).min(doc.len());
            let span = doc[at..end].to_vec();
            doc.splice(end..end, span);
        }
        Mutation::Nest(i, n) => {
            // At a tag start, so the result is often still well-formed.
            let starts: Vec<usize> = doc
                .iter()
                .enumerate()
                .filter(|&(_, &b)| b == b'<')
                .map(|(p, _)| p)
                .collect();
            if starts.is_empty() {
                return;
            }
            let at = starts[i.index(starts.len())];
            let nested = format!("{}{}", "<n>".repeat(*n), "</n>".repeat(*n));
            doc.splice(at..at, nested.bytes());
        }
    }
}

/// Outcomes, to show the mutations reach past the XML parser into the rules.
#[derive(Default)]
struct Stats {
    accepted: Cell<u32>,
    refused_well_formed: Cell<u32>,
    refused_malformed: Cell<u32>,
}

fn bump(c: &Cell<u32>) {
    c.set(c.get() + 1);
}

fn check(doc: &[u8], stats: &Stats) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(doc);
    match ModelDescription::parse(&text) {
        Ok(md) => {
            bump(&stats.accepted);
            // A document that passes must be usable without panics.
            let n = md.model_variables.len();
            for (out, ins) in md.output_feedthrough() {
                prop_assert!(out < n && ins.iter().all(|&i| i < n));
            }
            for v in &md.model_variables {
                let _ = (v.start_text(), v.unit(), v.min(), v.max(), v.nominal());
                prop_assert!(md.variable(&v.name).is_some_and(|w| std::ptr::eq(w, v)));
            }
        }
        Err(e) => {
            prop_assert!(!e.message.is_empty());
            prop_assert!(!e.to_string().is_empty());
            if roxmltree::Document::parse(&text).is_ok() {
                bump(&stats.refused_well_formed);
                prop_assert!(e.line.is_some(), "well-formed but no line: {}", e);
            } else {
                bump(&stats.refused_malformed);
            }
        }
    }
    Ok(())
}

fn run(cases: u32) -> (Stats, std::time::Duration) {
    let config = Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_f312),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let strategy = (0..BASES.len(), proptest::collection::vec(mutation(), 1..4));
    let stats = Stats::default();
    let t = Instant::now();
    let result = runner.run(&strategy, |(base, mutations)| {
        let mut doc = BASES[base].as_bytes().to_vec();
        for m in &mutations {
            apply(&mut doc, m);
        }
        check(&doc, &stats)
    });
    let elapsed = t.elapsed();
    if let Err(e) = result {
        panic!("{e}");
    }
    (stats, elapsed)
}

fn report(cases: u32, stats: &Stats, t: std::time::Duration) -> String {
    format!(
        "description fuzz: {cases} cases in {t:?} ({} accepted, {} refused by the rules, {} not well-formed)",
        stats.accepted.get(),
        stats.refused_well_formed.get(),
        stats.refused_malformed.get()
    )
}

#[test]
fn fuzz_3000() {
    let (stats, t) = run(3000);
    eprintln!("{}", report(3000, &stats, t));
    // The mutations must exercise the rules, not only the XML parser.
    assert!(
        stats.refused_well_formed.get() > 300,
        "{}",
        report(3000, &stats, t)
    );
    assert!(stats.accepted.get() > 100, "{}", report(3000, &stats, t));
}

#[test]
#[ignore = "long: 100 000 cases; run with --release -- --ignored --nocapture"]
fn fuzz_100k() {
    let (stats, t) = run(100_000);
    println!("{}", report(100_000, &stats, t));
}

#[test]
fn the_unmutated_bases_are_valid() {
    for b in BASES {
        ModelDescription::parse(b).expect("valid base");
    }
}
