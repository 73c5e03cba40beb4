//! Transfer-function model data (docs/interface.md §2), read from TOML.
//!
//! A model is a p×m matrix of strictly proper SISO transfer functions
//! `G_ij(s) = b(s)/a(s)` (output i, input j), coefficients in descending powers
//! of s. The file format is the one of `models/arm.toml`:
//!
//! ```toml
//! name = "two-joint robot arm, paper eq. (23)"
//! inputs = ["u1", "u2"]
//! outputs = ["y1", "y2"]
//! [G11]
//! num = [0.16, 14.51, 7.6e8]
//! den = [5.25e-5, 0.01463, 0.91, 7.6e8]
//! ```
//!
//! Element tables are named `G<i><j>` (1-based); when the model has 10 or more
//! inputs or outputs the name is `G<i>_<j>` so that it stays unambiguous (see
//! [`element_name`]). Every element must be present; unknown keys are errors,
//! because a misspelt key would otherwise silently drop data.
//!
//! Instead of the elements a file may give a continuous state space in a table `[ss]`
//! with `a`, `b`, `c` (and `d`, which must be zero), read into the same matrix of
//! transfer functions ([`ss`]).

mod ss;

use std::fmt;
use std::path::{Path, PathBuf};

use thiserror::Error;
use toml::{Table, Value};

/// The embedded arm model of paper eq. (23) (docs/interface.md §2).
const ARM_TOML: &str = include_str!("../../../models/arm.toml");

/// A SISO transfer function `b(s)/a(s)`, coefficients in descending powers of s.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// Numerator coefficients b, highest power first; leading zeros are allowed.
    pub num: Vec<f64>,
    /// Denominator coefficients a, highest power first; `den[0]` must be nonzero.
    pub den: Vec<f64>,
}

/// A p×m matrix of SISO transfer functions with named inputs and outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct TfModel {
    /// Free-text model name.
    pub name: String,
    /// Input names (m of them), in order of the element column index j.
    pub inputs: Vec<String>,
    /// Output names (p of them), in order of the element row index i.
    pub outputs: Vec<String>,
    /// `elements[i][j]` maps input j to output i.
    pub elements: Vec<Vec<TransferFunction>>,
}

/// What is wrong at one location of a model (see [`ModelError::Invalid`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Problem {
    /// A required key or element is absent.
    #[error("missing")]
    Missing,
    /// A value has the wrong TOML type.
    #[error("not {expected} (found {found})")]
    WrongType {
        /// What was expected, with its article ("a number").
        expected: &'static str,
        /// What was found, e.g. `string "abc"`.
        found: String,
    },
    /// An array that must hold at least one entry is empty.
    #[error("empty array")]
    EmptyArray,
    /// A coefficient is NaN or infinite.
    #[error("not finite ({0})")]
    NonFinite(f64),
    /// A key that the format does not define.
    #[error("unknown key ({0})")]
    UnknownKey(String),
    /// Two inputs or two outputs have the same name.
    #[error("duplicate name \"{0}\"")]
    DuplicateName(String),
    /// An input or output name is the empty string.
    #[error("empty name")]
    EmptyName,
    /// `den[0] == 0`: the degree would be ill defined.
    #[error("leading denominator coefficient is zero")]
    ZeroLeadingDenominator,
    /// A denominator of degree 0 has no dynamics to realize.
    #[error(
        "denominator has degree 0 (a static gain is direct feedthrough, which is not \
         supported; write a zero element as num = [0], den = [1, 1])"
    )]
    ConstantDenominator,
    /// Numerator degree above the denominator degree.
    #[error(
        "improper transfer function (numerator degree {num_degree} > denominator degree \
         {den_degree})"
    )]
    Improper {
        /// Degree of the numerator after stripping leading zeros.
        num_degree: usize,
        /// Degree of the denominator.
        den_degree: usize,
    },
    /// Equal degrees: a proper but not strictly proper element.
    #[error(
        "not strictly proper (numerator degree {degree} = denominator degree {degree}): \
         direct feedthrough not supported"
    )]
    DirectFeedthrough {
        /// The common degree.
        degree: usize,
    },
    /// The number of element rows/columns does not match outputs/inputs.
    #[error("has {found} entries, expected {expected}")]
    WrongCount {
        /// How many there are.
        found: usize,
        /// How many the input/output names call for.
        expected: usize,
    },
}

/// Why a model could not be read or is not usable.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The model file could not be read.
    #[error("cannot read model file {}: {source}", path.display())]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The text is not valid TOML; toml's message carries line and column.
    #[error("TOML syntax error: {0}")]
    Syntax(String),
    /// A well-formed TOML document with invalid content.
    #[error("{location}: {problem}")]
    Invalid {
        /// Where, e.g. `G21.num[3]`, `G12`, `inputs`.
        location: String,
        /// What is wrong there.
        problem: Problem,
    },
}

impl ModelError {
    fn invalid(location: impl Into<String>, problem: Problem) -> Self {
        ModelError::Invalid {
            location: location.into(),
            problem,
        }
    }
}

/// Name of element (i, j), 0-based indices, of a model with `n_outputs` × `n_inputs`.
///
/// `G<i><j>` (1-based) as in the paper; `G<i>_<j>` once an index can have two
/// digits, because `G111` would be ambiguous.
pub fn element_name(i: usize, j: usize, n_outputs: usize, n_inputs: usize) -> String {
    if n_outputs <= 9 && n_inputs <= 9 {
        format!("G{}{}", i + 1, j + 1)
    } else {
        format!("G{}_{}", i + 1, j + 1)
    }
}

/// A key as a location: the empty key `""` written as such, so that the message still
/// names a place.
fn key_name(key: &str) -> String {
    if key.is_empty() {
        "\"\"".to_owned()
    } else {
        key.to_owned()
    }
}

/// Describes a TOML value for error messages: `string "abc"`, `boolean true`, ...
fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("string {s:?}"),
        Value::Integer(i) => format!("integer {i}"),
        Value::Float(x) => format!("float {x}"),
        Value::Boolean(b) => format!("boolean {b}"),
        Value::Datetime(d) => format!("datetime {d}"),
        Value::Array(_) => "an array".to_string(),
        Value::Table(_) => "a table".to_string(),
    }
}

/// Joins a location prefix and a sub-location (`""` + `num[3]` = `num[3]`).
fn join(prefix: &str, sub: fmt::Arguments<'_>) -> String {
    if prefix.is_empty() {
        sub.to_string()
    } else {
        format!("{prefix}.{sub}")
    }
}

impl TransferFunction {
    /// Builds a transfer function and checks it as the model file reader does.
    ///
    /// Errors carry a location relative to the element (`num[3]`, `den`, or
    /// `transfer function` for whole-element problems).
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self, ModelError> {
        let tf = TransferFunction { num, den };
        tf.check("")?;
        Ok(tf)
    }

    /// Degree n of the denominator (the number of states of its realization).
    pub fn degree(&self) -> usize {
        self.den.len().saturating_sub(1)
    }

    /// Degree of the numerator after stripping leading zeros; `None` if b ≡ 0.
    pub fn num_degree(&self) -> Option<usize> {
        let first = self.num.iter().position(|&b| b != 0.0)?;
        Some(self.num.len() - 1 - first)
    }

    /// Numerator left-padded (or stripped of leading zeros) to n+1 coefficients
    /// (docs/interface.md §2 step 1); `b[0] = 0` for a strictly proper element.
    ///
    /// Only meaningful for a checked element (numerator degree < n).
    pub fn padded_num(&self) -> Vec<f64> {
        let n1 = self.den.len();
        let mut b = vec![0.0; n1];
        let first = self.num.iter().position(|&x| x != 0.0);
        if let Some(first) = first {
            let used = &self.num[first..];
            let start = n1.saturating_sub(used.len());
            for (dst, &src) in b[start..].iter_mut().zip(used.iter()) {
                *dst = src;
            }
        }
        b
    }

    /// Checks the element; `element` is the location prefix for messages
    /// (`"G21"`, or `""` when there is none).
    pub(crate) fn check(&self, element: &str) -> Result<(), ModelError> {
        let whole = if element.is_empty() {
            "transfer function"
        } else {
            element
        };
        for (field, coeffs) in [("num", &self.num), ("den", &self.den)] {
            if coeffs.is_empty() {
                return Err(ModelError::invalid(
                    join(element, format_args!("{field}")),
                    Problem::EmptyArray,
                ));
            }
            if let Some((k, &v)) = coeffs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ModelError::invalid(
                    join(element, format_args!("{field}[{k}]")),
                    Problem::NonFinite(v),
                ));
            }
        }
        if self.den[0] == 0.0 {
            return Err(ModelError::invalid(whole, Problem::ZeroLeadingDenominator));
        }
        let n = self.degree();
        match self.num_degree() {
            Some(m) if m > n => Err(ModelError::invalid(
                whole,
                Problem::Improper {
                    num_degree: m,
                    den_degree: n,
                },
            )),
            Some(m) if m == n => Err(ModelError::invalid(
                whole,
                Problem::DirectFeedthrough { degree: n },
            )),
            _ if n == 0 => Err(ModelError::invalid(whole, Problem::ConstantDenominator)),
            _ => Ok(()),
        }
    }
}

/// Reads a required array of coefficients `element.field`.
fn coefficients(table: &Table, element: &str, field: &str) -> Result<Vec<f64>, ModelError> {
    let value = table
        .get(field)
        .ok_or_else(|| ModelError::invalid(format!("{element}.{field}"), Problem::Missing))?;
    let Value::Array(items) = value else {
        return Err(ModelError::invalid(
            format!("{element}.{field}"),
            Problem::WrongType {
                expected: "an array of numbers",
                found: describe(value),
            },
        ));
    };
    items
        .iter()
        .enumerate()
        .map(|(k, item)| match item {
            Value::Float(x) => Ok(*x),
            // Integers like `0` or `1347` are ordinary coefficients; beyond 2^53 they round.
            Value::Integer(i) => Ok(*i as f64),
            other => Err(ModelError::invalid(
                format!("{element}.{field}[{k}]"),
                Problem::WrongType {
                    expected: "a number",
                    found: describe(other),
                },
            )),
        })
        .collect()
}

/// Reads a required non-empty array of distinct, non-empty names.
fn names(doc: &Table, key: &str) -> Result<Vec<String>, ModelError> {
    let value = doc
        .get(key)
        .ok_or_else(|| ModelError::invalid(key, Problem::Missing))?;
    let Value::Array(items) = value else {
        return Err(ModelError::invalid(
            key,
            Problem::WrongType {
                expected: "an array of strings",
                found: describe(value),
            },
        ));
    };
    if items.is_empty() {
        return Err(ModelError::invalid(key, Problem::EmptyArray));
    }
    let mut out: Vec<String> = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        let Value::String(s) = item else {
            return Err(ModelError::invalid(
                format!("{key}[{k}]"),
                Problem::WrongType {
                    expected: "a string",
                    found: describe(item),
                },
            ));
        };
        out.push(s.clone());
    }
    check_names(key, &out)?;
    Ok(out)
}

fn check_names(key: &str, names: &[String]) -> Result<(), ModelError> {
    if names.is_empty() {
        return Err(ModelError::invalid(key, Problem::EmptyArray));
    }
    for (k, s) in names.iter().enumerate() {
        if s.is_empty() {
            return Err(ModelError::invalid(
                format!("{key}[{k}]"),
                Problem::EmptyName,
            ));
        }
        if names[..k].contains(s) {
            return Err(ModelError::invalid(
                format!("{key}[{k}]"),
                Problem::DuplicateName(s.clone()),
            ));
        }
    }
    Ok(())
}

/// A TOML syntax error as "line L, column C: what", without the offending line: toml's own
/// text quotes the source, and a file that is not a model (say, a password file a user
/// pointed at by mistake) must not be echoed through the FMU's logger.
fn syntax_message(text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {col}: {}", e.message().trim_end())
        }
        None => e.message().trim_end().to_string(),
    }
}

impl TfModel {
    /// Parses and checks a model in the format of `models/arm.toml`.
    pub fn from_toml_str(text: &str) -> Result<TfModel, ModelError> {
        let doc: Table = text
            .parse()
            .map_err(|e: toml::de::Error| ModelError::Syntax(syntax_message(text, &e)))?;

        let name = match doc.get("name") {
            None => String::new(),
            Some(Value::String(s)) => s.clone(),
            Some(other) => {
                return Err(ModelError::invalid(
                    "name",
                    Problem::WrongType {
                        expected: "a string",
                        found: describe(other),
                    },
                ));
            }
        };
        let inputs = names(&doc, "inputs")?;
        let outputs = names(&doc, "outputs")?;
        let (p, m) = (outputs.len(), inputs.len());

        if let Some(value) = doc.get("ss") {
            if let Some(key) = doc
                .keys()
                .find(|k| !matches!(k.as_str(), "name" | "inputs" | "outputs" | "ss"))
            {
                return Err(ModelError::invalid(
                    key_name(key),
                    Problem::UnknownKey(
                        "a model with [ss] has only name, inputs, outputs and ss".into(),
                    ),
                ));
            }
            return Ok(TfModel {
                name,
                inputs,
                outputs,
                elements: ss::elements(value, p, m)?,
            });
        }

        let expected: Vec<String> = (0..p)
            .flat_map(|i| (0..m).map(move |j| element_name(i, j, p, m)))
            .collect();
        // Unknown keys first: a typo such as `G13` in a 2×2 model explains a
        // "missing" element better than the "missing" message would.
        for key in doc.keys() {
            let known = matches!(key.as_str(), "name" | "inputs" | "outputs")
                || expected.iter().any(|e| e == key);
            if !known {
                let hint = if key.starts_with('G') {
                    format!(
                        "not an element of a model with {p} output(s) and {m} input(s): \
                         expected {}",
                        expected.join(", ")
                    )
                } else {
                    format!(
                        "expected name, inputs, outputs, ss or {}",
                        expected.join(", ")
                    )
                };
                return Err(ModelError::invalid(
                    key_name(key),
                    Problem::UnknownKey(hint),
                ));
            }
        }

        let mut elements = Vec::with_capacity(p);
        for i in 0..p {
            let mut row = Vec::with_capacity(m);
            for j in 0..m {
                let el = element_name(i, j, p, m);
                let value = doc
                    .get(&el)
                    .ok_or_else(|| ModelError::invalid(el.clone(), Problem::Missing))?;
                let Value::Table(table) = value else {
                    return Err(ModelError::invalid(
                        el,
                        Problem::WrongType {
                            expected: "a table with num and den",
                            found: describe(value),
                        },
                    ));
                };
                if let Some(key) = table.keys().find(|k| *k != "num" && *k != "den") {
                    return Err(ModelError::invalid(
                        format!("{el}.{}", key_name(key)),
                        Problem::UnknownKey("expected num, den".into()),
                    ));
                }
                let tf = TransferFunction {
                    num: coefficients(table, &el, "num")?,
                    den: coefficients(table, &el, "den")?,
                };
                tf.check(&el)?;
                row.push(tf);
            }
            elements.push(row);
        }
        Ok(TfModel {
            name,
            inputs,
            outputs,
            elements,
        })
    }

    /// Reads and checks a model file.
    pub fn from_file(path: &Path) -> Result<TfModel, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// The two-joint robot arm of paper eq. (23), from the embedded `models/arm.toml`.
    pub fn arm() -> TfModel {
        Self::from_toml_str(ARM_TOML).expect("the embedded models/arm.toml is valid")
    }

    /// Number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of outputs p.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Checks a model built in code (fields are public) as the file reader does.
    pub fn validate(&self) -> Result<(), ModelError> {
        check_names("inputs", &self.inputs)?;
        check_names("outputs", &self.outputs)?;
        let (p, m) = (self.n_outputs(), self.n_inputs());
        if self.elements.len() != p {
            return Err(ModelError::invalid(
                "elements",
                Problem::WrongCount {
                    found: self.elements.len(),
                    expected: p,
                },
            ));
        }
        for (i, row) in self.elements.iter().enumerate() {
            if row.len() != m {
                return Err(ModelError::invalid(
                    format!("elements[{i}]"),
                    Problem::WrongCount {
                        found: row.len(),
                        expected: m,
                    },
                ));
            }
            for (j, tf) in row.iter().enumerate() {
                tf.check(&element_name(i, j, p, m))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid 2×2 model text with `G11` replaced by `g11` (a TOML table body).
    fn with_g11(g11: &str) -> String {
        format!(
            "inputs = [\"u1\", \"u2\"]\noutputs = [\"y1\", \"y2\"]\n\
             [G11]\n{g11}\n\
             [G12]\nnum = [1]\nden = [1, 2]\n\
             [G21]\nnum = [1]\nden = [1, 3]\n\
             [G22]\nnum = [1, 0]\nden = [1, 2, 4]\n"
        )
    }

    fn err(text: &str) -> String {
        TfModel::from_toml_str(text).unwrap_err().to_string()
    }

    #[test]
    fn arm_model_matches_spec_table() {
        let m = TfModel::arm();
        assert_eq!(m.inputs, ["u1", "u2"]);
        assert_eq!(m.outputs, ["y1", "y2"]);
        let degrees: Vec<usize> = m.elements.iter().flatten().map(|tf| tf.degree()).collect();
        assert_eq!(degrees, [12, 10, 10, 12]);
        // Integers in the file (`1347`, `0`) are read as numbers.
        assert_eq!(m.elements[0][1].num[3], -1347.0);
        assert_eq!(m.elements[0][1].num[7], 0.0);
        assert_eq!(m.elements[1][1].den[0], 5.25e-5);
        assert_eq!(m.elements[0][0].num.last(), Some(&7.6e8));
    }

    #[test]
    fn integers_and_leading_numerator_zeros_are_accepted() {
        let m = TfModel::from_toml_str(&with_g11("num = [0, 0, 3]\nden = [2, 1]")).unwrap();
        let tf = &m.elements[0][0];
        assert_eq!(tf.num, [0.0, 0.0, 3.0]);
        assert_eq!(tf.num_degree(), Some(0));
        assert_eq!(tf.padded_num(), [0.0, 3.0]);
    }

    #[test]
    fn padding_of_short_and_zero_numerators() {
        let tf = TransferFunction::new(vec![1.0, 2.0], vec![1.0, 0.0, 0.0, 5.0]).unwrap();
        assert_eq!(tf.padded_num(), [0.0, 0.0, 1.0, 2.0]);
        let zero = TransferFunction::new(vec![0.0], vec![1.0, 1.0]).unwrap();
        assert_eq!(zero.num_degree(), None);
        assert_eq!(zero.padded_num(), [0.0, 0.0]);
    }

    #[test]
    fn missing_element_is_named() {
        let text = "inputs = [\"u\"]\noutputs = [\"y1\", \"y2\"]\n[G11]\nnum=[1]\nden=[1,1]\n";
        assert_eq!(err(text), "G21: missing");
    }

    #[test]
    fn non_numeric_coefficient_is_located() {
        let e = err(&with_g11(
            "num = [1, 2, 3, \"abc\"]\nden = [1, 2, 3, 4, 5, 6]",
        ));
        assert_eq!(e, "G11.num[3]: not a number (found string \"abc\")");
        let e = err(&with_g11("num = [1]\nden = [1, true]"));
        assert_eq!(e, "G11.den[1]: not a number (found boolean true)");
        let e = err(&with_g11("num = 1\nden = [1, 1]"));
        assert_eq!(e, "G11.num: not an array of numbers (found integer 1)");
    }

    #[test]
    fn improper_and_feedthrough_are_rejected() {
        let e = err(&with_g11("num = [1, 2, 3]\nden = [1, 2]"));
        assert_eq!(
            e,
            "G11: improper transfer function (numerator degree 2 > denominator degree 1)"
        );
        let e = err(&with_g11("num = [0, 1, 2]\nden = [1, 2]"));
        assert!(
            e.starts_with("G11: not strictly proper (numerator degree 1 = denominator degree 1)")
                && e.contains("direct feedthrough not supported"),
            "{e}"
        );
        let e = err(&with_g11("num = [0]\nden = [3]"));
        assert!(e.starts_with("G11: denominator has degree 0"), "{e}");
    }

    #[test]
    fn zero_leading_denominator_empty_and_non_finite() {
        assert_eq!(
            err(&with_g11("num = [1]\nden = [0, 1, 2]")),
            "G11: leading denominator coefficient is zero"
        );
        assert_eq!(
            err(&with_g11("num = []\nden = [1, 2]")),
            "G11.num: empty array"
        );
        assert_eq!(
            err(&with_g11("num = [1]\nden = []")),
            "G11.den: empty array"
        );
        assert_eq!(
            err(&with_g11("num = [1]\nden = [1, nan]")),
            "G11.den[1]: not finite (NaN)"
        );
        assert_eq!(
            err(&with_g11("num = [-inf]\nden = [1, 1]")),
            "G11.num[0]: not finite (-inf)"
        );
        assert_eq!(err(&with_g11("den = [1, 1]")), "G11.num: missing");
    }

    #[test]
    fn unknown_keys_and_elements_are_rejected() {
        let e = err(&format!(
            "{}[G13]\nnum=[1]\nden=[1,1]\n",
            with_g11("num=[1]\nden=[1,1]")
        ));
        assert!(
            e.starts_with(
                "G13: unknown key (not an element of a model with 2 output(s) and 2 input(s)"
            ),
            "{e}"
        );
        let e = err(&format!("colour = 1\n{}", with_g11("num=[1]\nden=[1,1]")));
        assert!(e.starts_with("colour: unknown key"), "{e}");
        let e = err(&with_g11("num=[1]\nden=[1,1]\nnun=[2]"));
        assert_eq!(e, "G11.nun: unknown key (expected num, den)");
        let e = err(&format!("\"\" = 1\n{}", with_g11("num=[1]\nden=[1,1]")));
        assert!(e.starts_with("\"\": unknown key"), "{e}");
        let e = err(&with_g11("num=[1]\nden=[1,1]\n\"\"=[2]"));
        assert_eq!(e, "G11.\"\": unknown key (expected num, den)");
    }

    #[test]
    fn syntax_errors_carry_the_line() {
        let e = err("inputs = [\"u1\"]\noutputs = [\"y1\"]\n[G11]\nnum = [1,\n");
        assert!(e.starts_with("TOML syntax error:"), "{e}");
        assert!(e.contains("line 4") || e.contains("line 5"), "{e}");
    }

    #[test]
    fn names_are_checked() {
        let text = with_g11("num=[1]\nden=[1,1]").replace("[\"u1\", \"u2\"]", "[\"u\", \"u\"]");
        assert_eq!(err(&text), "inputs[1]: duplicate name \"u\"");
        let text = with_g11("num=[1]\nden=[1,1]").replace("outputs = [\"y1\", \"y2\"]", "");
        assert_eq!(err(&text), "outputs: missing");
    }

    #[test]
    fn from_file_reads_and_reports_the_path() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/arm.toml");
        assert_eq!(TfModel::from_file(&path).unwrap(), TfModel::arm());
        let e = TfModel::from_file(Path::new("/nonexistent/model.toml")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("cannot read model file /nonexistent/model.toml")
        );
    }

    #[test]
    fn validate_checks_models_built_in_code() {
        let mut m = TfModel::arm();
        m.elements[1][0].den[0] = 0.0;
        assert_eq!(
            m.validate().unwrap_err().to_string(),
            "G21: leading denominator coefficient is zero"
        );
        m.elements[1].pop();
        assert_eq!(
            m.validate().unwrap_err().to_string(),
            "elements[1]: has 1 entries, expected 2"
        );
        let large = element_name(9, 0, 10, 2);
        assert_eq!(large, "G10_1");
    }
}
