//! The FMI 2.0 co-simulation calling-sequence table (FMI 2.0.4 §4.2.4: which function
//! may be called in which state), written out here as data, independently of
//! `fmi2-slave/src/fsm.rs`, for the states these FMUs reach. Both the misuse table and
//! the call-sequence fuzzing take their expectations from it.
//!
//! Of the standard's states the FMUs reach Instantiated, InitializationMode,
//! StepComplete, Terminated and Error; StepInProgress, StepFailed and StepCanceled are
//! never entered (steps are synchronous and never return fmi2Discard or fmi2Pending),
//! Fatal is never returned.

/// The reachable states of the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum St {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode,
    /// Ready for fmi2DoStep.
    StepComplete,
    /// After fmi2Terminate.
    Terminated,
    /// After a function returned fmi2Error.
    Error,
}

impl St {
    /// Every reachable state.
    pub const ALL: [St; 5] = [
        St::Instantiated,
        St::InitializationMode,
        St::StepComplete,
        St::Terminated,
        St::Error,
    ];

    /// The name in the standard.
    pub fn name(self) -> &'static str {
        match self {
            St::Instantiated => "Instantiated",
            St::InitializationMode => "InitializationMode",
            St::StepComplete => "StepComplete",
            St::Terminated => "Terminated",
            St::Error => "Error",
        }
    }
}

/// Every function that takes a component (fmi2Instantiate and fmi2FreeInstance apart:
/// they are legal without one / in every state).
#[allow(missing_docs)] // each variant is the fmi2 function of its name
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

use St::*;

const EVERY: &[St] = &St::ALL;
const GETTERS: &[St] = &[InitializationMode, StepComplete, Terminated, Error];
const SETTERS: &[St] = &[Instantiated, InitializationMode, StepComplete];
const STATUS: &[St] = &[StepComplete, Terminated];

/// FMI 2.0.4 §4.2.4, the co-simulation calling-sequence table: each function with the
/// reachable states it may be called in (columns of the other states omitted).
pub const TABLE: [(F, &[St]); 30] = [
    (F::SetDebugLogging, EVERY),
    (F::SetupExperiment, &[Instantiated]),
    (F::EnterInitializationMode, &[Instantiated]),
    (F::ExitInitializationMode, &[InitializationMode]),
    (F::Terminate, &[StepComplete]),
    (F::Reset, EVERY),
    (F::GetReal, GETTERS),
    (F::GetInteger, GETTERS),
    (F::GetBoolean, GETTERS),
    (F::GetString, GETTERS),
    (F::SetReal, SETTERS),
    (F::SetInteger, SETTERS),
    (F::SetBoolean, SETTERS),
    (F::SetString, SETTERS),
    (F::GetFMUstate, EVERY),
    (F::SetFMUstate, EVERY),
    (F::FreeFMUstate, EVERY),
    (F::SerializedFMUstateSize, EVERY),
    (F::SerializeFMUstate, EVERY),
    (F::DeSerializeFMUstate, EVERY),
    (F::GetDirectionalDerivative, GETTERS),
    (F::SetRealInputDerivatives, SETTERS),
    (
        F::GetRealOutputDerivatives,
        &[StepComplete, Terminated, Error],
    ),
    (F::DoStep, &[StepComplete]),
    // StepInProgress only, which is never entered.
    (F::CancelStep, &[]),
    (F::GetStatus, STATUS),
    (F::GetRealStatus, STATUS),
    (F::GetIntegerStatus, STATUS),
    (F::GetBooleanStatus, STATUS),
    (F::GetStringStatus, STATUS),
];

impl F {
    /// Every function of the table, in table order.
    pub fn all() -> impl Iterator<Item = F> {
        TABLE.iter().map(|(f, _)| *f)
    }

    /// The C name (`fmi2DoStep`).
    pub fn name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// The states of [`TABLE`] in which `self` may be called.
    pub fn states(self) -> &'static [St] {
        TABLE
            .iter()
            .find(|(f, _)| *f == self)
            .map_or(&[], |(_, s)| s)
    }

    /// Whether `self` may be called in `s`.
    pub fn legal(self, s: St) -> bool {
        self.states().contains(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_function_is_in_the_table_once() {
        let fs: Vec<F> = F::all().collect();
        for (i, f) in fs.iter().enumerate() {
            assert!(!fs[i + 1..].contains(f), "{f:?} twice");
        }
        assert_eq!(fs.len(), 30);
    }
}
