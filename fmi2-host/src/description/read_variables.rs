//! Reading `<ModelVariables>` and applying the standard's per-variable rules (FMI 2.0
//! §2.2.7): legal causality × variability, allowed `initial`, when a start value is
//! required or forbidden, and `declaredType` resolution.

use std::collections::HashMap;
use std::sync::Arc;

use fmi2_types::{Causality, Initial, VarType, Variability, illegal_combination, initial_rule};

use super::error::DescriptionError;
use super::types::{SimpleType, TypeKind, Unit, check_order, one_type_element};
use super::variable::{ScalarVariable, VariableKind};
use super::xml::El;

/// What the variables are checked against.
pub(crate) struct Context<'c> {
    pub(crate) types: &'c HashMap<String, Arc<SimpleType>>,
    pub(crate) units: &'c [Unit],
    pub(crate) max_variables: usize,
}

/// The variables in document order and the name → position map.
pub(crate) fn read_variables(
    mv: El<'_, '_>,
    cx: &Context<'_>,
    warnings: &mut Vec<String>,
) -> Result<(Vec<ScalarVariable>, HashMap<String, usize>), DescriptionError> {
    // Counted before anything is allocated per variable.
    let n = mv
        .children()
        .filter(|c| c.name() == "ScalarVariable")
        .count();
    if n > cx.max_variables {
        return Err(mv.err(format!(
            "{n} variables exceed the limit of {}",
            cx.max_variables
        )));
    }
    let mut vars = Vec::with_capacity(n);
    let mut index = HashMap::with_capacity(n);
    let mut independent: Option<String> = None;
    for sv in mv.children().filter(|c| c.name() == "ScalarVariable") {
        let v = read_variable(sv, n, cx, warnings)?;
        if index.insert(v.name.clone(), vars.len()).is_some() {
            return Err(sv.attr_err("name", format!("duplicate variable name {:?}", v.name)));
        }
        if v.causality == Causality::Independent {
            if let Some(first) = &independent {
                return Err(sv.attr_err(
                    "causality",
                    format!(
                        "variable {:?} is a second independent variable (the first is {first:?})",
                        v.name
                    ),
                ));
            }
            if v.ty() != VarType::Real {
                return Err(sv.attr_err(
                    "causality",
                    format!("the independent variable {:?} must be a Real", v.name),
                ));
            }
            independent = Some(v.name.clone());
        }
        vars.push(v);
    }
    check_derivatives(mv, &vars)?;
    Ok((vars, index))
}

/// `derivative` must name another Real (1-based, in range).
fn check_derivatives(mv: El<'_, '_>, vars: &[ScalarVariable]) -> Result<(), DescriptionError> {
    let svs: Vec<El<'_, '_>> = mv
        .children()
        .filter(|c| c.name() == "ScalarVariable")
        .collect();
    for (pos, v) in vars.iter().enumerate() {
        let Some(d) = v.derivative() else { continue };
        let bad = match d.checked_sub(1).and_then(|i| vars.get(i)) {
            None => Some(format!("index {d} is not in 1..={}", vars.len())),
            Some(_) if d - 1 == pos => Some("a variable is not its own derivative".to_string()),
            Some(s) if s.ty() != VarType::Real => Some(format!(
                "index {d} is variable {:?}, a {}, not a Real",
                s.name,
                s.ty()
            )),
            Some(_) => None,
        };
        if let Some(why) = bad {
            let el = svs
                .get(pos)
                .and_then(|sv| sv.children().find(|c| c.name() == "Real"));
            let msg = format!("variable {:?}: derivative: {why}", v.name);
            return Err(match el {
                Some(e) => e.attr_err("derivative", msg),
                None => mv.err(msg),
            });
        }
    }
    Ok(())
}

fn read_variable(
    sv: El<'_, '_>,
    n: usize,
    cx: &Context<'_>,
    warnings: &mut Vec<String>,
) -> Result<ScalarVariable, DescriptionError> {
    let name = sv.req_name("name")?;
    let value_reference = sv
        .opt_u32("valueReference")?
        .ok_or_else(|| sv.attr_err("valueReference", "required attribute missing"))?;
    let causality = sv
        .opt_enum(
            "causality",
            Causality::from_xml_name,
            &Causality::ALL,
            Causality::xml_name,
        )?
        .unwrap_or(Causality::Local);
    let variability = sv
        .opt_enum(
            "variability",
            Variability::from_xml_name,
            &Variability::ALL,
            Variability::xml_name,
        )?
        .unwrap_or(Variability::Continuous);
    if let Some(why) = illegal_combination(causality, variability) {
        let attr = if sv.opt_str("variability").is_some() {
            "variability"
        } else {
            "causality"
        };
        return Err(sv.attr_err(
            attr,
            format!("variable {name:?}: causality {causality} with variability {variability} is illegal ({why})"),
        ));
    }
    let initial = sv.opt_enum(
        "initial",
        Initial::from_xml_name,
        &Initial::ALL,
        Initial::xml_name,
    )?;
    let (default, allowed) = initial_rule(causality, variability);
    if let Some(i) = initial
        && !allowed.contains(&i)
    {
        let msg = if allowed.is_empty() {
            format!("variable {name:?}: initial must not be given for causality {causality}")
        } else {
            let names: Vec<&str> = allowed.iter().map(|a| a.xml_name()).collect();
            format!(
                "variable {name:?}: initial {i} is not allowed for causality {causality} with variability {variability} (allowed: {})",
                names.join(", ")
            )
        };
        return Err(sv.attr_err("initial", msg));
    }
    let initial_effective = initial.or(default);
    let can_handle_multiple_set_per_time_instant =
        sv.opt_bool("canHandleMultipleSetPerTimeInstant")?;
    if can_handle_multiple_set_per_time_instant.is_some() && causality != Causality::Input {
        warnings.push(format!(
            "line {}: variable {name:?} has canHandleMultipleSetPerTimeInstant but is not an input",
            sv.line()
        ));
    }

    let te = one_type_element(sv, &format!("variable {name:?}"))?;
    let kind = read_kind(te, &name, n)?;
    let declared = resolve_declared(te, &name, &kind, cx)?;

    // FMI 2.0 §2.2.7: inputs and initial exact/approx need a start value; calculated
    // variables and the independent variable must not have one.
    let needs = causality == Causality::Input
        || matches!(initial_effective, Some(Initial::Exact | Initial::Approx));
    let forbidden =
        causality == Causality::Independent || initial_effective == Some(Initial::Calculated);
    let why = || match initial_effective {
        Some(i) => format!("causality {causality}, initial {i}"),
        None => format!("causality {causality}"),
    };
    if needs && !kind.has_start() {
        return Err(te.attr_err(
            "start",
            format!("variable {name:?} ({}) needs a start value", why()),
        ));
    }
    if forbidden && kind.has_start() {
        // The standard forbids it, but exporters write start values on computed locals
        // and outputs all the time; the value is meaningless, not dangerous: an importer
        // ignores it and says so rather than refusing the FMU.
        warnings.push(format!(
            "line {}: variable {name:?} ({}) has a start value, which FMI 2.0 does not allow; it is ignored",
            sv.line(),
            why()
        ));
    }

    let v = ScalarVariable {
        name,
        value_reference,
        description: sv.opt_string("description"),
        causality,
        variability,
        initial,
        initial_effective,
        can_handle_multiple_set_per_time_instant,
        kind,
        declared,
        line: sv.line(),
    };
    soft_checks(te, &v, cx, warnings);
    Ok(v)
}

fn read_kind(te: El<'_, '_>, name: &str, n: usize) -> Result<VariableKind, DescriptionError> {
    let declared_type = te.opt_string("declaredType");
    Ok(match te.name() {
        "Real" => VariableKind::Real {
            declared_type,
            quantity: te.opt_string("quantity"),
            unit: te.opt_string("unit"),
            display_unit: te.opt_string("displayUnit"),
            relative_quantity: te.opt_bool("relativeQuantity")?,
            min: te.opt_f64("min")?,
            max: te.opt_f64("max")?,
            nominal: te.opt_f64("nominal")?,
            unbounded: te.opt_bool("unbounded")?,
            start: te.opt_f64("start")?,
            derivative: match te.opt_u32("derivative")? {
                Some(d) => Some(usize::try_from(d).map_err(|_| {
                    te.attr_err("derivative", format!("index {d} is not in 1..={n}"))
                })?),
                None => None,
            },
            reinit: te.bool_or("reinit", false)?,
        },
        "Integer" => VariableKind::Integer {
            declared_type,
            quantity: te.opt_string("quantity"),
            min: te.opt_i32("min")?,
            max: te.opt_i32("max")?,
            start: te.opt_i32("start")?,
        },
        "Boolean" => VariableKind::Boolean {
            declared_type,
            start: te.opt_bool("start")?,
        },
        "String" => VariableKind::String {
            declared_type,
            start: te.opt_string("start"),
        },
        _ => VariableKind::Enumeration {
            declared_type: declared_type.ok_or_else(|| {
                te.attr_err(
                    "declaredType",
                    format!("enumeration variable {name:?} needs a declaredType"),
                )
            })?,
            quantity: te.opt_string("quantity"),
            min: te.opt_i32("min")?,
            max: te.opt_i32("max")?,
            start: te.opt_i32("start")?,
        },
    })
}

fn resolve_declared(
    te: El<'_, '_>,
    name: &str,
    kind: &VariableKind,
    cx: &Context<'_>,
) -> Result<Option<Arc<SimpleType>>, DescriptionError> {
    let Some(dt) = kind.declared_type() else {
        return Ok(None);
    };
    let t = cx.types.get(dt).ok_or_else(|| {
        te.attr_err(
            "declaredType",
            format!("variable {name:?}: no <SimpleType> named {dt:?}"),
        )
    })?;
    if t.ty() != kind.ty() {
        return Err(te.attr_err(
            "declaredType",
            format!(
                "variable {name:?} is a {} but type {dt:?} is a {}",
                kind.ty(),
                t.ty()
            ),
        ));
    }
    Ok(Some(Arc::clone(t)))
}

/// Issues the standard states but an importer can live with: warnings.
fn soft_checks(te: El<'_, '_>, v: &ScalarVariable, cx: &Context<'_>, warnings: &mut Vec<String>) {
    let line = te.line();
    match &v.kind {
        VariableKind::Real { min, max, .. } => check_order(te, *min, *max, warnings),
        VariableKind::Integer { min, max, .. } | VariableKind::Enumeration { min, max, .. } => {
            check_order(te, *min, *max, warnings)
        }
        _ => {}
    }
    let start = match &v.kind {
        VariableKind::Real { start, .. } => *start,
        VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => {
            start.map(f64::from)
        }
        _ => None,
    };
    if let Some(s) = start {
        let below = v.min().is_some_and(|m| s < m);
        let above = v.max().is_some_and(|m| s > m);
        if below || above {
            warnings.push(format!(
                "line {line}: variable {:?} has start {s} outside its [min, max]",
                v.name
            ));
        }
    }
    if let (
        VariableKind::Enumeration {
            start: Some(s),
            declared_type,
            ..
        },
        Some(TypeKind::Enumeration { items, .. }),
    ) = (&v.kind, v.declared.as_deref().map(|t| &t.kind))
        && !items.iter().any(|i| i.value == *s)
    {
        warnings.push(format!(
            "line {line}: variable {:?} has start {s}, no item of {declared_type:?}",
            v.name
        ));
    }
    // A unit must be defined when unit definitions are given at all; many tools write
    // units without definitions, so only then is a missing one worth a word.
    if !cx.units.is_empty()
        && let Some(u) = v.unit()
    {
        match cx.units.iter().find(|x| x.name == u) {
            None => warnings.push(format!(
                "line {line}: variable {:?} has unit {u:?}, not in <UnitDefinitions>",
                v.name
            )),
            Some(unit) => {
                if let Some(du) = v.display_unit()
                    && !unit.display_units.iter().any(|d| d.name == du)
                {
                    warnings.push(format!(
                        "line {line}: variable {:?} has display unit {du:?}, not a display unit of {u:?}",
                        v.name
                    ));
                }
            }
        }
    }
}
