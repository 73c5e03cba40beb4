//! `documentation/index.html`, generated from the same [`ModelInfo`] as the XML: the
//! model's own prose followed by the variable table, the capabilities and the log
//! categories.

use std::fmt::Write;

use crate::guid::guid;
use crate::logger::Category;
use crate::variables::{ModelInfo, Start, VarType};
use crate::xml::{escape, real};

/// The complete documentation page.
pub fn documentation(info: &ModelInfo) -> String {
    let mut h = String::new();
    writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name}</title>\n<style>\nbody {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; line-height: 1.45; }}\ntable {{ border-collapse: collapse; }} td, th {{ border: 1px solid #bbb; padding: 0.25em 0.5em; vertical-align: top; }}\nth {{ background: #eee; }} code {{ background: #f4f4f4; }}\n</style>\n</head>\n<body>\n<h1>{name} <small>({id}.fmu, FMI 2.0 Co-Simulation)</small></h1>\n<p>{desc}</p>",
        name = escape(info.model_name),
        id = escape(info.model_identifier),
        desc = escape(info.description)
    )
    .unwrap();
    h.push_str(info.documentation_html);
    h.push_str("\n<h2>Variables</h2>\n<p>Value references are stable: new variables are only ever appended.</p>\n<table>\n<tr><th>vr</th><th>name</th><th>causality</th><th>variability</th><th>type</th><th>start</th><th>range</th><th>unit</th><th>description</th></tr>\n");
    for v in info.variables {
        let start = match v.start {
            Start::None => "(calculated)".to_string(),
            Start::Real(x) => real(x),
            Start::Integer(x) => x.to_string(),
            Start::Boolean(x) => x.to_string(),
            Start::String(x) => format!("\"{}\"", escape(x)),
        };
        let fmt = |x: f64| {
            if v.ty == VarType::Integer {
                format!("{}", x as i64)
            } else {
                real(x)
            }
        };
        let range = match (v.min, v.max) {
            (None, None) => String::new(),
            (Some(a), None) => format!("≥ {}", fmt(a)),
            (None, Some(b)) => format!("≤ {}", fmt(b)),
            (Some(a), Some(b)) => format!("[{}, {}]", fmt(a), fmt(b)),
        };
        writeln!(
            h,
            "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            v.vr,
            escape(v.name),
            v.causality.xml_name(),
            v.variability.xml_name(),
            v.ty.xml_name(),
            start,
            range,
            v.unit.map(escape).unwrap_or_default(),
            escape(v.description)
        )
        .unwrap();
    }
    h.push_str("</table>\n");
    let d = info.default_experiment;
    writeln!(
        h,
        "<h2>Capabilities</h2>\n<ul>\n<li>GUID <code>{}</code>, derived from the variable table.</li>\n<li>Default experiment: start {}, stop {}, step {} s.</li>\n<li>canHandleVariableCommunicationStepSize: {}.</li>\n<li>FMU state get/set and serialization: yes (versioned, checksummed; a state from another model, build layout or variable table is refused with a message).</li>\n<li>No directional derivatives, no input interpolation, no output derivatives, no asynchronous steps: those functions return fmi2Error with a log message.</li>\n<li>Many instances per process, in any threads (no global mutable state); the memory callbacks may be NULL.</li>\n</ul>",
        guid(info),
        real(d.start_time),
        real(d.stop_time),
        real(d.step_size),
        info.can_handle_variable_step
    )
    .unwrap();
    h.push_str("<h2>Log categories</h2>\n<p>Messages that accompany a return status other than fmi2OK are always delivered; the debug categories only while debug logging is on for them (<code>loggingOn</code> of fmi2Instantiate, fmi2SetDebugLogging; no list = all, <code>logAll</code> = all).</p>\n<table>\n<tr><th>category</th><th>meaning</th></tr>\n");
    for c in Category::ALL {
        writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td></tr>",
            c.name(),
            escape(c.description())
        )
        .unwrap();
    }
    h.push_str("</table>\n</body>\n</html>\n");
    h
}
