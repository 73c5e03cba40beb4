//! The reader's error type and its resource limits.

use std::fmt;

/// Why a modelDescription.xml was refused.
///
/// Every error the reader raises after the XML is well-formed carries the line, and, when
/// the problem is in one, the element and the attribute; well-formedness errors carry the
/// line roxmltree reports. Only errors about the input as a whole (too large, not UTF-8,
/// unreadable file) have no line.
#[derive(thiserror::Error, Debug, Clone, PartialEq, Eq)]
#[error("{}", self.render())]
pub struct DescriptionError {
    /// 1-based line in modelDescription.xml.
    pub line: Option<u32>,
    /// Element the problem is in (`Real`, `ScalarVariable`, ...).
    pub element: Option<String>,
    /// Attribute the problem is in.
    pub attribute: Option<String>,
    /// What is wrong, never empty.
    pub message: String,
}

impl DescriptionError {
    /// An error about the whole input (no position).
    pub(crate) fn input(message: impl Into<String>) -> DescriptionError {
        DescriptionError {
            line: None,
            element: None,
            attribute: None,
            message: message.into(),
        }
    }

    /// `modelDescription.xml line 12, <Real> attribute start: not a number: "abc"`.
    fn render(&self) -> String {
        let mut s = String::from("modelDescription.xml");
        if let Some(line) = self.line {
            s.push_str(&format!(" line {line}"));
        }
        if let Some(element) = &self.element {
            s.push_str(&format!(", <{element}>"));
        }
        if let Some(attribute) = &self.attribute {
            s.push_str(&format!(" attribute {attribute}"));
        }
        s.push_str(": ");
        s.push_str(&self.message);
        s
    }
}

/// Resource limits of the reader, so that a hostile modelDescription.xml costs bounded
/// time and memory. The defaults are far above what real FMUs need (the largest
/// industrial models have a few hundred thousand variables in some tens of MiB).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReaderLimits {
    /// Largest accepted input in bytes. Default 64 MiB.
    pub max_input_bytes: usize,
    /// Largest number of XML nodes (elements, text, comments) roxmltree may build; it
    /// stops parsing there, so memory stays bounded (about 50 bytes a node). Default
    /// 8 000 000.
    pub max_nodes: u32,
    /// Deepest element nesting (the root element is depth 1). modelDescription.xml
    /// needs 4 levels plus whatever annotations hold. Default 64.
    pub max_depth: usize,
    /// Longest attribute value in bytes. Default 1 MiB.
    pub max_attribute_bytes: usize,
    /// Largest number of `<ScalarVariable>` elements. Default 1 000 000.
    pub max_variables: usize,
}

impl ReaderLimits {
    /// The documented defaults (also `Default`).
    pub const DEFAULT: ReaderLimits = ReaderLimits {
        max_input_bytes: 64 << 20,
        max_nodes: 8_000_000,
        max_depth: 64,
        max_attribute_bytes: 1 << 20,
        max_variables: 1_000_000,
    };
}

impl Default for ReaderLimits {
    fn default() -> Self {
        ReaderLimits::DEFAULT
    }
}

impl fmt::Display for ReaderLimits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "input ≤ {} bytes, ≤ {} nodes, depth ≤ {}, attribute values ≤ {} bytes, ≤ {} variables",
            self.max_input_bytes,
            self.max_nodes,
            self.max_depth,
            self.max_attribute_bytes,
            self.max_variables
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_line_element_and_attribute() {
        let e = DescriptionError {
            line: Some(12),
            element: Some("Real".into()),
            attribute: Some("start".into()),
            message: "not a number: \"abc\"".into(),
        };
        assert_eq!(
            e.to_string(),
            "modelDescription.xml line 12, <Real> attribute start: not a number: \"abc\""
        );
        assert_eq!(
            DescriptionError::input("too large").to_string(),
            "modelDescription.xml: too large"
        );
    }
}
