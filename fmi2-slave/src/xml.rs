//! modelDescription.xml, generated from the [`ModelInfo`]: elements in the order of the
//! FMI 2.0 schema (CoSimulation, UnitDefinitions, LogCategories, DefaultExperiment,
//! ModelVariables, ModelStructure), capability flags stating exactly what the layer
//! supports.

use std::fmt::Write;

use crate::guid::guid;
use crate::logger::Category;
use crate::variables::{Causality, ModelInfo, Start, Variable};

/// Escape text for an XML attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            c => out.push(c),
        }
    }
    out
}

/// A Real in the shortest form that reads back to the same bits.
pub fn real(x: f64) -> String {
    if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        // Rust's Display is the shortest round-trip representation.
        let s = format!("{x}");
        if s.contains('e') || s.contains('.') || s.contains("inf") || s.contains("NaN") {
            s
        } else {
            format!("{s}.0")
        }
    }
}

fn type_element(v: &Variable) -> String {
    let mut attrs = String::new();
    match v.start {
        Start::None => {}
        Start::Real(x) => write!(attrs, " start=\"{}\"", real(x)).unwrap(),
        Start::Integer(x) => write!(attrs, " start=\"{x}\"").unwrap(),
        Start::Boolean(x) => write!(attrs, " start=\"{x}\"").unwrap(),
        Start::String(x) => write!(attrs, " start=\"{}\"", escape(x)).unwrap(),
    }
    let fmt_num = |x: f64| -> String {
        if v.ty == crate::VarType::Integer {
            format!("{}", x as i64)
        } else {
            real(x)
        }
    };
    if let Some(m) = v.min {
        write!(attrs, " min=\"{}\"", fmt_num(m)).unwrap();
    }
    if let Some(m) = v.max {
        write!(attrs, " max=\"{}\"", fmt_num(m)).unwrap();
    }
    if let Some(u) = v.unit {
        write!(attrs, " unit=\"{}\"", escape(u)).unwrap();
    }
    format!("<{}{attrs}/>", v.ty.xml_name())
}

/// The complete modelDescription.xml.
pub fn model_description(info: &ModelInfo) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        x,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  description=\"{}\"\n  version=\"{}\"\n  generationTool=\"prc-fmu {}\"\n  variableNamingConvention=\"flat\"\n  numberOfEventIndicators=\"0\">",
        escape(info.model_name),
        guid(info),
        escape(info.description),
        escape(info.version),
        escape(info.version),
    )
    .unwrap();
    writeln!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{}\"\n    needsExecutionTool=\"false\"\n    canHandleVariableCommunicationStepSize=\"{}\"\n    canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"true\"\n    canSerializeFMUstate=\"true\"\n    providesDirectionalDerivative=\"false\"/>",
        escape(info.model_identifier),
        info.can_handle_variable_step
    )
    .unwrap();
    if !info.units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in info.units {
            match u.base {
                None => writeln!(x, "    <Unit name=\"{}\"/>", escape(u.name)).unwrap(),
                Some(b) => {
                    let mut attrs = String::new();
                    if b.s != 0 {
                        write!(attrs, " s=\"{}\"", b.s).unwrap();
                    }
                    if b.rad != 0 {
                        write!(attrs, " rad=\"{}\"", b.rad).unwrap();
                    }
                    if b.factor != 1.0 {
                        write!(attrs, " factor=\"{}\"", real(b.factor)).unwrap();
                    }
                    writeln!(
                        x,
                        "    <Unit name=\"{}\">\n      <BaseUnit{attrs}/>\n    </Unit>",
                        escape(u.name)
                    )
                    .unwrap();
                }
            }
        }
        x.push_str("  </UnitDefinitions>\n");
    }
    x.push_str("  <LogCategories>\n");
    for c in Category::ALL {
        writeln!(
            x,
            "    <Category name=\"{}\" description=\"{}\"/>",
            c.name(),
            escape(c.description())
        )
        .unwrap();
    }
    x.push_str("  </LogCategories>\n");
    let d = info.default_experiment;
    writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(d.start_time),
        real(d.stop_time),
        real(d.step_size)
    )
    .unwrap();
    x.push_str("  <ModelVariables>\n");
    for (i, v) in info.variables.iter().enumerate() {
        writeln!(x, "    <!-- index {} -->", i + 1).unwrap();
        let mut attrs = format!(
            "name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            escape(v.name),
            v.vr,
            escape(v.description),
            v.causality.xml_name(),
            v.variability.xml_name()
        );
        if let Some(init) = v.initial {
            write!(attrs, " initial=\"{}\"", init.xml_name()).unwrap();
        }
        writeln!(
            x,
            "    <ScalarVariable {attrs}>\n      {}\n    </ScalarVariable>",
            type_element(v)
        )
        .unwrap();
    }
    x.push_str("  </ModelVariables>\n");
    x.push_str("  <ModelStructure>\n");
    // No output depends on an input at the same communication point: the layer's models
    // read their inputs in fmi2DoStep only (outputs change at step ends, never on a set).
    x.push_str("    <Outputs>\n");
    for (i, _) in info.outputs() {
        writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1).unwrap();
    }
    x.push_str("    </Outputs>\n");
    x.push_str("    <InitialUnknowns>\n");
    for (i, v) in info.variables.iter().enumerate() {
        if v.causality == Causality::Output || v.causality == Causality::CalculatedParameter {
            writeln!(x, "      <Unknown index=\"{}\"/>", i + 1).unwrap();
        }
    }
    x.push_str("    </InitialUnknowns>\n");
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip() {
        for v in [0.0, 1.0, -40.019487185716294, 1e300, -1e-300, 0.1, 5e-324] {
            assert_eq!(real(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(real(1.0), "1.0");
        assert_eq!(real(f64::INFINITY), "INF");
    }

    #[test]
    fn escapes() {
        assert_eq!(escape("a<b & \"c\"'"), "a&lt;b &amp; &quot;c&quot;&apos;");
    }
}
