//! FMI 2.0 co-simulation slave layer shared by the prc-fmu FMUs.
//!
//! A model implements [`Model`]: it gets the typed variable [`Values`] (allocated once
//! from its variable table) and computes its outputs in [`Model::initialize`] and
//! [`Model::do_step`]. Everything else an FMI host relies on is done here, once: the
//! calling-sequence state machine ([`fsm`]), pointer, value-reference, type and
//! causality checks, panic containment, logging with categories ([`logger`]), string
//! lifetimes, FMU-state snapshots and their versioned serialization ([`api::state`],
//! [`state_io`]),
//! resource-location parsing ([`resource`]), the GUID ([`guid`]) and the
//! modelDescription.xml / HTML writers ([`xml`], [`html`]).
//!
//! The FMU crate then writes `fmi2_slave::export_fmi2_cs!(MyModel);` to emit every
//! `fmi2*` function of the common and co-simulation API with its exact C name.

pub mod api;
mod export;
pub mod files;
pub mod fsm;
pub mod guid;
pub mod html;
pub mod kept;
pub mod logger;
pub mod markdown;
pub mod resource;
pub mod state_io;
pub mod values;
pub mod variables;
pub mod xml;

/// The FMI 2.0 C definitions (shared with the host layer).
pub use fmi2_types::ffi;

use std::path::PathBuf;

use serde::Serialize;
use serde::de::DeserializeOwned;

pub use logger::{Category, Logger};
pub use state_io::StateError;
pub use values::Values;
pub use variables::{
    BaseUnit, Causality, DefaultExperiment, Initial, ModelInfo, Start, Unit, VarType, Variability,
    Variable,
};

/// Where the FMU's `resources/` directory is, from `fmuResourceLocation`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Resources {
    /// The host passed NULL.
    None,
    /// The resources directory.
    Dir(PathBuf),
    /// The host passed something that is not a usable file URI (the message says why).
    Invalid(String),
}

/// What `fmi2Instantiate` tells the model.
pub struct InstantiateContext<'a> {
    /// The instance name.
    pub instance_name: &'a str,
    /// The resources directory.
    pub resources: &'a Resources,
    /// The environment's logger.
    pub logger: &'a Logger,
}

/// What the model sees during initialization and steps.
pub struct Context<'a> {
    /// The environment's logger.
    pub logger: &'a Logger,
    /// Start time from `fmi2SetupExperiment` (0 if it was not called).
    pub start_time: f64,
    /// Stop time from `fmi2SetupExperiment`, if defined.
    pub stop_time: Option<f64>,
}

/// Why a step did not happen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepError {
    /// The request was invalid and nothing changed (e.g. a step size the model cannot
    /// take): `fmi2Error`, the instance stays usable.
    Rejected(String),
    /// The computation failed midway: `fmi2Error`, the instance goes to state `Error`
    /// (reset or restore an FMU state to continue).
    Failed(String),
}

/// A co-simulation model behind the FMI 2.0 API.
///
/// The layer guarantees that every value reference passed on is in the table with the
/// right type and that the call is legal in the current state. Variable values live in
/// [`Values`], indexed by value reference; the model keeps only what is not a variable
/// (designs, internal states).
pub trait Model: Clone + Send + Sized + 'static {
    /// Version of the model's serialized payload ([`Model::State`]); bump it when its
    /// layout changes (fields added, removed, reordered or retyped) so older states are
    /// rejected with a message naming both versions.
    const STATE_VERSION: u32;

    /// The description: identification and the variable table. Fixed for the life of
    /// the library once [`Model::prepare`] has chosen it, and one `static` (the same
    /// address on every call after that): the layer tells its instances and FMU states
    /// from those of other libraries by that address.
    fn info() -> &'static ModelInfo;

    /// Chooses the description from the FMU's resources before anything reads
    /// [`Model::info`]: called by `fmi2Instantiate` (first, before the GUID check) and by
    /// the file writer ([`files::main`] with a resources folder). A model whose table is
    /// fixed at compile time keeps the default, which does nothing; a model generated for
    /// a plant reads its dimensions here (and refuses resources that do not fit a table
    /// chosen before, since one library serves one table).
    fn prepare(resources: &Resources) -> Result<(), String> {
        let _ = resources;
        Ok(())
    }

    /// A new instance, called by `fmi2Instantiate` and `fmi2Reset`. Variables already
    /// hold their start values.
    fn new(ctx: &InstantiateContext<'_>) -> Result<Self, String>;

    /// Compute everything that follows from the parameters — the design, the initial
    /// state, the outputs at the start time. Called at `fmi2ExitInitializationMode`, and
    /// earlier when a host reads values in initialization mode after changing
    /// parameters. Validate parameters here, naming the variable and its allowed range.
    fn initialize(&mut self, values: &mut Values, ctx: &Context<'_>) -> Result<(), String>;

    /// Advance from `t` to `t + h`, reading inputs from and writing outputs to `values`.
    /// The layer has checked `t` against the FMU time, `h > 0`, the stop time and that
    /// all Real inputs are finite. Must not allocate on the normal path. Afterwards the
    /// layer checks that every Real output is finite: a NaN or infinite output fails the
    /// step (`fmi2Error`, state `Error`), as after [`Model::initialize`].
    fn do_step(
        &mut self,
        values: &mut Values,
        ctx: &Context<'_>,
        t: f64,
        h: f64,
    ) -> Result<(), StepError>;

    /// The model's non-variable state as plain data (variables are saved by the
    /// layer), serialized by the layer with serde (postcard) inside its versioned,
    /// checksummed envelope. In-memory FMU states clone the model instead.
    type State: Serialize + DeserializeOwned;

    /// The model's state now. Only called while that state can be observed: not in
    /// Instantiated, not in InitializationMode with parameters changed since the last
    /// [`Model::initialize`], not in Error; such states restore with a fresh
    /// [`Model::new`] instead, so a model may refuse in [`Model::restore_state`]
    /// whatever does not fit the restored parameters.
    fn save_state(&self) -> Self::State;

    /// Continue from `state`, saved by [`Model::save_state`] (maybe by another instance
    /// or process). `values` already holds the restored variables, so a model can
    /// re-derive a design from restored parameters; an `Err` says why the state does not
    /// fit them (the layer prefixes "FMU state does not fit: ").
    fn restore_state(
        &mut self,
        state: Self::State,
        values: &Values,
        ctx: &Context<'_>,
    ) -> Result<(), String>;
}
