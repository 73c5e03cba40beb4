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

use std::time::{Duration, Instant};

use fmi2_testkit::fuzz::{self, Op, mutate};
use prc::model::{ModelError, TfModel};
use proptest::prelude::*;

const SEED: &str = include_str!("../../models/arm.toml");

const SECRET: &str = "root:x:0:0:root:/root:/bin/bash";

/// The model file's keys and values after TOML's own tokens.
fn tokens() -> Vec<&'static str> {
    fuzz::toml_tokens(&[
        "1e309",
        "0x10",
        "9223372036854775807",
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
    ])
}

/// The model's lines with the secret line inserted before line `at` (mod the count) and
/// the lines after it mutated: the secret stands on a line of its own, outside any token.
fn with_secret(at: usize, o: &[Op]) -> String {
    let lines: Vec<&str> = SEED.lines().collect();
    let k = at % (lines.len() + 1);
    let head = lines[..k].join("\n");
    let tail = mutate(&lines[k..].join("\n"), &tokens(), o);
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
    let plain = fuzz::count_accepted(cases, fuzz::texts(SEED, tokens(), 10), |text| {
        case(text, false)
    });
    let secret = fuzz::count_accepted(
        cases,
        (any::<usize>(), prop::collection::vec(ops_any(), 0..4))
            .prop_map(|(at, o)| with_secret(at, &o)),
        |text| case(text, true),
    );
    [(cases, plain), (cases, secret)]
}

/// One mutation of any kind.
fn ops_any() -> impl Strategy<Value = Op> {
    (0u8..10, any::<usize>(), 0usize..40, any::<usize>())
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
    let [arrays, tables, dotted] = fuzz::deep_toml(n);
    for (what, text) in [
        (arrays.0, format!("inputs = {}\n", arrays.1)),
        (tables.0, format!("G11 = {}\n", tables.1)),
        (dotted.0, format!("{} = 1\n", dotted.1)),
        ("a deep header", format!("[{}]\n", vec!["G11"; n].join("."))),
    ] {
        let t0 = Instant::now();
        let e = TfModel::from_toml_str(&text).expect_err(what);
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "10 000 {what}: {:?}",
            t0.elapsed()
        );
        assert!(names_a_place(&e), "10 000 {what}: {e}");
    }
}
