//! `cosim info FMU`: what an FMU offers, from its modelDescription.xml alone (the binary
//! is not loaded).

use std::fmt::Write;
use std::path::Path;

use anyhow::Result;

use crate::model::{Causality, ModelInfo};

/// The report for the FMU at `path`.
pub fn describe(path: &Path) -> Result<String> {
    let m = ModelInfo::from_fmu(path)?;
    Ok(render(&path.display().to_string(), &m))
}

/// The report for a parsed description.
pub fn render(file: &str, m: &ModelInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{file}: FMI {} co-simulation FMU", m.fmi_version);
    let row = |s: &mut String, k: &str, v: &str| {
        let _ = writeln!(s, "  {k:<20}{v}");
    };
    row(&mut s, "model name", &m.model_name);
    row(&mut s, "modelIdentifier", &m.model_identifier);
    row(&mut s, "GUID", &m.guid);
    if let Some(v) = &m.version {
        row(&mut s, "version", v);
    }
    if let Some(g) = &m.generation_tool {
        row(&mut s, "generation tool", g);
    }
    if let Some(d) = &m.description {
        row(&mut s, "description", d);
    }
    let de = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v}"));
    row(
        &mut s,
        "default experiment",
        &format!(
            "start {} s, stop {} s, step {} s",
            de(m.default_start),
            de(m.default_stop),
            de(m.default_step)
        ),
    );
    let caps = [
        (
            "canHandleVariableCommunicationStepSize",
            m.can_handle_variable_step,
        ),
        ("canGetAndSetFMUstate", m.can_get_and_set_state),
        ("canSerializeFMUstate", m.can_serialize_state),
        ("canInterpolateInputs", m.can_interpolate_inputs),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            m.only_once_per_process,
        ),
        ("needsExecutionTool", m.needs_execution_tool),
    ];
    let yes: Vec<&str> = caps.iter().filter(|c| c.1).map(|c| c.0).collect();
    let no: Vec<&str> = caps.iter().filter(|c| !c.1).map(|c| c.0).collect();
    row(&mut s, "capabilities", &list(&yes));
    row(&mut s, "not declared", &list(&no));
    row(&mut s, "log categories", &list(&m.log_categories));
    let _ = writeln!(s);

    let mut table: Vec<[String; 8]> = vec![[
        "vr".into(),
        "name".into(),
        "causality".into(),
        "variability".into(),
        "type".into(),
        "start".into(),
        "unit".into(),
        "description".into(),
    ]];
    let order = [
        Causality::Input,
        Causality::Output,
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Local,
        Causality::Independent,
    ];
    for c in order {
        for v in m.variables.iter().filter(|v| v.causality == c) {
            table.push([
                v.vr.to_string(),
                v.name.clone(),
                v.causality.to_string(),
                v.variability.to_string(),
                v.ty.to_string(),
                v.start.clone().unwrap_or_default(),
                v.unit.clone().unwrap_or_default(),
                v.description.clone().unwrap_or_default(),
            ]);
        }
    }
    let widths: Vec<usize> = (0..7)
        .map(|i| {
            table
                .iter()
                .map(|r| r[i].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let _ = writeln!(s, "  {} variables:", m.variables.len());
    for r in &table {
        let mut line = String::from("  ");
        for i in 0..7 {
            let _ = write!(line, "{:<w$}  ", r[i], w = widths[i]);
        }
        line.push_str(&r[7]);
        let _ = writeln!(s, "{}", line.trim_end());
    }
    let _ = writeln!(s);
    let mut ft = Vec::new();
    for (i, v) in m.variables.iter().enumerate() {
        if let Some(deps) = m.feedthrough.get(&i)
            && !deps.is_empty()
        {
            let names: Vec<&str> = deps.iter().map(|&d| m.variables[d].name.as_str()).collect();
            ft.push(format!("{} <- {}", v.name, names.join(", ")));
        }
    }
    if ft.is_empty() {
        let _ = writeln!(
            s,
            "  direct feedthrough: none (no output depends directly on an input)"
        );
    } else {
        let _ = writeln!(s, "  direct feedthrough: {}", ft.join("; "));
    }
    s
}

fn list<S: AsRef<str>>(v: &[S]) -> String {
    if v.is_empty() {
        "-".into()
    } else {
        v.iter().map(AsRef::as_ref).collect::<Vec<_>>().join(", ")
    }
}
