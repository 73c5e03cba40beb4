//! The system file as written (serde), before validation.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSystem {
    pub(super) name: Option<Spanned<String>>,
    pub(super) start: Option<Spanned<f64>>,
    pub(super) stop: Option<Spanned<f64>>,
    pub(super) step: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) connections: Vec<Spanned<String>>,
    pub(super) record: Option<Vec<Spanned<String>>>,
    #[serde(default)]
    pub(super) components: Vec<Spanned<RawComponent>>,
    #[serde(default)]
    pub(super) signals: Vec<Spanned<RawSignal>>,
    pub(super) report: Option<Spanned<RawReport>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawComponent {
    pub(super) name: Spanned<String>,
    pub(super) fmu: Spanned<String>,
    #[serde(default)]
    pub(super) parameters: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    /// Skip the step-size check against DefaultExperiment (for FMUs whose step is a
    /// parameter).
    #[serde(default = "yes")]
    pub(super) check_step: bool,
    /// Libraries to load with RTLD_GLOBAL before the FMU (relative to the file).
    #[serde(default)]
    pub(super) preload: Vec<Spanned<String>>,
    /// Run the FMU in a worker process (a crash is an error of this component).
    #[serde(default)]
    pub(super) isolate: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSignal {
    pub(super) name: Spanned<String>,
    pub(super) file: Spanned<String>,
    /// `"hold"` (default) or `"linear"`.
    pub(super) interpolation: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReport {
    #[serde(default)]
    pub(super) tracking: Vec<Spanned<RawTracking>>,
    #[serde(default)]
    pub(super) controls: Vec<Spanned<String>>,
    pub(super) period: Option<Spanned<RawPeriod>>,
    pub(super) plot: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTracking {
    pub(super) output: Spanned<String>,
    pub(super) reference: Spanned<String>,
    pub(super) label: Option<String>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum RawPeriod {
    Seconds(f64),
    Variable(String),
}
