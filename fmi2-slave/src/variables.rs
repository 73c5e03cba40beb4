//! The variable table: the one source of truth from which the FMI layer checks every
//! access, and from which `modelDescription.xml`, the HTML documentation and the GUID
//! are generated.
//!
//! A table is a `&'static [Variable]` whose entry `i` has value reference `i`, so a value
//! reference is checked and resolved with one bounds check.

pub use fmi2_types::{Causality, Initial, VarType, Variability};

/// Start value of a variable, typed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// No start value (calculated variables).
    None,
    /// Real start value.
    Real(f64),
    /// Integer start value.
    Integer(i32),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    String(&'static str),
}

/// One scalar variable of the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Name, the interface users see.
    pub name: &'static str,
    /// Value reference; equals the position in the table.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial` attribute, written only where FMI 2.0 allows one.
    pub initial: Option<Initial>,
    /// Start value.
    pub start: Start,
    /// One-line description.
    pub description: &'static str,
    /// Unit name (must be declared in the model's unit list), Real only.
    pub unit: Option<&'static str>,
    /// Smallest allowed value (Real/Integer), checked on every set.
    pub min: Option<f64>,
    /// Largest allowed value (Real/Integer), checked on every set.
    pub max: Option<f64>,
}

impl Variable {
    const fn new(name: &'static str, vr: u32, ty: VarType) -> Self {
        Variable {
            name,
            vr,
            ty,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            start: Start::None,
            description: "",
            unit: None,
            min: None,
            max: None,
        }
    }
    /// A Real variable.
    pub const fn real(name: &'static str, vr: u32) -> Self {
        Self::new(name, vr, VarType::Real)
    }
    /// An Integer variable.
    pub const fn integer(name: &'static str, vr: u32) -> Self {
        Self::new(name, vr, VarType::Integer)
    }
    /// A Boolean variable.
    pub const fn boolean(name: &'static str, vr: u32) -> Self {
        Self::new(name, vr, VarType::Boolean)
    }
    /// A String variable.
    pub const fn string(name: &'static str, vr: u32) -> Self {
        Self::new(name, vr, VarType::String)
    }
    /// A fixed parameter (set before initialization only) with an exact start value.
    pub const fn parameter(mut self, start: Start) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start = start;
        self
    }
    /// Make a parameter tunable (settable between steps).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }
    /// An input with its start value.
    pub const fn input(mut self, start: Start, variability: Variability) -> Self {
        self.causality = Causality::Input;
        self.variability = variability;
        self.initial = None;
        self.start = start;
        self
    }
    /// An output computed by the FMU.
    pub const fn output(mut self, variability: Variability) -> Self {
        self.causality = Causality::Output;
        self.variability = variability;
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }
    /// A parameter computed during initialization.
    pub const fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Calculated);
        self.start = Start::None;
        self
    }
    /// Set the description.
    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }
    /// Set the unit.
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    /// Set the allowed range (inclusive).
    pub const fn range(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self
    }
    /// Set only a lower bound (inclusive).
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Whether FMI 2.0 allows `fmi2Set*` on this variable before `fmi2ExitInitializationMode`
    /// (variability ≠ constant and initial = exact/approx, or an input).
    pub fn settable_before_init(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx)))
    }

    /// Whether FMI 2.0 allows `fmi2Set*` on this variable after initialization
    /// (inputs and tunable parameters).
    pub fn settable_after_init(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }

    /// Check a numeric value against the declared range; `Err` names the variable and
    /// the range.
    #[inline]
    pub fn check_range(&self, value: f64) -> Result<(), String> {
        let lo = self.min.unwrap_or(f64::NEG_INFINITY);
        let hi = self.max.unwrap_or(f64::INFINITY);
        // NaN fails both comparisons, so it takes the error path too.
        if value >= lo && value <= hi {
            return Ok(());
        }
        Err(self.range_error(value, lo, hi))
    }

    /// The message for a `value` outside [`lo`, `hi`] or NaN (off the per-call path).
    #[cold]
    fn range_error(&self, value: f64, lo: f64, hi: f64) -> String {
        if value.is_nan() {
            return format!("{} must be a number, got NaN", self.name);
        }
        format!(
            "{} = {} is out of its allowed range [{}, {}]",
            self.name,
            value,
            fmt_bound(lo),
            fmt_bound(hi)
        )
    }
}

fn fmt_bound(x: f64) -> String {
    if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x}")
    }
}

/// A unit of `<UnitDefinitions>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Unit name as used in `Variable::unit`.
    pub name: &'static str,
    /// SI base-unit exponents and factor, written as `<BaseUnit .../>`: (`s`, `rad`, factor).
    pub base: Option<BaseUnit>,
}

impl Unit {
    /// Degree (angle), 1 deg = π/180 rad.
    pub const DEGREE: Unit = Unit {
        name: "deg",
        base: Some(BaseUnit {
            s: 0,
            rad: 1,
            factor: std::f64::consts::PI / 180.0,
        }),
    };
    /// Second.
    pub const SECOND: Unit = Unit {
        name: "s",
        base: Some(BaseUnit {
            s: 1,
            rad: 0,
            factor: 1.0,
        }),
    };
}

/// The `<BaseUnit>` of a unit, restricted to what this project needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of the second.
    pub s: i32,
    /// Exponent of the radian.
    pub rad: i32,
    /// Factor: value in base units = factor · value.
    pub factor: f64,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// Start time [s].
    pub start_time: f64,
    /// Stop time [s].
    pub stop_time: f64,
    /// Communication step size [s].
    pub step_size: f64,
}

/// Everything static about a model: identification, capabilities and the variable table.
#[derive(Debug)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the name of the shared library.
    pub model_identifier: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Model version (the crate version).
    pub version: &'static str,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// Default experiment.
    pub default_experiment: DefaultExperiment,
    /// Units used by the variables.
    pub units: &'static [Unit],
    /// The variable table; entry `i` has value reference `i`.
    pub variables: &'static [Variable],
    /// Model-specific HTML (method, semantics) placed in `documentation/index.html`.
    pub documentation_html: &'static str,
    /// Files shipped in the FMU's `resources/` directory: (file name, contents).
    pub resources: &'static [(&'static str, &'static [u8])],
}

impl ModelInfo {
    /// The variable with value reference `vr`, if any.
    #[inline]
    pub fn variable(&self, vr: u32) -> Option<&'static Variable> {
        self.variables.get(vr as usize)
    }

    /// The variable called `name`, if any.
    pub fn by_name(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Check the table's internal consistency: value references equal positions, names
    /// are unique, start values match types, FMI 2.0 causality/variability/initial rules
    /// hold, units are declared. Run by a unit test of each FMU.
    pub fn validate(&self) -> Result<(), String> {
        for (i, v) in self.variables.iter().enumerate() {
            if v.vr as usize != i {
                return Err(format!(
                    "{}: value reference {} at position {i}",
                    v.name, v.vr
                ));
            }
            if self.variables[..i].iter().any(|w| w.name == v.name) {
                return Err(format!("{}: duplicate name", v.name));
            }
            let start_ok = matches!(
                (v.ty, v.start),
                (_, Start::None)
                    | (VarType::Real, Start::Real(_))
                    | (VarType::Integer, Start::Integer(_))
                    | (VarType::Boolean, Start::Boolean(_))
                    | (VarType::String, Start::String(_))
            );
            if !start_ok {
                return Err(format!("{}: start value does not match type", v.name));
            }
            let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input)
                || matches!(v.initial, Some(Initial::Exact) | Some(Initial::Approx));
            if needs_start == matches!(v.start, Start::None) {
                return Err(format!(
                    "{}: a start value is required exactly for parameters, inputs and initial=exact/approx",
                    v.name
                ));
            }
            if v.ty == VarType::Enumeration || v.causality == Causality::Independent {
                return Err(format!(
                    "{}: the export layer has no enumeration or independent variables",
                    v.name
                ));
            }
            if let Some(why) = fmi2_types::illegal_combination(v.causality, v.variability) {
                return Err(format!(
                    "{}: causality {} with variability {}: {why}",
                    v.name, v.causality, v.variability
                ));
            }
            let (_, allowed) = fmi2_types::initial_rule(v.causality, v.variability);
            if let Some(i) = v.initial
                && !allowed.contains(&i)
            {
                return Err(format!(
                    "{}: initial = {i} is not allowed for causality {} with variability {}",
                    v.name, v.causality, v.variability
                ));
            }
            if let Some(u) = v.unit {
                if v.ty != VarType::Real {
                    return Err(format!("{}: only Real variables carry units", v.name));
                }
                if !self.units.iter().any(|d| d.name == u) {
                    return Err(format!("{}: unit '{u}' is not declared", v.name));
                }
            }
            if let Start::Real(x) = v.start {
                v.check_range(x).map_err(|e| format!("start value: {e}"))?;
            }
            if let Start::Integer(x) = v.start {
                v.check_range(f64::from(x))
                    .map_err(|e| format!("start value: {e}"))?;
            }
        }
        Ok(())
    }

    /// Positions (0-based) of the outputs, in table order.
    pub fn outputs(&self) -> impl Iterator<Item = (usize, &'static Variable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
    }
}
