//! The SSP reader: an SSP in the style other tools export (a sub-system, system
//! connectors, suppressUnitConversion, parameter bindings with a prefix and a parameter
//! mapping), the `.ssp` archive, `--parameter-set` and `--set`, and every refusal with the
//! element and line it names. The FMUs' model descriptions come from the committed
//! modelDescription/*.xml (and a small model with units), so no FMU needs to be built.

use std::io::Write;
use std::path::Path;

use cosim::ssp::{self, SspSystem};
use cosim::system::{Node, Overrides, SystemError, Value};

mod common;
use common::{FOREIGN_SSD, loader};

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
    xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
    name="model" version="1.0">
"#;

/// The foreign-style SSD of `tests/data/foreign.ssd` (see [`common::FOREIGN_SSD`]).
fn foreign() -> String {
    FOREIGN_SSD.to_owned()
}

/// A folder with the SSD, the (empty) FMU files and the .ssv files.
fn folder(ssd: &str, extra: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = common::stub_package();
    for (name, text) in extra {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    std::fs::write(dir.path().join("SystemStructure.ssd"), ssd).unwrap();
    dir
}

fn load(dir: &Path, set: Option<&str>, ov: &Overrides) -> Result<SspSystem, SystemError> {
    ssp::load(&dir.join("SystemStructure.ssd"), set, ov, &loader)
}

fn param(sys: &SspSystem, comp: &str, var: &str) -> Option<Value> {
    let c = sys.components.iter().find(|c| c.name == comp)?;
    let pos = c.info.position(var)?;
    c.parameters
        .iter()
        .find(|(p, _)| *p == pos)
        .map(|(_, v)| v.clone())
}

fn connection_names(sys: &SspSystem) -> Vec<String> {
    sys.connections
        .iter()
        .map(|c| {
            format!(
                "{} -> {}",
                sys.node_name(c.from),
                sys.node_name(Node::Fmu {
                    comp: c.to_comp,
                    var: c.to_var
                })
            )
        })
        .collect()
}

#[test]
fn a_foreign_style_ssp_with_a_sub_system_and_a_parameter_mapping() {
    let dir = folder(&foreign(), &[]);
    let sys = load(dir.path(), None, &Overrides::default()).unwrap();
    assert_eq!(sys.name, "model");
    assert_eq!(
        (sys.start, sys.stop, sys.step, sys.n_steps),
        (1.0, 3.0, 0.05, 40)
    );
    let names: Vec<&str> = sys.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["ArmPlant", "PrcController"]);
    let mut conns = connection_names(&sys);
    conns.sort();
    assert_eq!(
        conns,
        [
            "ArmPlant.y1 -> PrcController.y1",
            "ArmPlant.y2 -> PrcController.y2",
            "PrcController.u1 -> ArmPlant.u1",
            "PrcController.u2 -> ArmPlant.u2",
        ]
    );
    // The mapping renamed and transformed: rob = 5000·2 + 1.
    assert_eq!(
        param(&sys, "PrcController", "rob"),
        Some(Value::Real(10001.0))
    );
    // An integer-valued ssv:Real into a Real.
    assert_eq!(param(&sys, "ArmPlant", "gain1"), Some(Value::Real(3.0)));
    assert_eq!(param(&sys, "PrcController", "Np"), Some(Value::Integer(25)));
    assert_eq!(
        param(&sys, "PrcController", "harmonics"),
        Some(Value::Integer(3))
    );
    // Every output is recorded.
    assert_eq!(sys.record.len(), 2 + 7);

    // Without the outer connection nothing drives the sub-system's input y1_in.
    let open = foreign().replace(
        "<ssd:Connection startElement=\"loop\" startConnector=\"y1_out\" endElement=\"loop\" endConnector=\"y1_in\"/>",
        "",
    );
    let dir = folder(&open, &[]);
    let e = load(dir.path(), None, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("<ssd:Connection>: the connection reaches connector \"y1_in\" of system \"loop\", and nothing drives it"),
        "{e}"
    );
}

fn table1_ssd(bound: &str) -> String {
    format!(
        r#"{HEAD}  <ssd:System name="ArmPrc">
    <ssd:ParameterBindings><ssd:ParameterBinding source="{bound}"/></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="ArmPlant" source="resources/ArmPlant.fmu">
        <ssd:Connectors><ssd:Connector name="u1" kind="input"/><ssd:Connector name="y1" kind="output"/></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="PrcController" source="resources/PrcController.fmu">
        <ssd:Connectors><ssd:Connector name="y1" kind="input"/><ssd:Connector name="u1" kind="output"/></ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="inner"><ssv:Parameters>
            <ssv:Parameter name="rc"><ssv:Real value="0.2"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="ArmPlant" startConnector="y1" endElement="PrcController" endConnector="y1"/>
      <ssd:Connection startElement="PrcController" startConnector="u1" endElement="ArmPlant" endConnector="u1"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment stopTime="60"/>
</ssd:SystemStructureDescription>
"#
    )
}

fn set_file(name: &str, params: &[(&str, &str, &str)]) -> String {
    let mut s = format!(
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{name}\"><ssv:Parameters>\n"
    );
    for (n, ty, v) in params {
        s += &format!("<ssv:Parameter name=\"{n}\"><ssv:{ty} value=\"{v}\"/></ssv:Parameter>\n");
    }
    s + "</ssv:Parameters></ssv:ParameterSet>\n"
}

#[test]
fn parameter_sets_set_and_their_order() {
    let t1 = set_file(
        "Table1",
        &[
            ("PrcController.rob", "Real", "1e4"),
            ("PrcController.rc", "Real", "0.1"),
            ("PrcController.harmonics", "Integer", "2"),
        ],
    );
    let robust = set_file("robust", &[("PrcController.harmonics", "Integer", "40")]);
    let dir = folder(
        &table1_ssd("resources/t1.ssv"),
        &[("resources/t1.ssv", &t1), ("resources/robust.ssv", &robust)],
    );
    let ov = Overrides::default();
    let sys = load(dir.path(), None, &ov).unwrap();
    assert_eq!(param(&sys, "PrcController", "rob"), Some(Value::Real(1e4)));
    assert_eq!(
        param(&sys, "PrcController", "harmonics"),
        Some(Value::Integer(2))
    );
    // The component's own binding comes after the system's: it wins.
    assert_eq!(param(&sys, "PrcController", "rc"), Some(Value::Real(0.2)));
    // --parameter-set replaces the top-level system's bindings (by name or file stem) ...
    for name in ["robust", "t1"] {
        let sys = load(dir.path(), Some(name), &ov).unwrap();
        let want = if name == "robust" { 40 } else { 2 };
        assert_eq!(
            param(&sys, "PrcController", "harmonics"),
            Some(Value::Integer(want))
        );
        assert_eq!(param(&sys, "PrcController", "rc"), Some(Value::Real(0.2)));
        assert_eq!(param(&sys, "PrcController", "rob").is_some(), name == "t1");
    }
    // ... and --set, --stop-time, --step apply on top of everything.
    let ov = Overrides {
        stop: Some(2.0),
        step: Some(0.1),
        set: vec![
            "PrcController.rc=0.3".into(),
            "PrcController.harmonics=7".into(),
        ],
    };
    let sys = load(dir.path(), Some("robust"), &ov).unwrap();
    assert_eq!(param(&sys, "PrcController", "rc"), Some(Value::Real(0.3)));
    assert_eq!(
        param(&sys, "PrcController", "harmonics"),
        Some(Value::Integer(7))
    );
    assert_eq!((sys.stop, sys.step, sys.n_steps), (2.0, 0.1, 20));
    let e = load(dir.path(), Some("fast"), &Overrides::default()).unwrap_err();
    assert!(e.problems[0].contains("--parameter-set fast: no parameter set of that name in the package's resources/ (sets: ctrl (resources/ctrl set.ssv), robust (resources/robust.ssv), Table1 (resources/t1.ssv))"), "{e}");
}

fn zip(dir: &Path, out: &Path, names: &[&str]) {
    let f = std::fs::File::create(out).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let o = zip::write::SimpleFileOptions::default();
    for n in names {
        z.start_file(*n, o).unwrap();
        z.write_all(&std::fs::read(dir.join(n.trim_start_matches("../"))).unwrap_or_default())
            .unwrap();
    }
    z.finish().unwrap();
}

#[test]
fn an_ssp_archive_is_extracted_for_as_long_as_the_system_lives() {
    let t1 = set_file("Table1", &[("PrcController.rob", "Real", "1e5")]);
    let dir = folder(
        &table1_ssd("resources/t1.ssv"),
        &[("resources/t1.ssv", &t1)],
    );
    let ssp_path = dir.path().join("loop.ssp");
    let files = [
        "SystemStructure.ssd",
        "resources/t1.ssv",
        "resources/ArmPlant.fmu",
        "resources/PrcController.fmu",
    ];
    zip(dir.path(), &ssp_path, &files);
    let sys = ssp::load(&ssp_path, None, &Overrides::default(), &loader).unwrap();
    assert_eq!(param(&sys, "PrcController", "rob"), Some(Value::Real(1e5)));
    let fmu = sys.components[0].fmu.clone();
    assert!(
        fmu.starts_with(&sys.folder) && fmu.is_file(),
        "{}",
        fmu.display()
    );
    let folder = sys.folder.clone();
    let (system, guard) = sys.into_parts();
    drop(system);
    assert!(folder.is_dir());
    drop(guard);
    assert!(!folder.exists(), "the extraction is removed");

    // A source outside the package is refused.
    let ssd = table1_ssd("resources/t1.ssv").replace("resources/ArmPlant.fmu", "../ArmPlant.fmu");
    std::fs::write(dir.path().join("SystemStructure.ssd"), ssd).unwrap();
    zip(dir.path(), &ssp_path, &files);
    let e = ssp::load(&ssp_path, None, &Overrides::default(), &loader).unwrap_err();
    assert!(e.to_string().contains("SystemStructure.ssd:11: <ssd:Component>: \"../ArmPlant.fmu\": leaves the package (\"..\")"), "{e}");
    // An archive without an SSD.
    zip(dir.path(), &ssp_path, &files[1..]);
    let e = ssp::load(&ssp_path, None, &Overrides::default(), &loader).unwrap_err();
    assert!(
        e.to_string()
            .contains("the archive has no SystemStructure.ssd at its root"),
        "{e}"
    );
}

/// `(find, replace)` on the Table 1 SSD, then the problem expected (line, text).
fn refused(find: &str, replace: &str, line: u32, text: &str) {
    let t1 = set_file("Table1", &[("PrcController.rob", "Real", "1e4")]);
    let ssd = table1_ssd("resources/t1.ssv");
    assert!(ssd.contains(find), "{find}");
    let ssd = ssd.replacen(find, replace, 1);
    let dir = folder(&ssd, &[("resources/t1.ssv", &t1)]);
    let e = load(dir.path(), None, &Overrides::default()).unwrap_err();
    let want = if line == 0 {
        text.to_owned()
    } else {
        format!("SystemStructure.ssd:{line}: {text}")
    };
    assert!(
        e.problems.iter().any(|p| p.contains(&want)),
        "expected `{want}` in:\n{e}"
    );
}

#[test]
fn what_is_refused_names_the_element_and_the_line() {
    let conn = "<ssd:Connection startElement=\"ArmPlant\" startConnector=\"y1\" endElement=\"PrcController\" endConnector=\"y1\"/>";
    refused(
        conn,
        &conn.replace(
            "/>",
            "><ssc:LinearTransformation factor=\"2\"/></ssd:Connection>",
        ),
        24,
        "<ssc:LinearTransformation>: a linear transformation (factor 2, offset 0) on a connection is not supported",
    );
    refused(
        conn,
        &conn.replace(
            "/>",
            "><ssc:IntegerMappingTransformation/></ssd:Connection>",
        ),
        24,
        "<ssc:IntegerMappingTransformation>: transformations on connections are not supported",
    );
    refused(
        conn,
        &conn.replace("endConnector=\"y1\"", "endConnector=\"y9\""),
        24,
        "<ssd:Connection>: component \"PrcController\" has no connector named \"y9\" (connectors: y1, u1)",
    );
    refused(
        conn,
        &conn.replace("endElement=\"PrcController\"", "endElement=\"Ctrl\""),
        24,
        "<ssd:Connection>: system \"ArmPrc\" has no element named \"Ctrl\" (elements: ArmPlant, PrcController)",
    );
    // A validation problem of the system lands on the connection's line too.
    refused(
        conn,
        &conn.replace("startConnector=\"y1\"", "startConnector=\"u1\""),
        24,
        "<ssd:Connection>: ArmPlant.u1 is an input: a connection must start at an output",
    );
    refused(
        "<ssd:Elements>",
        "<ssd:Elements><ssd:SignalDictionaryReference name=\"d\" dictionary=\"x\"/>",
        10,
        "<ssd:SignalDictionaryReference>: signal dictionaries are not supported",
    );
    refused(
        "source=\"resources/ArmPlant.fmu\"",
        "source=\"resources/ArmPlant.ssp\" type=\"application/x-ssp-package\"",
        11,
        "<ssd:Component>: component \"ArmPlant\": type=\"application/x-ssp-package\" is not supported",
    );
    refused(
        "source=\"resources/ArmPlant.fmu\"",
        "source=\"resources/ArmPlant.fmu\" implementation=\"ModelExchange\"",
        11,
        "<ssd:Component>: component \"ArmPlant\": implementation=\"ModelExchange\": cosim runs co-simulation FMUs only",
    );
    refused(
        "source=\"resources/ArmPlant.fmu\"",
        "source=\"resources/Nothing.fmu\"",
        11,
        "<ssd:Component>: \"resources/Nothing.fmu\": no such file in the package",
    );
    refused(
        "<ssd:Connector name=\"u1\" kind=\"input\"/>",
        "<ssd:Connector name=\"u1\" kind=\"output\"/>",
        12,
        "<ssd:Connector>: connector ArmPlant.u1 is kind=\"output\", but the FMU's variable is causality=\"input\"",
    );
    refused(
        "<ssd:Connector name=\"u1\" kind=\"input\"/>",
        "<ssd:Connector name=\"u1\" kind=\"input\"><ssc:Integer/></ssd:Connector>",
        12,
        "<ssd:Connector>: connector ArmPlant.u1 is declared Integer, but the FMU's variable is Real",
    );
    refused(
        "<ssd:Connector name=\"u1\" kind=\"input\"/>",
        "<ssd:Connector name=\"u1\" kind=\"input\"/><ssd:Connector name=\"u7\" kind=\"input\"/>",
        12,
        "<ssd:Connector>: ArmPlant has no variable \"u7\" (connectors name FMU variables)",
    );
    refused(
        "<ssd:DefaultExperiment stopTime=\"60\"/>",
        "<ssd:DefaultExperiment stopTime=\"soon\"/><ssd:Bogus/>",
        28,
        "<ssd:DefaultExperiment>: stopTime=\"soon\" is not an xs:double",
    );
    refused(
        "<ssd:DefaultExperiment stopTime=\"60\"/>",
        "<ssd:Bogus/>",
        28,
        "<ssd:Bogus>: ssd:Bogus in ssd:SystemStructureDescription is not supported by this reader",
    );
    refused(
        "<ssd:ParameterBinding source=\"resources/t1.ssv\"/>",
        "<ssd:ParameterBinding source=\"resources/t1.ssv\" sourceBase=\"component\"/>",
        9,
        "<ssd:ParameterBinding>: sourceBase=\"component\" is not supported",
    );
    refused(
        "<ssv:Real value=\"0.2\"/>",
        "<ssv:Enumeration value=\"fast\"/>",
        18,
        "<ssv:Enumeration>: parameter \"rc\": ssv:Enumeration values are not supported",
    );
    // A parameter of the wrong type lands on its ssv:Parameter.
    refused(
        "<ssv:Real value=\"0.2\"/>",
        "<ssv:Boolean value=\"true\"/>",
        18,
        "<ssv:Parameter>: PrcController.rc is a Real, got a boolean",
    );
    refused(
        "version=\"1.0\">\n  <ssd:System",
        "version=\"2.0\">\n  <ssd:System",
        2,
        "<ssd:SystemStructureDescription>: version=\"2.0\": this reader reads SSP 1.0 and 1.1",
    );
    refused(
        "<ssd:System name=\"ArmPrc\">",
        "<ssd:System name=\"ArmPrc\"><ssd:Connectors>",
        0,
        "not well-formed XML",
    );
}

#[test]
fn units_are_not_converted() {
    let ssd = format!(
        r#"{HEAD}  <ssd:System name="s">
    <ssd:Elements>
      <ssd:Component name="A" source="resources/Gain.fmu"><ssd:Connectors><ssd:Connector name="y" kind="output"/></ssd:Connectors></ssd:Component>
      <ssd:Component name="B" source="resources/Gain.fmu"><ssd:Connectors><ssd:Connector name="u" kind="input"/></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
          <ssv:Parameter name="k"><ssv:Real value="2" unit="rad"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections><ssd:Connection startElement="A" startConnector="y" endElement="B" endConnector="u"/></ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
    );
    let dir = folder(&ssd, &[]);
    let ov = Overrides {
        stop: Some(1.0),
        ..Overrides::default()
    };
    let e = load(dir.path(), None, &ov).unwrap_err().to_string();
    assert!(e.contains("SystemStructure.ssd:17: <ssd:Connection>: A.y is in deg and B.u in rad: cosim converts no units; set suppressUnitConversion=\"true\""), "{e}");
    assert!(e.contains("SystemStructure.ssd:13: <ssv:Parameter>: B.k is in deg, the parameter in rad: cosim converts no units"), "{e}");
    // Suppressed (and the parameter in the FMU's unit): accepted; the step is the FMU's.
    let ssd = ssd
        .replace(
            "endConnector=\"u\"",
            "endConnector=\"u\" suppressUnitConversion=\"true\"",
        )
        .replace("unit=\"rad\"", "unit=\"deg\"");
    let dir = folder(&ssd, &[]);
    let sys = load(dir.path(), None, &ov).unwrap();
    assert_eq!((sys.step, sys.n_steps), (0.05, 20));
    assert_eq!(param(&sys, "B", "k"), Some(Value::Real(2.0)));
    // Without a stop time anywhere.
    let e = load(dir.path(), None, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no stop time: the SSD has no ssd:DefaultExperiment stopTime; give --stop-time"),
        "{e}"
    );
}
