//! The variable table as Markdown, for docs/fmus.md: generated from the same
//! [`ModelInfo`] as the XML, and checked against docs/fmus.md by each FMU's tests.

use std::fmt::Write;

use crate::variables::{ModelInfo, Start};
use crate::xml::real;

/// Marker lines around a generated table in a Markdown file.
pub fn markers(info: &ModelInfo) -> (String, String) {
    (
        format!(
            "<!-- variables:{} (generated from the Rust variable table; PRC_FMU_BLESS=1 cargo test updates it) -->",
            info.model_identifier
        ),
        format!("<!-- /variables:{} -->", info.model_identifier),
    )
}

/// One Markdown table row per variable.
pub fn variable_table(info: &ModelInfo) -> String {
    let mut t = String::from(
        "| vr | name | causality | type | unit | start | description |\n|---|---|---|---|---|---|---|\n",
    );
    for v in info.variables {
        let start = match v.start {
            Start::None => String::new(),
            Start::Real(x) if x.abs() >= 1e300 => {
                if x > 0.0 {
                    "1e300".into()
                } else {
                    "−1e300".into()
                }
            }
            Start::Real(x) => real(x),
            Start::Integer(x) => x.to_string(),
            Start::Boolean(x) => x.to_string(),
            Start::String(x) => format!("`{x}`"),
        };
        let ty = v.ty.xml_name();
        writeln!(
            t,
            "| {} | `{}` | {} | {} | {} | {} | {} |",
            v.vr,
            v.name,
            v.causality.xml_name(),
            ty,
            v.unit.unwrap_or(""),
            start,
            v.description.replace('|', "\\|")
        )
        .unwrap();
    }
    t
}

/// Check (or, with `bless`, rewrite) the generated table between the markers in `path`.
pub fn check_readme(info: &ModelInfo, path: &std::path::Path, bless: bool) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (begin, end) = markers(info);
    let table = variable_table(info);
    let (Some(a), Some(b)) = (text.find(&begin), text.find(&end)) else {
        return Err(format!(
            "{}: markers for {} not found ({begin})",
            path.display(),
            info.model_identifier
        ));
    };
    let current = &text[a + begin.len()..b];
    let wanted = format!("\n{table}");
    if current == wanted {
        return Ok(());
    }
    if bless {
        let updated = format!("{}{}{}", &text[..a + begin.len()], wanted, &text[b..]);
        std::fs::write(path, updated).map_err(|e| e.to_string())?;
        return Ok(());
    }
    Err(format!(
        "{}: the {} variable table differs from the Rust table; regenerate with PRC_FMU_BLESS=1 cargo test --release",
        path.display(),
        info.model_identifier
    ))
}
