//! Text mutations for the fuzz tests of the workspace's readers (system files, signal
//! CSVs, sweep files, model files): one mutator and one fixed-seed runner, so every
//! reader is fuzzed the same way and a case sequence is reproducible.
//!
//! A mutation is `(kind, position, length, token)`; [`ops`] draws 1–4 of them with kinds
//! below `kinds`. Kinds 0–4 are structure-blind (insert a token, delete, duplicate a range,
//! swap two lines); 5–8 flip bits of a character, truncate, remove or duplicate a line; 9
//! inserts up to 2 000 levels of TOML nesting (arrays or inline tables).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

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

/// `seed` with `ops` applied in order (the result stays valid UTF-8).
pub fn mutate(seed: &str, tokens: &[&str], ops: &[Op]) -> String {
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
