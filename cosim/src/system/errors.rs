//! Located problems of a system description and how they are printed.

use std::fmt;
use std::ops::Range;

/// Where a problem is.
#[derive(Clone, Debug, PartialEq)]
pub enum Loc {
    /// A byte range of the system file.
    File(Range<usize>),
    /// A command-line option (its text).
    Cli(String),
    /// The file as a whole.
    Whole,
}

/// One problem of a system description, located.
#[derive(Clone, Debug)]
pub struct Problem {
    /// Where.
    pub loc: Loc,
    /// What is wrong.
    pub message: String,
}

/// All problems of a system description, ready to print.
#[derive(Debug)]
pub struct SystemError {
    /// The file's name as given.
    pub file: String,
    /// Each problem: `file:line:col: message` plus the source line, or `--opt: message`.
    pub problems: Vec<String>,
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "{} has {} problem{}:",
            self.file,
            n,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            write!(f, "\n{p}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SystemError {}

/// 1-based line and column of byte offset `pos` in `text`.
pub fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A located problem as both cosim and the sweep files show it: `file:line:col: message`,
/// the source line, a caret under the span.
pub fn render(file: &str, text: &str, p: &Problem) -> String {
    match &p.loc {
        Loc::Cli(opt) => format!("  {opt}: {}", p.message),
        Loc::Whole => format!("  {file}: {}", p.message),
        Loc::File(span) => {
            let (line, col) = line_col(text, span.start);
            let src = text.lines().nth(line - 1).unwrap_or("");
            let width = text[span.start.min(text.len())..span.end.min(text.len())]
                .lines()
                .next()
                .map_or(1, |l| l.chars().count().max(1));
            format!(
                "  {file}:{line}:{col}: {}\n   {line:>4} | {src}\n        | {}{}",
                p.message,
                " ".repeat(col - 1),
                "^".repeat(width)
            )
        }
    }
}
