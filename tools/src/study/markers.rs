//! The `<!-- study:NAME -->` … `<!-- /study:NAME -->` regions of docs/REPORT.md.

use std::collections::BTreeMap;

/// Replaces the content of every `<!-- study:NAME -->…<!-- /study:NAME -->` region whose
/// NAME is in `values`. Returns the new text, the number of regions replaced and the
/// names of regions without a value.
pub fn fill_markers(text: &str, values: &BTreeMap<String, String>) -> (String, usize, Vec<String>) {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut replaced = 0;
    let mut unknown = Vec::new();
    while let Some(i) = rest.find("<!-- study:") {
        let after = &rest[i + "<!-- study:".len()..];
        let Some(j) = after.find(" -->") else { break };
        let name = &after[..j];
        let open_end = i + "<!-- study:".len() + j + " -->".len();
        let close = format!("<!-- /study:{name} -->");
        let Some(k) = rest[open_end..].find(&close) else {
            out.push_str(&rest[..open_end]);
            rest = &rest[open_end..];
            continue;
        };
        out.push_str(&rest[..open_end]);
        match values.get(name) {
            Some(v) => {
                out.push_str(v);
                replaced += 1;
            }
            None => {
                out.push_str(&rest[open_end..open_end + k]);
                unknown.push(name.to_string());
            }
        }
        out.push_str(&close);
        rest = &rest[open_end + k + close.len()..];
    }
    out.push_str(rest);
    (out, replaced, unknown)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_are_filled_inline_and_as_blocks() {
        let mut v = BTreeMap::new();
        v.insert("a".to_string(), "1.5".to_string());
        v.insert("t".to_string(), "\n| x |\n".to_string());
        let text = "x <!-- study:a -->old<!-- /study:a --> y\n<!-- study:t -->\nold\n<!-- /study:t -->\n<!-- study:zz -->keep<!-- /study:zz -->";
        let (out, n, unknown) = fill_markers(text, &v);
        assert_eq!(n, 2);
        assert_eq!(unknown, vec!["zz".to_string()]);
        assert_eq!(
            out,
            "x <!-- study:a -->1.5<!-- /study:a --> y\n<!-- study:t -->\n| x |\n<!-- /study:t -->\n<!-- study:zz -->keep<!-- /study:zz -->"
        );
        // Idempotent.
        assert_eq!(fill_markers(&out, &v).0, out);
    }
}
