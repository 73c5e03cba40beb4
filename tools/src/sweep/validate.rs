//! Checking the parts of a sweep file against the base system: `Component.parameter`
//! keys, values typed after the variable, ranges and distributions; located problems,
//! rendered like cosim's.

use cosim::model::{ModelInfo, VarType};
use cosim::system::{Loc, Problem, System, Value};
use toml::Spanned;

use super::spec::{Distribution, Param};

/// x > 0 (false for NaN).
pub(super) fn positive(x: f64) -> bool {
    x > 0.0
}

/// The names of the variables of `info` that can be given a value before initialization,
/// parameters first (for messages).
fn settable(info: &ModelInfo) -> String {
    let (mut params, mut inputs) = (Vec::new(), Vec::new());
    for v in info.variables.iter().filter(|v| v.settable()) {
        if v.causality == cosim::model::Causality::Parameter {
            params.push(v.name.as_str());
        } else {
            inputs.push(v.name.as_str());
        }
    }
    params.extend(inputs);
    params.join(", ")
}

pub(super) fn loc<T>(s: &Spanned<T>) -> Loc {
    Loc::File(s.span())
}

/// Collects problems.
pub(super) struct V {
    pub(super) problems: Vec<Problem>,
}

impl V {
    pub(super) fn err(&mut self, loc: Loc, message: impl Into<String>) {
        self.problems.push(Problem {
            loc,
            message: message.into(),
        });
    }

    /// `Component.parameter` of `sys`, settable before initialization.
    pub(super) fn param(&mut self, sys: &System, key: &Spanned<String>) -> Option<Param> {
        let text = key.get_ref();
        let Some((cname, var)) = text.split_once('.') else {
            self.err(
                loc(key),
                format!("\"{text}\" is not of the form Component.parameter"),
            );
            return None;
        };
        let Some(comp) = sys.components.iter().position(|c| c.name == cname) else {
            let names: Vec<&str> = sys.components.iter().map(|c| c.name.as_str()).collect();
            self.err(
                loc(key),
                format!(
                    "no component named \"{cname}\" (components: {})",
                    names.join(", ")
                ),
            );
            return None;
        };
        let c = &sys.components[comp];
        let Some(pos) = c.info.position(var) else {
            self.err(
                loc(key),
                format!(
                    "{cname} has no variable \"{var}\" (settable: {})",
                    settable(&c.info)
                ),
            );
            return None;
        };
        let v = &c.info.variables[pos];
        if !v.settable() {
            self.err(
                loc(key),
                format!(
                    "{text} is a {} variable that cannot be given a value (settable: {})",
                    v.causality,
                    settable(&c.info)
                ),
            );
            return None;
        }
        Some(Param {
            name: text.clone(),
            comp,
            var: pos,
            ty: v.ty,
        })
    }

    /// A TOML value as a value of `p`.
    pub(super) fn value(&mut self, p: &Param, v: &toml::Value, at: &Loc) -> Option<Value> {
        let out = match (p.ty, v) {
            (VarType::Real, toml::Value::Float(x)) if x.is_finite() => Some(Value::Real(*x)),
            (VarType::Real, toml::Value::Integer(x)) => Some(Value::Real(*x as f64)),
            (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x)) => {
                i32::try_from(*x).ok().map(Value::Integer)
            }
            (VarType::Boolean, toml::Value::Boolean(b)) => Some(Value::Boolean(*b)),
            (VarType::String, toml::Value::String(s)) => Some(Value::String(s.clone())),
            _ => None,
        };
        if out.is_none() {
            self.err(
                at.clone(),
                format!("{} is {:?}: {v} is not such a value", p.name, p.ty),
            );
        }
        out
    }

    fn number(&mut self, t: &toml::Table, key: &str, at: &Loc) -> Option<f64> {
        match t.get(key)? {
            toml::Value::Float(x) if x.is_finite() => Some(*x),
            toml::Value::Integer(x) => Some(*x as f64),
            other => {
                self.err(at.clone(), format!("`{key}` must be a number, got {other}"));
                None
            }
        }
    }

    /// The values of one axis: a list, or a range table.
    pub(super) fn axis(&mut self, p: &Param, v: &Spanned<toml::Value>) -> Option<Vec<Value>> {
        let at = loc(v);
        match v.get_ref() {
            toml::Value::Array(items) => {
                if items.is_empty() {
                    self.err(at, format!("{}: an axis needs at least one value", p.name));
                    return None;
                }
                let vals: Vec<Option<Value>> =
                    items.iter().map(|x| self.value(p, x, &at)).collect();
                vals.into_iter().collect()
            }
            toml::Value::Table(t) => {
                for k in t.keys() {
                    if !["from", "to", "step", "num", "log"].contains(&k.as_str()) {
                        self.err(
                            at.clone(),
                            format!("unknown key `{k}` in a range (from, to, step, num, log)"),
                        );
                        return None;
                    }
                }
                let (Some(a), Some(b)) = (self.number(t, "from", &at), self.number(t, "to", &at))
                else {
                    self.err(at, "a range needs `from` and `to`");
                    return None;
                };
                let log = matches!(t.get("log"), Some(toml::Value::Boolean(true)));
                let xs: Vec<f64> = if let Some(n) = t.get("num") {
                    let Some(n) = n.as_integer().filter(|n| (1..=1_000_000).contains(n)) else {
                        self.err(at, "`num` must be an integer from 1 to 1000000");
                        return None;
                    };
                    if log && (a <= 0.0 || b <= 0.0) {
                        self.err(at, "`log = true` needs from > 0 and to > 0");
                        return None;
                    }
                    let n = n as usize;
                    (0..n)
                        .map(|k| {
                            let f = if n == 1 {
                                0.0
                            } else {
                                k as f64 / (n - 1) as f64
                            };
                            if k + 1 == n && n > 1 {
                                b
                            } else if log {
                                (a.ln() + (b.ln() - a.ln()) * f).exp()
                            } else {
                                a + (b - a) * f
                            }
                        })
                        .collect()
                } else {
                    if log {
                        self.err(at, "`log = true` needs `num`");
                        return None;
                    }
                    let s = self.number(t, "step", &at).unwrap_or(1.0);
                    if !positive(s) || b < a {
                        self.err(at, "a range needs step > 0 and from <= to");
                        return None;
                    }
                    let n = ((b - a) / s * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
                    if n > 1_000_000 {
                        self.err(at, format!("the range has {n} values (at most 1000000)"));
                        return None;
                    }
                    (0..n).map(|k| a + k as f64 * s).collect()
                };
                let mut out = Vec::with_capacity(xs.len());
                for x in xs {
                    let tv = match p.ty {
                        VarType::Integer | VarType::Enumeration => {
                            if x.fract() != 0.0 {
                                self.err(
                                    at,
                                    format!("{} is an Integer: the range gives {x}", p.name),
                                );
                                return None;
                            }
                            toml::Value::Integer(x as i64)
                        }
                        _ => toml::Value::Float(x),
                    };
                    out.push(self.value(p, &tv, &at)?);
                }
                Some(out)
            }
            other => {
                self.err(
                    at,
                    format!(
                        "{}: an axis is a list of values or a range {{ from, to, step | num }}, got {other}",
                        p.name
                    ),
                );
                None
            }
        }
    }

    pub(super) fn distribution(
        &mut self,
        p: &Param,
        v: &Spanned<toml::Value>,
    ) -> Option<Distribution> {
        let at = loc(v);
        let bad = "a distribution is { uniform = [a, b] }, { normal = [mean, std] } or { log_uniform = [a, b] }";
        let Some(t) = v.get_ref().as_table().filter(|t| t.len() == 1) else {
            self.err(at, format!("{}: {bad}", p.name));
            return None;
        };
        let (kind, args) = t.iter().next().expect("one entry");
        let nums: Option<Vec<f64>> = args.as_array().and_then(|a| {
            a.iter()
                .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                .collect()
        });
        let Some([a, b]) = nums
            .as_deref()
            .map(<[f64]>::to_vec)
            .as_deref()
            .and_then(|n| {
                <[f64; 2]>::try_from(n)
                    .ok()
                    .filter(|[a, b]| a.is_finite() && b.is_finite())
            })
        else {
            self.err(at, format!("{}: `{kind}` needs two finite numbers", p.name));
            return None;
        };
        if matches!(p.ty, VarType::Boolean | VarType::String) {
            self.err(at, format!("{} is {:?}: it cannot be drawn", p.name, p.ty));
            return None;
        }
        let d = match kind.as_str() {
            "uniform" if a <= b => Distribution::Uniform(a, b),
            "normal" if b >= 0.0 => Distribution::Normal(a, b),
            "log_uniform" if 0.0 < a && a <= b => Distribution::LogUniform(a, b),
            "uniform" | "log_uniform" => {
                self.err(
                    at,
                    format!("{}: `{kind}` needs 0 < a <= b (log) or a <= b", p.name),
                );
                return None;
            }
            "normal" => {
                self.err(at, format!("{}: `normal` needs std >= 0", p.name));
                return None;
            }
            _ => {
                self.err(
                    at,
                    format!("{}: unknown distribution `{kind}`; {bad}", p.name),
                );
                return None;
            }
        };
        Some(d)
    }
}
