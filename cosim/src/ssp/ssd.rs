//! Reading `SystemStructure.ssd`: the systems (nested ones flattened), the FMU
//! components and their connectors, the connections traced through the systems'
//! connectors to the FMU variables at both ends, the parameter bindings and the default
//! experiment. What cosim cannot run is refused with the element and its line.

use std::collections::HashMap;

use super::params::{self, Binding};
use super::xml::{El, NS_SSC, NS_SSD, Origin, SspProblem, XmlFile};

/// A connector as declared.
#[derive(Clone, Debug)]
pub(crate) struct Connector {
    pub(crate) name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, `inout`.
    pub(crate) kind: String,
    /// The declared type's local name (`Real`, `Integer`, ...), if any.
    pub(crate) ty: Option<String>,
    pub(crate) origin: Origin,
}

/// An element of a system: a component or a sub-system (by index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ElemRef {
    Comp(usize),
    Sys(usize),
}

/// A system (the top-level one is index 0).
#[derive(Clone, Debug)]
pub(crate) struct Sys {
    pub(crate) name: String,
    pub(crate) elements: Vec<(String, ElemRef)>,
    pub(crate) connectors: Vec<Connector>,
}

/// An FMU component.
#[derive(Clone, Debug)]
pub(crate) struct Comp {
    pub(crate) name: String,
    /// The `source` URI, percent-decoded, relative to the SSD's folder.
    pub(crate) source: String,
    pub(crate) connectors: Vec<Connector>,
    pub(crate) origin: Origin,
}

/// A connection between two FMU variables (after tracing through systems).
#[derive(Clone, Debug)]
pub(crate) struct Conn {
    pub(crate) from: (usize, String),
    pub(crate) to: (usize, String),
    pub(crate) suppress_unit_conversion: bool,
    /// The connection that ends at the FMU input.
    pub(crate) origin: Origin,
}

/// What the SSD says.
pub(crate) struct Ssd {
    pub(crate) name: String,
    pub(crate) root: Origin,
    pub(crate) start: Option<(f64, Origin)>,
    pub(crate) stop: Option<(f64, Origin)>,
    pub(crate) systems: Vec<Sys>,
    pub(crate) components: Vec<Comp>,
    pub(crate) connections: Vec<Conn>,
    /// In the order they apply: outer systems first, each element's in document order.
    pub(crate) bindings: Vec<Binding>,
}

#[derive(Clone, Debug, PartialEq)]
enum Port {
    Comp(usize, String),
    Sys(usize, String),
}

struct Edge {
    from: Port,
    to: Port,
    suppress: bool,
    origin: Origin,
}

struct Reader {
    problems: Vec<SspProblem>,
    ssd: Ssd,
    edges: Vec<Edge>,
    /// Bindings per depth, flattened at the end (outer first).
    by_depth: Vec<Vec<Binding>>,
}

/// Reads the SSD; every problem found is returned.
/// How deep `ssd:System` elements may nest (the top-level system is depth 0).
const MAX_SYSTEM_DEPTH: usize = 64;

pub(crate) fn read(file: &XmlFile) -> Result<Ssd, Vec<SspProblem>> {
    let doc = file.parse().map_err(|p| vec![p])?;
    let root = file.el(doc.root_element());
    if !root.is(NS_SSD, "SystemStructureDescription") {
        return Err(vec![root.err(format!(
            "the root element must be ssd:SystemStructureDescription in namespace {NS_SSD}"
        ))]);
    }
    let mut r = Reader {
        problems: Vec::new(),
        ssd: Ssd {
            name: root.attr("name").unwrap_or("system").to_owned(),
            root: root.origin(),
            start: None,
            stop: None,
            systems: Vec::new(),
            components: Vec::new(),
            connections: Vec::new(),
            bindings: Vec::new(),
        },
        edges: Vec::new(),
        by_depth: Vec::new(),
    };
    match root.attr("version") {
        Some(v) if v.starts_with("1.") => {}
        Some(v) => r.problems.push(root.err(format!(
            "version=\"{v}\": this reader reads SSP 1.0 and 1.1 (version 1.x)"
        ))),
        None => r
            .problems
            .push(root.err("the attribute version is missing")),
    }
    let mut system = None;
    for c in root.children() {
        match (c.is_ssp(), c.name()) {
            (true, "System") if system.is_none() => system = Some(c),
            (true, "Enumerations" | "Units" | "Annotations" | "MetaData" | "Signature") => {}
            (true, "DefaultExperiment") => r.experiment(c),
            _ => r.unknown(c, "ssd:SystemStructureDescription"),
        }
    }
    match system {
        Some(s) => {
            r.system(s, 0);
        }
        None => r.problems.push(root.err("there is no ssd:System")),
    }
    r.trace();
    r.ssd.bindings = r.by_depth.into_iter().flatten().collect();
    if r.problems.is_empty() {
        Ok(r.ssd)
    } else {
        Err(r.problems)
    }
}

impl El<'_, '_> {
    /// An element of the SSP namespaces (ssd or ssc).
    pub(crate) fn is_ssp(&self) -> bool {
        matches!(self.node.tag_name().namespace(), Some(NS_SSD | NS_SSC))
    }
}

impl Reader {
    fn unknown(&mut self, c: El<'_, '_>, parent: &str) {
        // Elements of other namespaces are tool extensions: ignored.
        if c.is_ssp() {
            self.problems.push(c.err(format!(
                "{} in {parent} is not supported by this reader",
                c.qname()
            )));
        }
    }

    fn experiment(&mut self, e: El<'_, '_>) {
        match e.double("startTime") {
            Ok(v) => self.ssd.start = v.map(|v| (v, e.origin())),
            Err(p) => self.problems.push(p),
        }
        match e.double("stopTime") {
            Ok(v) => self.ssd.stop = v.map(|v| (v, e.origin())),
            Err(p) => self.problems.push(p),
        }
    }

    fn connectors(&mut self, e: El<'_, '_>, owner: &str) -> Vec<Connector> {
        let mut out: Vec<Connector> = Vec::new();
        for c in e.children() {
            if !c.is(NS_SSD, "Connector") {
                self.unknown(c, "ssd:Connectors");
                continue;
            }
            let (Ok(name), Ok(kind)) = (c.req("name"), c.req("kind")) else {
                self.problems.push(c.err("a connector needs name and kind"));
                continue;
            };
            let mut ty = None;
            for t in c.children() {
                match t.name() {
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
                        if t.is_ssp() =>
                    {
                        ty = Some(t.name().to_owned())
                    }
                    "ConnectorGeometry" | "Annotations" | "Dictionary" => {}
                    _ => self.unknown(t, "ssd:Connector"),
                }
            }
            if let Some(prev) = out.iter().find(|p| p.name == name) {
                self.problems.push(c.err(format!(
                    "{owner} has two connectors named \"{name}\" (the first at line {})",
                    prev.origin.line
                )));
                continue;
            }
            out.push(Connector {
                name: name.to_owned(),
                kind: kind.to_owned(),
                ty,
                origin: c.origin(),
            });
        }
        out
    }

    fn bindings(&mut self, e: El<'_, '_>, elem: ElemRef, depth: usize) {
        for b in e.children() {
            if !b.is(NS_SSD, "ParameterBinding") {
                self.unknown(b, "ssd:ParameterBindings");
                continue;
            }
            match params::binding(b, elem) {
                Ok(binding) => {
                    if self.by_depth.len() <= depth {
                        self.by_depth.resize_with(depth + 1, Vec::new);
                    }
                    self.by_depth[depth].push(binding);
                }
                Err(p) => self.problems.push(p),
            }
        }
    }

    fn system(&mut self, s: El<'_, '_>, depth: usize) -> usize {
        let idx = self.ssd.systems.len();
        let name = s.attr("name").unwrap_or("").to_owned();
        self.ssd.systems.push(Sys {
            name: name.clone(),
            elements: Vec::new(),
            connectors: Vec::new(),
        });
        // The reader recurses into sub-systems: a bound keeps a hostile file from
        // overflowing the stack.
        if depth >= MAX_SYSTEM_DEPTH {
            self.problems.push(s.err(format!(
                "systems nest more than {MAX_SYSTEM_DEPTH} levels deep"
            )));
            return idx;
        }
        let mut connections = Vec::new();
        for c in s.children() {
            match (c.is_ssp(), c.name()) {
                (true, "Connectors") => {
                    let conns = self.connectors(c, &format!("system \"{name}\""));
                    self.ssd.systems[idx].connectors = conns;
                }
                (true, "ParameterBindings") => self.bindings(c, ElemRef::Sys(idx), depth),
                (true, "Elements") => {
                    for e in c.children() {
                        let r = match (e.is_ssp(), e.name()) {
                            (true, "Component") => self.component(e, depth + 1),
                            (true, "System") => Some(ElemRef::Sys(self.system(e, depth + 1))),
                            (true, "SignalDictionaryReference") => {
                                self.problems.push(e.err(
                                    "signal dictionaries are not supported: connect the FMU connectors directly",
                                ));
                                None
                            }
                            _ => {
                                self.unknown(e, "ssd:Elements");
                                None
                            }
                        };
                        if let (Some(r), Some(n)) = (r, e.attr("name")) {
                            if self.ssd.systems[idx].elements.iter().any(|(en, _)| en == n) {
                                self.problems.push(e.err(format!(
                                    "system \"{name}\" has two elements named \"{n}\""
                                )));
                            }
                            self.ssd.systems[idx].elements.push((n.to_owned(), r));
                        }
                    }
                }
                (true, "Connections") => connections.push(c),
                (true, "SignalDictionaries") => {
                    if c.children().next().is_some() {
                        self.problems
                            .push(c.err("signal dictionaries are not supported"));
                    }
                }
                (true, "ElementGeometry" | "SystemGeometry" | "GraphicalElements")
                | (true, "Annotations") => {}
                _ => self.unknown(c, "ssd:System"),
            }
        }
        for c in connections {
            for conn in c.children() {
                if conn.is(NS_SSD, "Connection") {
                    self.connection(conn, idx);
                } else {
                    self.unknown(conn, "ssd:Connections");
                }
            }
        }
        idx
    }

    fn component(&mut self, c: El<'_, '_>, depth: usize) -> Option<ElemRef> {
        let name = match c.req("name") {
            Ok(n) => n.to_owned(),
            Err(p) => {
                self.problems.push(p);
                return None;
            }
        };
        let ty = c.attr("type").unwrap_or("application/x-fmu-sharedlibrary");
        if ty != "application/x-fmu-sharedlibrary" {
            self.problems.push(c.err(format!(
                "component \"{name}\": type=\"{ty}\" is not supported: cosim runs FMU components (application/x-fmu-sharedlibrary); nested SSDs go in as ssd:System elements"
            )));
            return None;
        }
        if let Some(imp) = c.attr("implementation")
            && !matches!(imp, "any" | "CoSimulation")
        {
            self.problems.push(c.err(format!(
                "component \"{name}\": implementation=\"{imp}\": cosim runs co-simulation FMUs only"
            )));
        }
        let source = match c.req("source").map(percent_decode) {
            Ok(Some(s)) => s,
            Ok(None) => {
                self.problems.push(c.err(format!(
                    "component \"{name}\": source=\"{}\" is not a valid percent-encoded URI",
                    c.attr("source").unwrap_or("")
                )));
                return None;
            }
            Err(p) => {
                self.problems.push(p);
                return None;
            }
        };
        if let Some(prev) = self.ssd.components.iter().find(|p| p.name == name) {
            self.problems.push(c.err(format!(
                "two components are named \"{name}\" (the first at line {}); cosim names the columns Component.variable, so component names must be unique across sub-systems",
                prev.origin.line
            )));
            return None;
        }
        let idx = self.ssd.components.len();
        self.ssd.components.push(Comp {
            name: name.clone(),
            source,
            connectors: Vec::new(),
            origin: c.origin(),
        });
        for e in c.children() {
            match (e.is_ssp(), e.name()) {
                (true, "Connectors") => {
                    let conns = self.connectors(e, &format!("component \"{name}\""));
                    self.ssd.components[idx].connectors = conns;
                }
                (true, "ParameterBindings") => self.bindings(e, ElemRef::Comp(idx), depth),
                (true, "ElementGeometry" | "Annotations") => {}
                _ => self.unknown(e, "ssd:Component"),
            }
        }
        Some(ElemRef::Comp(idx))
    }

    fn port(&mut self, c: El<'_, '_>, sys: usize, elem: Option<&str>, conn: &str) -> Option<Port> {
        let s = &self.ssd.systems[sys];
        let (port, connectors, what) = match elem {
            None | Some("") => (
                Port::Sys(sys, conn.to_owned()),
                &s.connectors,
                format!("system \"{}\"", s.name),
            ),
            Some(e) => match s.elements.iter().find(|(n, _)| n == e) {
                Some((_, ElemRef::Comp(i))) => {
                    let comp = &self.ssd.components[*i];
                    (
                        Port::Comp(*i, conn.to_owned()),
                        &comp.connectors,
                        format!("component \"{e}\""),
                    )
                }
                Some((_, ElemRef::Sys(j))) => (
                    Port::Sys(*j, conn.to_owned()),
                    &self.ssd.systems[*j].connectors,
                    format!("system \"{e}\""),
                ),
                None => {
                    let known: Vec<&str> = s.elements.iter().map(|(n, _)| n.as_str()).collect();
                    let msg = format!(
                        "system \"{}\" has no element named \"{e}\" (elements: {})",
                        s.name,
                        known.join(", ")
                    );
                    self.problems.push(c.err(msg));
                    return None;
                }
            },
        };
        if !connectors.iter().any(|k| k.name == conn) {
            let known: Vec<&str> = connectors.iter().map(|k| k.name.as_str()).collect();
            let msg = format!(
                "{what} has no connector named \"{conn}\" (connectors: {})",
                if known.is_empty() {
                    "none".to_owned()
                } else {
                    known.join(", ")
                }
            );
            self.problems.push(c.err(msg));
            return None;
        }
        Some(port)
    }

    fn connection(&mut self, c: El<'_, '_>, sys: usize) {
        let (Ok(sc), Ok(ec)) = (c.req("startConnector"), c.req("endConnector")) else {
            self.problems
                .push(c.err("a connection needs startConnector and endConnector"));
            return;
        };
        let suppress = match c.boolean("suppressUnitConversion") {
            Ok(b) => b.unwrap_or(false),
            Err(p) => {
                self.problems.push(p);
                false
            }
        };
        for t in c.children() {
            match t.name() {
                "ConnectionGeometry" | "Annotations" => {}
                "LinearTransformation" => {
                    let factor = t.double("factor").ok().flatten().unwrap_or(1.0);
                    let offset = t.double("offset").ok().flatten().unwrap_or(0.0);
                    if factor != 1.0 || offset != 0.0 {
                        self.problems.push(t.err(format!(
                            "a linear transformation (factor {factor}, offset {offset}) on a connection is not supported: cosim passes values unchanged"
                        )));
                    }
                }
                n if n.ends_with("Transformation") => self.problems.push(t.err(
                    "transformations on connections are not supported: cosim passes values unchanged",
                )),
                _ => self.unknown(t, "ssd:Connection"),
            }
        }
        let from = self.port(c, sys, c.attr("startElement"), sc);
        let to = self.port(c, sys, c.attr("endElement"), ec);
        if let (Some(from), Some(to)) = (from, to) {
            self.edges.push(Edge {
                from,
                to,
                suppress,
                origin: c.origin(),
            });
        }
    }

    /// Every connection that ends at a component, traced back through system connectors
    /// to the component output that drives it.
    fn trace(&mut self) {
        let mut into: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, e) in self.edges.iter().enumerate() {
            into.entry(format!("{:?}", e.to)).or_default().push(i);
        }
        for e in &self.edges {
            let Port::Comp(tc, tv) = &e.to else { continue };
            let mut from = e.from.clone();
            let mut suppress = e.suppress;
            let mut hops = 0;
            while let Port::Sys(s, name) = &from {
                let sys_name = &self.ssd.systems[*s].name;
                let drivers = into.get(&format!("{from:?}")).map_or(&[][..], |v| &v[..]);
                if drivers.len() != 1 || hops > self.edges.len() {
                    let why = if drivers.is_empty() {
                        "nothing drives it (cosim runs closed systems: every input is driven by an FMU output)".to_owned()
                    } else {
                        let lines: Vec<String> = drivers
                            .iter()
                            .map(|&d| self.edges[d].origin.line.to_string())
                            .collect();
                        format!(
                            "it is driven by the connections at lines {}",
                            lines.join(", ")
                        )
                    };
                    self.problems.push(SspProblem {
                        origin: e.origin.clone(),
                        message: format!(
                            "the connection reaches connector \"{name}\" of system \"{sys_name}\", and {why}"
                        ),
                    });
                    break;
                }
                let d = &self.edges[drivers[0]];
                suppress |= d.suppress;
                from = d.from.clone();
                hops += 1;
            }
            if let Port::Comp(fc, fv) = from {
                self.ssd.connections.push(Conn {
                    from: (fc, fv),
                    to: (*tc, tv.clone()),
                    suppress_unit_conversion: suppress,
                    origin: e.origin.clone(),
                });
            }
        }
    }
}

/// Percent-decodes a relative URI reference; `None` if it is malformed.
pub(crate) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}
