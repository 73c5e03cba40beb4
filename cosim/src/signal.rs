//! Input signals from CSV files: a pseudo-component whose outputs are the file's columns.
//!
//! File format: a header `time,<name>,<name>,...` and one row per sample, `.` as
//! decimal separator, fields quoted as in RFC 4180 where they contain a comma or a quote
//! (String signals); `#` starts a comment line; blank lines are skipped. Times must not
//! decrease; two rows with the same time are a jump at that time. A column takes the
//! type of the variable it is connected to: Real (a finite number), Integer and
//! Enumeration (an integer), Boolean (`0`/`1` or `true`/`false`), String (the text).
//!
//! Semantics at communication point t_k, with `hold` (the default): the value of the
//! **last row whose time is ≤ t_k** (a time within a relative 1e-9 of t_k counts as
//! equal, like fmpy's `isclose`); before the first row the first row holds, after the
//! last row the last row holds. With `linear` (Real columns only; the others hold), the
//! value between two rows of different times is interpolated linearly, so a jump (two
//! rows with the same time) applies its new value from the jump time on — as
//! `fmpy.simulate_fmu(input=...)` does for continuous Real inputs.

use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::model::VarType;

/// Largest signal file read, in bytes (1 GiB: about 20 million rows of a few columns).
pub const MAX_FILE_SIZE: u64 = 1 << 30;

/// How a signal's Real columns are evaluated between rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// Sample and hold: the last row at or before the time.
    #[default]
    Hold,
    /// Linear between rows (Real columns; other types hold).
    Linear,
}

/// A loaded signal table (cells as text until a column's type is known).
#[derive(Clone, Debug)]
pub struct SignalTable {
    /// Column names (without `time`).
    pub columns: Vec<String>,
    /// Sample times, non-decreasing.
    pub times: Vec<f64>,
    /// `cells[c][r]`: column c at row r, as written.
    pub cells: Vec<Vec<String>>,
    /// File line of each row (for messages).
    pub lines: Vec<u64>,
}

/// One column converted to the type of the variable it drives.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Real values.
    Real(Vec<f64>),
    /// Integer or enumeration values.
    Integer(Vec<i32>),
    /// Booleans as fmi2Boolean (0/1).
    Boolean(Vec<i32>),
    /// Strings.
    String(Vec<String>),
}

impl SignalTable {
    /// Read a CSV file (at most [`MAX_FILE_SIZE`] bytes).
    pub fn load(path: &Path) -> Result<SignalTable> {
        use std::io::Read;
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_FILE_SIZE + 1).read_to_string(&mut text))
            .with_context(|| format!("cannot read signal file {}", path.display()))?;
        if text.len() as u64 > MAX_FILE_SIZE {
            bail!(
                "signal file {}: larger than {} MiB, the limit for signal files",
                path.display(),
                MAX_FILE_SIZE >> 20
            );
        }
        Self::parse(&text).with_context(|| format!("signal file {}", path.display()))
    }

    /// Parse CSV text.
    pub fn parse(text: &str) -> Result<SignalTable> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut records = rdr.records();
        let header = loop {
            match records.next() {
                None => bail!("empty file: expected a header `time,<name>,...`"),
                Some(r) => {
                    let r = r.map_err(|e| anyhow::anyhow!("{e}"))?;
                    if r.iter().all(str::is_empty) {
                        continue;
                    }
                    break r;
                }
            }
        };
        let hline = header.position().map_or(1, |p| p.line());
        let names: Vec<String> = header.iter().map(str::to_owned).collect();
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
        let mut times: Vec<f64> = Vec::new();
        let mut lines = Vec::new();
        let mut cells = vec![Vec::new(); columns.len()];
        for r in records {
            let r = r.map_err(|e| anyhow::anyhow!("{e}"))?;
            let ln = r.position().map_or(0, |p| p.line());
            if r.iter().all(str::is_empty) {
                continue;
            }
            if r.len() != names.len() {
                bail!(
                    "line {ln}: {} fields, the header has {}",
                    r.len(),
                    names.len()
                );
            }
            let t: f64 = r[0]
                .parse()
                .map_err(|_| anyhow::anyhow!("line {ln}: time `{}` is not a number", &r[0]))?;
            if !t.is_finite() {
                bail!("line {ln}: time `{}` is not finite", &r[0]);
            }
            if let Some(&last) = times.last()
                && t < last
            {
                bail!(
                    "line {ln}: time {t} is before the previous row's time {last} (times must not decrease)"
                );
            }
            times.push(t);
            lines.push(ln);
            for (c, f) in r.iter().skip(1).enumerate() {
                cells[c].push(f.to_owned());
            }
        }
        if times.is_empty() {
            bail!("no data rows after the header");
        }
        Ok(SignalTable {
            columns,
            times,
            cells,
            lines,
        })
    }

    /// Position of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Column `col` converted to `ty`; the error names the line, column and value.
    pub fn convert(&self, col: usize, ty: VarType) -> Result<Values> {
        let name = &self.columns[col];
        let bad = |r: usize, what: &str| {
            anyhow::anyhow!(
                "line {}: `{}` in column `{name}` is not {what}",
                self.lines[r],
                self.cells[col][r]
            )
        };
        let cells = &self.cells[col];
        Ok(match ty {
            VarType::Real => Values::Real(
                cells
                    .iter()
                    .enumerate()
                    .map(|(r, s)| match s.parse::<f64>() {
                        Ok(x) if x.is_finite() => Ok(x),
                        _ => Err(bad(r, "a finite number")),
                    })
                    .collect::<Result<_>>()?,
            ),
            VarType::Integer | VarType::Enumeration => Values::Integer(
                cells
                    .iter()
                    .enumerate()
                    .map(|(r, s)| s.parse::<i32>().map_err(|_| bad(r, "an integer")))
                    .collect::<Result<_>>()?,
            ),
            VarType::Boolean => Values::Boolean(
                cells
                    .iter()
                    .enumerate()
                    .map(|(r, s)| match s.as_str() {
                        "1" | "true" => Ok(1),
                        "0" | "false" => Ok(0),
                        _ => Err(bad(r, "a Boolean (0, 1, true or false)")),
                    })
                    .collect::<Result<_>>()?,
            ),
            VarType::String => Values::String(cells.clone()),
        })
    }
}

/// Cursor over a table for non-decreasing query times (O(1) amortized).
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

/// The value of a Real column at `t`, given the row in force (from [`Cursor::row_at`]).
#[inline]
pub fn real_at(times: &[f64], values: &[f64], row: usize, t: f64, interp: Interpolation) -> f64 {
    let v = values[row];
    if interp == Interpolation::Hold || row + 1 >= times.len() || t <= times[row] {
        return v;
    }
    let (t0, t1) = (times[row], times[row + 1]);
    // The cursor has not moved past row + 1, so t < t1 (not within isclose of it).
    let w = (t - t0) / (t1 - t0);
    v + w * (values[row + 1] - v)
}

/// a ≤ b, or a and b equal within fmpy's `math.isclose` (relative 1e-9).
#[inline]
fn le(a: f64, b: f64) -> bool {
    a <= b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reals(t: &SignalTable, c: usize) -> Vec<f64> {
        match t.convert(c, VarType::Real).unwrap() {
            Values::Real(v) => v,
            _ => unreachable!(),
        }
    }

    #[test]
    fn parse_and_hold() {
        let t =
            SignalTable::parse("# drive\ntime,u1,u2\n0,0.1,0\n1.0,0.1,0\n1.0,0.2,0.5\n3,0.2,0.5\n")
                .unwrap();
        assert_eq!(t.columns, ["u1", "u2"]);
        let u1 = reals(&t, 0);
        let mut c = Cursor::default();
        let mut v = |x: f64| u1[c.row_at(&t.times, x)];
        assert_eq!(v(-1.0), 0.1);
        assert_eq!(v(0.0), 0.1);
        assert_eq!(v(0.95), 0.1);
        // At the jump time: the value after the jump; 20*0.05 is 1.0 within isclose.
        assert_eq!(v(1.0 - 1e-12), 0.2);
        assert_eq!(v(2.0), 0.2);
        assert_eq!(v(10.0), 0.2);
    }

    #[test]
    fn linear_between_rows_and_jumps() {
        let t = SignalTable::parse("time,u\n0,0\n2,4\n2,10\n4,10\n").unwrap();
        let u = reals(&t, 0);
        let mut c = Cursor::default();
        let mut at = |x: f64| {
            let r = c.row_at(&t.times, x);
            real_at(&t.times, &u, r, x, Interpolation::Linear)
        };
        assert_eq!(at(-1.0), 0.0);
        assert_eq!(at(0.5), 1.0);
        assert_eq!(at(1.5), 3.0);
        // The jump applies from its time on.
        assert_eq!(at(2.0), 10.0);
        assert_eq!(at(3.0), 10.0);
        assert_eq!(at(9.0), 10.0);
    }

    #[test]
    fn types() {
        let t = SignalTable::parse("time,n,b,s\n0,3,true,\"a, b\"\n1,-2,0,x\n").unwrap();
        assert_eq!(
            t.convert(0, VarType::Integer).unwrap(),
            Values::Integer(vec![3, -2])
        );
        assert_eq!(
            t.convert(1, VarType::Boolean).unwrap(),
            Values::Boolean(vec![1, 0])
        );
        assert_eq!(
            t.convert(2, VarType::String).unwrap(),
            Values::String(vec!["a, b".into(), "x".into()])
        );
        let e = t.convert(1, VarType::Integer).unwrap_err();
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("`true`"),
            "{e}"
        );
        let e = t.convert(2, VarType::Real).unwrap_err();
        assert!(e.to_string().contains("not a finite number"), "{e}");
    }

    #[test]
    fn errors_name_the_line() {
        let t = SignalTable::parse("time,u\n0,1\n2,x\n").unwrap();
        let e = t.convert(0, VarType::Real).unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = SignalTable::parse("time,u\n1,1\n0,1\n").unwrap_err();
        assert!(e.to_string().contains("must not decrease"), "{e}");
        let e = SignalTable::parse("t,u\n1,1\n").unwrap_err();
        assert!(e.to_string().contains("first column must be `time`"), "{e}");
        let e = SignalTable::parse("time,u\n1,1,2\n").unwrap_err();
        assert!(e.to_string().contains("3 fields"), "{e}");
    }
}
