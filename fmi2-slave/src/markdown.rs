//! The variable table as Markdown, for an FMU's documentation: generated from the same
//! [`ModelInfo`] as the XML, so a test can check a checked-in copy against it.

use std::fmt::Write;

use crate::variables::{ModelInfo, Start};
use crate::xml::real;

/// Where the generated table of the model `id` (its modelIdentifier) sits in `text`: the end of the begin marker
/// `<!-- variables:<modelIdentifier> … -->` (any note may follow the identifier) and the
/// start of the end marker `<!-- /variables:<modelIdentifier> -->`.
fn table_span(id: &str, text: &str) -> Option<(usize, usize)> {
    let begin = format!("<!-- variables:{id}");
    let end = format!("<!-- /variables:{id} -->");
    // The identifier must end there (ArmPlant is not ArmPlant2).
    let a = text.match_indices(&begin).map(|(i, _)| i).find(|&i| {
        matches!(
            text[i + begin.len()..].chars().next(),
            Some(' ' | '-' | '\n')
        )
    })?;
    let a = a + text[a..].find("-->")? + "-->".len();
    let b = a + text[a..].find(&end)?;
    Some((a, b))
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

/// Check (or, with `bless`, rewrite) the generated table between the markers (see
/// `table_span`) in the Markdown file `path`; `regenerate` says how, in the error.
pub fn check_table(
    info: &ModelInfo,
    path: &std::path::Path,
    bless: bool,
    regenerate: &str,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let Some((a, b)) = table_span(info.model_identifier, &text) else {
        return Err(format!(
            "{}: markers <!-- variables:{id} ... --> and <!-- /variables:{id} --> not found",
            path.display(),
            id = info.model_identifier
        ));
    };
    let wanted = format!("\n{}", variable_table(info));
    if text[a..b] == wanted {
        return Ok(());
    }
    if bless {
        let updated = format!("{}{}{}", &text[..a], wanted, &text[b..]);
        std::fs::write(path, updated).map_err(|e| e.to_string())?;
        return Ok(());
    }
    Err(format!(
        "{}: the {} variable table differs from the Rust table; regenerate with {regenerate}",
        path.display(),
        info.model_identifier
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_found_after_any_note_and_not_in_a_longer_identifier() {
        let text = "<!-- variables:M2 x -->\nold\n<!-- /variables:M2 -->\n<!-- variables:M (any note) -->\nold\n<!-- /variables:M -->";
        let (a, b) = table_span("M", text).unwrap();
        assert_eq!(&text[a..b], "\nold\n");
        assert!(text[..a].ends_with("(any note) -->"));
        assert!(table_span("M", "<!-- variables:MM -->\n<!-- /variables:M -->").is_none());
    }
}
