//! Input signals from CSV files: a pseudo-component whose outputs are the file's columns.
//!
//! File format: a header `time,<name>,<name>,...` and one row of numbers per sample,
//! `.` as decimal separator; `#` starts a comment line; blank lines are skipped. Times
//! must not decrease; two rows with the same time are a jump at that time.
//!
//! Semantics (sample-and-hold at communication points): the value at communication
//! point t_k is the value of the **last row whose time is ≤ t_k** (a time within a
//! relative 1e-9 of t_k counts as equal, like fmpy's `isclose`). Before the first row the
//! first row holds, after the last row the last row holds. The value is set at t_k and
//! held by the FMU over [t_k, t_k + h]: nothing is interpolated, and a jump between two
//! communication points takes effect at the next one.
//!
//! This equals `fmpy.simulate_fmu(input=...)` for piecewise-constant signals written the
//! way fmpy expects them (a jump as two rows with the same time, the old value first)
//! whose jumps lie on communication points: fmpy applies the value after the jump at the
//! jump time (`after_event=True`) and holds constant segments. The one difference is a
//! jump at the very first row's time, where fmpy takes the first of the two rows; and
//! fmpy interpolates linearly between rows of different value, where this master holds.

use std::path::Path;

use anyhow::{Context, Result, bail};

/// A loaded signal table.
#[derive(Clone, Debug)]
pub struct SignalTable {
    /// Column names (without `time`).
    pub columns: Vec<String>,
    /// Sample times, non-decreasing.
    pub times: Vec<f64>,
    /// `values[c][r]`: column c at row r.
    pub values: Vec<Vec<f64>>,
}

impl SignalTable {
    /// Read a CSV file.
    pub fn load(path: &Path) -> Result<SignalTable> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read signal file {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("signal file {}", path.display()))
    }

    /// Parse CSV text.
    pub fn parse(text: &str) -> Result<SignalTable> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((hline, header)) = lines.next() else {
            bail!("empty file: expected a header `time,<name>,...`");
        };
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_owned()).collect();
        if names.first().map(String::as_str) != Some("time") {
            bail!(
                "line {hline}: the first column must be `time`, found `{}`",
                names[0]
            );
        }
        if names.len() < 2 {
            bail!("line {hline}: no signal columns after `time`");
        }
        for (i, n) in names.iter().enumerate().skip(1) {
            if n.is_empty() {
                bail!("line {hline}: column {} has an empty name", i + 1);
            }
            if names[..i].contains(n) {
                bail!("line {hline}: column `{n}` appears twice");
            }
        }
        let columns = names[1..].to_vec();
        let mut times = Vec::new();
        let mut values = vec![Vec::new(); columns.len()];
        for (ln, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != names.len() {
                bail!(
                    "line {ln}: {} fields, the header has {}",
                    fields.len(),
                    names.len()
                );
            }
            let mut row = Vec::with_capacity(fields.len());
            for (f, name) in fields.iter().zip(&names) {
                let x: f64 = f.parse().map_err(|_| {
                    anyhow::anyhow!("line {ln}: `{f}` in column `{name}` is not a number")
                })?;
                if !x.is_finite() {
                    bail!("line {ln}: `{f}` in column `{name}` is not finite");
                }
                row.push(x);
            }
            if let Some(&last) = times.last()
                && row[0] < last
            {
                bail!(
                    "line {ln}: time {} is before the previous row's time {last} (times must not decrease)",
                    row[0]
                );
            }
            times.push(row[0]);
            for (c, x) in row[1..].iter().enumerate() {
                values[c].push(*x);
            }
        }
        if times.is_empty() {
            bail!("no data rows after the header");
        }
        Ok(SignalTable {
            columns,
            times,
            values,
        })
    }

    /// Position of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// Sample-and-hold cursor over a table for non-decreasing query times (O(1) amortized).
#[derive(Clone, Debug, Default)]
pub struct Cursor {
    row: usize,
}

impl Cursor {
    /// The row in force at `t`: the last row with time ≤ t (isclose counts as equal), or
    /// row 0 before the first time. Query times must not decrease between calls.
    #[inline]
    pub fn row_at(&mut self, times: &[f64], t: f64) -> usize {
        while self.row + 1 < times.len() && le(times[self.row + 1], t) {
            self.row += 1;
        }
        self.row
    }
}

/// a ≤ b, or a and b equal within fmpy's `math.isclose` (relative 1e-9).
#[inline]
fn le(a: f64, b: f64) -> bool {
    a <= b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_hold() {
        let t =
            SignalTable::parse("# drive\ntime,u1,u2\n0,0.1,0\n1.0,0.1,0\n1.0,0.2,0.5\n3,0.2,0.5\n")
                .unwrap();
        assert_eq!(t.columns, ["u1", "u2"]);
        let mut c = Cursor::default();
        let v = |c: &mut Cursor, x: f64| t.values[0][c.row_at(&t.times, x)];
        assert_eq!(v(&mut c, -1.0), 0.1);
        assert_eq!(v(&mut c, 0.0), 0.1);
        assert_eq!(v(&mut c, 0.95), 0.1);
        // At the jump time: the value after the jump; 20*0.05 is 1.0 within isclose.
        assert_eq!(v(&mut c, 1.0 - 1e-12), 0.2);
        assert_eq!(v(&mut c, 2.0), 0.2);
        assert_eq!(v(&mut c, 10.0), 0.2);
    }

    #[test]
    fn errors_name_the_line() {
        let e = SignalTable::parse("time,u\n0,1\n2,x\n").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = SignalTable::parse("time,u\n1,1\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("must not decrease"), "{e}");
        let e = SignalTable::parse("t,u\n1,1\n").unwrap_err();
        assert!(e.to_string().contains("first column must be `time`"), "{e}");
        let e = SignalTable::parse("time,u\n1,1,2\n").unwrap_err();
        assert!(e.to_string().contains("3 fields"), "{e}");
    }
}
