//! `<ModelStructure>` (fmi2ModelStructure.xsd, FMI 2.0 §2.2.8): which variables the
//! outputs, derivatives and initial unknowns depend on.

use std::collections::HashSet;

use fmi2_types::{Causality, Initial};

use super::error::DescriptionError;
use super::variable::ScalarVariable;
use super::xml::{El, quoted};

/// `<ModelStructure>`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelStructure {
    /// `<Outputs>`: exactly the variables with causality output.
    pub outputs: Vec<Unknown>,
    /// `<Derivatives>`: the state derivatives.
    pub derivatives: Vec<Unknown>,
    /// `<InitialUnknowns>`: what initialization computes.
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unknown>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    /// 1-based index into the model variables.
    pub index: usize,
    /// 1-based indices of the variables it depends on. `None`: the attribute is absent,
    /// meaning it may depend on every known; `Some(vec![])`: it depends on none.
    pub dependencies: Option<Vec<usize>>,
    /// How it depends on each of `dependencies` (same length), if given.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

/// One entry of `dependenciesKind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    /// Depends, possibly nonlinearly.
    Dependent,
    /// Linearly with a constant factor.
    Constant,
    /// Linearly with a factor fixed after initialization.
    Fixed,
    /// Linearly with a factor that changes with tunable parameters.
    Tunable,
    /// Linearly with a factor that changes only at events.
    Discrete,
}

impl DependencyKind {
    /// Every kind.
    pub const ALL: [DependencyKind; 5] = [
        DependencyKind::Dependent,
        DependencyKind::Constant,
        DependencyKind::Fixed,
        DependencyKind::Tunable,
        DependencyKind::Discrete,
    ];

    /// Value in modelDescription.xml.
    pub const fn xml_name(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Tunable => "tunable",
            DependencyKind::Discrete => "discrete",
        }
    }

    /// The kind named by a value.
    pub fn from_xml_name(name: &str) -> Option<DependencyKind> {
        DependencyKind::ALL
            .into_iter()
            .find(|k| k.xml_name() == name)
    }
}

pub(crate) fn read_structure(
    ms: El<'_, '_>,
    vars: &[ScalarVariable],
    warnings: &mut Vec<String>,
) -> Result<ModelStructure, DescriptionError> {
    let outputs_el = ms.child("Outputs")?;
    let derivatives_el = ms.child("Derivatives")?;
    let initial_el = ms.child("InitialUnknowns")?;
    let structure = ModelStructure {
        outputs: read_list(outputs_el, vars)?,
        derivatives: read_list(derivatives_el, vars)?,
        initial_unknowns: read_list(initial_el, vars)?,
    };
    check_outputs(
        outputs_el.unwrap_or(ms),
        outputs_el,
        &structure,
        vars,
        warnings,
    )?;
    check_derivatives(derivatives_el, &structure, vars)?;
    check_initial_unknowns(ms, &structure, vars, warnings);
    Ok(structure)
}

fn read_list(
    list: Option<El<'_, '_>>,
    vars: &[ScalarVariable],
) -> Result<Vec<Unknown>, DescriptionError> {
    let Some(list) = list else {
        return Ok(Vec::new());
    };
    let mut seen = HashSet::new();
    let mut unknowns = Vec::new();
    for u in list.children().filter(|c| c.name() == "Unknown") {
        let index = in_range(u, "index", u.opt_u32("index")?, vars.len())?
            .ok_or_else(|| u.attr_err("index", "required attribute missing"))?;
        if !seen.insert(index) {
            return Err(u.attr_err(
                "index",
                format!(
                    "variable {index} ({:?}) is listed twice in <{}>",
                    vars[index - 1].name,
                    list.name()
                ),
            ));
        }
        let dependencies = match u.opt_str("dependencies") {
            None => None,
            Some(raw) => {
                let mut deps = Vec::new();
                for word in raw.split_ascii_whitespace() {
                    let d = word.parse::<u32>().map_err(|_| {
                        u.attr_err(
                            "dependencies",
                            format!("not a list of variable indices: {}", quoted(raw)),
                        )
                    })?;
                    deps.extend(in_range(u, "dependencies", Some(d), vars.len())?);
                }
                Some(deps)
            }
        };
        let dependencies_kind = match u.opt_str("dependenciesKind") {
            None => None,
            Some(raw) => {
                let mut kinds = Vec::new();
                for word in raw.split_ascii_whitespace() {
                    kinds.push(DependencyKind::from_xml_name(word).ok_or_else(|| {
                        u.attr_err(
                            "dependenciesKind",
                            format!(
                                "unknown value {word:?} (expected dependent, constant, fixed, tunable or discrete)"
                            ),
                        )
                    })?);
                }
                let n_deps = dependencies.as_ref().map(Vec::len);
                if n_deps != Some(kinds.len()) {
                    return Err(u.attr_err(
                        "dependenciesKind",
                        match n_deps {
                            None => "given without dependencies".to_string(),
                            Some(n) => {
                                format!("has {} entries but dependencies has {n}", kinds.len())
                            }
                        },
                    ));
                }
                Some(kinds)
            }
        };
        unknowns.push(Unknown {
            index,
            dependencies,
            dependencies_kind,
        });
    }
    Ok(unknowns)
}

/// A 1-based variable index, checked against the number of variables.
fn in_range(
    u: El<'_, '_>,
    attr: &str,
    i: Option<u32>,
    n: usize,
) -> Result<Option<usize>, DescriptionError> {
    let Some(i) = i else { return Ok(None) };
    match usize::try_from(i) {
        Ok(i) if (1..=n).contains(&i) => Ok(Some(i)),
        _ => Err(u.attr_err(
            attr,
            format!("variable index {i} is not in 1..={n} (the number of variables)"),
        )),
    }
}

/// `<Outputs>` lists exactly the variables with causality output (FMI 2.0 §2.2.8).
fn check_outputs(
    at: El<'_, '_>,
    outputs_el: Option<El<'_, '_>>,
    s: &ModelStructure,
    vars: &[ScalarVariable],
    warnings: &mut Vec<String>,
) -> Result<(), DescriptionError> {
    let listed: HashSet<usize> = s.outputs.iter().map(|u| u.index).collect();
    if let Some(list) = outputs_el {
        let unknowns = list.children().filter(|c| c.name() == "Unknown");
        for (u, el) in s.outputs.iter().zip(unknowns) {
            let v = &vars[u.index - 1];
            if v.causality != Causality::Output {
                return Err(el.attr_err(
                    "index",
                    format!(
                        "<Outputs> lists variable {} ({:?}) whose causality is {}, not output",
                        u.index, v.name, v.causality
                    ),
                ));
            }
        }
    }
    if let Some((i, v)) = vars
        .iter()
        .enumerate()
        .find(|(i, v)| v.causality == Causality::Output && !listed.contains(&(i + 1)))
    {
        return Err(at.err(format!(
            "output variable {:?} (index {}) is missing from <ModelStructure><Outputs>",
            v.name,
            i + 1
        )));
    }
    if s.outputs.windows(2).any(|w| w[0].index > w[1].index) {
        warnings.push(format!(
            "line {}: <Outputs> is not ordered by variable index",
            at.line()
        ));
    }
    Ok(())
}

/// Every `<Derivatives>` entry is a Real with a `derivative` attribute.
fn check_derivatives(
    list: Option<El<'_, '_>>,
    s: &ModelStructure,
    vars: &[ScalarVariable],
) -> Result<(), DescriptionError> {
    let Some(list) = list else { return Ok(()) };
    let unknowns = list.children().filter(|c| c.name() == "Unknown");
    for (u, el) in s.derivatives.iter().zip(unknowns) {
        let v = &vars[u.index - 1];
        if v.derivative().is_none() {
            return Err(el.attr_err(
                "index",
                format!(
                    "<Derivatives> lists variable {} ({:?}), which is not a Real with a derivative attribute",
                    u.index, v.name
                ),
            ));
        }
    }
    Ok(())
}

/// FMI 2.0 §2.2.8: InitialUnknowns are the outputs with initial approx/calculated, the
/// calculated parameters, and the states and derivatives with initial approx/calculated.
/// Tools get this wrong often enough (and an importer rarely needs it) that a mismatch
/// is a warning.
fn check_initial_unknowns(
    ms: El<'_, '_>,
    s: &ModelStructure,
    vars: &[ScalarVariable],
    warnings: &mut Vec<String>,
) {
    let not_exact = |i: usize| {
        matches!(
            vars[i - 1].initial_effective,
            Some(Initial::Approx | Initial::Calculated)
        )
    };
    let mut expected: HashSet<usize> = HashSet::new();
    for (i, v) in vars.iter().enumerate() {
        let idx = i + 1;
        if (v.causality == Causality::Output && not_exact(idx))
            || v.causality == Causality::CalculatedParameter
        {
            expected.insert(idx);
        }
    }
    for d in &s.derivatives {
        if not_exact(d.index) {
            expected.insert(d.index);
        }
        if let Some(state) = vars[d.index - 1].derivative()
            && not_exact(state)
        {
            expected.insert(state);
        }
    }
    let listed: HashSet<usize> = s.initial_unknowns.iter().map(|u| u.index).collect();
    let mut missing: Vec<usize> = expected.difference(&listed).copied().collect();
    missing.sort_unstable();
    if let Some(&i) = missing.first() {
        warnings.push(format!(
            "line {}: <InitialUnknowns> lacks {} expected variable(s), e.g. {:?}",
            ms.line(),
            missing.len(),
            vars[i - 1].name
        ));
    }
    let mut extra: Vec<usize> = listed.difference(&expected).copied().collect();
    extra.sort_unstable();
    if let Some(&i) = extra.first() {
        warnings.push(format!(
            "line {}: <InitialUnknowns> lists {} unexpected variable(s), e.g. {:?}",
            ms.line(),
            extra.len(),
            vars[i - 1].name
        ));
    }
}
