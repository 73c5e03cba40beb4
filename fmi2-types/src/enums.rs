//! The enumerated attributes of an FMI 2.0 `ScalarVariable` (causality, variability,
//! initial, base type) and the standard's rules that tie them together (FMI 2.0 §2.2.7:
//! the table of legal causality × variability combinations and the default and allowed
//! values of `initial`). Both sides use these: the export layer checks its variable tables
//! with them, the host layer's modelDescription reader applies them to a foreign file.

use std::fmt;

/// Base type of a variable: the element inside `<ScalarVariable>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Real>`, accessed with `fmi2GetReal`/`fmi2SetReal`.
    Real,
    /// `<Integer>`.
    Integer,
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
    /// `<Enumeration>`, accessed with `fmi2GetInteger`/`fmi2SetInteger`.
    Enumeration,
}

/// A value of one of the four access types (what `fmi2Set*` of that type takes), for the
/// places that set variables generically: system files, the conformance suites.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// fmi2Real.
    Real(f64),
    /// fmi2Integer (also enumerations).
    Integer(i32),
    /// fmi2Boolean.
    Boolean(bool),
    /// fmi2String.
    String(String),
}

impl VarType {
    /// Every base type.
    pub const ALL: [VarType; 5] = [
        VarType::Real,
        VarType::Integer,
        VarType::Boolean,
        VarType::String,
        VarType::Enumeration,
    ];

    /// Element name in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }

    /// The type whose `fmi2Get*`/`fmi2Set*` functions access it (an enumeration is an
    /// Integer on the API).
    pub const fn access(self) -> VarType {
        match self {
            VarType::Enumeration => VarType::Integer,
            other => other,
        }
    }

    /// The type named by an element name.
    pub fn from_xml_name(name: &str) -> Option<VarType> {
        VarType::ALL.into_iter().find(|t| t.xml_name() == name)
    }
}

/// FMI 2.0 causality (default `local`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set by the user before initialization (or while running, if tunable).
    Parameter,
    /// Computed from parameters during initialization.
    CalculatedParameter,
    /// Set by the master at every communication point.
    Input,
    /// Computed by the FMU.
    Output,
    /// Internal, exposed for inspection.
    Local,
    /// The independent variable (time); at most one, Real, continuous.
    Independent,
}

impl Causality {
    /// Every causality.
    pub const ALL: [Causality; 6] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::Independent,
    ];

    /// Attribute value in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    /// The causality named by an attribute value.
    pub fn from_xml_name(name: &str) -> Option<Causality> {
        Causality::ALL.into_iter().find(|c| c.xml_name() == name)
    }
}

/// FMI 2.0 variability (default `continuous`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May be changed between steps (parameters only).
    Tunable,
    /// Changes only at communication points / samples.
    Discrete,
    /// Changes continuously in time.
    Continuous,
}

impl Variability {
    /// Every variability.
    pub const ALL: [Variability; 5] = [
        Variability::Constant,
        Variability::Fixed,
        Variability::Tunable,
        Variability::Discrete,
        Variability::Continuous,
    ];

    /// Attribute value in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }

    /// The variability named by an attribute value.
    pub fn from_xml_name(name: &str) -> Option<Variability> {
        Variability::ALL.into_iter().find(|v| v.xml_name() == name)
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is used as is.
    Exact,
    /// The start value is a guess.
    Approx,
    /// Computed during initialization (no start value).
    Calculated,
}

impl Initial {
    /// Every value of `initial`.
    pub const ALL: [Initial; 3] = [Initial::Exact, Initial::Approx, Initial::Calculated];

    /// Attribute value in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }

    /// The value named by an attribute value.
    pub fn from_xml_name(name: &str) -> Option<Initial> {
        Initial::ALL.into_iter().find(|i| i.xml_name() == name)
    }

    /// Whether a variable with this `initial` must have a start value (exact and approx
    /// must, calculated must not).
    pub const fn needs_start(self) -> bool {
        !matches!(self, Initial::Calculated)
    }
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.xml_name())
    }
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.xml_name())
    }
}

impl fmt::Display for Variability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.xml_name())
    }
}

impl fmt::Display for Initial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.xml_name())
    }
}

/// Why a causality × variability combination is illegal (FMI 2.0 §2.2.7, the notes
/// (a)–(e) of the table), or `None` when it is legal.
pub const fn illegal_combination(c: Causality, v: Variability) -> Option<&'static str> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Parameter | C::CalculatedParameter | C::Input, V::Constant) => {
            Some("a constant has no parameter or input causality: use causality output or local")
        }
        (C::Parameter | C::CalculatedParameter, V::Discrete | V::Continuous) => {
            Some("parameters are fixed or tunable")
        }
        (C::Input | C::Output, V::Fixed | V::Tunable) => {
            Some("fixed and tunable are for parameters and locals, not inputs or outputs")
        }
        (C::Independent, V::Continuous) => None,
        (C::Independent, _) => Some("the independent variable is continuous"),
        _ => None,
    }
}

/// The `initial` FMI 2.0 assumes when the attribute is absent, and the values allowed
/// for it, for a legal causality × variability combination (FMI 2.0 §2.2.7, cases A–E).
/// `None` as default means the attribute must not be given (inputs and the independent
/// variable: an input has a start value, the independent variable none).
pub const fn initial_rule(c: Causality, v: Variability) -> (Option<Initial>, &'static [Initial]) {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v) {
        // (A) exact only.
        (C::Output | C::Local, V::Constant) | (C::Parameter, V::Fixed | V::Tunable) => {
            (Some(I::Exact), &[I::Exact])
        }
        // (B) calculated, or approx.
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => {
            (Some(I::Calculated), &[I::Approx, I::Calculated])
        }
        // (C) any; calculated by default.
        (C::Output | C::Local, V::Discrete | V::Continuous) => {
            (Some(I::Calculated), &[I::Exact, I::Approx, I::Calculated])
        }
        // (D) inputs, (E) independent, and the illegal combinations: no initial.
        _ => (None, &[]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in VarType::ALL {
            assert_eq!(VarType::from_xml_name(t.xml_name()), Some(t));
        }
        for c in Causality::ALL {
            assert_eq!(Causality::from_xml_name(c.xml_name()), Some(c));
        }
        for v in Variability::ALL {
            assert_eq!(Variability::from_xml_name(v.xml_name()), Some(v));
        }
        for i in Initial::ALL {
            assert_eq!(Initial::from_xml_name(i.xml_name()), Some(i));
        }
        assert_eq!(Causality::from_xml_name("Input"), None);
    }

    /// The table of FMI 2.0 §2.2.7, written out cell by cell (rows: variability
    /// constant … continuous; columns: parameter, calculatedParameter, input, output,
    /// local, independent; `-` illegal, else the default initial: e exact, c calculated,
    /// i none for an input, n none for independent).
    #[test]
    fn the_standard_table() {
        let table = [
            "- - - e e -", // constant
            "e c - - c -", // fixed
            "e c - - c -", // tunable
            "- - i c c -", // discrete
            "- - i c c n", // continuous
        ];
        for (v, row) in Variability::ALL.into_iter().zip(table) {
            for (c, cell) in Causality::ALL.into_iter().zip(row.split(' ')) {
                let legal = illegal_combination(c, v).is_none();
                assert_eq!(legal, cell != "-", "{c} × {v}");
                if !legal {
                    continue;
                }
                let (default, allowed) = initial_rule(c, v);
                match cell {
                    "e" => assert_eq!(default, Some(Initial::Exact)),
                    "c" => assert_eq!(default, Some(Initial::Calculated)),
                    _ => assert_eq!((default, allowed.len()), (None, 0), "{c} × {v}"),
                }
                if let Some(d) = default {
                    assert!(allowed.contains(&d));
                }
            }
        }
    }
}
