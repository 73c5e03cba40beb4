//! The XML side of the SSP reader: documents parsed with `roxmltree` (no DTD, bounded
//! size), elements that know their file and line, and located problems.

use std::fmt;

use roxmltree::{Document, Node, ParsingOptions};

/// The SSP 1.x namespaces (SSP 1.1 keeps those of 1.0).
pub(crate) const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub(crate) const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub(crate) const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
pub(crate) const NS_SSM: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";

/// Largest SSD, SSV or SSM file read (bytes).
pub(crate) const MAX_FILE: u64 = 64 << 20;

/// Where a problem is: a file of the package (as named in messages) and a line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Origin {
    /// The file, relative to the package (`SystemStructure.ssd`, `resources/x.ssv`).
    pub(crate) file: String,
    /// 1-based line (0: the file as a whole).
    pub(crate) line: u32,
    /// The element, with its prefix as written in the file (`ssd:Connection`).
    pub(crate) element: String,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.file)
        } else if self.element.is_empty() {
            write!(f, "{}:{}", self.file, self.line)
        } else {
            write!(f, "{}:{}: <{}>", self.file, self.line, self.element)
        }
    }
}

/// One problem of an SSP, located.
#[derive(Clone, Debug)]
pub(crate) struct SspProblem {
    /// Where.
    pub(crate) origin: Origin,
    /// What is wrong.
    pub(crate) message: String,
}

/// A parsed XML file of the package.
pub(crate) struct XmlFile {
    /// Name in messages.
    pub(crate) name: String,
    /// The text.
    pub(crate) text: String,
    newlines: Vec<usize>,
}

impl XmlFile {
    /// Reads `path` (at most [`MAX_FILE`] bytes), named `name` in messages.
    pub(crate) fn read(path: &std::path::Path, name: &str) -> Result<XmlFile, SspProblem> {
        let whole = |message: String| SspProblem {
            origin: Origin {
                file: name.to_owned(),
                line: 0,
                element: String::new(),
            },
            message,
        };
        let len = std::fs::metadata(path)
            .map_err(|e| whole(format!("cannot read {}: {e}", path.display())))?
            .len();
        if len > MAX_FILE {
            return Err(whole(format!(
                "{len} bytes: larger than the {MAX_FILE}-byte limit"
            )));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| whole(format!("cannot read {}: {e}", path.display())))?;
        Ok(XmlFile::new(name, text))
    }

    /// A file from its text.
    pub(crate) fn new(name: &str, text: String) -> XmlFile {
        let newlines = text
            .bytes()
            .enumerate()
            .filter(|&(_, b)| b == b'\n')
            .map(|(i, _)| i)
            .collect();
        XmlFile {
            name: name.to_owned(),
            text,
            newlines,
        }
    }

    /// 1-based line of a byte offset.
    pub(crate) fn line(&self, pos: usize) -> u32 {
        let line = self.newlines.partition_point(|&nl| nl < pos) + 1;
        u32::try_from(line).unwrap_or(u32::MAX)
    }

    /// The text of line `line` (1-based), for messages.
    pub(crate) fn line_text(&self, line: u32) -> &str {
        self.text.lines().nth(line as usize - 1).unwrap_or("")
    }

    /// Parses the document (no DTD; roxmltree's node and depth limits).
    pub(crate) fn parse(&self) -> Result<Document<'_>, SspProblem> {
        let opts = ParsingOptions {
            allow_dtd: false,
            nodes_limit: 1 << 22,
            ..ParsingOptions::default()
        };
        Document::parse_with_options(&self.text, opts).map_err(|e| SspProblem {
            origin: Origin {
                file: self.name.clone(),
                line: e.pos().row,
                element: String::new(),
            },
            message: format!("not well-formed XML: {e}"),
        })
    }

    /// An element of this file.
    pub(crate) fn el<'a, 'i>(&'a self, node: Node<'a, 'i>) -> El<'a, 'i> {
        El { node, file: self }
    }
}

/// An element with its file, for located problems.
#[derive(Clone, Copy)]
pub(crate) struct El<'a, 'i> {
    pub(crate) node: Node<'a, 'i>,
    file: &'a XmlFile,
}

impl<'a, 'i> El<'a, 'i> {
    /// Local name.
    pub(crate) fn name(&self) -> &'a str {
        self.node.tag_name().name()
    }

    /// Whether the element is `local` in namespace `ns`.
    pub(crate) fn is(&self, ns: &str, local: &str) -> bool {
        self.node.tag_name().namespace() == Some(ns) && self.name() == local
    }

    /// The name as written (`prefix:local`).
    pub(crate) fn qname(&self) -> String {
        match self
            .node
            .tag_name()
            .namespace()
            .and_then(|ns| self.node.lookup_prefix(ns))
        {
            Some(p) if !p.is_empty() => format!("{p}:{}", self.name()),
            _ => self.name().to_owned(),
        }
    }

    /// Where the element starts.
    pub(crate) fn origin(&self) -> Origin {
        Origin {
            file: self.file.name.clone(),
            line: self.file.line(self.node.range().start),
            element: self.qname(),
        }
    }

    /// A problem about this element.
    pub(crate) fn err(&self, message: impl Into<String>) -> SspProblem {
        SspProblem {
            origin: self.origin(),
            message: message.into(),
        }
    }

    /// An attribute.
    pub(crate) fn attr(&self, name: &str) -> Option<&'a str> {
        self.node.attribute(name)
    }

    /// A required attribute.
    pub(crate) fn req(&self, name: &str) -> Result<&'a str, SspProblem> {
        self.attr(name)
            .ok_or_else(|| self.err(format!("the attribute {name} is missing")))
    }

    /// An `xs:double` attribute.
    pub(crate) fn double(&self, name: &str) -> Result<Option<f64>, SspProblem> {
        self.attr(name)
            .map(|t| {
                parse_double(t)
                    .ok_or_else(|| self.err(format!("{name}=\"{t}\" is not an xs:double")))
            })
            .transpose()
    }

    /// An `xs:boolean` attribute.
    pub(crate) fn boolean(&self, name: &str) -> Result<Option<bool>, SspProblem> {
        self.attr(name)
            .map(|t| {
                parse_bool(t)
                    .ok_or_else(|| self.err(format!("{name}=\"{t}\" is not an xs:boolean")))
            })
            .transpose()
    }

    /// Child elements.
    pub(crate) fn children(&self) -> impl Iterator<Item = El<'a, 'i>> + '_ {
        let file = self.file;
        self.node
            .children()
            .filter(|n| n.is_element())
            .map(move |node| El { node, file })
    }
}

/// `xs:double`: decimal or scientific, `INF`, `-INF`, `NaN`, whitespace collapsed.
pub(crate) fn parse_double(t: &str) -> Option<f64> {
    match t.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        s if s
            .bytes()
            .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
            && !s.is_empty() =>
        {
            s.parse().ok()
        }
        _ => None,
    }
}

/// `xs:boolean`: `true`, `false`, `1`, `0`.
pub(crate) fn parse_bool(t: &str) -> Option<bool> {
    match t.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}
