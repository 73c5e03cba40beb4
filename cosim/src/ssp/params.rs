//! Parameter bindings: `ssd:ParameterBinding` with its values (an `.ssv` file or an
//! inline `ssv:ParameterSet`) and an optional `ssd:ParameterMapping` (an `.ssm` file or an
//! inline `ssm:ParameterMapping`), and the names they resolve to.

use super::ssd::{ElemRef, Ssd, percent_decode};
use super::xml::{El, NS_SSC, NS_SSD, NS_SSM, NS_SSV, Origin, SspProblem, XmlFile, parse_bool};

/// A parameter value as the SSV types it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ParamValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
}

/// One `ssv:Parameter`.
#[derive(Clone, Debug)]
pub(crate) struct Param {
    pub(crate) name: String,
    pub(crate) value: ParamValue,
    pub(crate) unit: Option<String>,
    pub(crate) origin: Origin,
}

/// One `ssm:MappingEntry` (with an optional linear transformation of Real values).
#[derive(Clone, Debug)]
pub(crate) struct MapEntry {
    pub(crate) source: String,
    pub(crate) target: String,
    pub(crate) linear: Option<(f64, f64)>,
    pub(crate) origin: Origin,
}

/// Where a binding's values are.
#[derive(Clone, Debug)]
pub(crate) enum BindingValues {
    /// An inline `ssv:ParameterSet`.
    Inline(Vec<Param>),
    /// A file, relative to the SSD's folder.
    File { source: String, origin: Origin },
}

/// Where a binding's mapping is.
#[derive(Clone, Debug)]
pub(crate) enum Mapping {
    None,
    Inline(Vec<MapEntry>),
    File { source: String, origin: Origin },
}

/// One `ssd:ParameterBinding`.
#[derive(Clone, Debug)]
pub(crate) struct Binding {
    pub(crate) elem: ElemRef,
    pub(crate) prefix: String,
    pub(crate) values: BindingValues,
    pub(crate) mapping: Mapping,
}

fn source_attr(e: El<'_, '_>, default_type: &str) -> Result<Option<String>, SspProblem> {
    let ty = e.attr("type").unwrap_or(default_type);
    if ty != default_type {
        return Err(e.err(format!(
            "type=\"{ty}\" is not supported (only {default_type})"
        )));
    }
    if let Some(base) = e.attr("sourceBase")
        && base != "SSD"
    {
        return Err(e.err(format!(
            "sourceBase=\"{base}\" is not supported: sources are resolved against the SSD"
        )));
    }
    e.attr("source")
        .map(|s| {
            percent_decode(s)
                .ok_or_else(|| e.err(format!("source=\"{s}\" is not a valid URI reference")))
        })
        .transpose()
}

/// Reads an `ssd:ParameterBinding` of element `elem`.
pub(crate) fn binding(b: El<'_, '_>, elem: ElemRef) -> Result<Binding, SspProblem> {
    let source = source_attr(b, "application/x-ssp-parameter-set")?;
    let mut inline = None;
    let mut mapping = Mapping::None;
    for c in b.children() {
        if c.is(NS_SSD, "ParameterValues") {
            let set = c
                .children()
                .find(|s| s.is(NS_SSV, "ParameterSet"))
                .ok_or_else(|| c.err("ssd:ParameterValues holds no ssv:ParameterSet"))?;
            inline = Some(parameter_set(set)?.1);
        } else if c.is(NS_SSD, "ParameterMapping") {
            mapping = match source_attr(c, "application/x-ssp-parameter-mapping")? {
                Some(source) => Mapping::File {
                    source,
                    origin: c.origin(),
                },
                None => {
                    let m = c
                        .children()
                        .find(|m| m.is(NS_SSM, "ParameterMapping"))
                        .ok_or_else(|| {
                            c.err("ssd:ParameterMapping has neither a source nor an inline ssm:ParameterMapping")
                        })?;
                    Mapping::Inline(mapping_entries(m)?)
                }
            };
        } else if c.is_ssp() && c.name() != "Annotations" {
            return Err(c.err(format!(
                "{} in ssd:ParameterBinding is not supported",
                c.qname()
            )));
        }
    }
    let values = match (source, inline) {
        (Some(source), None) => BindingValues::File {
            source,
            origin: b.origin(),
        },
        (None, Some(v)) => BindingValues::Inline(v),
        (Some(_), Some(_)) => {
            return Err(b.err("a binding has either a source or ssd:ParameterValues, not both"));
        }
        (None, None) => return Err(b.err("a binding needs a source or ssd:ParameterValues")),
    };
    Ok(Binding {
        elem,
        prefix: b.attr("prefix").unwrap_or("").to_owned(),
        values,
        mapping,
    })
}

/// An `ssv:ParameterSet`: its name and parameters.
pub(crate) fn parameter_set(set: El<'_, '_>) -> Result<(String, Vec<Param>), SspProblem> {
    if !set.is(NS_SSV, "ParameterSet") {
        return Err(set.err(format!("expected ssv:ParameterSet in namespace {NS_SSV}")));
    }
    let name = set.attr("name").unwrap_or("").to_owned();
    let mut out = Vec::new();
    for ps in set.children().filter(|c| c.is(NS_SSV, "Parameters")) {
        for p in ps.children() {
            if !p.is(NS_SSV, "Parameter") {
                continue;
            }
            let pname = p.req("name")?;
            let Some(v) = p
                .children()
                .find(|v| v.node.tag_name().namespace() == Some(NS_SSV))
            else {
                return Err(p.err(format!("parameter \"{pname}\" has no value")));
            };
            let text = v.req("value")?;
            let bad = || v.err(format!("value=\"{text}\" is not a valid {}", v.name()));
            let value = match v.name() {
                "Real" => ParamValue::Real(super::xml::parse_double(text).ok_or_else(bad)?),
                "Integer" => ParamValue::Integer(text.trim().parse().map_err(|_| bad())?),
                "Boolean" => ParamValue::Boolean(parse_bool(text).ok_or_else(bad)?),
                "String" => ParamValue::String(text.to_owned()),
                other => {
                    return Err(v.err(format!(
                        "parameter \"{pname}\": ssv:{other} values are not supported (Real, Integer, Boolean, String; give an enumeration its Integer value)"
                    )));
                }
            };
            out.push(Param {
                name: pname.to_owned(),
                value,
                unit: v.attr("unit").map(str::to_owned),
                origin: p.origin(),
            });
        }
    }
    Ok((name, out))
}

/// The entries of an `ssm:ParameterMapping`.
pub(crate) fn mapping_entries(m: El<'_, '_>) -> Result<Vec<MapEntry>, SspProblem> {
    if !m.is(NS_SSM, "ParameterMapping") {
        return Err(m.err(format!(
            "expected ssm:ParameterMapping in namespace {NS_SSM}"
        )));
    }
    let mut out = Vec::new();
    for e in m.children() {
        if !e.is(NS_SSM, "MappingEntry") {
            continue;
        }
        let mut linear = None;
        for t in e.children() {
            if t.is(NS_SSC, "LinearTransformation") {
                linear = Some((
                    t.double("factor")?.unwrap_or(1.0),
                    t.double("offset")?.unwrap_or(0.0),
                ));
            } else if t.name().ends_with("Transformation") {
                return Err(t.err(format!(
                    "{} is not supported (ssc:LinearTransformation of Real values is)",
                    t.qname()
                )));
            }
        }
        out.push(MapEntry {
            source: e.req("source")?.to_owned(),
            target: e.req("target")?.to_owned(),
            linear,
            origin: e.origin(),
        });
    }
    Ok(out)
}

/// Reads an `.ssv` file.
pub(crate) fn read_ssv(file: &XmlFile) -> Result<(String, Vec<Param>), SspProblem> {
    let doc = file.parse()?;
    parameter_set(file.el(doc.root_element()))
}

/// Reads an `.ssm` file.
pub(crate) fn read_ssm(file: &XmlFile) -> Result<Vec<MapEntry>, SspProblem> {
    let doc = file.parse()?;
    mapping_entries(file.el(doc.root_element()))
}

/// Parameters that resolved, and names that reached no component (with their origin).
pub(crate) type Resolution = (Vec<Resolved>, Vec<(String, Origin)>);

/// A parameter after prefix, mapping and name resolution: component, variable, value.
#[derive(Clone, Debug)]
pub(crate) struct Resolved {
    pub(crate) comp: usize,
    pub(crate) var: String,
    pub(crate) value: ParamValue,
    pub(crate) unit: Option<String>,
    pub(crate) origin: Origin,
}

/// Applies prefix and mapping to the parameters of one binding and resolves each name
/// from the bound element down to an FMU variable. Names that reach no component are
/// returned apart (the standard ignores them; cosim warns).
pub(crate) fn resolve(
    ssd: &Ssd,
    b: &Binding,
    params: &[Param],
    mapping: &[MapEntry],
) -> Result<Resolution, SspProblem> {
    let mut out = Vec::new();
    let mut unresolved = Vec::new();
    for p in params {
        let mut name = format!("{}{}", b.prefix, p.name);
        let mut value = p.value.clone();
        if let Some(m) = mapping.iter().find(|m| m.source == name) {
            name.clone_from(&m.target);
            if let Some((factor, offset)) = m.linear {
                match value {
                    ParamValue::Real(x) => value = ParamValue::Real(factor * x + offset),
                    _ => {
                        return Err(SspProblem {
                            origin: m.origin.clone(),
                            message: format!(
                                "a linear transformation maps \"{}\", which is not a Real",
                                m.source
                            ),
                        });
                    }
                }
            }
        }
        match locate(ssd, b.elem, &name) {
            Some((comp, var)) => out.push(Resolved {
                comp,
                var,
                value,
                unit: p.unit.clone(),
                origin: p.origin.clone(),
            }),
            None => unresolved.push((name, p.origin.clone())),
        }
    }
    Ok((out, unresolved))
}

/// The component and variable a hierarchical name reaches from `elem`.
fn locate(ssd: &Ssd, elem: ElemRef, name: &str) -> Option<(usize, String)> {
    match elem {
        ElemRef::Comp(c) => Some((c, name.to_owned())),
        ElemRef::Sys(s) => ssd.systems[s].elements.iter().find_map(|(en, r)| {
            let rest = name.strip_prefix(en.as_str())?.strip_prefix('.')?;
            locate(ssd, *r, rest)
        }),
    }
}
