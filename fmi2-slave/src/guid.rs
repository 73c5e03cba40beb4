//! The GUID: a hash of what makes two FMUs interchangeable (identifier, name and the
//! variable table), so it changes exactly when the interface changes and never with the
//! clock. Used by the XML writer and by `fmi2Instantiate`'s check: one function, no GUID
//! written in two places.

use crate::state_io::fnv1a64;
use crate::variables::{ModelInfo, Start};

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` derived from the model's table.
pub fn guid(info: &ModelInfo) -> String {
    let mut text = format!("fmi2|{}|{}|", info.model_identifier, info.model_name);
    for v in info.variables {
        let start = match v.start {
            Start::None => String::new(),
            Start::Real(x) => format!("{:016x}", x.to_bits()),
            Start::Integer(x) => x.to_string(),
            Start::Boolean(x) => x.to_string(),
            Start::String(x) => format!("{x:?}"),
        };
        text.push_str(&format!(
            "{}:{}:{:?}:{:?}:{:?}:{:?}:{};",
            v.vr, v.name, v.ty, v.causality, v.variability, v.initial, start
        ));
    }
    let a = fnv1a64(text.as_bytes());
    let b = fnv1a64(format!("{text}#").as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
