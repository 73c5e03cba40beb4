//! What a run records: one column per recorded variable, one row per communication
//! point. Columns are allocated for every row kept before the run, so recording a number
//! writes into place; a String column stores each distinct consecutive value once.
//!
//! A run may keep only its last rows in memory (the CSV still gets every row): the
//! columns then form a ring, row k at k mod capacity, put in order when the run ends
//! ([`Recording::finish_ring`]).

use crate::model::VarType;

/// A recorded column.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Real values.
    Real(Vec<f64>),
    /// Integer (and enumeration) values.
    Integer(Vec<i32>),
    /// Boolean values.
    Boolean(Vec<bool>),
    /// String values: `index[k]` into `values` (a new entry only when the value changes).
    String {
        /// Per row: which value.
        index: Vec<u32>,
        /// The distinct consecutive values.
        values: Vec<String>,
    },
}

impl Column {
    /// A column of `rows` rows for a variable of type `ty`, every cell zero (0.0, 0,
    /// false, the first String) until written. Zero rather than NaN: a zeroed buffer is
    /// mapped lazily by the allocator (calloc), so megabytes for a long run cost nothing
    /// until the run writes them (a NaN fill took ~2 ms of the hour's initialization);
    /// rows a run does not reach are cut off by [`Recording::finish_ring`] anyway.
    pub fn with_rows(ty: VarType, rows: usize) -> Column {
        match ty {
            VarType::Real => Column::Real(vec![0.0; rows]),
            VarType::Integer | VarType::Enumeration => Column::Integer(vec![0; rows]),
            VarType::Boolean => Column::Boolean(vec![false; rows]),
            VarType::String => Column::String {
                index: vec![0; rows],
                values: vec![String::new()],
            },
        }
    }

    /// Keep the first `n` rows.
    pub fn truncate(&mut self, n: usize) {
        match self {
            Column::Real(v) => v.truncate(n),
            Column::Integer(v) => v.truncate(n),
            Column::Boolean(v) => v.truncate(n),
            Column::String { index, .. } => index.truncate(n),
        }
    }

    /// Rotate the rows left by `n` (row `n` becomes the first).
    fn rotate_left(&mut self, n: usize) {
        match self {
            Column::Real(v) => v.rotate_left(n),
            Column::Integer(v) => v.rotate_left(n),
            Column::Boolean(v) => v.rotate_left(n),
            Column::String { index, .. } => index.rotate_left(n),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::Real(v) => v.len(),
            Column::Integer(v) => v.len(),
            Column::Boolean(v) => v.len(),
            Column::String { index, .. } => index.len(),
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[inline]
    pub(crate) fn set_real(&mut self, k: usize, x: f64) {
        if let Column::Real(v) = self {
            v[k] = x;
        }
    }

    /// Integer, enumeration or Boolean (0 false, else true) value at row `k`.
    #[inline]
    pub(crate) fn set_integer(&mut self, k: usize, x: i32) {
        match self {
            Column::Integer(v) => v[k] = x,
            Column::Boolean(v) => v[k] = x != 0,
            _ => {}
        }
    }

    #[inline]
    pub(crate) fn set_string(&mut self, k: usize, s: &str) {
        if let Column::String { index, values } = self {
            let last = values.len() - 1;
            if values[last] != s {
                values.push(s.to_owned());
            }
            index[k] = (values.len() - 1) as u32;
        }
    }

    /// Value at row `k` as f64 (Strings: NaN).
    pub fn get(&self, k: usize) -> f64 {
        match self {
            Column::Real(v) => v[k],
            Column::Integer(v) => f64::from(v[k]),
            Column::Boolean(v) => f64::from(u8::from(v[k])),
            Column::String { .. } => f64::NAN,
        }
    }

    /// The String at row `k`, for a String column.
    pub fn get_str(&self, k: usize) -> Option<&str> {
        match self {
            Column::String { index, values } => Some(&values[index[k] as usize]),
            _ => None,
        }
    }

    /// The Real data, if it is a Real column.
    pub fn as_real(&self) -> Option<&[f64]> {
        match self {
            Column::Real(v) => Some(v),
            _ => None,
        }
    }
}

/// What a run recorded.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Column names (`Component.variable`, or plain names), without `time`.
    pub names: Vec<String>,
    /// Communication points recorded.
    pub time: Vec<f64>,
    /// One column per name, as long as `time`.
    pub columns: Vec<Column>,
    /// The run's index of the first row held: 0, unless the run kept only its last rows
    /// (`master::Keep`), when row `i` here is communication point `first + i`.
    pub first: usize,
}

impl Recording {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }

    /// After a run of `rows` rows whose row k went to row k mod `capacity` of every
    /// column (each `capacity` long), put the rows kept — the last `capacity`, or all of
    /// them — in order and give them their times, `time(k)` for communication point k.
    pub(crate) fn finish_ring(
        &mut self,
        rows: usize,
        capacity: usize,
        time: impl Fn(usize) -> f64,
    ) {
        if rows <= capacity {
            for c in &mut self.columns {
                c.truncate(rows);
            }
            self.first = 0;
        } else {
            for c in &mut self.columns {
                c.rotate_left(rows % capacity);
            }
            self.first = rows - capacity;
        }
        self.time = (self.first..rows).map(time).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows written into a ring of `cap` rows (row k at k mod cap) and put in order
    /// are the last `cap` rows of the same rows written in full, for every type.
    #[test]
    fn a_ring_holds_the_last_rows_in_order() {
        let cell = |k: usize| {
            (
                k as f64 * 0.25 - 3.0,
                k as i32 * 7 - 40,
                k.is_multiple_of(3),
                k / 4,
            )
        };
        let text = ["a", "b, c", "", "d"];
        let write = |rec: &mut Recording, slot: usize, k: usize| {
            let (x, i, b, s) = cell(k);
            rec.columns[0].set_real(slot, x);
            rec.columns[1].set_integer(slot, i);
            rec.columns[2].set_integer(slot, i32::from(b));
            rec.columns[3].set_string(slot, text[s % 4]);
        };
        let empty = |rows: usize| Recording {
            names: vec!["x".into(), "i".into(), "b".into(), "s".into()],
            time: Vec::new(),
            columns: [
                VarType::Real,
                VarType::Integer,
                VarType::Boolean,
                VarType::String,
            ]
            .into_iter()
            .map(|t| Column::with_rows(t, rows))
            .collect(),
            first: 0,
        };
        let time = |k: usize| k as f64 * 0.05;
        for rows in [0, 1, 5, 12, 13, 40] {
            let mut full = empty(rows);
            for k in 0..rows {
                write(&mut full, k, k);
            }
            full.finish_ring(rows, rows, time);
            for cap in [1, 4, 12, 13, 50] {
                let mut ring = empty(cap);
                for k in 0..rows {
                    write(&mut ring, k % cap, k);
                }
                ring.finish_ring(rows, cap, time);
                let kept = rows.min(cap);
                assert_eq!(ring.first, rows - kept, "{rows} rows, capacity {cap}");
                assert_eq!(ring.time, full.time[rows - kept..]);
                for (r, f) in ring.columns.iter().zip(&full.columns) {
                    assert_eq!(r.len(), kept);
                    for i in 0..kept {
                        let k = ring.first + i;
                        assert_eq!(r.get(i).to_bits(), f.get(k).to_bits(), "row {k}");
                        assert_eq!(r.get_str(i), f.get_str(k), "row {k}");
                    }
                }
            }
        }
    }
}
