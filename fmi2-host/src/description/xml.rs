//! Typed access to elements and attributes of the parsed document, each failure turned
//! into a [`DescriptionError`] that names element, attribute and line.
//!
//! The lexical forms are XML Schema's: `xs:double` (decimal or scientific, `INF`,
//! `-INF`, `NaN`), `xs:int`/`xs:unsignedInt`, `xs:boolean` (`true`, `false`, `1`, `0`),
//! all with surrounding whitespace collapsed as the schema's `whiteSpace="collapse"` does.

use roxmltree::Node;

use super::error::DescriptionError;

/// The source text's line starts, so that a byte offset becomes a line in O(log n)
/// (roxmltree's `text_pos_at` scans from the start, quadratic over a million variables).
pub(crate) struct Lines {
    newlines: Vec<usize>,
}

impl Lines {
    pub(crate) fn new(text: &str) -> Lines {
        Lines {
            newlines: text
                .bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i)
                .collect(),
        }
    }

    /// 1-based line of a byte offset.
    pub(crate) fn line(&self, pos: usize) -> u32 {
        let line = self.newlines.partition_point(|&nl| nl < pos) + 1;
        u32::try_from(line).unwrap_or(u32::MAX)
    }
}

/// An element of the document with the line table, for error positions.
#[derive(Clone, Copy)]
pub(crate) struct El<'a, 'i> {
    pub(crate) node: Node<'a, 'i>,
    lines: &'a Lines,
}

impl<'a, 'i> El<'a, 'i> {
    pub(crate) fn new(node: Node<'a, 'i>, lines: &'a Lines) -> El<'a, 'i> {
        El { node, lines }
    }

    /// Local name of the element.
    pub(crate) fn name(&self) -> &'a str {
        self.node.tag_name().name()
    }

    /// 1-based line of the element's start tag.
    pub(crate) fn line(&self) -> u32 {
        self.lines.line(self.node.range().start)
    }

    /// An error about the element as a whole.
    pub(crate) fn err(&self, message: impl Into<String>) -> DescriptionError {
        DescriptionError {
            line: Some(self.line()),
            element: Some(self.name().to_string()),
            attribute: None,
            message: message.into(),
        }
    }

    /// An error about one attribute, positioned at the attribute when it is present.
    pub(crate) fn attr_err(&self, attr: &str, message: impl Into<String>) -> DescriptionError {
        let line = match self.node.attribute_node(attr) {
            Some(a) => self.lines.line(a.range().start),
            None => self.line(),
        };
        DescriptionError {
            line: Some(line),
            element: Some(self.name().to_string()),
            attribute: Some(attr.to_string()),
            message: message.into(),
        }
    }

    /// Child elements (text, comments and processing instructions skipped).
    pub(crate) fn children(&self) -> impl Iterator<Item = El<'a, 'i>> + use<'a, 'i> {
        let lines = self.lines;
        self.node
            .children()
            .filter(|n| n.is_element())
            .map(move |node| El { node, lines })
    }

    /// The child element of that name, refusing a second one.
    pub(crate) fn child(&self, name: &str) -> Result<Option<El<'a, 'i>>, DescriptionError> {
        let mut found = None;
        for c in self.children().filter(|c| c.name() == name) {
            if found.is_some() {
                return Err(c.err(format!(
                    "<{name}> appears more than once in <{}>",
                    self.name()
                )));
            }
            found = Some(c);
        }
        Ok(found)
    }

    /// The raw attribute value.
    pub(crate) fn opt_str(&self, attr: &str) -> Option<&'a str> {
        self.node.attribute(attr)
    }

    /// A required attribute.
    pub(crate) fn req_str(&self, attr: &str) -> Result<&'a str, DescriptionError> {
        self.opt_str(attr)
            .ok_or_else(|| self.attr_err(attr, "required attribute missing"))
    }

    /// A required attribute that must not be empty (names, identifiers).
    pub(crate) fn req_name(&self, attr: &str) -> Result<String, DescriptionError> {
        let v = self.req_str(attr)?;
        if v.is_empty() {
            return Err(self.attr_err(attr, "must not be empty"));
        }
        Ok(v.to_string())
    }

    /// An optional string attribute, copied.
    pub(crate) fn opt_string(&self, attr: &str) -> Option<String> {
        self.opt_str(attr).map(str::to_string)
    }

    /// An optional `xs:double`.
    pub(crate) fn opt_f64(&self, attr: &str) -> Result<Option<f64>, DescriptionError> {
        self.opt_parsed(attr, parse_f64, "not a number")
    }

    /// An optional `xs:int`.
    pub(crate) fn opt_i32(&self, attr: &str) -> Result<Option<i32>, DescriptionError> {
        self.opt_parsed(attr, |s| s.parse().ok(), "not a 32-bit integer")
    }

    /// An optional `xs:unsignedInt`.
    pub(crate) fn opt_u32(&self, attr: &str) -> Result<Option<u32>, DescriptionError> {
        self.opt_parsed(attr, |s| s.parse().ok(), "not an unsigned 32-bit integer")
    }

    /// An optional `xs:boolean`.
    pub(crate) fn opt_bool(&self, attr: &str) -> Result<Option<bool>, DescriptionError> {
        self.opt_parsed(attr, parse_bool, "not a boolean (true, false, 1 or 0)")
    }

    /// An `xs:boolean` with the schema's default.
    pub(crate) fn bool_or(&self, attr: &str, default: bool) -> Result<bool, DescriptionError> {
        Ok(self.opt_bool(attr)?.unwrap_or(default))
    }

    /// An enumerated attribute, refusing unknown values by name.
    pub(crate) fn opt_enum<T: Copy>(
        &self,
        attr: &str,
        from: fn(&str) -> Option<T>,
        all: &[T],
        name: fn(T) -> &'static str,
    ) -> Result<Option<T>, DescriptionError> {
        let Some(raw) = self.opt_str(attr) else {
            return Ok(None);
        };
        from(raw.trim()).map(Some).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
            self.attr_err(
                attr,
                format!(
                    "unknown value {:?} (expected one of {})",
                    raw,
                    names.join(", ")
                ),
            )
        })
    }

    fn opt_parsed<T>(
        &self,
        attr: &str,
        parse: impl Fn(&str) -> Option<T>,
        what: &str,
    ) -> Result<Option<T>, DescriptionError> {
        let Some(raw) = self.opt_str(attr) else {
            return Ok(None);
        };
        parse(raw.trim_matches(is_xml_space))
            .map(Some)
            .ok_or_else(|| self.attr_err(attr, format!("{what}: {}", quoted(raw))))
    }
}

fn is_xml_space(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\n' | '\r')
}

/// A value for an error message, cut to a readable length (values may be 1 MiB).
pub(crate) fn quoted(raw: &str) -> String {
    const MAX: usize = 60;
    if raw.len() <= MAX {
        return format!("{raw:?}");
    }
    let mut end = MAX;
    while !raw.is_char_boundary(end) {
        end -= 1;
    }
    format!("{:?}… ({} bytes)", &raw[..end], raw.len())
}

/// `xs:double`: Rust's float syntax restricted to the schema's characters (Rust would
/// also take `inf`, `infinity` and `nan`, which the schema does not), plus the schema's
/// `INF`, `+INF`, `-INF` and `NaN`.
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    match s {
        "INF" | "+INF" => return Some(f64::INFINITY),
        "-INF" => return Some(f64::NEG_INFINITY),
        "NaN" => return Some(f64::NAN),
        _ => {}
    }
    if s.is_empty()
        || !s
            .bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'))
        || !s.bytes().any(|b| b.is_ascii_digit())
    {
        return None;
    }
    s.parse().ok()
}

/// `xs:boolean`.
pub(crate) fn parse_bool(s: &str) -> Option<bool> {
    match s {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_follow_the_schema() {
        assert_eq!(parse_f64("1.5e3"), Some(1500.0));
        assert_eq!(parse_f64("-.5"), Some(-0.5));
        assert_eq!(parse_f64("INF"), Some(f64::INFINITY));
        assert_eq!(parse_f64("-INF"), Some(f64::NEG_INFINITY));
        assert!(parse_f64("NaN").is_some_and(f64::is_nan));
        for bad in [
            "", "inf", "nan", "infinity", "abc", "1,5", "e", ".", "0x10", "1 2",
        ] {
            assert_eq!(parse_f64(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn booleans_follow_the_schema() {
        assert_eq!(parse_bool("1"), Some(true));
        assert_eq!(parse_bool("false"), Some(false));
        assert_eq!(parse_bool("True"), None);
        assert_eq!(parse_bool("yes"), None);
    }

    #[test]
    fn lines_are_one_based() {
        let l = Lines::new("a\nb\n\nc");
        assert_eq!(l.line(0), 1);
        assert_eq!(l.line(1), 1);
        assert_eq!(l.line(2), 2);
        assert_eq!(l.line(5), 4);
    }

    #[test]
    fn long_values_are_cut_in_messages() {
        let long = "é".repeat(100);
        let q = quoted(&long);
        assert!(q.len() < 100, "{q}");
        assert!(q.ends_with("(200 bytes)"));
    }
}
