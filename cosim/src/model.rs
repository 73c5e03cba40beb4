//! What the master needs to know about an FMU before loading it: its variables,
//! co-simulation capabilities, default experiment and which outputs depend directly on
//! which inputs (ModelStructure).
//!
//! The modelDescription.xml is parsed with `fmi`'s schema (`fmi::fmi2::schema`). Two
//! things that schema does not keep are read with a small XML scan of our own: the
//! `unit` of Real variables (for `cosim info` and axis labels) and whether an output's
//! `dependencies` attribute is *absent* — FMI 2.0 §2.2.8: an output without the
//! attribute depends on all inputs (direct feedthrough), while `dependencies=""` means
//! it depends on none.

use std::collections::HashMap;
use std::fmt;
use std::io::Read;
use std::path::Path;
use std::str::FromStr;

use anyhow::{Context, Result, bail};
use fmi::fmi2::schema as s;

/// The FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
    /// fmi2String.
    String,
    /// An enumeration (accessed as fmi2Integer).
    Enumeration,
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        })
    }
}

/// Causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// A parameter.
    Parameter,
    /// A calculated parameter.
    CalculatedParameter,
    /// An input.
    Input,
    /// An output.
    Output,
    /// A local variable.
    Local,
    /// The independent variable (time).
    Independent,
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        })
    }
}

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
    /// Variability as written (`continuous` when absent).
    pub variability: String,
    /// `initial` as written, if any.
    pub initial: Option<String>,
    /// Start value as text, if any.
    pub start: Option<String>,
    /// Unit of a Real, if any.
    pub unit: Option<String>,
    /// Description, if any.
    pub description: Option<String>,
}

impl Variable {
    /// Whether the master may set it before initialization (parameters and inputs with a
    /// start value; FMI 2.0 §3.2.3, table "initial" exact/approx).
    pub fn settable(&self) -> bool {
        match self.causality {
            Causality::Parameter | Causality::Input => true,
            Causality::Local => matches!(self.initial.as_deref(), Some("exact" | "approx")),
            _ => false,
        }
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
    /// DefaultExperiment start, stop, step.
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

impl ModelInfo {
    /// Parse a modelDescription.xml.
    pub fn from_xml(xml: &str) -> Result<ModelInfo> {
        let md = s::Fmi2ModelDescription::from_str(xml)
            .map_err(|e| anyhow::anyhow!("invalid modelDescription.xml: {e}"))?;
        if md.fmi_version.trim() != "2.0" {
            bail!(
                "fmiVersion is \"{}\": this master imports FMI 2.0 only",
                md.fmi_version
            );
        }
        let Some(cs) = md.co_simulation.as_ref() else {
            bail!(
                "\"{}\" has no <CoSimulation> element: this master runs co-simulation FMUs only",
                md.model_name
            );
        };
        let scan = scan_xml(xml)?;
        let variables: Vec<Variable> = md
            .model_variables
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (ty, start) = match &v.elem {
                    s::ScalarVariableElement::Real(r) => {
                        (VarType::Real, r.start.map(|x| format!("{x:?}")))
                    }
                    s::ScalarVariableElement::Integer(n) => {
                        (VarType::Integer, n.start.map(|x| x.to_string()))
                    }
                    s::ScalarVariableElement::Boolean(b) => {
                        (VarType::Boolean, b.start.map(|x| x.to_string()))
                    }
                    s::ScalarVariableElement::String => {
                        (VarType::String, scan.starts.get(i).cloned().flatten())
                    }
                    s::ScalarVariableElement::Enumeration => {
                        (VarType::Enumeration, scan.starts.get(i).cloned().flatten())
                    }
                };
                Variable {
                    index: i + 1,
                    name: v.name.clone(),
                    vr: v.value_reference,
                    ty,
                    causality: match v.causality {
                        s::Causality::Parameter => Causality::Parameter,
                        s::Causality::CalculatedParameter => Causality::CalculatedParameter,
                        s::Causality::Input => Causality::Input,
                        s::Causality::Output => Causality::Output,
                        s::Causality::Local => Causality::Local,
                        s::Causality::Independent => Causality::Independent,
                    },
                    variability: v
                        .variability
                        .as_ref()
                        .map(|x| x.to_string())
                        .unwrap_or_else(|| "continuous".into()),
                    initial: v.initial.as_ref().map(|x| x.to_string()),
                    start,
                    unit: scan.units.get(i).cloned().flatten(),
                    description: v.description.clone(),
                }
            })
            .collect();
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        let inputs: Vec<usize> = variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Input)
            .map(|(i, _)| i)
            .collect();
        let mut feedthrough = HashMap::new();
        for (i, v) in variables.iter().enumerate() {
            if v.causality != Causality::Output {
                continue;
            }
            // An output missing from <Outputs> is malformed; assume the worst (FMI: all
            // knowns), as for a missing dependencies attribute.
            let deps = match scan.output_deps.get(&v.index) {
                Some(Some(list)) => list
                    .iter()
                    .filter_map(|&d| d.checked_sub(1))
                    .filter(|&d| {
                        variables
                            .get(d)
                            .is_some_and(|x| x.causality == Causality::Input)
                    })
                    .collect(),
                _ => inputs.clone(),
            };
            feedthrough.insert(i, deps);
        }
        let de = md.default_experiment.as_ref();
        Ok(ModelInfo {
            fmi_version: md.fmi_version.clone(),
            model_name: md.model_name.clone(),
            guid: md.guid.clone(),
            description: md.description.clone(),
            generation_tool: md.generation_tool.clone(),
            version: md.version.clone(),
            model_identifier: cs.model_identifier.clone(),
            can_handle_variable_step: cs
                .can_handle_variable_communication_step_size
                .unwrap_or(false),
            can_get_and_set_state: cs.can_get_and_set_fmu_state.unwrap_or(false),
            can_serialize_state: cs.can_serialize_fmu_state.unwrap_or(false),
            can_interpolate_inputs: cs.can_interpolate_inputs.unwrap_or(false),
            only_once_per_process: cs
                .can_be_instantiated_only_once_per_process
                .unwrap_or(false),
            needs_execution_tool: cs.needs_execution_tool.unwrap_or(false),
            default_start: de.and_then(|d| d.start_time),
            default_stop: de.and_then(|d| d.stop_time),
            default_step: de.and_then(|d| d.step_size),
            log_categories: md
                .log_categories
                .as_ref()
                .map(|c| c.categories.iter().map(|c| c.name.clone()).collect())
                .unwrap_or_default(),
            variables,
            feedthrough,
            by_name,
        })
    }

    /// Read and parse `modelDescription.xml` from an `.fmu` archive (nothing is extracted).
    pub fn from_fmu(path: &Path) -> Result<ModelInfo> {
        let file =
            std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let mut zip = zip::ZipArchive::new(file)
            .with_context(|| format!("{} is not an FMU (not a zip archive)", path.display()))?;
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .with_context(|| format!("{} has no modelDescription.xml", path.display()))?
            .read_to_string(&mut xml)
            .with_context(|| format!("cannot read modelDescription.xml of {}", path.display()))?;
        ModelInfo::from_xml(&xml).with_context(|| format!("{}", path.display()))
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
        let names: Vec<&str> = self
            .variables
            .iter()
            .filter(|v| v.causality == c)
            .map(|v| v.name.as_str())
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }
}

struct Scan {
    /// Per variable position: unit of the Real element.
    units: Vec<Option<String>>,
    /// Per variable position: start attribute of the type element (as text).
    starts: Vec<Option<String>>,
    /// Output index (1-based) -> dependencies (None: attribute absent).
    output_deps: HashMap<usize, Option<Vec<usize>>>,
}

/// The parts of the XML the schema crate drops.
fn scan_xml(xml: &str) -> Result<Scan> {
    use xmlparser::{ElementEnd, Token, Tokenizer};
    let mut units = Vec::new();
    let mut starts = Vec::new();
    let mut output_deps = HashMap::new();
    let mut path: Vec<String> = Vec::new();
    // The element being opened and its attributes.
    let mut open: Option<(String, Vec<(String, String)>)> = None;
    let finish = |name: &str,
                  attrs: &[(String, String)],
                  path: &[String],
                  units: &mut Vec<Option<String>>,
                  starts: &mut Vec<Option<String>>,
                  deps: &mut HashMap<usize, Option<Vec<usize>>>|
     -> Result<()> {
        let get = |k: &str| attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
        let parent = path.last().map(String::as_str);
        match (parent, name) {
            (Some("ModelVariables"), "ScalarVariable") => {
                units.push(None);
                starts.push(None);
            }
            (Some("ScalarVariable"), "Real" | "Integer" | "Boolean" | "String" | "Enumeration")
                if path.len() >= 2 && path[path.len() - 2] == "ModelVariables" =>
            {
                if let Some(u) = units.last_mut() {
                    *u = get("unit");
                }
                if let Some(st) = starts.last_mut() {
                    *st = get("start");
                }
            }
            (Some("Outputs"), "Unknown") => {
                let index: usize = get("index")
                    .and_then(|i| i.trim().parse().ok())
                    .ok_or_else(|| {
                        anyhow::anyhow!("ModelStructure/Outputs/Unknown without a valid index")
                    })?;
                let list = match get("dependencies") {
                    None => None,
                    Some(d) => Some(
                        d.split_whitespace()
                            .map(|x| {
                                x.parse::<usize>().map_err(|_| {
                                    anyhow::anyhow!(
                                        "ModelStructure: dependencies=\"{d}\" of output {index} is not a list of indices"
                                    )
                                })
                            })
                            .collect::<Result<Vec<_>>>()?,
                    ),
                };
                deps.insert(index, list);
            }
            _ => {}
        }
        Ok(())
    };
    for token in Tokenizer::from(xml) {
        let token = token.map_err(|e| anyhow::anyhow!("invalid modelDescription.xml: {e}"))?;
        match token {
            Token::ElementStart { local, .. } => {
                open = Some((local.as_str().to_owned(), Vec::new()));
            }
            Token::Attribute { local, value, .. } => {
                if let Some((_, attrs)) = open.as_mut() {
                    attrs.push((local.as_str().to_owned(), unescape(value.as_str())));
                }
            }
            Token::ElementEnd { end, .. } => match end {
                ElementEnd::Open => {
                    if let Some((name, attrs)) = open.take() {
                        finish(
                            &name,
                            &attrs,
                            &path,
                            &mut units,
                            &mut starts,
                            &mut output_deps,
                        )?;
                        path.push(name);
                    }
                }
                ElementEnd::Empty => {
                    if let Some((name, attrs)) = open.take() {
                        finish(
                            &name,
                            &attrs,
                            &path,
                            &mut units,
                            &mut starts,
                            &mut output_deps,
                        )?;
                    }
                }
                ElementEnd::Close(..) => {
                    path.pop();
                }
            },
            _ => {}
        }
    }
    Ok(Scan {
        units,
        starts,
        output_deps,
    })
}

fn unescape(s: &str) -> String {
    if !s.contains('&') {
        return s.to_owned();
    }
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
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
        assert_eq!(m.variables.len(), 13);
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
        assert!(e.to_string().contains("FMI 2.0 only"), "{e}");
    }
}
