//! What a run records: one column per recorded variable, one row per communication
//! point. Columns are allocated for every row before the run, so recording a number
//! writes into place; a String column stores each distinct consecutive value once.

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
    /// rows a run does not reach are cut off by [`Recording::truncate`] anyway.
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
}

impl Recording {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }

    /// Keep the first `rows` rows.
    pub fn truncate(&mut self, rows: usize) {
        self.time.truncate(rows);
        for c in &mut self.columns {
            c.truncate(rows);
        }
    }
}
