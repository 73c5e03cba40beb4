//! From the read SSD to the validated [`System`]: the components' FMUs are checked
//! against their connectors, the parameter bindings are applied in order, and the result
//! is written as a system description that goes through the same validation as a TOML
//! file. Each generated line remembers the SSD/SSV element it came from, so the
//! validator's problems are reported at the element and line of the package.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Component as PathPart, Path, PathBuf};

use super::params::{self, BindingValues, MapEntry, Mapping, Param, ParamValue};
use super::ssd::{ElemRef, Ssd};
use super::xml::{Origin, SspProblem, XmlFile};
use crate::model::{Causality, Loader, ModelInfo, VarType};
use crate::system::{Loc, Overrides, Problem, Source, System, validate_source};

/// The package being read.
pub(crate) struct Package<'a> {
    /// Folder of the SSD (the extraction of an `.ssp`).
    pub(crate) dir: &'a Path,
    /// Whether it is an extracted archive (then no path may leave `dir`).
    pub(crate) archive: bool,
    /// The SSD as read.
    pub(crate) ssd_file: &'a XmlFile,
    /// `--parameter-set`.
    pub(crate) parameter_set: Option<&'a str>,
}

/// The generated description, line by line with the origin of each line.
#[derive(Default)]
struct Gen {
    text: String,
    lines: Vec<(Range<usize>, Origin)>,
}

impl Gen {
    fn line(&mut self, s: &str, origin: Option<&Origin>) {
        let start = self.text.len();
        self.text.push_str(s);
        if let Some(o) = origin {
            self.lines.push((start..self.text.len(), o.clone()));
        }
        self.text.push('\n');
    }

    fn origin_of(&self, pos: usize) -> Option<&Origin> {
        self.lines
            .iter()
            .find(|(r, _)| r.start <= pos && pos <= r.end)
            .map(|(_, o)| o)
    }
}

fn q(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

fn value_text(v: &ParamValue) -> String {
    match v {
        ParamValue::Real(x) => toml::Value::Float(*x).to_string(),
        ParamValue::Integer(i) => i.to_string(),
        ParamValue::Boolean(b) => b.to_string(),
        ParamValue::String(s) => q(s),
    }
}

/// A path of the package: relative, and inside the package when it is an archive.
fn package_path(pkg: &Package<'_>, rel: &str, origin: &Origin) -> Result<PathBuf, SspProblem> {
    let p = Path::new(rel);
    let bad = |why: &str| SspProblem {
        origin: origin.clone(),
        message: format!("\"{rel}\": {why}"),
    };
    if rel.contains("://") || rel.starts_with("file:") {
        return Err(bad(
            "only relative references to files of the package are supported",
        ));
    }
    if p.is_absolute() {
        return Err(bad("an absolute path; use a path relative to the SSD"));
    }
    if pkg.archive && p.components().any(|c| matches!(c, PathPart::ParentDir)) {
        return Err(bad("leaves the package (\"..\")"));
    }
    let path = pkg.dir.join(p);
    if !path.exists() {
        return Err(bad("no such file in the package"));
    }
    Ok(path)
}

struct Ctx<'a> {
    pkg: &'a Package<'a>,
    files: RefCell<Vec<XmlFile>>,
    problems: Vec<SspProblem>,
}

impl Ctx<'_> {
    fn xml(&self, rel: &str, origin: &Origin) -> Result<usize, SspProblem> {
        let path = package_path(self.pkg, rel, origin)?;
        let name = rel.trim_start_matches("./").to_owned();
        if let Some(i) = self.files.borrow().iter().position(|f| f.name == name) {
            return Ok(i);
        }
        let f = XmlFile::read(&path, &name)?;
        let mut files = self.files.borrow_mut();
        files.push(f);
        Ok(files.len() - 1)
    }

    fn ssv(&self, rel: &str, origin: &Origin) -> Result<(String, Vec<Param>), SspProblem> {
        let i = self.xml(rel, origin)?;
        params::read_ssv(&self.files.borrow()[i])
    }

    fn ssm(&self, rel: &str, origin: &Origin) -> Result<Vec<MapEntry>, SspProblem> {
        let i = self.xml(rel, origin)?;
        params::read_ssm(&self.files.borrow()[i])
    }
}

fn kind_of(c: Causality) -> &'static str {
    match c {
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        _ => "(none)",
    }
}

fn type_matches(declared: &str, ty: VarType) -> bool {
    matches!(
        (declared, ty),
        ("Real", VarType::Real)
            | ("Integer", VarType::Integer)
            | ("Boolean", VarType::Boolean)
            | ("String", VarType::String)
            | ("Enumeration", VarType::Enumeration)
    )
}

/// The parameter sets a user can choose: every `.ssv` in the package's `resources/`.
fn available_sets(ctx: &Ctx<'_>, origin: &Origin) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(ctx.pkg.dir.join("resources")) else {
        return out;
    };
    let mut files: Vec<String> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ssv"))
        .collect();
    files.sort();
    for f in files {
        let rel = format!("resources/{f}");
        if let Ok((name, _)) = ctx.ssv(&rel, origin) {
            out.push((name, rel));
        }
    }
    out
}

/// Builds and validates the system.
pub(crate) fn build(
    pkg: &Package<'_>,
    mut ssd: Ssd,
    overrides: &Overrides,
    load: &dyn Loader,
) -> Result<System, Vec<String>> {
    let ctx = Ctx {
        pkg,
        files: RefCell::new(Vec::new()),
        problems: Vec::new(),
    };
    let mut ctx = ctx;
    let cache: RefCell<HashMap<PathBuf, ModelInfo>> = RefCell::new(HashMap::new());
    let cached = |p: &Path| -> anyhow::Result<ModelInfo> {
        if let Some(i) = cache.borrow().get(p) {
            return Ok(i.clone());
        }
        let info = load.load(p, false)?;
        cache.borrow_mut().insert(p.to_path_buf(), info.clone());
        Ok(info)
    };

    // Components: their FMUs, checked against the declared connectors.
    let mut fmus: Vec<Option<(PathBuf, ModelInfo)>> = Vec::new();
    for c in &ssd.components {
        let info = package_path(pkg, &c.source, &c.origin).and_then(|p| {
            cached(&p).map(|i| (p, i)).map_err(|e| SspProblem {
                origin: c.origin.clone(),
                message: format!("component \"{}\": {e:#}", c.name),
            })
        });
        match info {
            Ok((p, info)) => {
                for k in &c.connectors {
                    let err = |m: String| SspProblem {
                        origin: k.origin.clone(),
                        message: m,
                    };
                    match info.var(&k.name) {
                        None => ctx.problems.push(err(format!(
                            "{} has no variable \"{}\" (connectors name FMU variables)",
                            c.name, k.name
                        ))),
                        Some(v) if kind_of(v.causality) != k.kind => ctx.problems.push(err(format!(
                            "connector {}.{} is kind=\"{}\", but the FMU's variable is causality=\"{}\"",
                            c.name, k.name, k.kind, v.causality
                        ))),
                        Some(v) if k.ty.as_deref().is_some_and(|t| !type_matches(t, v.ty)) => {
                            ctx.problems.push(err(format!(
                                "connector {}.{} is declared {}, but the FMU's variable is {}",
                                c.name,
                                k.name,
                                k.ty.as_deref().unwrap_or(""),
                                v.ty
                            )))
                        }
                        Some(_) => {}
                    }
                }
                fmus.push(Some((p, info)));
            }
            Err(p) => {
                ctx.problems.push(p);
                fmus.push(None);
            }
        }
    }

    // Connections without unit conversion.
    for conn in &ssd.connections {
        let (Some((_, fi)), Some((_, ti))) = (&fmus[conn.from.0], &fmus[conn.to.0]) else {
            continue;
        };
        let fu = fi.var(&conn.from.1).and_then(|v| v.unit.as_deref());
        let tu = ti.var(&conn.to.1).and_then(|v| v.unit.as_deref());
        if let (Some(a), Some(b)) = (fu, tu)
            && a != b
            && !conn.suppress_unit_conversion
        {
            ctx.problems.push(SspProblem {
                origin: conn.origin.clone(),
                message: format!(
                    "{}.{} is in {a} and {}.{} in {b}: cosim converts no units; set suppressUnitConversion=\"true\" to pass the value unchanged",
                    ssd.components[conn.from.0].name,
                    conn.from.1,
                    ssd.components[conn.to.0].name,
                    conn.to.1
                ),
            });
        }
    }

    // --parameter-set: the chosen set replaces the top-level system's bindings.
    let mut cli_set: Option<(String, Vec<Param>)> = None;
    if let Some(want) = pkg.parameter_set {
        let sets = available_sets(&ctx, &ssd.root);
        let stem = |rel: &str| {
            Path::new(rel)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        };
        match sets
            .iter()
            .find(|(n, rel)| n == want || stem(rel).as_deref() == Some(want))
        {
            Some((_, rel)) => {
                ssd.bindings.retain(|b| b.elem != ElemRef::Sys(0));
                match ctx.ssv(rel, &ssd.root) {
                    Ok(set) => cli_set = Some(set),
                    Err(p) => ctx.problems.push(p),
                }
            }
            None => {
                let list: Vec<String> = sets.iter().map(|(n, r)| format!("{n} ({r})")).collect();
                return Err(vec![format!(
                    "  --parameter-set {want}: no parameter set of that name in the package's resources/ (sets: {})",
                    if list.is_empty() {
                        "none".to_owned()
                    } else {
                        list.join(", ")
                    }
                )]);
            }
        }
    }

    // Parameters: the bindings in order (a later value wins), then --set on top.
    let mut values: Vec<BTreeMap<String, (ParamValue, Origin)>> =
        vec![BTreeMap::new(); ssd.components.len()];
    let mut apply = |ctx: &mut Ctx<'_>,
                     elem: ElemRef,
                     prefix: &str,
                     params: &[Param],
                     mapping: &[MapEntry]| {
        let b = params::Binding {
            elem,
            prefix: prefix.to_owned(),
            values: BindingValues::Inline(Vec::new()),
            mapping: Mapping::None,
        };
        match params::resolve(&ssd, &b, params, mapping) {
            Ok((resolved, unresolved)) => {
                for (name, o) in unresolved {
                    log::warn!(
                        "{o}: no element of the system has the parameter \"{name}\"; ignored (as the SSP standard says)"
                    );
                }
                for r in resolved {
                    let Some((_, info)) = &fmus[r.comp] else {
                        continue;
                    };
                    let cname = &ssd.components[r.comp].name;
                    match info.var(&r.var) {
                        None => log::warn!(
                            "{}: {cname} has no variable \"{}\"; the parameter is ignored (as the SSP standard says)",
                            r.origin,
                            r.var
                        ),
                        Some(v) => {
                            if let (Some(pu), Some(vu)) = (&r.unit, &v.unit)
                                && pu != vu
                            {
                                ctx.problems.push(SspProblem {
                                    origin: r.origin.clone(),
                                    message: format!(
                                        "{cname}.{} is in {vu}, the parameter in {pu}: cosim converts no units",
                                        r.var
                                    ),
                                });
                                continue;
                            }
                            values[r.comp].insert(r.var, (r.value, r.origin));
                        }
                    }
                }
            }
            Err(p) => ctx.problems.push(p),
        }
    };
    if let Some((_, set)) = &cli_set {
        apply(&mut ctx, ElemRef::Sys(0), "", set, &[]);
    }
    for b in ssd.bindings.clone() {
        let set = match &b.values {
            BindingValues::Inline(v) => Ok(v.clone()),
            BindingValues::File { source, origin } => ctx.ssv(source, origin).map(|s| s.1),
        };
        let mapping = match &b.mapping {
            Mapping::None => Ok(Vec::new()),
            Mapping::Inline(m) => Ok(m.clone()),
            Mapping::File { source, origin } => ctx.ssm(source, origin),
        };
        match (set, mapping) {
            (Ok(set), Ok(mapping)) => apply(&mut ctx, b.elem, &b.prefix, &set, &mapping),
            (Err(p), _) | (_, Err(p)) => ctx.problems.push(p),
        }
    }

    // Timing: the default experiment, the step from the FMUs.
    let start = ssd.start.as_ref().map_or(0.0, |s| s.0);
    if ssd.stop.is_none() && overrides.stop.is_none() {
        ctx.problems.push(SspProblem {
            origin: ssd.root.clone(),
            message:
                "no stop time: the SSD has no ssd:DefaultExperiment stopTime; give --stop-time"
                    .into(),
        });
    }
    let step = fmus
        .iter()
        .flatten()
        .filter_map(|(_, i)| i.default_step)
        .filter(|h| *h > 0.0)
        .reduce(f64::min);
    if step.is_none() && overrides.step.is_none() {
        ctx.problems.push(SspProblem {
            origin: ssd.root.clone(),
            message: "no communication step: SSP 1.0 has no place for it and no FMU declares a DefaultExperiment stepSize; give --step".into(),
        });
    }
    if !ctx.problems.is_empty() {
        return Err(render_all(&ctx, pkg, &ctx.problems));
    }

    // The generated description.
    let mut g = Gen::default();
    g.line(&format!("name = {}", q(&ssd.name)), Some(&ssd.root));
    let exp = ssd.stop.as_ref().map(|s| s.1.clone());
    g.line(
        &format!("start = {}", toml::Value::Float(start)),
        exp.as_ref(),
    );
    if let Some((stop, o)) = &ssd.stop {
        g.line(&format!("stop = {}", toml::Value::Float(*stop)), Some(o));
    }
    if let Some(h) = step {
        g.line(&format!("step = {}", toml::Value::Float(h)), None);
    }
    g.line("connections = [", None);
    for c in &ssd.connections {
        let text = format!(
            "{}.{} -> {}.{}",
            ssd.components[c.from.0].name, c.from.1, ssd.components[c.to.0].name, c.to.1
        );
        g.line(&format!("  {},", q(&text)), Some(&c.origin));
    }
    g.line("]", None);
    for (i, c) in ssd.components.iter().enumerate() {
        let Some((path, _)) = &fmus[i] else { continue };
        g.line("[[components]]", None);
        g.line(&format!("name = {}", q(&c.name)), Some(&c.origin));
        g.line(
            &format!("fmu = {}", q(&path.display().to_string())),
            Some(&c.origin),
        );
        g.line("[components.parameters]", None);
        for (k, (v, o)) in &values[i] {
            g.line(&format!("{} = {}", q(k), value_text(v)), Some(o));
        }
    }
    let src = Source {
        name: ctx.pkg.ssd_file.name.clone(),
        text: &g.text,
        base_dir: pkg.dir.to_path_buf(),
    };
    validate_source(&src, overrides, &cached).map_err(|problems| {
        let mapped: Vec<SspProblem> = problems.into_iter().map(|p| to_ssp(&g, &ssd, p)).collect();
        render_all(&ctx, pkg, &mapped)
    })
}

fn to_ssp(g: &Gen, ssd: &Ssd, p: Problem) -> SspProblem {
    let origin = match &p.loc {
        Loc::File(span) => g.origin_of(span.start).cloned(),
        Loc::Cli(opt) => Some(Origin {
            file: opt.clone(),
            line: 0,
            element: String::new(),
        }),
        Loc::Whole => None,
    };
    SspProblem {
        origin: origin.unwrap_or_else(|| Origin {
            file: ssd.root.file.clone(),
            line: 0,
            element: String::new(),
        }),
        message: p.message,
    }
}

fn render_all(ctx: &Ctx<'_>, pkg: &Package<'_>, problems: &[SspProblem]) -> Vec<String> {
    let files = ctx.files.borrow();
    let all: Vec<&XmlFile> = std::iter::once(pkg.ssd_file).chain(files.iter()).collect();
    super::render(problems, &all)
}
