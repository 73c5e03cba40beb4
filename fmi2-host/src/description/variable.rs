//! `<ScalarVariable>` (fmi2ScalarVariable.xsd) and its attribute accessors, which apply
//! the `declaredType`'s values when the variable does not give its own.

use std::sync::Arc;

use fmi2_types::{Causality, Initial, VarType, Variability};

use super::types::{SimpleType, TypeKind};

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarVariable {
    /// Unique name.
    pub name: String,
    /// Handle for `fmi2Get*`/`fmi2Set*`; not unique (aliases share one per base type).
    pub value_reference: u32,
    /// Free text.
    pub description: Option<String>,
    /// Causality (default local).
    pub causality: Causality,
    /// Variability (default continuous).
    pub variability: Variability,
    /// `initial` as written.
    pub initial: Option<Initial>,
    /// `initial` with the standard's default applied (`None` for inputs and the
    /// independent variable, which have none).
    pub initial_effective: Option<Initial>,
    /// `canHandleMultipleSetPerTimeInstant` (only meaningful for inputs).
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// The base type element and its attributes as written.
    pub kind: VariableKind,
    /// The `<SimpleType>` named by `declaredType`, resolved when reading (shared, not
    /// copied per variable).
    pub declared: Option<Arc<SimpleType>>,
    /// Line of the `<ScalarVariable>` element.
    pub line: u32,
}

/// The base type element of a variable, with its attributes as written (no defaults
/// from the declared type applied; the accessors on [`ScalarVariable`] do that).
#[derive(Clone, Debug, PartialEq)]
pub enum VariableKind {
    /// `<Real>`.
    Real {
        /// Name of a Real `<SimpleType>`.
        declared_type: Option<String>,
        /// Physical quantity.
        quantity: Option<String>,
        /// Unit.
        unit: Option<String>,
        /// Display unit.
        display_unit: Option<String>,
        /// `relativeQuantity`, if written.
        relative_quantity: Option<bool>,
        /// Lower bound.
        min: Option<f64>,
        /// Upper bound.
        max: Option<f64>,
        /// Typical magnitude.
        nominal: Option<f64>,
        /// `unbounded`, if written.
        unbounded: Option<bool>,
        /// Start value.
        start: Option<f64>,
        /// 1-based index (into the model variables) of the variable this one is the
        /// derivative of.
        derivative: Option<usize>,
        /// Whether a Model Exchange FMU may reinitialize it at events.
        reinit: bool,
    },
    /// `<Integer>`.
    Integer {
        /// Name of an Integer `<SimpleType>`.
        declared_type: Option<String>,
        /// Physical quantity.
        quantity: Option<String>,
        /// Lower bound.
        min: Option<i32>,
        /// Upper bound.
        max: Option<i32>,
        /// Start value.
        start: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean {
        /// Name of a Boolean `<SimpleType>`.
        declared_type: Option<String>,
        /// Start value.
        start: Option<bool>,
    },
    /// `<String>`.
    String {
        /// Name of a String `<SimpleType>`.
        declared_type: Option<String>,
        /// Start value.
        start: Option<String>,
    },
    /// `<Enumeration>`.
    Enumeration {
        /// Name of the Enumeration `<SimpleType>` (required).
        declared_type: String,
        /// Physical quantity.
        quantity: Option<String>,
        /// Lower bound.
        min: Option<i32>,
        /// Upper bound.
        max: Option<i32>,
        /// Start value.
        start: Option<i32>,
    },
}

impl VariableKind {
    /// The base type.
    pub fn ty(&self) -> VarType {
        match self {
            VariableKind::Real { .. } => VarType::Real,
            VariableKind::Integer { .. } => VarType::Integer,
            VariableKind::Boolean { .. } => VarType::Boolean,
            VariableKind::String { .. } => VarType::String,
            VariableKind::Enumeration { .. } => VarType::Enumeration,
        }
    }

    /// The `declaredType` attribute.
    pub fn declared_type(&self) -> Option<&str> {
        match self {
            VariableKind::Real { declared_type, .. }
            | VariableKind::Integer { declared_type, .. }
            | VariableKind::Boolean { declared_type, .. }
            | VariableKind::String { declared_type, .. } => declared_type.as_deref(),
            VariableKind::Enumeration { declared_type, .. } => Some(declared_type),
        }
    }

    /// Whether a start value is given.
    pub fn has_start(&self) -> bool {
        match self {
            VariableKind::Real { start, .. } => start.is_some(),
            VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
                start.is_some()
            }
            VariableKind::Boolean { start, .. } => start.is_some(),
            VariableKind::String { start, .. } => start.is_some(),
        }
    }
}

/// A Real in the shortest form that reads back to the same value (Rust's `{:?}`:
/// `1.0`, `0.1`, `1e-7`), with the non-finite values spelled as `xs:double` spells them
/// (`INF`, `-INF`, `NaN`) so that the text is valid in a modelDescription.xml again.
pub fn real_text(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else if x == f64::INFINITY {
        "INF".to_string()
    } else if x == f64::NEG_INFINITY {
        "-INF".to_string()
    } else {
        format!("{x:?}")
    }
}

impl ScalarVariable {
    /// The base type.
    pub fn ty(&self) -> VarType {
        self.kind.ty()
    }

    /// The start value as text: Reals by [`real_text`], Integers and Enumerations in
    /// decimal, Booleans `true`/`false`, Strings as they are.
    pub fn start_text(&self) -> Option<String> {
        match &self.kind {
            VariableKind::Real { start, .. } => start.map(real_text),
            VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
                start.map(|v| v.to_string())
            }
            VariableKind::Boolean { start, .. } => start.map(|v| v.to_string()),
            VariableKind::String { start, .. } => start.clone(),
        }
    }

    /// The Real start value.
    pub fn start_real(&self) -> Option<f64> {
        match &self.kind {
            VariableKind::Real { start, .. } => *start,
            _ => None,
        }
    }

    fn declared_kind(&self) -> Option<&TypeKind> {
        self.declared.as_deref().map(|t| &t.kind)
    }

    /// Unit of a Real: its own, else its declared type's.
    pub fn unit(&self) -> Option<&str> {
        match (&self.kind, self.declared_kind()) {
            (VariableKind::Real { unit: Some(u), .. }, _) => Some(u),
            (VariableKind::Real { .. }, Some(TypeKind::Real { unit, .. })) => unit.as_deref(),
            _ => None,
        }
    }

    /// Display unit of a Real: its own, else its declared type's.
    pub fn display_unit(&self) -> Option<&str> {
        match (&self.kind, self.declared_kind()) {
            (
                VariableKind::Real {
                    display_unit: Some(u),
                    ..
                },
                _,
            ) => Some(u),
            (VariableKind::Real { .. }, Some(TypeKind::Real { display_unit, .. })) => {
                display_unit.as_deref()
            }
            _ => None,
        }
    }

    /// Quantity of a Real, Integer or Enumeration: its own, else its declared type's.
    pub fn quantity(&self) -> Option<&str> {
        let own = match &self.kind {
            VariableKind::Real { quantity, .. }
            | VariableKind::Integer { quantity, .. }
            | VariableKind::Enumeration { quantity, .. } => quantity.as_deref(),
            _ => None,
        };
        own.or(match self.declared_kind() {
            Some(
                TypeKind::Real { quantity, .. }
                | TypeKind::Integer { quantity, .. }
                | TypeKind::Enumeration { quantity, .. },
            ) => quantity.as_deref(),
            _ => None,
        })
    }

    /// Lower bound of a Real, Integer or Enumeration (as `f64`, exact for every `i32`):
    /// its own, else its declared type's; an enumeration's default is its smallest item.
    pub fn min(&self) -> Option<f64> {
        self.bound(true)
    }

    /// Upper bound, resolved like [`ScalarVariable::min`] (an enumeration's default is
    /// its largest item).
    pub fn max(&self) -> Option<f64> {
        self.bound(false)
    }

    fn bound(&self, lower: bool) -> Option<f64> {
        let pick = |min: Option<f64>, max: Option<f64>| if lower { min } else { max };
        let own = match &self.kind {
            VariableKind::Real { min, max, .. } => pick(*min, *max),
            VariableKind::Integer { min, max, .. } | VariableKind::Enumeration { min, max, .. } => {
                pick(min.map(f64::from), max.map(f64::from))
            }
            _ => None,
        };
        own.or_else(|| match self.declared_kind()? {
            TypeKind::Real { min, max, .. } => pick(*min, *max),
            TypeKind::Integer { min, max, .. } => pick(min.map(f64::from), max.map(f64::from)),
            TypeKind::Enumeration { items, .. } => {
                let values = items.iter().map(|i| i.value);
                let v = if lower { values.min() } else { values.max() };
                v.map(f64::from)
            }
            _ => None,
        })
    }

    /// Nominal value of a Real: its own, else its declared type's.
    pub fn nominal(&self) -> Option<f64> {
        match (&self.kind, self.declared_kind()) {
            (
                VariableKind::Real {
                    nominal: Some(n), ..
                },
                _,
            ) => Some(*n),
            (VariableKind::Real { .. }, Some(TypeKind::Real { nominal, .. })) => *nominal,
            _ => None,
        }
    }

    /// `relativeQuantity` of a Real: its own, else its declared type's, else false.
    pub fn relative_quantity(&self) -> bool {
        match (&self.kind, self.declared_kind()) {
            (
                VariableKind::Real {
                    relative_quantity: Some(r),
                    ..
                },
                _,
            ) => *r,
            (
                VariableKind::Real { .. },
                Some(TypeKind::Real {
                    relative_quantity, ..
                }),
            ) => *relative_quantity,
            _ => false,
        }
    }

    /// `unbounded` of a Real: its own, else its declared type's, else false.
    pub fn unbounded(&self) -> bool {
        match (&self.kind, self.declared_kind()) {
            (
                VariableKind::Real {
                    unbounded: Some(u), ..
                },
                _,
            ) => *u,
            (VariableKind::Real { .. }, Some(TypeKind::Real { unbounded, .. })) => *unbounded,
            _ => false,
        }
    }

    /// 1-based index of the state this Real is the derivative of.
    pub fn derivative(&self) -> Option<usize> {
        match &self.kind {
            VariableKind::Real { derivative, .. } => *derivative,
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_text_is_shortest_round_trip_and_schema_valid() {
        for (x, s) in [
            (1.0, "1.0"),
            (0.1, "0.1"),
            (-40.019487185716294, "-40.019487185716294"),
            (1e-7, "1e-7"),
            (1e300, "1e300"),
            (f64::INFINITY, "INF"),
            (f64::NEG_INFINITY, "-INF"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(real_text(x), s);
            let back = super::super::xml::parse_f64(s);
            assert!(
                back.is_some_and(|b| b == x || (b.is_nan() && x.is_nan())),
                "{s}"
            );
        }
    }
}
