//! `target/fmu/ArmPrc.ssp`: the closed loop (ArmPlant + PrcController) as an SSP 1.0
//! package (System Structure and Parameterization), for any tool that imports SSP; the
//! same writer makes `<NAME>.ssp` of a generated pair ([`ClosedLoop`], [`write_loop`]).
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

/// A closed loop of a plant and a controller FMU of this project, with p outputs and m
/// inputs: the shipped ArmPlant + PrcController ([`ClosedLoop::arm`]) or a pair written
/// by `prc-fmu generate`.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// The system's name (`ArmPrc`; the archive is `<name>.ssp`).
    pub name: String,
    /// Its description.
    pub description: String,
    /// The plant's component name (its modelIdentifier).
    pub plant: String,
    /// The controller's component name (its modelIdentifier).
    pub controller: String,
    /// Outputs p.
    pub p: usize,
    /// Inputs m.
    pub m: usize,
    /// The default experiment's stop time [s].
    pub stop_time: f64,
}

fn channels(prefix: &str, n: usize) -> impl Iterator<Item = String> + '_ {
    (1..=n).map(move |i| format!("{prefix}{i}"))
}

impl ClosedLoop {
    /// ArmPlant + PrcController, 0 … 60 s.
    pub fn arm() -> ClosedLoop {
        ClosedLoop {
            name: "ArmPrc".into(),
            description:
                "Two-joint robot arm in closed loop with the predictive repetitive controller"
                    .into(),
            plant: "ArmPlant".into(),
            controller: "PrcController".into(),
            p: 2,
            m: 2,
            stop_time: 60.0,
        }
    }

    /// The plant's connectors: u1…um, y1…yp.
    pub fn plant_connectors(&self) -> Vec<String> {
        channels("u", self.m).chain(channels("y", self.p)).collect()
    }

    /// The controller's connectors: y, u, r, mu, qp_status.
    pub fn controller_connectors(&self) -> Vec<String> {
        channels("y", self.p)
            .chain(channels("u", self.m))
            .chain(channels("r", self.p))
            .chain(channels("mu", self.m))
            .chain(std::iter::once("qp_status".to_string()))
            .collect()
    }

    /// The loop: (from component, variable, to component, variable), y_i → controller,
    /// then u_j → plant.
    pub fn connections(&self) -> Vec<(String, String, String, String)> {
        let (pl, c) = (&self.plant, &self.controller);
        channels("y", self.p)
            .map(|y| (pl.clone(), y.clone(), c.clone(), y))
            .chain(channels("u", self.m).map(|u| (c.clone(), u.clone(), pl.clone(), u)))
            .collect()
    }
}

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

/// The `.ssv` file of a parameter set; names are `<controller>.<variable>` (bound to
/// the top-level system).
pub fn ssv_xml(set: &ParameterSet, controller: &str) -> io::Result<Vec<u8>> {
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
                        let full = format!("{controller}.{name}");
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
    names: &[String],
) -> io::Result<()> {
    w.create_element("ssd:Connectors")
        .write_inner_content(|w| {
            for name in names {
                let name = name.as_str();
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
pub fn ssd_xml(
    lp: &ClosedLoop,
    plant: &ModelInfo,
    controller: &ModelInfo,
    bound: &str,
) -> io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    decl(&mut w)?;
    let tool = generation_tool();
    w.create_element("ssd:SystemStructureDescription")
        .with_attributes([
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssd", NS_SSD),
            ("version", "1.0"),
            ("name", lp.name.as_str()),
            ("description", lp.description.as_str()),
            ("generationTool", tool.as_str()),
        ])
        .write_inner_content(|w| {
            w.create_element("ssd:System")
                .with_attribute(("name", lp.name.as_str()))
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
                            (lp.plant.as_str(), plant, lp.plant_connectors()),
                            (
                                lp.controller.as_str(),
                                controller,
                                lp.controller_connectors(),
                            ),
                        ] {
                            let src = format!("resources/{name}.fmu");
                            w.create_element("ssd:Component")
                                .with_attributes([
                                    ("name", name),
                                    ("type", "application/x-fmu-sharedlibrary"),
                                    ("source", src.as_str()),
                                ])
                                .write_inner_content(|w| connectors(w, name, info, &conns))?;
                        }
                        Ok(())
                    })?;
                    w.create_element("ssd:Connections")
                        .write_inner_content(|w| {
                            for (a, ac, b, bc) in lp.connections() {
                                w.create_element("ssd:Connection")
                                    .with_attributes([
                                        ("startElement", a.as_str()),
                                        ("startConnector", ac.as_str()),
                                        ("endElement", b.as_str()),
                                        ("endConnector", bc.as_str()),
                                    ])
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                    Ok(())
                })?;
            let stop = real_text(lp.stop_time);
            w.create_element("ssd:DefaultExperiment")
                .with_attributes([("startTime", "0.0"), ("stopTime", stop.as_str())])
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
    let lp = ClosedLoop::arm();
    let robust_path = root.join("systems").join("robust.toml");
    let robust_text = fs::read_to_string(&robust_path)
        .with_context(|| format!("cannot read {}", robust_path.display()))?;
    write_loop(&lp, out_dir, Some(&robust_text))
}

/// Write `out_dir/<name>.ssp` for the loop `lp` from its two FMUs in `out_dir`: the
/// controller's defaults as the bound set `Table1`, and, given a system file's text, its
/// controller parameters as the set `robust`.
pub fn write_loop(lp: &ClosedLoop, out_dir: &Path, robust: Option<&str>) -> Result<PathBuf> {
    let plant_fmu = out_dir.join(format!("{}.fmu", lp.plant));
    let ctrl_fmu = out_dir.join(format!("{}.fmu", lp.controller));
    let plant = ModelInfo::from_fmu(&plant_fmu)?;
    let controller = ModelInfo::from_fmu(&ctrl_fmu)?;
    let table1 = table1(&controller)?;
    let mut sets = vec![table1.clone()];
    if let Some(text) = robust {
        sets.push(from_system_file(&table1, "robust", text)?);
    }

    let stage = out_dir.join(".stage").join(&lp.name);
    if stage.exists() {
        fs::remove_dir_all(&stage).with_context(|| format!("cannot clear {}", stage.display()))?;
    }
    let res = stage.join("resources");
    fs::create_dir_all(&res)?;
    let bound = format!("{}.ssv", table1.name);
    fs::write(
        stage.join("SystemStructure.ssd"),
        ssd_xml(lp, &plant, &controller, &bound)?,
    )?;
    for set in &sets {
        fs::write(
            res.join(format!("{}.ssv", set.name)),
            ssv_xml(set, &lp.controller)?,
        )?;
    }
    fs::copy(&plant_fmu, res.join(format!("{}.fmu", lp.plant)))?;
    fs::copy(&ctrl_fmu, res.join(format!("{}.fmu", lp.controller)))?;
    let ssp = out_dir.join(format!("{}.ssp", lp.name));
    zip_dir(&stage, &ssp)?;
    fs::remove_dir_all(&stage).ok();
    Ok(ssp)
}
