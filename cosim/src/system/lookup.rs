//! Looking up the names a system file uses: components, signals, variables, and the
//! values given to parameters.

use std::collections::HashMap;
use std::path::Path;

use toml::Spanned;

use super::validate::{Validator, span};
use super::{Component, Loc, Node, System, Value};
use crate::model::{Causality, ModelInfo, VarType};

impl Validator {
    pub(super) fn check_name(&mut self, name: &str, loc: Loc, names: &mut HashMap<String, Loc>) {
        if name.is_empty() || name.contains('.') || name.contains("->") {
            self.err(
                loc.clone(),
                format!("name \"{name}\" must be non-empty and contain no '.'"),
            );
        }
        if names.insert(name.to_owned(), loc.clone()).is_some() {
            self.err(
                loc,
                format!("there are two components or signals named \"{name}\""),
            );
        }
    }

    pub(super) fn param(
        &mut self,
        c: &Component,
        name: &str,
        val: &toml::Value,
        key_loc: Loc,
        val_loc: Loc,
    ) -> Option<Value> {
        let Some(var) = c.info.var(name) else {
            self.err(
                key_loc,
                format!(
                    "{} has no variable \"{name}\" (parameters: {})",
                    c.name,
                    c.info.names_with(Causality::Parameter)
                ),
            );
            return None;
        };
        if !var.settable() {
            self.err(
                key_loc,
                format!(
                    "{}.{name} is {} {}: only parameters and inputs can be given values",
                    c.name,
                    article(&var.causality.to_string()),
                    var.causality
                ),
            );
            return None;
        }
        let got = match val {
            toml::Value::Float(_) => "a float",
            toml::Value::Integer(_) => "an integer",
            toml::Value::Boolean(_) => "a boolean",
            toml::Value::String(_) => "a string",
            _ => "a table or array",
        };
        let v = match (var.ty, val) {
            (VarType::Real, toml::Value::Float(x)) if x.is_finite() => Some(Value::Real(*x)),
            (VarType::Real, toml::Value::Integer(x)) => Some(Value::Real(*x as f64)),
            (VarType::Integer | VarType::Enumeration, toml::Value::Integer(x)) => {
                match i32::try_from(*x) {
                    Ok(x) => Some(Value::Integer(x)),
                    Err(_) => {
                        self.err(
                            val_loc,
                            format!("{}.{name} = {x} does not fit an Integer (32 bit)", c.name),
                        );
                        return None;
                    }
                }
            }
            (VarType::Boolean, toml::Value::Boolean(b)) => Some(Value::Boolean(*b)),
            (VarType::String, toml::Value::String(s)) => Some(Value::String(s.clone())),
            _ => None,
        };
        if v.is_none() {
            let what = if matches!(val, toml::Value::Float(x) if !x.is_finite()) {
                "a non-finite float".to_owned()
            } else {
                got.to_owned()
            };
            self.err(
                val_loc,
                format!(
                    "{}.{name} is {} {}, got {what}",
                    c.name,
                    article(&var.ty.to_string()),
                    var.ty
                ),
            );
        }
        v
    }

    /// `Comp.var` split, the component looked up; None (with a problem) if unknown.
    pub(super) fn lookup<'s>(
        &mut self,
        sys: &System,
        text: &'s str,
        loc: &Loc,
    ) -> Option<(Result<usize, usize>, &'s str)> {
        let Some((cname, var)) = text.split_once('.') else {
            self.err(
                loc.clone(),
                format!("\"{text}\" is not of the form Component.variable"),
            );
            return None;
        };
        if let Some(i) = sys.components.iter().position(|c| c.name == cname) {
            return Some((Ok(i), var));
        }
        if let Some(i) = sys.signals.iter().position(|s| s.name == cname) {
            return Some((Err(i), var));
        }
        self.err(
            loc.clone(),
            format!(
                "\"{text}\": there is no component or signal named \"{cname}\" ({})",
                comp_names(sys)
            ),
        );
        None
    }

    pub(super) fn signal_col(
        &mut self,
        sys: &System,
        si: usize,
        col: &str,
        loc: &Loc,
    ) -> Option<Node> {
        let s = &sys.signals[si];
        if s.table.columns.is_empty() {
            return None; // the file already failed
        }
        match s.table.column(col) {
            Some(c) => Some(Node::Signal { sig: si, col: c }),
            None => {
                self.err(
                    loc.clone(),
                    format!(
                        "signal \"{}\" has no column \"{col}\" (columns of {}: {})",
                        s.name,
                        s.file.display(),
                        s.table.columns.join(", ")
                    ),
                );
                None
            }
        }
    }

    /// The start of a connection: a signal column, or an output of a component.
    pub(super) fn source(
        &mut self,
        sys: &System,
        ok: &[bool],
        text: &str,
        loc: Loc,
    ) -> Option<Node> {
        let n = self.any_node(sys, ok, text, loc.clone())?;
        if let Node::Fmu { comp, var } = n {
            let c = &sys.components[comp];
            let v = &c.info.variables[var];
            if v.causality != Causality::Output {
                self.err(
                    loc,
                    format!(
                        "{text} is {} {}: a connection must start at an output (outputs of {}: {})",
                        article(&v.causality.to_string()),
                        v.causality,
                        c.name,
                        c.info.names_with(Causality::Output)
                    ),
                );
                return None;
            }
        }
        Some(n)
    }

    pub(super) fn destination(
        &mut self,
        sys: &System,
        ok: &[bool],
        text: &str,
        loc: Loc,
    ) -> Option<(usize, usize)> {
        match self.lookup(sys, text, &loc)? {
            (Err(si), _) => {
                self.err(
                    loc,
                    format!("{text}: signal \"{}\" has no inputs; a connection must end at an input of a component", sys.signals[si].name),
                );
                None
            }
            (Ok(ci), var) => {
                let (c, vi) = self.component_var(sys, ok, ci, var, &loc, SETTABLE)?;
                let v = &c.info.variables[vi];
                if !v.settable_while_running() {
                    self.err(
                        loc,
                        format!(
                            "{text} is {} {} {}: a connection must end at an input or a tunable parameter (those of {}: {})",
                            article(&v.variability.to_string()),
                            v.variability,
                            v.causality,
                            c.name,
                            c.info.settable_names()
                        ),
                    );
                    return None;
                }
                Some((ci, vi))
            }
        }
    }

    pub(super) fn any_node(
        &mut self,
        sys: &System,
        ok: &[bool],
        text: &str,
        loc: Loc,
    ) -> Option<Node> {
        match self.lookup(sys, text, &loc)? {
            (Err(si), col) => self.signal_col(sys, si, col, &loc),
            (Ok(ci), var) => {
                let (_, vi) = self.component_var(sys, ok, ci, var, &loc, OUTPUTS)?;
                Some(Node::Fmu { comp: ci, var: vi })
            }
        }
    }

    /// Component `ci` and the position of its variable `var`; `None` if the component
    /// already failed (`!ok[ci]`) or has no such variable (a problem naming the variables
    /// `wanted` describes, the kind a connection end there needs).
    fn component_var<'s>(
        &mut self,
        sys: &'s System,
        ok: &[bool],
        ci: usize,
        var: &str,
        loc: &Loc,
        wanted: Wanted,
    ) -> Option<(&'s Component, usize)> {
        if !ok[ci] {
            return None;
        }
        let c = &sys.components[ci];
        let Some(vi) = c.info.position(var) else {
            let (what, names) = wanted;
            self.err(
                loc.clone(),
                format!(
                    "{} has no variable \"{var}\" ({what}: {})",
                    c.name,
                    names(&c.info)
                ),
            );
            return None;
        };
        Some((c, vi))
    }

    pub(super) fn real_node(
        &mut self,
        sys: &System,
        ok: &[bool],
        s: &Spanned<String>,
    ) -> Option<Node> {
        let n = self.any_node(sys, ok, s.get_ref(), span(s))?;
        if sys.node_type(n) != VarType::Real {
            self.err(span(s), format!("{} is not a Real", s.get_ref()));
            return None;
        }
        Some(n)
    }
}

/// The variables a place in a system file wants, for the message when a name is unknown:
/// how the message calls them and their names.
type Wanted = (&'static str, fn(&ModelInfo) -> String);
/// A connection starts at an output.
const OUTPUTS: Wanted = ("outputs", |info| info.names_with(Causality::Output));
/// A connection ends at an input or a tunable parameter.
const SETTABLE: Wanted = ("inputs and tunable parameters", ModelInfo::settable_names);

pub(super) fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u' | 'A' | 'E' | 'I' | 'O' | 'U') => "an",
        _ => "a",
    }
}

pub(super) fn comp_names(sys: &System) -> String {
    let names: Vec<&str> = sys
        .components
        .iter()
        .map(|c| c.name.as_str())
        .chain(sys.signals.iter().map(|s| s.name.as_str()))
        .collect();
    if names.is_empty() {
        "the system has none".into()
    } else {
        format!("known: {}", names.join(", "))
    }
}

pub(super) fn stem(name: &str) -> String {
    Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "system".into())
}

pub(super) fn empty_info() -> ModelInfo {
    ModelInfo::from_xml(EMPTY_XML).expect("the placeholder description parses")
}

const EMPTY_XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="missing" guid="{}">
  <CoSimulation modelIdentifier="missing"/>
  <ModelVariables/>
  <ModelStructure/>
</fmiModelDescription>"#;
