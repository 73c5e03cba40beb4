//! Fuzzing the model-file reader (`prc::model::TfModel::from_toml_str`): mutations of
//! `models/arm.toml` (tokens of the format inserted, bytes flipped, the text truncated,
//! ranges deleted or duplicated, lines removed, duplicated or swapped, values nested
//! deep) and random token soups. Every case must return (no panic, well under a second)
//! and every error must name a place: a line and column for a syntax error, the key or
//! element (`G21.num[3]`, `inputs`) otherwise.
//!
//! The reader runs inside the FMU, whose messages go to a foreign logger, and a user may
//! point `model_file` at a file that is not a model: errors must not echo the input. Cases
//! that put a password-file line before or in between the model's lines (not inside one
//! of its tokens) must give errors without it.
//!
//! `cargo test` runs 2 000 cases per generator (fixed seed); the `#[ignore]`d
//! `hundred_thousand_cases` runs 100 000 each and prints counts and times:
//! `cargo test --release -p prc --test model_fuzz -- --ignored --nocapture`.

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use prc::model::{ModelError, TfModel};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const SEED: &str = include_str!("../../models/arm.toml");

const SECRET: &str = "root:x:0:0:root:/root:/bin/bash";

const TOKENS: &[&str] = &[
    "[",
    "]",
    "{",
    "}",
    "\"",
    "'",
    "=",
    ",",
    "\n",
    ".",
    "#",
    " ",
    "0",
    "-1",
    "1e308",
    "1e309",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "0x10",
    "9223372036854775807",
    "\"\"\"",
    "'''",
    "\\u0000",
    "\\",
    "[G11]",
    "[G13]",
    "[G3]",
    "[[G21]]",
    "G22.num = [1]",
    "name",
    "inputs",
    "outputs",
    "num",
    "den",
    "\"u1\"",
    "\"\"",
    "\n\"\" = 1\n",
    "\"y1\", \"y3\"",
    "[0, 0]",
    "[0]",
    "[1]",
    "[]",
    "true",
    "1979-05-27T07:32:00Z",
    "\t",
    "é",
    "\u{0}",
    "\r\n",
    "_",
    "+",
];

/// A mutation: (kind, position, length, token).
type Op = (u8, usize, usize, usize);

fn line_starts(s: &[char]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            s.iter()
                .enumerate()
                .filter(|(_, c)| **c == '\n')
                .map(|(i, _)| i + 1),
        )
        .collect()
}

fn mutate(seed: &str, tokens: &[&str], ops: &[Op]) -> String {
    let mut s: Vec<char> = seed.chars().collect();
    for &(kind, pos, len, tok) in ops {
        let n = s.len().max(1);
        let at = (pos % n).min(s.len());
        let end = (at + len).min(s.len());
        match kind % 10 {
            0 | 1 => {
                let t: Vec<char> = tokens[tok % tokens.len()].chars().collect();
                s.splice(at..at, t);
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
                let text: String = s.iter().collect();
                let mut lines: Vec<&str> = text.split('\n').collect();
                let k = lines.len();
                lines.swap(at % k, tok % k);
                s = lines.join("\n").chars().collect();
            }
            5 => {
                // Flip bits of a character (staying a character).
                if at < s.len() {
                    let c = u32::from(s[at]) ^ (tok as u32 & 0xff | 1);
                    s[at] = char::from_u32(c).unwrap_or('\u{fffd}');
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
                // Deep nesting: up to 2 000 arrays or inline tables.
                let depth = 1 + len * 50;
                let t = if tok % 2 == 0 {
                    format!("{}{}", "[".repeat(depth), "]".repeat(depth))
                } else {
                    format!("{}1{}", "{ a = ".repeat(depth), " }".repeat(depth))
                };
                s.splice(at..at, t.chars());
            }
        }
    }
    s.into_iter().collect()
}

fn soup(tokens: &[&str], picks: &[usize]) -> String {
    picks.iter().map(|&i| tokens[i % tokens.len()]).collect()
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec((0u8..10, any::<usize>(), 0usize..40, any::<usize>()), 1..5)
}

/// The model's lines with the secret line inserted before line `at` (mod the count) and
/// the lines after it mutated: the secret stands on a line of its own, outside any token.
fn with_secret(at: usize, o: &[Op]) -> String {
    let lines: Vec<&str> = SEED.lines().collect();
    let k = at % (lines.len() + 1);
    let head = lines[..k].join("\n");
    let tail = mutate(&lines[k..].join("\n"), TOKENS, o);
    if k == 0 {
        format!("{SECRET}\n{tail}")
    } else {
        format!("{head}\n{SECRET}\n{tail}")
    }
}

/// Whether an error names where it is.
fn names_a_place(e: &ModelError) -> bool {
    match e {
        ModelError::Syntax(m) => m.starts_with("line "),
        ModelError::Invalid { location, .. } => !location.is_empty() && !location.ends_with('.'),
        ModelError::Io { .. } => false,
    }
}

/// One case; `Ok(true)` if it was accepted.
fn case(text: &str, secret: bool) -> Result<bool, TestCaseError> {
    let t0 = Instant::now();
    let r = TfModel::from_toml_str(text);
    let dt = t0.elapsed();
    prop_assert!(dt < Duration::from_secs(1), "{dt:?} for {text:?}");
    match r {
        Ok(_) => {
            prop_assert!(!secret, "accepted with the secret line: {text:?}");
            Ok(true)
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(names_a_place(&e), "no place in {m:?}\nfor {text:?}");
            if secret {
                prop_assert!(
                    !m.contains("root:x:0:0"),
                    "the error echoes the input: {m:?}\nfor {text:?}"
                );
            }
            Ok(false)
        }
    }
}

/// Run `cases` of the mutations and of the secret-line cases; (cases, accepted) each.
fn fuzz(cases: u32) -> [(u32, u32); 2] {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = || TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
    let ok = AtomicU32::new(0);
    let mut runner = TestRunner::new_with_rng(config.clone(), rng());
    runner
        .run(
            &prop_oneof![
                3 => ops().prop_map(|o| mutate(SEED, TOKENS, &o)),
                1 => prop::collection::vec(any::<usize>(), 0..60).prop_map(|p| soup(TOKENS, &p)),
            ],
            |text| {
                ok.fetch_add(u32::from(case(&text, false)?), Ordering::Relaxed);
                Ok(())
            },
        )
        .unwrap();
    let first = (cases, ok.swap(0, Ordering::Relaxed));
    let mut runner = TestRunner::new_with_rng(config, rng());
    runner
        .run(
            &(
                any::<usize>(),
                prop::collection::vec((0u8..10, any::<usize>(), 0usize..40, any::<usize>()), 0..4),
            )
                .prop_map(|(at, o)| with_secret(at, &o)),
            |text| {
                ok.fetch_add(u32::from(case(&text, true)?), Ordering::Relaxed);
                Ok(())
            },
        )
        .unwrap();
    [first, (cases, ok.load(Ordering::Relaxed))]
}

#[test]
fn the_seed_is_valid() {
    TfModel::from_toml_str(SEED).unwrap();
}

#[test]
fn two_thousand_cases_per_generator() {
    let [(n, ok), (_, ok_secret)] = fuzz(2000);
    eprintln!("{n} cases per generator: {ok} models accepted, {ok_secret} with the secret line");
    // Mutations must also keep some inputs valid, or the fuzzer only tests the parser.
    assert!(ok > 10, "{ok}");
}

#[test]
#[ignore = "100 000 cases per generator, about a minute in release"]
fn hundred_thousand_cases() {
    let t0 = Instant::now();
    let [(n, ok), (_, ok_secret)] = fuzz(100_000);
    println!(
        "{n} cases per generator in {:.1} s: {ok} models accepted ({ok_secret} with the secret line), the rest refused with a located message",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 10_000;
    for (what, text) in [
        (
            "10 000 nested arrays",
            format!("inputs = {}{}\n", "[".repeat(n), "]".repeat(n)),
        ),
        (
            "10 000 nested inline tables",
            format!("G11 = {}1{}\n", "{ a = ".repeat(n), " }".repeat(n)),
        ),
        (
            "a 10 000-part dotted key",
            format!("{} = 1\n", vec!["a"; n].join(".")),
        ),
        (
            "a 10 000-deep header",
            format!("[{}]\n", vec!["G11"; n].join(".")),
        ),
    ] {
        let t0 = Instant::now();
        let e = TfModel::from_toml_str(&text).expect_err(what);
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "{what}: {:?}",
            t0.elapsed()
        );
        assert!(names_a_place(&e), "{what}: {e}");
    }
}
