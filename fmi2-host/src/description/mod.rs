//! The modelDescription.xml reader (FMI 2.0 §2.2): every element and attribute an
//! importer uses, with the standard's defaults and rules applied.
//!
//! The file comes from a foreign FMU and is treated as hostile: DTDs are refused (no
//! entity expansion), and input size, node count, nesting depth, attribute length and
//! variable count are bounded by [`ReaderLimits`]. Errors name element, attribute and
//! line ([`DescriptionError`]); what the standard states but an importer can live with
//! (min > max, a start outside its bounds, an unknown unit) goes to
//! [`ModelDescription::warnings`] instead.
//!
//! ```
//! # use fmi2_host::description::ModelDescription;
//! let md = ModelDescription::parse(r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}">
//!   <CoSimulation modelIdentifier="M"/>
//!   <ModelVariables>
//!     <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
//!     <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
//!   </ModelVariables>
//!   <ModelStructure><Outputs><Unknown index="2" dependencies="1"/></Outputs></ModelStructure>
//! </fmiModelDescription>"#).unwrap();
//! assert_eq!(md.output_feedthrough(), vec![(1, vec![0])]);
//! ```

mod error;
mod read_variables;
mod reader;
mod structure;
mod types;
mod variable;
mod xml;

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use fmi2_types::Causality;

pub use error::{DescriptionError, ReaderLimits};
pub use structure::{DependencyKind, ModelStructure, Unknown};
pub use types::{BaseUnit, DisplayUnit, Item, SimpleType, TypeKind, Unit};
pub use variable::{ScalarVariable, VariableKind, real_text};

/// A parsed modelDescription.xml.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    /// Always `"2.0"`.
    pub fmi_version: String,
    /// Model name.
    pub model_name: String,
    /// The GUID an instance must be created with.
    pub guid: String,
    /// Free text.
    pub description: Option<String>,
    /// Author.
    pub author: Option<String>,
    /// Model version.
    pub version: Option<String>,
    /// Copyright.
    pub copyright: Option<String>,
    /// License.
    pub license: Option<String>,
    /// Exporting tool.
    pub generation_tool: Option<String>,
    /// Export date (`xs:dateTime`, kept as text).
    pub generation_date_and_time: Option<String>,
    /// How variable names are structured.
    pub variable_naming_convention: NamingConvention,
    /// Number of event indicators (Model Exchange).
    pub number_of_event_indicators: u32,
    /// `<CoSimulation>`, if the FMU implements it.
    pub co_simulation: Option<CoSimulation>,
    /// `<ModelExchange>`, if the FMU implements it.
    pub model_exchange: Option<ModelExchange>,
    /// `<UnitDefinitions>`.
    pub unit_definitions: Vec<Unit>,
    /// `<TypeDefinitions>`.
    pub type_definitions: Vec<SimpleType>,
    /// `<LogCategories>`.
    pub log_categories: Vec<LogCategory>,
    /// `<DefaultExperiment>`.
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>` in document order (index `i` is the standard's `i + 1`).
    pub model_variables: Vec<ScalarVariable>,
    /// `<ModelStructure>`.
    pub model_structure: ModelStructure,
    /// Soft issues: what the standard states but an importer can live with, each
    /// starting with `line N:`.
    pub warnings: Vec<String>,
    /// Name → position in `model_variables`, for O(1) lookup.
    by_name: HashMap<String, usize>,
}

/// `variableNamingConvention`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NamingConvention {
    /// Names are arbitrary strings (the default).
    #[default]
    Flat,
    /// Names follow the standard's `a.b[1].c` grammar.
    Structured,
}

impl NamingConvention {
    /// Both conventions.
    pub const ALL: [NamingConvention; 2] = [NamingConvention::Flat, NamingConvention::Structured];

    /// Attribute value.
    pub const fn xml_name(self) -> &'static str {
        match self {
            NamingConvention::Flat => "flat",
            NamingConvention::Structured => "structured",
        }
    }

    /// The convention named by an attribute value.
    pub fn from_xml_name(name: &str) -> Option<NamingConvention> {
        NamingConvention::ALL
            .into_iter()
            .find(|n| n.xml_name() == name)
    }
}

/// The attributes `<CoSimulation>` and `<ModelExchange>` share (all flags default false);
/// each interface derefs to its copy, so `cs.model_identifier` reads as in the XML.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Interface {
    /// File name (without extension) of the shared library and prefix of nothing else
    /// (FMI 2.0 binaries export unprefixed `fmi2*` symbols).
    pub model_identifier: String,
    /// Needs the exporting tool at run time.
    pub needs_execution_tool: bool,
    /// Only one instance per process.
    pub can_be_instantiated_only_once_per_process: bool,
    /// Ignores the host's memory callbacks.
    pub can_not_use_memory_management_functions: bool,
    /// `fmi2GetFMUstate`/`fmi2SetFMUstate`/`fmi2FreeFMUstate` work.
    pub can_get_and_set_fmu_state: bool,
    /// FMU states can be serialized.
    pub can_serialize_fmu_state: bool,
    /// `fmi2GetDirectionalDerivative` works.
    pub provides_directional_derivative: bool,
    /// `<SourceFiles>` file names.
    pub source_files: Vec<String>,
}

/// `<CoSimulation>`: the shared [`Interface`] attributes and the co-simulation flags (all
/// default false).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CoSimulation {
    /// The attributes both interfaces have.
    pub interface: Interface,
    /// `fmi2DoStep` accepts varying step sizes.
    pub can_handle_variable_communication_step_size: bool,
    /// `fmi2SetRealInputDerivatives` is supported.
    pub can_interpolate_inputs: bool,
    /// Highest order of `fmi2GetRealOutputDerivatives` (0: not supported).
    pub max_output_derivative_order: u32,
    /// `fmi2DoStep` may return `fmi2Pending` (spelled as in the standard).
    pub can_run_asynchronuously: bool,
}

/// `<ModelExchange>`: the shared [`Interface`] attributes and the one Model Exchange flag.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelExchange {
    /// The attributes both interfaces have.
    pub interface: Interface,
    /// `fmi2CompletedIntegratorStep` need not be called.
    pub completed_integrator_step_not_needed: bool,
}

impl std::ops::Deref for CoSimulation {
    type Target = Interface;
    fn deref(&self) -> &Interface {
        &self.interface
    }
}

impl std::ops::Deref for ModelExchange {
    type Target = Interface;
    fn deref(&self) -> &Interface {
        &self.interface
    }
}

/// `<Category>` of `<LogCategories>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogCategory {
    /// Name passed to `fmi2SetDebugLogging`.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
}

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DefaultExperiment {
    /// Start time.
    pub start_time: Option<f64>,
    /// Stop time.
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    pub tolerance: Option<f64>,
    /// Communication step size.
    pub step_size: Option<f64>,
}

impl ModelDescription {
    /// Reads a modelDescription.xml with the default [`ReaderLimits`].
    pub fn parse(xml: &str) -> Result<ModelDescription, DescriptionError> {
        reader::parse(xml, &ReaderLimits::DEFAULT)
    }

    /// Reads a modelDescription.xml with the given limits.
    pub fn parse_with(
        xml: &str,
        limits: &ReaderLimits,
    ) -> Result<ModelDescription, DescriptionError> {
        reader::parse(xml, limits)
    }

    /// Reads a file with the default limits; no more than `max_input_bytes + 1` bytes
    /// are read, whatever its size.
    pub fn from_file(path: &Path) -> Result<ModelDescription, DescriptionError> {
        ModelDescription::from_file_with(path, &ReaderLimits::DEFAULT)
    }

    /// Reads a file with the given limits.
    pub fn from_file_with(
        path: &Path,
        limits: &ReaderLimits,
    ) -> Result<ModelDescription, DescriptionError> {
        let io = |e: std::io::Error| {
            DescriptionError::input(format!("cannot read {}: {e}", path.display()))
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let cap = u64::try_from(limits.max_input_bytes)
            .unwrap_or(u64::MAX)
            .saturating_add(1);
        let mut bytes = Vec::new();
        // `take` bounds the read even if the file grows or lies about its size.
        file.take(cap).read_to_end(&mut bytes).map_err(io)?;
        if bytes.len() > limits.max_input_bytes {
            return Err(DescriptionError::input(format!(
                "{} is larger than the limit of {} bytes",
                path.display(),
                limits.max_input_bytes
            )));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = xml::Lines::new(&String::from_utf8_lossy(&e.as_bytes()[..at])).line(at);
            DescriptionError {
                line: Some(line),
                element: None,
                attribute: None,
                message: format!("{} is not UTF-8 (byte {at})", path.display()),
            }
        })?;
        reader::parse(&text, limits)
    }

    /// The variable of that name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.by_name
            .get(name)
            .and_then(|&i| self.model_variables.get(i))
    }

    /// 0-based position in [`ModelDescription::model_variables`] of the variable of that
    /// name (the standard's 1-based index minus one).
    pub fn variable_index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The variables of one causality, with their 0-based positions.
    pub fn variables_with(
        &self,
        causality: Causality,
    ) -> impl Iterator<Item = (usize, &ScalarVariable)> {
        self.model_variables
            .iter()
            .enumerate()
            .filter(move |(_, v)| v.causality == causality)
    }

    /// For each output (0-based variable position, in `<Outputs>` order): the 0-based
    /// positions of the inputs (causality input) it depends on directly. An absent
    /// `dependencies` attribute means every input; dependencies on states, parameters
    /// and other non-inputs are left out.
    pub fn output_feedthrough(&self) -> Vec<(usize, Vec<usize>)> {
        let is_input = |i: usize| {
            self.model_variables
                .get(i)
                .is_some_and(|v| v.causality == Causality::Input)
        };
        self.model_structure
            .outputs
            .iter()
            .map(|u| {
                let inputs = match &u.dependencies {
                    None => self
                        .variables_with(Causality::Input)
                        .map(|(i, _)| i)
                        .collect(),
                    Some(deps) => {
                        let mut v: Vec<usize> = deps
                            .iter()
                            .map(|d| d.saturating_sub(1))
                            .filter(|&i| is_input(i))
                            .collect();
                        v.sort_unstable();
                        v.dedup();
                        v
                    }
                };
                (u.index.saturating_sub(1), inputs)
            })
            .collect()
    }
}
