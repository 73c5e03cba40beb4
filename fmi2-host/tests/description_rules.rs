//! Each rule the reader enforces, one refusal (or acceptance) at a time, with the error
//! naming element, attribute and line.

use fmi2_host::description::{DescriptionError, ModelDescription};

/// A small valid document around the given variables and structure: an input `u` (1)
/// and an output `y` (2) come first.
fn doc(vars: &str, outputs: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{g}}">
  <CoSimulation modelIdentifier="M"/>
  <UnitDefinitions><Unit name="rad"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" min="-4" max="4" nominal="2"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="off" value="-1"/><Item name="on" value="5"/></Enumeration></SimpleType>
    <SimpleType name="Count"><Integer min="0"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
{vars}
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1"/>{outputs}</Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns></ModelStructure>
</fmiModelDescription>"#
    )
}

/// A document with one extra variable (index 3).
fn with_var(attrs: &str, ty: &str) -> String {
    doc(
        &format!(
            "    <ScalarVariable name=\"x\" valueReference=\"7\" {attrs}>{ty}</ScalarVariable>"
        ),
        "",
    )
}

fn line_of(xml: &str, needle: &str) -> u32 {
    let at = xml.find(needle).expect("needle in document");
    xml[..at].matches('\n').count() as u32 + 1
}

#[track_caller]
fn refused(xml: &str, element: &str, attribute: Option<&str>, needle: &str) -> DescriptionError {
    let e = ModelDescription::parse(xml).expect_err("must be refused");
    assert_eq!(e.element.as_deref(), Some(element), "{e}");
    assert_eq!(e.attribute.as_deref(), attribute, "{e}");
    assert!(e.line.is_some(), "{e}");
    assert!(!e.message.is_empty());
    let s = e.to_string();
    assert!(s.contains(needle), "{s:?} lacks {needle:?}");
    e
}

#[track_caller]
fn accepted(xml: &str) -> ModelDescription {
    ModelDescription::parse(xml).unwrap_or_else(|e| panic!("refused: {e}"))
}

#[test]
fn the_base_document_is_valid() {
    let md = accepted(&doc("", ""));
    assert_eq!(md.model_variables.len(), 2);
    assert!(md.warnings.is_empty(), "{:?}", md.warnings);
}

#[test]
fn fmi_version_must_be_2_0() {
    for v in ["1.0", "3.0", "2.0.1", ""] {
        let xml = doc("", "").replace("fmiVersion=\"2.0\"", &format!("fmiVersion=\"{v}\""));
        refused(
            &xml,
            "fmiModelDescription",
            Some("fmiVersion"),
            "not supported",
        );
    }
    let xml = doc("", "").replace("fmiVersion=\"2.0\"", "");
    refused(
        &xml,
        "fmiModelDescription",
        Some("fmiVersion"),
        "required attribute missing",
    );
}

#[test]
fn required_attributes() {
    let base = doc("", "");
    let cases = [
        ("modelName=\"M\"", "fmiModelDescription", "modelName"),
        ("guid=\"{g}\"", "fmiModelDescription", "guid"),
        ("modelIdentifier=\"M\"", "CoSimulation", "modelIdentifier"),
        ("<Unit name=\"rad\"/>", "Unit", "name"),
        ("name=\"u\" ", "ScalarVariable", "name"),
        ("valueReference=\"1\"", "ScalarVariable", "valueReference"),
        ("index=\"2\"", "Unknown", "index"),
        ("name=\"off\"", "Item", "name"),
        ("value=\"5\"", "Item", "value"),
    ];
    for (needle, element, attr) in cases {
        let replacement = if needle.starts_with("<Unit") {
            "<Unit/>"
        } else {
            ""
        };
        let xml = base.replacen(needle, replacement, 1);
        assert_ne!(xml, base, "{needle}");
        refused(&xml, element, Some(attr), "required attribute missing");
    }
}

#[test]
fn numbers_are_xs_double_and_name_the_value() {
    let xml = with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Real start=\"abc\"/>",
    );
    let e = refused(&xml, "Real", Some("start"), "not a number: \"abc\"");
    assert_eq!(
        e.to_string(),
        format!(
            "modelDescription.xml line {}, <Real> attribute start: not a number: \"abc\"",
            line_of(&xml, "start=\"abc\"")
        )
    );
    for bad in ["inf", "1,5", "0x1", ""] {
        let xml = with_var(
            "causality=\"parameter\" variability=\"fixed\"",
            &format!("<Real start=\"{bad}\"/>"),
        );
        refused(&xml, "Real", Some("start"), "not a number");
    }
    for (text, check) in [
        ("INF", f64::INFINITY),
        ("-INF", f64::NEG_INFINITY),
        (" 2.5e1 ", 25.0),
    ] {
        let md = accepted(&with_var(
            "causality=\"parameter\" variability=\"fixed\"",
            &format!("<Real start=\"{text}\"/>"),
        ));
        assert_eq!(md.variable("x").and_then(|v| v.start_real()), Some(check));
    }
    let md = accepted(&with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Real start=\"NaN\"/>",
    ));
    assert!(
        md.variable("x")
            .and_then(|v| v.start_real())
            .is_some_and(f64::is_nan)
    );
    assert_eq!(
        md.variable("x").and_then(|v| v.start_text()).as_deref(),
        Some("NaN")
    );
    let xml = with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Integer start=\"2147483648\"/>",
    );
    refused(&xml, "Integer", Some("start"), "not a 32-bit integer");
    let xml = doc("", "").replace("valueReference=\"0\"", "valueReference=\"-1\"");
    refused(
        &xml,
        "ScalarVariable",
        Some("valueReference"),
        "not an unsigned",
    );
}

#[test]
fn booleans_are_xs_boolean() {
    for (text, value) in [("1", true), ("0", false), ("true", true), ("false", false)] {
        let md = accepted(&with_var(
            "causality=\"parameter\" variability=\"fixed\"",
            &format!("<Boolean start=\"{text}\"/>"),
        ));
        assert_eq!(
            md.variable("x").and_then(|v| v.start_text()),
            Some(value.to_string())
        );
    }
    let xml = with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Boolean start=\"yes\"/>",
    );
    refused(&xml, "Boolean", Some("start"), "not a boolean");
    let xml = doc("", "").replace(
        "modelIdentifier=\"M\"",
        "modelIdentifier=\"M\" canInterpolateInputs=\"TRUE\"",
    );
    refused(
        &xml,
        "CoSimulation",
        Some("canInterpolateInputs"),
        "\"TRUE\"",
    );
}

#[test]
fn exactly_one_type_element() {
    let xml = with_var("", "<Real/><Integer/>");
    refused(&xml, "Integer", None, "exactly one");
    let xml = with_var("", "<Annotations/>");
    refused(&xml, "ScalarVariable", None, "no type element");
}

#[test]
fn unknown_enumerated_values_are_named() {
    let xml = with_var("causality=\"inputs\"", "<Real start=\"0\"/>");
    refused(&xml, "ScalarVariable", Some("causality"), "\"inputs\"");
    let xml = with_var("variability=\"sometimes\"", "<Real/>");
    refused(&xml, "ScalarVariable", Some("variability"), "\"sometimes\"");
    let xml = with_var("initial=\"guess\"", "<Real/>");
    refused(&xml, "ScalarVariable", Some("initial"), "\"guess\"");
    let xml = doc("", "").replace("guid=", "variableNamingConvention=\"tree\" guid=");
    refused(
        &xml,
        "fmiModelDescription",
        Some("variableNamingConvention"),
        "\"tree\"",
    );
    let xml = doc("", "").replace(
        "dependencies=\"1\"",
        "dependencies=\"1\" dependenciesKind=\"linear\"",
    );
    refused(&xml, "Unknown", Some("dependenciesKind"), "\"linear\"");
}

#[test]
fn illegal_causality_variability_is_refused() {
    let xml = with_var("causality=\"parameter\"", "<Real start=\"1\"/>");
    refused(
        &xml,
        "ScalarVariable",
        Some("causality"),
        "parameters are fixed or tunable",
    );
    let xml = with_var(
        "causality=\"input\" variability=\"constant\"",
        "<Real start=\"1\"/>",
    );
    refused(&xml, "ScalarVariable", Some("variability"), "illegal");
    let xml = with_var(
        "causality=\"independent\" variability=\"discrete\"",
        "<Real/>",
    );
    refused(&xml, "ScalarVariable", Some("variability"), "continuous");
}

#[test]
fn initial_must_be_allowed() {
    let xml = with_var(
        "causality=\"parameter\" variability=\"fixed\" initial=\"calculated\"",
        "<Real/>",
    );
    refused(&xml, "ScalarVariable", Some("initial"), "allowed: exact");
    let xml = with_var(
        "causality=\"input\" initial=\"exact\"",
        "<Real start=\"0\"/>",
    );
    refused(&xml, "ScalarVariable", Some("initial"), "must not be given");
    let md = accepted(&with_var(
        "causality=\"calculatedParameter\" variability=\"fixed\" initial=\"approx\"",
        "<Real start=\"1\"/>",
    ));
    assert_eq!(
        md.variable("x")
            .and_then(|v| v.initial)
            .map(|i| i.xml_name()),
        Some("approx")
    );
}

#[test]
fn start_required_and_forbidden() {
    for attrs in [
        "causality=\"input\"",
        "causality=\"parameter\" variability=\"fixed\"",
        "causality=\"output\" initial=\"exact\"",
        "variability=\"constant\"",
    ] {
        let xml = with_var(attrs, "<Real/>");
        refused(&xml, "Real", Some("start"), "needs a start value");
    }
    for attrs in [
        "causality=\"local\" initial=\"calculated\"",
        "causality=\"independent\"",
        "causality=\"calculatedParameter\" variability=\"fixed\"",
    ] {
        let xml = with_var(attrs, "<Integer start=\"1\"/>");
        let xml = if attrs.contains("independent") {
            xml.replace("Integer", "Real")
        } else {
            xml
        };
        // Forbidden by the standard but common in exported FMUs: accepted with a
        // warning naming the variable; the value is ignored.
        let md = accepted(&xml);
        assert!(
            md.warnings
                .iter()
                .any(|w| w.contains("has a start value") && w.contains("ignored")),
            "{attrs}: {:?}",
            md.warnings
        );
    }
    accepted(&with_var(
        "causality=\"local\" initial=\"approx\"",
        "<String start=\"\"/>",
    ));
}

#[test]
fn declared_types_are_resolved_by_kind() {
    let xml = with_var("", "<Real declaredType=\"Speed\"/>");
    refused(
        &xml,
        "Real",
        Some("declaredType"),
        "no <SimpleType> named \"Speed\"",
    );
    let xml = with_var("", "<Real declaredType=\"Count\"/>");
    refused(
        &xml,
        "Real",
        Some("declaredType"),
        "is a Real but type \"Count\" is a Integer",
    );
    let xml = with_var(
        "causality=\"input\" variability=\"discrete\"",
        "<Enumeration start=\"5\"/>",
    );
    refused(
        &xml,
        "Enumeration",
        Some("declaredType"),
        "needs a declaredType",
    );
    let md = accepted(&with_var("", "<Real declaredType=\"Angle\" max=\"3\"/>"));
    let x = md.variable("x").expect("x");
    assert_eq!(
        (x.unit(), x.quantity(), x.nominal()),
        (Some("rad"), Some("Angle"), Some(2.0))
    );
    assert_eq!((x.min(), x.max()), (Some(-4.0), Some(3.0)), "own max wins");
    let md = accepted(&with_var(
        "causality=\"input\" variability=\"discrete\"",
        "<Enumeration declaredType=\"Mode\" start=\"5\"/>",
    ));
    let x = md.variable("x").expect("x");
    assert_eq!((x.min(), x.max()), (Some(-1.0), Some(5.0)));
    let md = accepted(&with_var(
        "causality=\"input\" variability=\"discrete\"",
        "<Integer declaredType=\"Count\" start=\"3\"/>",
    ));
    assert_eq!(md.variable("x").and_then(|v| v.min()), Some(0.0));
}

#[test]
fn soft_issues_are_warnings_not_errors() {
    let md = accepted(&with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Real min=\"2\" max=\"1\" start=\"5\" unit=\"furlong\"/>",
    ));
    assert_eq!(md.warnings.len(), 3, "{:?}", md.warnings);
    assert!(md.warnings.iter().any(|w| w.contains("min 2 > max 1")));
    assert!(md.warnings.iter().any(|w| w.contains("outside")));
    assert!(md.warnings.iter().any(|w| w.contains("\"furlong\"")));
    let line = line_of(&md_text_of_x(), "min=\"2\"");
    assert!(
        md.warnings[0].starts_with(&format!("line {line}:")),
        "{:?}",
        md.warnings
    );
}

fn md_text_of_x() -> String {
    with_var(
        "causality=\"parameter\" variability=\"fixed\"",
        "<Real min=\"2\" max=\"1\" start=\"5\" unit=\"furlong\"/>",
    )
}

#[test]
fn duplicate_names_are_refused_but_aliases_are_not() {
    let xml = doc(
        "    <ScalarVariable name=\"u\" valueReference=\"9\"><Real/></ScalarVariable>",
        "",
    );
    let e = refused(
        &xml,
        "ScalarVariable",
        Some("name"),
        "duplicate variable name \"u\"",
    );
    assert_eq!(e.line, Some(line_of(&xml, "valueReference=\"9\"")));
    let xml = doc(
        "    <ScalarVariable name=\"y_alias\" valueReference=\"1\" causality=\"output\"><Real/></ScalarVariable>",
        "<Unknown index=\"3\"/>",
    );
    let md = accepted(&xml);
    assert_eq!(md.variable("y_alias").map(|v| v.value_reference), Some(1));
}

#[test]
fn unknown_indices_and_dependencies_are_checked() {
    let base = doc("", "");
    for (from, to, attr, needle) in [
        ("index=\"2\"", "index=\"0\"", "index", "not in 1..=2"),
        ("index=\"2\"", "index=\"3\"", "index", "not in 1..=2"),
        (
            "dependencies=\"1\"",
            "dependencies=\"1 3\"",
            "dependencies",
            "index 3 is not in 1..=2",
        ),
        (
            "dependencies=\"1\"",
            "dependencies=\"1 x\"",
            "dependencies",
            "not a list",
        ),
        (
            "dependencies=\"1\"",
            "dependencies=\"1\" dependenciesKind=\"fixed constant\"",
            "dependenciesKind",
            "has 2 entries but dependencies has 1",
        ),
        (
            "dependencies=\"1\"",
            "dependenciesKind=\"fixed\"",
            "dependenciesKind",
            "without dependencies",
        ),
    ] {
        refused(&base.replace(from, to), "Unknown", Some(attr), needle);
    }
    let xml = base.replace(
        "<Unknown index=\"2\" dependencies=\"1\"/>",
        "<Unknown index=\"2\"/><Unknown index=\"2\"/>",
    );
    refused(&xml, "Unknown", Some("index"), "listed twice");
}

#[test]
fn outputs_list_exactly_the_outputs() {
    let xml = doc(
        "    <ScalarVariable name=\"z\" valueReference=\"3\" causality=\"output\"><Real/></ScalarVariable>",
        "",
    );
    let e = refused(
        &xml,
        "Outputs",
        None,
        "output variable \"z\" (index 3) is missing",
    );
    assert_eq!(e.line, Some(line_of(&xml, "<Outputs>")));
    let xml = doc("", "<Unknown index=\"1\"/>");
    refused(
        &xml,
        "Unknown",
        Some("index"),
        "(\"u\") whose causality is input",
    );
    let xml = doc("", "").replace(
        "<Outputs><Unknown index=\"2\" dependencies=\"1\"/></Outputs>",
        "",
    );
    refused(&xml, "ModelStructure", None, "\"y\"");
}

#[test]
fn derivatives_must_be_derivatives() {
    let xml = doc("", "").replace(
        "</Outputs>",
        "</Outputs><Derivatives><Unknown index=\"1\"/></Derivatives>",
    );
    refused(
        &xml,
        "Unknown",
        Some("index"),
        "not a Real with a derivative attribute",
    );
    let xml = with_var("", "<Real derivative=\"9\"/>");
    refused(&xml, "Real", Some("derivative"), "index 9 is not in 1..=3");
    let xml = with_var("", "<Real derivative=\"3\"/>");
    refused(&xml, "Real", Some("derivative"), "its own derivative");
}

#[test]
fn one_real_independent_variable() {
    let xml = doc(
        "    <ScalarVariable name=\"t\" valueReference=\"8\" causality=\"independent\"><Real/></ScalarVariable>\n    <ScalarVariable name=\"t2\" valueReference=\"9\" causality=\"independent\"><Real/></ScalarVariable>",
        "",
    );
    refused(
        &xml,
        "ScalarVariable",
        Some("causality"),
        "second independent",
    );
    let xml = with_var("causality=\"independent\"", "<Integer/>");
    refused(&xml, "ScalarVariable", Some("causality"), "must be a Real");
}

#[test]
fn an_interface_is_required_but_model_exchange_alone_is_read() {
    let xml = doc("", "").replace("<CoSimulation modelIdentifier=\"M\"/>", "");
    refused(
        &xml,
        "fmiModelDescription",
        None,
        "neither <CoSimulation> nor <ModelExchange>",
    );
    let md = accepted(&doc("", "").replace("<CoSimulation", "<ModelExchange"));
    assert!(md.co_simulation.is_none() && md.model_exchange.is_some());
    let xml = doc("", "").replace(
        "<CoSimulation modelIdentifier=\"M\"/>",
        "<CoSimulation modelIdentifier=\"M\"/><CoSimulation modelIdentifier=\"N\"/>",
    );
    refused(&xml, "CoSimulation", None, "more than once");
}

#[test]
fn unknown_elements_and_attributes_are_skipped() {
    let xml = doc("", "")
        .replace("<ModelVariables>", "<VendorAnnotations><Tool name=\"t\"><x a=\"1\"/></Tool></VendorAnnotations><Extra/><ModelVariables>")
        .replace("<Real/>", "<Real vendor:attr=\"1\" xmlns:vendor=\"urn:v\"/><Annotations><Tool name=\"t\"/></Annotations>");
    let md = accepted(&xml);
    assert_eq!(md.model_variables.len(), 2);
}

#[test]
fn missing_sections_are_named() {
    let xml = doc("", "")
        .replace("<ModelStructure>", "<X>")
        .replace("</ModelStructure>", "</X>");
    refused(
        &xml,
        "fmiModelDescription",
        None,
        "<ModelStructure> is missing",
    );
    let xml = "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"M\" guid=\"g\"><CoSimulation modelIdentifier=\"M\"/></fmiModelDescription>";
    refused(
        xml,
        "fmiModelDescription",
        None,
        "<ModelVariables> is missing",
    );
    refused(
        "<fmuDescription/>",
        "fmuDescription",
        None,
        "not <fmiModelDescription>",
    );
}
