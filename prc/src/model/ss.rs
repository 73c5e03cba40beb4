//! The `[ss]` form of a model file: a continuous state space ẋ = A x + B u, y = C x
//! (an optional D must be zero: no direct feedthrough), read into the same p×m matrix
//! of transfer functions as the element form, so that the realization, the plant and
//! the controller treat both alike.
//!
//! ```toml
//! inputs = ["u"]
//! outputs = ["y"]
//! [ss]
//! a = [[0, 1], [-4, -0.8]]
//! b = [[0], [4]]
//! c = [[1, 0]]
//! ```
//!
//! Element G_ij = c_i (sI − A)⁻¹ b_j has the denominator det(sI − A) and, by the
//! determinant identity det(sI − A + b_j c_i) = det(sI − A)·(1 + G_ij), the numerator
//! det(sI − (A − b_j c_i)) − det(sI − A). Both characteristic polynomials are expanded
//! from the eigenvalues, so the file's own realization is kept only as this matrix of
//! transfer functions (each element realized with n states, p·m·n in all).

use nalgebra::{Complex, DMatrix};
use toml::{Table, Value};

use super::{ModelError, Problem, TransferFunction, describe, key_name};

/// The location of entry (i, j) of matrix `name` of the `[ss]` table.
fn at(name: &str, i: usize, j: usize) -> String {
    format!("ss.{name}[{i}][{j}]")
}

/// Reads matrix `name` as rows of numbers; `rows`/`cols` = `None` takes the file's.
fn matrix(
    table: &Table,
    name: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> Result<DMatrix<f64>, ModelError> {
    let loc = format!("ss.{name}");
    let value = table
        .get(name)
        .ok_or_else(|| ModelError::invalid(loc.clone(), Problem::Missing))?;
    let wrong = |v: &Value, expected: &'static str, loc: String| {
        ModelError::invalid(
            loc,
            Problem::WrongType {
                expected,
                found: describe(v),
            },
        )
    };
    let Value::Array(items) = value else {
        return Err(wrong(value, "an array of rows", loc));
    };
    if items.is_empty() {
        return Err(ModelError::invalid(loc, Problem::EmptyArray));
    }
    if let Some(r) = rows
        && items.len() != r
    {
        return Err(ModelError::invalid(
            loc,
            Problem::WrongCount {
                found: items.len(),
                expected: r,
            },
        ));
    }
    let mut data: Vec<Vec<f64>> = Vec::with_capacity(items.len());
    for (i, row) in items.iter().enumerate() {
        let Value::Array(row) = row else {
            return Err(wrong(row, "an array of numbers", format!("ss.{name}[{i}]")));
        };
        let want = cols.or(data.first().map(Vec::len));
        if let Some(c) = want
            && row.len() != c
        {
            return Err(ModelError::invalid(
                format!("ss.{name}[{i}]"),
                Problem::WrongCount {
                    found: row.len(),
                    expected: c,
                },
            ));
        }
        if row.is_empty() {
            return Err(ModelError::invalid(
                format!("ss.{name}[{i}]"),
                Problem::EmptyArray,
            ));
        }
        let mut out = Vec::with_capacity(row.len());
        for (j, x) in row.iter().enumerate() {
            let x = match x {
                Value::Float(x) => *x,
                Value::Integer(k) => *k as f64,
                other => return Err(wrong(other, "a number", at(name, i, j))),
            };
            if !x.is_finite() {
                return Err(ModelError::invalid(at(name, i, j), Problem::NonFinite(x)));
            }
            out.push(x);
        }
        data.push(out);
    }
    let (r, c) = (data.len(), data[0].len());
    Ok(DMatrix::from_fn(r, c, |i, j| data[i][j]))
}

/// det(sI − A) in descending powers of s (monic, n + 1 coefficients).
fn char_poly(a: &DMatrix<f64>) -> Vec<f64> {
    let mut poly = vec![Complex::new(1.0, 0.0)];
    for lambda in a.complex_eigenvalues().iter() {
        // poly · (s − λ)
        let mut next = vec![Complex::new(0.0, 0.0); poly.len() + 1];
        for (k, &c) in poly.iter().enumerate() {
            next[k] += c;
            next[k + 1] -= c * lambda;
        }
        poly = next;
    }
    // The eigenvalues come in conjugate pairs: the imaginary parts are rounding.
    poly.iter().map(|c| c.re).collect()
}

/// The p×m transfer functions of the `[ss]` table `value` of a model with `p` outputs
/// and `m` inputs. Errors name the entry (`ss.b[2][0]`, `ss.d[0][1]`, `ss.c`).
pub(super) fn elements(
    value: &Value,
    p: usize,
    m: usize,
) -> Result<Vec<Vec<TransferFunction>>, ModelError> {
    let Value::Table(table) = value else {
        return Err(ModelError::invalid(
            "ss",
            Problem::WrongType {
                expected: "a table with a, b, c (and d)",
                found: describe(value),
            },
        ));
    };
    if let Some(key) = table
        .keys()
        .find(|k| !matches!(k.as_str(), "a" | "b" | "c" | "d"))
    {
        return Err(ModelError::invalid(
            format!("ss.{}", key_name(key)),
            Problem::UnknownKey("expected a, b, c, d".into()),
        ));
    }
    let a = matrix(table, "a", None, None)?;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(ModelError::invalid(
            "ss.a[0]",
            Problem::WrongCount {
                found: a.ncols(),
                expected: n,
            },
        ));
    }
    let b = matrix(table, "b", Some(n), Some(m))?;
    let c = matrix(table, "c", Some(p), Some(n))?;
    if table.contains_key("d") {
        let d = matrix(table, "d", Some(p), Some(m))?;
        if let Some(k) = d.iter().position(|&x| x != 0.0) {
            // Column-major position k.
            let (i, j) = (k % p, k / p);
            return Err(ModelError::invalid(
                at("d", i, j),
                Problem::DirectFeedthrough { degree: n },
            ));
        }
    }
    let den = char_poly(&a);
    let mut rows = Vec::with_capacity(p);
    for i in 0..p {
        let mut row = Vec::with_capacity(m);
        for j in 0..m {
            let bc = b.column(j) * c.row(i);
            let with = char_poly(&(&a - bc));
            // Both are monic: the s^n terms cancel exactly, the rest is the numerator.
            let num: Vec<f64> = with[1..]
                .iter()
                .zip(&den[1..])
                .map(|(x, y)| x - y)
                .collect();
            let tf = TransferFunction {
                num,
                den: den.clone(),
            };
            tf.check(&format!("ss (element G{}{})", i + 1, j + 1))?;
            row.push(tf);
        }
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use crate::model::TfModel;

    fn err(text: &str) -> String {
        TfModel::from_toml_str(text).unwrap_err().to_string()
    }

    const HEAD: &str = "inputs = [\"u1\", \"u2\"]\noutputs = [\"y\"]\n[ss]\n";

    #[test]
    fn a_second_order_system_has_its_textbook_transfer_functions() {
        // ẋ1 = x2, ẋ2 = −4 x1 − 0.8 x2 + 4 u1 + u2, y = x1 + 0.5 x2:
        // G1 = (2 s + 4)/(s² + 0.8 s + 4), G2 = (0.5 s + 1)/(s² + 0.8 s + 4).
        let m = TfModel::from_toml_str(&format!(
            "{HEAD}a = [[0, 1], [-4, -0.8]]\nb = [[0, 0], [4, 1]]\nc = [[1, 0.5]]\nd = [[0, 0]]\n"
        ))
        .unwrap();
        let close = |x: &[f64], y: &[f64]| {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| (a - b).abs() < 1e-12)
        };
        let g1 = &m.elements[0][0];
        let g2 = &m.elements[0][1];
        assert!(close(&g1.den, &[1.0, 0.8, 4.0]), "{:?}", g1.den);
        assert!(close(&g1.num, &[2.0, 4.0]), "{:?}", g1.num);
        assert!(close(&g2.num, &[0.5, 1.0]), "{:?}", g2.num);
    }

    #[test]
    fn malformed_entries_are_named() {
        let ok_b = "b = [[0, 0], [4, 1]]\nc = [[1, 0]]\n";
        assert_eq!(
            err(&format!("{HEAD}a = [[0, 1], [-4, \"x\"]]\n{ok_b}")),
            "ss.a[1][1]: not a number (found string \"x\")"
        );
        assert_eq!(
            err(&format!("{HEAD}a = [[0, 1], [-4]]\n{ok_b}")),
            "ss.a[1]: has 1 entries, expected 2"
        );
        assert_eq!(
            err(&format!(
                "{HEAD}a = [[0, 1], [-4, -1]]\nb = [[0], [4]]\nc = [[1, 0]]\n"
            )),
            "ss.b[0]: has 1 entries, expected 2"
        );
        assert_eq!(
            err(&format!(
                "{HEAD}a = [[0, 1], [-4, -1]]\n{ok_b}d = [[0, 2]]\n"
            )),
            "ss.d[0][1]: not strictly proper (numerator degree 2 = denominator degree 2): direct feedthrough not supported"
        );
        assert_eq!(
            err(&format!(
                "{HEAD}a = [[0, 1], [-4, -1]]\nb = [[0, 0], [4, 1]]\n"
            )),
            "ss.c: missing"
        );
        assert!(
            err(&format!(
                "{HEAD}a = [[-1]]\nb = [[1, 1]]\nc = [[1]]\ne = 1\n"
            ))
            .starts_with("ss.e: unknown key")
        );
        assert!(
            err(&format!(
                "{HEAD}a = [[-1]]\nb = [[1, 1]]\nc = [[1]]\n[G11]\nnum=[1]\nden=[1,1]\n"
            ))
            .starts_with("G11: unknown key")
        );
    }
}
