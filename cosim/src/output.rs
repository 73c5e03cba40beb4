//! CSV output: header `time,<component>.<variable>,...`, one row per
//! communication point, `.` decimal separator, every Real in the shortest text that
//! reads back to the same f64 (`ryu`; e.g. `0.05`, `-40.019487185716294`, `1e-7`),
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
    let mut f = ryu::Buffer::new();
    let mut i = itoa::Buffer::new();
    for (k, &t) in rec.time.iter().enumerate() {
        w.write_all(f.format(t).as_bytes())?;
        for c in &rec.columns {
            w.write_all(b",")?;
            match c {
                Column::Real(v) => w.write_all(f.format(v[k]).as_bytes())?,
                Column::Integer(v) => w.write_all(i.format(v[k]).as_bytes())?,
                Column::Boolean(v) => w.write_all(if v[k] { b"1" } else { b"0" })?,
                Column::String { index, values } => write_text(w, &values[index[k] as usize])?,
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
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
