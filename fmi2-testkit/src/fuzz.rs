//! Text mutations for the fuzz tests of the workspace's readers (system files, signal
//! CSVs, sweep files, model files, SSP packages): one mutator, one vocabulary of TOML and
//! one fixed-seed runner, so every reader is fuzzed the same way and a case sequence is
//! reproducible.
//!
//! A mutation is `(kind, position, length, token)`; [`ops`] draws 1–4 of them with kinds
//! below `kinds`. Kinds 0–4 are structure-blind (insert a token, delete, duplicate a range,
//! swap two lines); 5–8 flip bits of a character (or byte), truncate, remove or duplicate
//! a line; 9 inserts up to 2 000 levels of the format's nesting (TOML arrays or inline
//! tables for [`mutate`], the caller's for [`mutate_bytes`]).

use std::cell::Cell;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// A mutation: (kind, position, length, token).
pub type Op = (u8, usize, usize, usize);

/// 1–4 mutations with kinds in `0..kinds` (at most 10).
pub fn ops(kinds: u8) -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(
        (0u8..kinds, any::<usize>(), 0usize..40, any::<usize>()),
        1..5,
    )
}

/// A runner of `cases` cases from the fixed seed every fuzz test uses (no persistence:
/// the sequence is the seed's).
pub fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

/// The tokens picked by `picks`, concatenated (a "soup" of the reader's vocabulary).
pub fn soup(tokens: &[&str], picks: &[usize]) -> String {
    picks.iter().map(|&i| tokens[i % tokens.len()]).collect()
}

/// TOML's syntax and edge values, which every TOML reader's fuzz test inserts; a test
/// appends the keys and values of its own format ([`toml_tokens`]).
pub const TOML_TOKENS: &[&str] = &[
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
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "\"\"\"",
    "'''",
    "\\u0000",
    "\\",
    "true",
    "1979-05-27T07:32:00Z",
    "\t",
    "é",
    "\u{0}",
    "\r\n",
    "_",
    "+",
];

/// [`TOML_TOKENS`] followed by `own` (a format's keys and values).
pub fn toml_tokens(own: &[&'static str]) -> Vec<&'static str> {
    [TOML_TOKENS, own].concat()
}

/// Whether a problem of a TOML file, rendered as `file:rest`, names its place: `rest`
/// starts with `line:column:`, or (a problem of the file as a whole) is ` message` naming
/// the key in quotes or backquotes.
pub fn names_toml_place(rest: &str) -> bool {
    let mut it = rest.splitn(3, ':');
    let line = it.next().is_some_and(|l| l.parse::<usize>().is_ok());
    let col = it.next().is_some_and(|c| c.parse::<usize>().is_ok());
    (line && col) || (rest.starts_with(' ') && (rest.contains('`') || rest.contains('"')))
}

/// Deep TOML for the readers' recursion limits: `n` nested arrays, `n` nested inline
/// tables (both values) and an `n`-part dotted key, each with its description.
pub fn deep_toml(n: usize) -> [(&'static str, String); 3] {
    [
        ("nested arrays", toml_nesting(n, 0)),
        ("nested inline tables", toml_nesting(n, 1)),
        ("a dotted key of that many parts", vec!["a"; n].join(".")),
    ]
}

/// What a mutation works on: a character of a text, or a byte of a file.
trait Unit: Copy + PartialEq {
    const NEWLINE: Self;
    fn units(s: &str) -> Vec<Self>;
    /// The unit with low bits flipped by `tok` (still a unit).
    fn flip(self, tok: usize) -> Self;
}

impl Unit for char {
    const NEWLINE: char = '\n';
    fn units(s: &str) -> Vec<char> {
        s.chars().collect()
    }
    fn flip(self, tok: usize) -> char {
        char::from_u32(u32::from(self) ^ (tok as u32 & 0xff | 1)).unwrap_or('\u{fffd}')
    }
}

impl Unit for u8 {
    const NEWLINE: u8 = b'\n';
    fn units(s: &str) -> Vec<u8> {
        s.as_bytes().to_vec()
    }
    fn flip(self, tok: usize) -> u8 {
        self ^ ((tok as u8) | 1)
    }
}

fn line_starts<T: Unit>(s: &[T]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            s.iter()
                .enumerate()
                .filter(|(_, c)| **c == T::NEWLINE)
                .map(|(i, _)| i + 1),
        )
        .collect()
}

/// The one mutator: `seed` with `ops` applied in order; kind 9 inserts `nest(depth, tok)`.
fn apply<T: Unit>(
    seed: &str,
    tokens: &[&str],
    ops: &[Op],
    nest: &dyn Fn(usize, usize) -> String,
) -> Vec<T> {
    let mut s = T::units(seed);
    for &(kind, pos, len, tok) in ops {
        let n = s.len().max(1);
        let at = (pos % n).min(s.len());
        let end = (at + len).min(s.len());
        match kind % 10 {
            0 | 1 => {
                let t = T::units(tokens[tok % tokens.len()]);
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
                let mut lines: Vec<Vec<T>> =
                    s.split(|c| *c == T::NEWLINE).map(<[T]>::to_vec).collect();
                let k = lines.len();
                lines.swap(at % k, tok % k);
                s = lines.join(&T::NEWLINE);
            }
            5 => {
                if at < s.len() {
                    s[at] = s[at].flip(tok);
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
                // Deep nesting: up to 2 000 levels.
                let t = T::units(&nest(1 + len * 50, tok));
                s.splice(at..at, t);
            }
        }
    }
    s
}

/// `depth` levels of TOML arrays (even `tok`) or inline tables (odd `tok`).
fn toml_nesting(depth: usize, tok: usize) -> String {
    if tok.is_multiple_of(2) {
        format!("{}{}", "[".repeat(depth), "]".repeat(depth))
    } else {
        format!("{}1{}", "{ a = ".repeat(depth), " }".repeat(depth))
    }
}

/// `seed` with `ops` applied in order, character by character (the result stays valid
/// UTF-8); kind 9 nests TOML arrays or inline tables.
pub fn mutate(seed: &str, tokens: &[&str], ops: &[Op]) -> String {
    apply::<char>(seed, tokens, ops, &toml_nesting)
        .into_iter()
        .collect()
}

/// `seed` with `ops` applied in order, byte by byte (the result may be invalid UTF-8);
/// kind 9 inserts `nest(depth, token)`, the format's own deep nesting.
pub fn mutate_bytes(
    seed: &str,
    tokens: &[&str],
    ops: &[Op],
    nest: &dyn Fn(usize, usize) -> String,
) -> Vec<u8> {
    apply::<u8>(seed, tokens, ops, nest)
}

/// Three of four cases mutate `seed` with kinds below `kinds`; one is a token soup.
pub fn texts(
    seed: &'static str,
    tokens: Vec<&'static str>,
    kinds: u8,
) -> impl Strategy<Value = String> {
    let soup_tokens = tokens.clone();
    prop_oneof![
        3 => ops(kinds).prop_map(move |o| mutate(seed, &tokens, &o)),
        1 => prop::collection::vec(any::<usize>(), 0..60).prop_map(move |p| soup(&soup_tokens, &p)),
    ]
}

/// [`texts`] byte by byte with every kind, `nest` the format's deep nesting.
pub fn byte_texts(
    seed: String,
    tokens: &'static [&'static str],
    nest: fn(usize, usize) -> String,
) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        3 => ops(10).prop_map(move |o| mutate_bytes(&seed, tokens, &o, &nest)),
        1 => prop::collection::vec(any::<usize>(), 0..60)
            .prop_map(move |p| soup(tokens, &p).into_bytes()),
    ]
}

/// Runs `cases` inputs drawn from `inputs` (the fixed seed) through `case` and returns
/// how many it accepted (`Ok(true)`); a failing case panics with the shrunk input.
pub fn count_accepted<S: Strategy>(
    cases: u32,
    inputs: S,
    case: impl Fn(&S::Value) -> Result<bool, TestCaseError>,
) -> u32 {
    let ok = Cell::new(0u32);
    runner(cases)
        .run(&inputs, |x| {
            ok.set(ok.get() + u32::from(case(&x)?));
            Ok(())
        })
        .unwrap();
    ok.get()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mutations_do_what_they_say() {
        let seed = "a = 1\nb = 2\n";
        assert_eq!(mutate(seed, &["X"], &[(0, 0, 0, 0)]), "Xa = 1\nb = 2\n");
        assert_eq!(mutate(seed, &["X"], &[(2, 0, 4, 0)]), "1\nb = 2\n");
        assert_eq!(mutate(seed, &["X"], &[(3, 0, 2, 0)]), "a a = 1\nb = 2\n");
        assert_eq!(mutate(seed, &["X"], &[(4, 0, 0, 1)]), "b = 2\na = 1\n");
        assert_eq!(mutate(seed, &["X"], &[(6, 3, 0, 0)]), "a =");
        assert_eq!(mutate(seed, &["X"], &[(7, 0, 0, 1)]), "a = 1\n");
        assert_eq!(
            mutate(seed, &["X"], &[(8, 0, 0, 0)]),
            "a = 1\na = 1\nb = 2\n"
        );
        assert_eq!(mutate(seed, &["X"], &[(9, 0, 0, 0)]), "[]a = 1\nb = 2\n");
        assert_eq!(soup(&["a", "b"], &[0, 1, 3]), "abb");
    }
}
