//! CSV output: header `time,<component>.<variable>,...`, one row per
//! communication point, `.` decimal separator, every Real in the shortest text that
//! reads back to the same f64 (as `ryu` writes it; e.g. `0.05`, `-40.019487185716294`,
//! `1e-7`, `1e16`; see [`RealText`]),
//! Integers as integers, Booleans as 0/1, Strings as text (quoted where they contain a
//! comma, a quote or a line break).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result};

use crate::recording::{Column, Recording};

/// Write `rec` as CSV to `path` (parent directories are created).
pub fn write_csv(rec: &Recording, path: &Path) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = BufWriter::with_capacity(1 << 16, file);
    write_to(rec, &mut w).with_context(|| format!("cannot write {}", path.display()))?;
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Write `rec` as CSV to any writer.
pub fn write_to(rec: &Recording, w: &mut impl Write) -> std::io::Result<()> {
    w.write_all(b"time")?;
    for n in &rec.names {
        w.write_all(b",")?;
        w.write_all(n.as_bytes())?;
    }
    w.write_all(b"\n")?;
    let mut f = RealText::new();
    let mut i = itoa::Buffer::new();
    let mut cell = Vec::with_capacity(32);
    let mut real = |w: &mut dyn Write, x: f64| {
        cell.clear();
        f.push(&mut cell, x);
        w.write_all(&cell)
    };
    for (k, &t) in rec.time.iter().enumerate() {
        real(w, t)?;
        for c in &rec.columns {
            w.write_all(b",")?;
            match c {
                Column::Real(v) => real(w, v[k])?,
                Column::Integer(v) => w.write_all(i.format(v[k]).as_bytes())?,
                Column::Boolean(v) => w.write_all(if v[k] { b"1" } else { b"0" })?,
                Column::String { index, values } => write_text(w, &values[index[k] as usize])?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// The text of a Real cell: the shortest decimal that reads back to the same f64, written
/// as `ryu` writes it (`1.0`, `0.05`, `1e-7`, `1e16`, `NaN`, `inf`). zmij computes the
/// same digits in about half the time; its one difference in form, the `+` of a positive
/// exponent (`1e+16`), is dropped.
pub(crate) struct RealText(zmij::Buffer);

impl RealText {
    /// A formatter (a small stack buffer, reused for every number).
    pub(crate) fn new() -> RealText {
        RealText(zmij::Buffer::new())
    }

    /// Append the text of `x` to `out`.
    #[inline]
    pub(crate) fn push(&mut self, out: &mut Vec<u8>, x: f64) {
        let s = self.0.format(x).as_bytes();
        // A '+' can only be the sign of the exponent, within the last five bytes (e+308).
        let tail = s.len().saturating_sub(5);
        match s[tail..].iter().position(|&b| b == b'+') {
            None => out.extend_from_slice(s),
            Some(p) => {
                out.extend_from_slice(&s[..tail + p]);
                out.extend_from_slice(&s[tail + p + 1..]);
            }
        }
    }
}

/// A String cell: as is, or quoted (RFC 4180) when it holds a comma, quote or line break.
pub(crate) fn text_cell(out: &mut Vec<u8>, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        out.push(b'"');
        out.extend_from_slice(s.replace('"', "\"\"").as_bytes());
        out.push(b'"');
    } else {
        out.extend_from_slice(s.as_bytes());
    }
}

fn write_text(w: &mut impl Write, s: &str) -> std::io::Result<()> {
    let mut b = Vec::new();
    text_cell(&mut b, s);
    w.write_all(&b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Real cells against ryu (the text the CSV has always had) on the special values,
    /// the edges of the exponent ranges and a million pseudo-random bit patterns.
    #[test]
    fn real_text_is_ryus_text() {
        let mut specials = vec![
            0.0,
            -0.0,
            1.0,
            0.05,
            1e-7,
            1e15,
            1e16,
            1e17,
            1.2345678901234567e21,
            1e22,
            -1e300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        specials.extend((-30..30).map(|e| 10f64.powi(e)));
        // xorshift64*: a fixed sequence of bit patterns over all exponents.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let random = std::iter::repeat_with(move || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            f64::from_bits(state.wrapping_mul(0x2545_F491_4F6C_DD1D))
        });
        let mut f = RealText::new();
        let mut r = ryu::Buffer::new();
        let mut out = Vec::new();
        for x in specials.into_iter().chain(random.take(1_000_000)) {
            out.clear();
            f.push(&mut out, x);
            assert_eq!(std::str::from_utf8(&out).unwrap(), r.format(x), "{x:e}");
        }
    }

    #[test]
    fn round_trip_text() {
        let rec = Recording {
            names: vec!["A.x".into(), "A.n".into(), "A.b".into()],
            time: vec![0.0, 0.05, 0.30000000000000004],
            columns: vec![
                Column::Real(vec![-40.019487185716294, 1e-300, f64::MAX]),
                Column::Integer(vec![0, -3, 7]),
                Column::Boolean(vec![true, false, true]),
            ],
            first: 0,
        };
        let mut out = Vec::new();
        write_to(&rec, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time,A.x,A.n,A.b");
        assert_eq!(lines[1], "0.0,-40.019487185716294,0,1");
        let row2: Vec<&str> = lines[2].split(',').collect();
        assert_eq!(row2[0].parse::<f64>().unwrap(), 0.05);
        assert_eq!(row2[1].parse::<f64>().unwrap(), 1e-300);
        let row3: Vec<&str> = lines[3].split(',').collect();
        assert_eq!(row3[0].parse::<f64>().unwrap(), 0.30000000000000004);
        assert_eq!(row3[1].parse::<f64>().unwrap(), f64::MAX);
    }
}
