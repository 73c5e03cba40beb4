//! `target/fmu/ArmPrc.ssp`: the closed loop (ArmPlant + PrcController) as an SSP 1.0
//! package (System Structure and Parameterization), for any tool that imports SSP.
//!
//! The archive holds `SystemStructure.ssd` (both components, their connectors, the four
//! connections of the loop, the default experiment 0 … 60 s), the two FMUs in
//! `resources/`, and two parameter sets of the controller: `resources/Table1.ssv` (the
//! paper's Table 1: the FMU's own defaults, read from its model description) and
//! `resources/robust.ssv` (Table 1 with the PrcController parameters of
//! `systems/robust.toml`). The SSD binds `Table1.ssv` to the top-level system; the robust
//! set is there to be chosen (`cosim run ArmPrc.ssp --parameter-set robust`, or fmpy's
//! `read_ssv` + `simulate_ssp(parameter_set=...)`).
//!
//! Boolean parameters at their defaults are left out of the sets, and a set may only
//! switch a Boolean on: fmpy's SSP master sets a Boolean from its text as
//! `value != 0.0`, which is true for `"false"` too, so only `true` means the same to every
//! reader. The XML is written with
//! `quick-xml`; the archive is as deterministic as the FMUs' (sorted entries, fixed
//! timestamps).

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cosim::model::{ModelInfo, VarType};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};

use crate::package::zip_dir;

/// The archive's file name (in the packaging folder).
pub const SSP_FILE: &str = "ArmPrc.ssp";

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// The PrcController parameters of the sets (Table 1 of the paper and the observer
/// options the robust configuration changes), in this order.
pub const SET_PARAMETERS: &[&str] = &[
    "Ts",
    "Np",
    "Nc",
    "rc",
    "rob",
    "period",
    "harmonics",
    "internal_model",
    "observer_weighting",
    "weight_exponent",
    "reference_source",
];

/// One connector of a component: a variable that a connection uses or that a user reads.
const ARM_CONNECTORS: &[&str] = &["u1", "u2", "y1", "y2"];
const PRC_CONNECTORS: &[&str] = &[
    "y1",
    "y2",
    "u1",
    "u2",
    "r1",
    "r2",
    "mu1",
    "mu2",
    "qp_status",
];

/// The loop: (from component, variable, to component, variable).
pub const CONNECTIONS: &[(&str, &str, &str, &str)] = &[
    ("ArmPlant", "y1", "PrcController", "y1"),
    ("ArmPlant", "y2", "PrcController", "y2"),
    ("PrcController", "u1", "ArmPlant", "u1"),
    ("PrcController", "u2", "ArmPlant", "u2"),
];

/// A typed parameter value, written as its SSV element.
#[derive(Clone, Debug, PartialEq)]
pub enum SetValue {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i64),
    /// `ssv:Boolean` (only `true` is written; see the module documentation).
    Boolean(bool),
}

/// A named parameter set of PrcController parameters.
#[derive(Clone, Debug)]
pub struct ParameterSet {
    /// `name` of the `ssv:ParameterSet` (also the file stem).
    pub name: String,
    /// What it is.
    pub description: String,
    /// (variable, value), in [`SET_PARAMETERS`] order.
    pub values: Vec<(String, SetValue)>,
}

/// Table 1: the start values of [`SET_PARAMETERS`] in PrcController's model description.
pub fn table1(controller: &ModelInfo) -> Result<ParameterSet> {
    let mut values = Vec::new();
    for &name in SET_PARAMETERS {
        let v = controller
            .var(name)
            .with_context(|| format!("PrcController has no parameter {name}"))?;
        let start = v
            .start
            .as_deref()
            .with_context(|| format!("PrcController.{name} has no start value"))?;
        let value = match v.ty {
            VarType::Real => SetValue::Real(start.trim().parse()?),
            VarType::Integer => SetValue::Integer(start.trim().parse()?),
            other => bail!("PrcController.{name} is {other}: only Real and Integer are written"),
        };
        values.push((name.to_owned(), value));
    }
    Ok(ParameterSet {
        name: "Table1".into(),
        description: "Table 1 of the paper: the PrcController defaults".into(),
        values,
    })
}

/// Table 1 with the PrcController parameters of a system file (`systems/robust.toml`).
pub fn from_system_file(base: &ParameterSet, name: &str, toml_text: &str) -> Result<ParameterSet> {
    let doc: toml::Table = toml::from_str(toml_text)?;
    let params = doc
        .get("components")
        .and_then(|c| c.as_array())
        .into_iter()
        .flatten()
        .filter_map(|c| c.as_table())
        .find(|c| c.get("name").and_then(|n| n.as_str()) == Some("PrcController"))
        .and_then(|c| c.get("parameters"))
        .and_then(|p| p.as_table())
        .context("the system file has no PrcController parameters")?;
    let mut set = base.clone();
    set.name = name.to_owned();
    set.description = "The recommended robust configuration (systems/robust.toml)".into();
    for (k, v) in params {
        let value = match v {
            toml::Value::Float(x) => SetValue::Real(*x),
            toml::Value::Integer(i) => SetValue::Integer(*i),
            toml::Value::Boolean(true) => SetValue::Boolean(true),
            other => bail!(
                "PrcController.{k} = {other}: only numbers and `true` are written (fmpy's SSP master reads every Boolean as true)"
            ),
        };
        // A Real parameter given as an integer stays a Real.
        let value = match (set.values.iter().find(|(n, _)| n == k), value) {
            (Some((_, SetValue::Real(_))), SetValue::Integer(i)) => SetValue::Real(i as f64),
            (_, v) => v,
        };
        match set.values.iter_mut().find(|(n, _)| n == k) {
            Some(slot) => slot.1 = value,
            None => set.values.push((k.clone(), value)),
        }
    }
    Ok(set)
}

fn decl(w: &mut Writer<Vec<u8>>) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
}

fn real_text(x: f64) -> String {
    // Shortest text that reads back to the same f64 (xs:double accepts it).
    format!("{x:?}")
}

/// The `.ssv` file of a parameter set; names are `PrcController.<variable>` (bound to
/// the top-level system).
pub fn ssv_xml(set: &ParameterSet) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    decl(&mut w)?;
    w.create_element("ssv:ParameterSet")
        .with_attributes([
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssv", NS_SSV),
            ("version", "1.0"),
            ("name", set.name.as_str()),
            ("description", set.description.as_str()),
            ("generationTool", generation_tool().as_str()),
        ])
        .write_inner_content(|w| {
            w.create_element("ssv:Parameters")
                .write_inner_content(|w| {
                    for (name, value) in &set.values {
                        let full = format!("PrcController.{name}");
                        w.create_element("ssv:Parameter")
                            .with_attribute(("name", full.as_str()))
                            .write_inner_content(|w| {
                                let (tag, text) = match value {
                                    SetValue::Real(x) => ("ssv:Real", real_text(*x)),
                                    SetValue::Integer(i) => ("ssv:Integer", i.to_string()),
                                    SetValue::Boolean(b) => ("ssv:Boolean", b.to_string()),
                                };
                                w.create_element(tag)
                                    .with_attribute(("value", text.as_str()))
                                    .write_empty()?;
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            Ok(())
        })?;
    let mut out = w.into_inner();
    out.push(b'\n');
    Ok(out)
}

fn generation_tool() -> String {
    format!("prc-fmu {}", env!("CARGO_PKG_VERSION"))
}

fn type_tag(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "ssc:Real",
        VarType::Integer => "ssc:Integer",
        VarType::Boolean => "ssc:Boolean",
        VarType::String => "ssc:String",
        VarType::Enumeration => "ssc:Enumeration",
    }
}

fn connectors(
    w: &mut Writer<Vec<u8>>,
    comp: &str,
    info: &ModelInfo,
    names: &[&str],
) -> io::Result<()> {
    w.create_element("ssd:Connectors")
        .write_inner_content(|w| {
            for &name in names {
                let v = info.var(name).ok_or_else(|| {
                    io::Error::other(format!("{comp} has no variable {name} for a connector"))
                })?;
                let kind = v.causality.to_string();
                w.create_element("ssd:Connector")
                    .with_attributes([("name", name), ("kind", kind.as_str())])
                    .write_inner_content(|w| {
                        w.create_element(type_tag(v.ty)).write_empty()?;
                        Ok(())
                    })?;
            }
            Ok(())
        })?;
    Ok(())
}

/// `SystemStructure.ssd`: the loop, the binding of `bound` (a file in `resources/`), the
/// default experiment.
pub fn ssd_xml(plant: &ModelInfo, controller: &ModelInfo, bound: &str) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    decl(&mut w)?;
    let tool = generation_tool();
    w.create_element("ssd:SystemStructureDescription")
        .with_attributes([
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssd", NS_SSD),
            ("version", "1.0"),
            ("name", "ArmPrc"),
            (
                "description",
                "Two-joint robot arm in closed loop with the predictive repetitive controller",
            ),
            ("generationTool", tool.as_str()),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:System")
                .with_attribute(("name", "ArmPrc"))
                .write_inner_content(|w| {
                    w.create_element("ssd:ParameterBindings")
                        .write_inner_content(|w| {
                            let src = format!("resources/{bound}");
                            w.create_element("ssd:ParameterBinding")
                                .with_attribute(("source", src.as_str()))
                                .write_empty()?;
                            Ok(())
                        })?;
                    w.create_element("ssd:Elements").write_inner_content(|w| {
                        for (name, info, conns) in [
                            ("ArmPlant", plant, ARM_CONNECTORS),
                            ("PrcController", controller, PRC_CONNECTORS),
                        ] {
                            let src = format!("resources/{name}.fmu");
                            w.create_element("ssd:Component")
                                .with_attributes([
                                    ("name", name),
                                    ("type", "application/x-fmu-sharedlibrary"),
                                    ("source", src.as_str()),
                                ])
                                .write_inner_content(|w| connectors(w, name, info, conns))?;
                        }
                        Ok(())
                    })?;
                    w.create_element("ssd:Connections")
                        .write_inner_content(|w| {
                            for &(a, ac, b, bc) in CONNECTIONS {
                                w.create_element("ssd:Connection")
                                    .with_attributes([
                                        ("startElement", a),
                                        ("startConnector", ac),
                                        ("endElement", b),
                                        ("endConnector", bc),
                                    ])
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                    Ok(())
                })?;
            w.create_element("ssd:DefaultExperiment")
                .with_attributes([("startTime", "0.0"), ("stopTime", "60.0")])
                .write_empty()?;
            Ok(())
        })?;
    let mut out = w.into_inner();
    out.push(b'\n');
    Ok(out)
}

/// Write `out_dir/ArmPrc.ssp` from the packaged FMUs in `out_dir` and the robust
/// configuration in `root/systems/robust.toml`.
pub fn write_ssp(root: &Path, out_dir: &Path) -> Result<PathBuf> {
    let plant_fmu = out_dir.join("ArmPlant.fmu");
    let ctrl_fmu = out_dir.join("PrcController.fmu");
    let plant = ModelInfo::from_fmu(&plant_fmu)?;
    let controller = ModelInfo::from_fmu(&ctrl_fmu)?;
    let table1 = table1(&controller)?;
    let robust_path = root.join("systems").join("robust.toml");
    let robust_text = fs::read_to_string(&robust_path)
        .with_context(|| format!("cannot read {}", robust_path.display()))?;
    let robust = from_system_file(&table1, "robust", &robust_text)?;

    let stage = out_dir.join(".stage").join("ArmPrc");
    if stage.exists() {
        fs::remove_dir_all(&stage).with_context(|| format!("cannot clear {}", stage.display()))?;
    }
    let res = stage.join("resources");
    fs::create_dir_all(&res)?;
    let bound = format!("{}.ssv", table1.name);
    fs::write(
        stage.join("SystemStructure.ssd"),
        ssd_xml(&plant, &controller, &bound)?,
    )?;
    for set in [&table1, &robust] {
        fs::write(res.join(format!("{}.ssv", set.name)), ssv_xml(set)?)?;
    }
    fs::copy(&plant_fmu, res.join("ArmPlant.fmu"))?;
    fs::copy(&ctrl_fmu, res.join("PrcController.fmu"))?;
    let ssp = out_dir.join(SSP_FILE);
    zip_dir(&stage, &ssp)?;
    fs::remove_dir_all(&stage).ok();
    Ok(ssp)
}
