//! What the master needs to know about an FMU before loading it: its variables,
//! co-simulation capabilities, default experiment and which outputs depend directly on
//! which inputs. A view derived from `fmi2_host`'s modelDescription reader (the one reader
//! of the workspace); FMI 2.0 §2.2.8: an output without a `dependencies` attribute depends
//! on all inputs (direct feedthrough), while `dependencies=""` means it depends on none.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Result, bail};
use fmi2_host::description::ModelDescription;

pub use fmi2_host::{Causality, Initial, VarType, Variability};

/// One scalar variable.
#[derive(Clone, Debug)]
pub struct Variable {
    /// 1-based index in `<ModelVariables>` (the numbering of ModelStructure).
    pub index: usize,
    /// Name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, with the standard's default applied (`None` for inputs).
    pub initial: Option<Initial>,
    /// Start value as text, if any.
    pub start: Option<String>,
    /// Unit of a Real (its own or its declared type's), if any.
    pub unit: Option<String>,
    /// Description, if any.
    pub description: Option<String>,
}

impl Variable {
    /// Whether the master may set it before initialization (FMI 2.0 §3.2.3: variables
    /// with initial exact or approx, and inputs).
    pub fn settable(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || matches!(self.initial, Some(Initial::Exact | Initial::Approx)))
    }

    /// Whether the master may set it between steps: inputs and tunable parameters.
    pub fn settable_while_running(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }
}

/// The co-simulation part of a model description, plus what the master derives from it.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`.
    pub guid: String,
    /// `description`.
    pub description: Option<String>,
    /// `generationTool`.
    pub generation_tool: Option<String>,
    /// `version`.
    pub version: Option<String>,
    /// `CoSimulation/@modelIdentifier`.
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize` (false when absent).
    pub can_handle_variable_step: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_state: bool,
    /// `canInterpolateInputs`.
    pub can_interpolate_inputs: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub only_once_per_process: bool,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
    /// DefaultExperiment startTime.
    pub default_start: Option<f64>,
    /// DefaultExperiment stopTime.
    pub default_stop: Option<f64>,
    /// DefaultExperiment stepSize.
    pub default_step: Option<f64>,
    /// Log categories.
    pub log_categories: Vec<String>,
    /// All variables in `<ModelVariables>` order.
    pub variables: Vec<Variable>,
    /// For each output (by variable position): the positions of the inputs it depends on
    /// directly (its direct feedthrough).
    pub feedthrough: HashMap<usize, Vec<usize>>,
    by_name: HashMap<String, usize>,
}

/// What reads the model description of a component's FMU while a system is checked:
/// normally [`ModelInfo::from_fmu`] — every `Fn(&Path) -> anyhow::Result<ModelInfo>` is
/// one. The CLI's also starts unpacking the archive of a component that runs in the
/// master's process ([`crate::unpacking`]).
pub trait Loader {
    /// The model description of the FMU at `path`; `isolated` says that the component
    /// runs in a worker process of its own (which opens the FMU itself).
    fn load(&self, path: &Path, isolated: bool) -> anyhow::Result<ModelInfo>;
}

impl<F: Fn(&Path) -> anyhow::Result<ModelInfo>> Loader for F {
    fn load(&self, path: &Path, _isolated: bool) -> anyhow::Result<ModelInfo> {
        self(path)
    }
}

impl ModelInfo {
    /// The master's view of a parsed model description; refuses FMUs without a
    /// co-simulation interface.
    pub fn from_description(md: &ModelDescription) -> Result<ModelInfo> {
        let Some(cs) = md.co_simulation.as_ref() else {
            bail!(
                "\"{}\" has no <CoSimulation> element: this master runs co-simulation FMUs only",
                md.model_name
            );
        };
        let variables: Vec<Variable> = md
            .model_variables
            .iter()
            .enumerate()
            .map(|(i, v)| Variable {
                index: i + 1,
                name: v.name.clone(),
                vr: v.value_reference,
                ty: v.ty(),
                causality: v.causality,
                variability: v.variability,
                initial: v.initial_effective,
                start: v.start_text(),
                unit: v.unit().map(str::to_owned),
                description: v.description.clone(),
            })
            .collect();
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        let feedthrough = md.output_feedthrough().into_iter().collect();
        let de = md.default_experiment.as_ref();
        Ok(ModelInfo {
            fmi_version: md.fmi_version.clone(),
            model_name: md.model_name.clone(),
            guid: md.guid.clone(),
            description: md.description.clone(),
            generation_tool: md.generation_tool.clone(),
            version: md.version.clone(),
            model_identifier: cs.model_identifier.clone(),
            can_handle_variable_step: cs.can_handle_variable_communication_step_size,
            can_get_and_set_state: cs.can_get_and_set_fmu_state,
            can_serialize_state: cs.can_serialize_fmu_state,
            can_interpolate_inputs: cs.can_interpolate_inputs,
            only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            needs_execution_tool: cs.needs_execution_tool,
            default_start: de.and_then(|d| d.start_time),
            default_stop: de.and_then(|d| d.stop_time),
            default_step: de.and_then(|d| d.step_size),
            log_categories: md.log_categories.iter().map(|c| c.name.clone()).collect(),
            variables,
            feedthrough,
            by_name,
        })
    }

    /// Parse a modelDescription.xml.
    pub fn from_xml(xml: &str) -> Result<ModelInfo> {
        let md = ModelDescription::parse(xml)
            .map_err(|e| anyhow::anyhow!("invalid modelDescription.xml: {e}"))?;
        ModelInfo::from_description(&md)
    }

    /// Read the model description of an `.fmu` archive (nothing is extracted) or of an
    /// unpacked FMU folder.
    pub fn from_fmu(path: &Path) -> Result<ModelInfo> {
        let md = fmi2_host::read_description(path)?;
        ModelInfo::from_description(&md).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// The variable called `name`.
    pub fn var(&self, name: &str) -> Option<&Variable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// Position of the variable called `name` in [`ModelInfo::variables`].
    pub fn position(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// Names of the variables with causality `c`, comma-separated (for messages).
    pub fn names_with(&self, c: Causality) -> String {
        self.names_where(|v| v.causality == c)
    }

    /// Names of the variables the master can set while running (inputs and tunable
    /// parameters), comma-separated.
    pub fn settable_names(&self) -> String {
        self.names_where(Variable::settable_while_running)
    }

    /// Names of the variables `keep` accepts, comma-separated, or "none".
    fn names_where(&self, keep: impl Fn(&Variable) -> bool) -> String {
        let names: Vec<&str> = self
            .variables
            .iter()
            .filter(|v| keep(v))
            .map(|v| v.name.as_str())
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = include_str!("../../modelDescription/ArmPlant.xml");

    #[test]
    fn arm_plant_description() {
        let m = ModelInfo::from_xml(ARM).unwrap();
        assert_eq!(m.model_identifier, "ArmPlant");
        assert!(m.can_handle_variable_step);
        assert_eq!(m.default_step, Some(0.05));
        assert_eq!(m.variables.len(), 16);
        let y1 = m.var("y1").unwrap();
        assert_eq!(
            (y1.vr, y1.causality, y1.ty),
            (4, Causality::Output, VarType::Real)
        );
        assert_eq!(y1.unit.as_deref(), Some("deg"));
        assert_eq!(m.var("noise_seed").unwrap().ty, VarType::Integer);
        // dependencies="" : no direct feedthrough.
        assert!(m.feedthrough.values().all(|d| d.is_empty()));
        assert_eq!(m.feedthrough.len(), 2);
    }

    #[test]
    fn absent_dependencies_mean_all_inputs() {
        let xml = ARM.replace(
            "<Unknown index=\"5\" dependencies=\"\"/>",
            "<Unknown index=\"5\"/>",
        );
        let xml = xml.replace(
            "<Unknown index=\"6\" dependencies=\"\"/>",
            "<Unknown index=\"6\" dependencies=\"2 7\"/>",
        );
        let m = ModelInfo::from_xml(&xml).unwrap();
        let y1 = m.position("y1").unwrap();
        let y2 = m.position("y2").unwrap();
        assert_eq!(m.feedthrough[&y1], vec![0, 1, 2, 3]);
        // index 2 = u2 (position 1); index 7 is a parameter, not an input.
        assert_eq!(m.feedthrough[&y2], vec![1]);
    }

    #[test]
    fn rejects_fmi1_and_model_exchange_only() {
        let e = ModelInfo::from_xml(&ARM.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\""))
            .unwrap_err();
        assert!(e.to_string().contains("2.0"), "{e}");
    }
}
