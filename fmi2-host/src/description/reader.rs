//! The top level of the reader: limits and well-formedness, then `<fmiModelDescription>`
//! and its children in the schema's order.

use std::collections::HashMap;
use std::sync::Arc;

use roxmltree::{Document, Error as XmlError, ParsingOptions};

use super::error::{DescriptionError, ReaderLimits};
use super::read_variables::{Context, read_variables};
use super::structure::read_structure;
use super::types::{SimpleType, read_types, read_units};
use super::xml::{El, Lines};
use super::{
    CoSimulation, DefaultExperiment, Interface, LogCategory, ModelDescription, ModelExchange,
    NamingConvention,
};

pub(crate) fn parse(
    xml: &str,
    limits: &ReaderLimits,
) -> Result<ModelDescription, DescriptionError> {
    if xml.len() > limits.max_input_bytes {
        return Err(DescriptionError::input(format!(
            "{} bytes exceed the limit of {} bytes",
            xml.len(),
            limits.max_input_bytes
        )));
    }
    let lines = Lines::new(xml);
    let opts = ParsingOptions {
        // A modelDescription.xml needs no DTD; refusing it closes entity expansion
        // ("billion laughs") and external entities at once.
        allow_dtd: false,
        nodes_limit: limits.max_nodes,
        ..ParsingOptions::default()
    };
    let doc =
        Document::parse_with_options(xml, opts).map_err(|e| xml_error(&e, xml, &lines, limits))?;
    check_shape(&doc, &lines, limits)?;
    let root = El::new(doc.root_element(), &lines);
    read_root(root, limits)
}

fn xml_error(e: &XmlError, xml: &str, lines: &Lines, limits: &ReaderLimits) -> DescriptionError {
    match e {
        XmlError::DtdDetected => DescriptionError {
            line: xml.find("<!DOCTYPE").map(|p| lines.line(p)),
            element: None,
            attribute: None,
            message: "a DTD (<!DOCTYPE ...>) is refused: modelDescription.xml needs none, and its entities could expand without bound".to_string(),
        },
        XmlError::NodesLimitReached => DescriptionError::input(format!(
            "more than {} XML nodes (the reader's limit) or nesting too deep",
            limits.max_nodes
        )),
        other => DescriptionError {
            line: Some(other.pos().row),
            element: None,
            attribute: None,
            message: format!("not well-formed XML: {other}"),
        },
    }
}

/// Nesting depth and attribute lengths, in one pass over the nodes in document order
/// (a parent comes before its children, so its depth is known).
fn check_shape(
    doc: &Document<'_>,
    lines: &Lines,
    limits: &ReaderLimits,
) -> Result<(), DescriptionError> {
    let mut depth: Vec<u32> = Vec::new();
    for node in doc.descendants() {
        let id = node.id().get_usize();
        if depth.len() <= id {
            depth.resize(id + 1, 0);
        }
        let parent = node
            .parent()
            .and_then(|p| depth.get(p.id().get_usize()).copied())
            .unwrap_or(0);
        if !node.is_element() {
            continue;
        }
        let d = parent + 1;
        depth[id] = d;
        let el = El::new(node, lines);
        if d as usize > limits.max_depth {
            return Err(el.err(format!(
                "elements nested deeper than {} levels",
                limits.max_depth
            )));
        }
        for a in node.attributes() {
            if a.value().len() > limits.max_attribute_bytes {
                return Err(el.attr_err(
                    a.name(),
                    format!(
                        "value of {} bytes exceeds the limit of {} bytes",
                        a.value().len(),
                        limits.max_attribute_bytes
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn read_root(
    root: El<'_, '_>,
    limits: &ReaderLimits,
) -> Result<ModelDescription, DescriptionError> {
    if root.name() != "fmiModelDescription" {
        return Err(root.err(format!(
            "the root element is <{}>, not <fmiModelDescription>",
            root.name()
        )));
    }
    let version = root.req_str("fmiVersion")?;
    if version.trim() != "2.0" {
        return Err(root.attr_err(
            "fmiVersion",
            format!("{version:?} is not supported: this reader reads FMI 2.0 (fmiVersion=\"2.0\")"),
        ));
    }
    // The header first, so that its errors come before those of the sections.
    let model_name = root.req_name("modelName")?;
    let guid = root.req_name("guid")?;
    let variable_naming_convention = root
        .opt_enum(
            "variableNamingConvention",
            NamingConvention::from_xml_name,
            &NamingConvention::ALL,
            NamingConvention::xml_name,
        )?
        .unwrap_or_default();
    let number_of_event_indicators = root.opt_u32("numberOfEventIndicators")?.unwrap_or(0);
    let mut warnings = Vec::new();
    let co_simulation = match root.child("CoSimulation")? {
        Some(cs) => Some(CoSimulation {
            interface: interface(cs)?,
            can_handle_variable_communication_step_size: cs
                .bool_or("canHandleVariableCommunicationStepSize", false)?,
            can_interpolate_inputs: cs.bool_or("canInterpolateInputs", false)?,
            max_output_derivative_order: cs.opt_u32("maxOutputDerivativeOrder")?.unwrap_or(0),
            can_run_asynchronuously: cs.bool_or("canRunAsynchronuously", false)?,
        }),
        None => None,
    };
    let model_exchange = match root.child("ModelExchange")? {
        Some(me) => Some(ModelExchange {
            interface: interface(me)?,
            completed_integrator_step_not_needed: me
                .bool_or("completedIntegratorStepNotNeeded", false)?,
        }),
        None => None,
    };
    if co_simulation.is_none() && model_exchange.is_none() {
        return Err(
            root.err("neither <CoSimulation> nor <ModelExchange>: the FMU implements no interface")
        );
    }

    let unit_definitions = match root.child("UnitDefinitions")? {
        Some(u) => read_units(u, &mut warnings)?,
        None => Vec::new(),
    };
    let type_definitions = match root.child("TypeDefinitions")? {
        Some(t) => read_types(t, &mut warnings)?,
        None => Vec::new(),
    };
    let log_categories = match root.child("LogCategories")? {
        Some(l) => log_categories(l, &mut warnings)?,
        None => Vec::new(),
    };
    let default_experiment = match root.child("DefaultExperiment")? {
        Some(d) => {
            let de = DefaultExperiment {
                start_time: d.opt_f64("startTime")?,
                stop_time: d.opt_f64("stopTime")?,
                tolerance: d.opt_f64("tolerance")?,
                step_size: d.opt_f64("stepSize")?,
            };
            if let (Some(a), Some(b)) = (de.start_time, de.stop_time)
                && b < a
            {
                warnings.push(format!(
                    "line {}: <DefaultExperiment> stopTime {b} < startTime {a}",
                    d.line()
                ));
            }
            Some(de)
        }
        None => None,
    };

    let types: HashMap<String, Arc<SimpleType>> = type_definitions
        .iter()
        .map(|t| (t.name.clone(), Arc::new(t.clone())))
        .collect();
    let mv = root
        .child("ModelVariables")?
        .ok_or_else(|| root.err("<ModelVariables> is missing"))?;
    let cx = Context {
        types: &types,
        units: &unit_definitions,
        max_variables: limits.max_variables,
    };
    let (model_variables, by_name) = read_variables(mv, &cx, &mut warnings)?;
    let ms = root
        .child("ModelStructure")?
        .ok_or_else(|| root.err("<ModelStructure> is missing"))?;
    let model_structure = read_structure(ms, &model_variables, &mut warnings)?;

    Ok(ModelDescription {
        fmi_version: version.trim().to_string(),
        model_name,
        guid,
        description: root.opt_string("description"),
        author: root.opt_string("author"),
        version: root.opt_string("version"),
        copyright: root.opt_string("copyright"),
        license: root.opt_string("license"),
        generation_tool: root.opt_string("generationTool"),
        generation_date_and_time: root.opt_string("generationDateAndTime"),
        variable_naming_convention,
        number_of_event_indicators,
        co_simulation,
        model_exchange,
        unit_definitions,
        type_definitions,
        log_categories,
        default_experiment,
        model_variables,
        model_structure,
        warnings,
        by_name,
    })
}

/// The attributes `<CoSimulation>` and `<ModelExchange>` share.
fn interface(el: El<'_, '_>) -> Result<Interface, DescriptionError> {
    Ok(Interface {
        model_identifier: el.req_name("modelIdentifier")?,
        needs_execution_tool: el.bool_or("needsExecutionTool", false)?,
        can_be_instantiated_only_once_per_process: el
            .bool_or("canBeInstantiatedOnlyOncePerProcess", false)?,
        can_not_use_memory_management_functions: el
            .bool_or("canNotUseMemoryManagementFunctions", false)?,
        can_get_and_set_fmu_state: el.bool_or("canGetAndSetFMUstate", false)?,
        can_serialize_fmu_state: el.bool_or("canSerializeFMUstate", false)?,
        provides_directional_derivative: el.bool_or("providesDirectionalDerivative", false)?,
        source_files: source_files(el)?,
    })
}

fn source_files(interface: El<'_, '_>) -> Result<Vec<String>, DescriptionError> {
    let Some(sf) = interface.child("SourceFiles")? else {
        return Ok(Vec::new());
    };
    sf.children()
        .filter(|c| c.name() == "File")
        .map(|f| f.req_name("name"))
        .collect()
}

fn log_categories(
    l: El<'_, '_>,
    warnings: &mut Vec<String>,
) -> Result<Vec<LogCategory>, DescriptionError> {
    let mut cats: Vec<LogCategory> = Vec::new();
    for c in l.children().filter(|c| c.name() == "Category") {
        let name = c.req_name("name")?;
        if cats.iter().any(|x| x.name == name) {
            warnings.push(format!(
                "line {}: log category {name:?} appears twice",
                c.line()
            ));
        }
        cats.push(LogCategory {
            name,
            description: c.opt_string("description"),
        });
    }
    Ok(cats)
}
