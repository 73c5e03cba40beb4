//! The FMI 2.0 co-simulation calling-sequence state machine (FMI 2.0.4 §4.2.4): the states
//! and, for every function, the set of states in which it may be called.

use std::fmt;

/// A state of the co-simulation slave.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 0,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode = 1,
    /// Ready for `fmi2DoStep`.
    StepComplete = 2,
    /// An asynchronous step is running (never entered: steps are synchronous).
    StepInProgress = 3,
    /// `fmi2DoStep` returned `fmi2Discard` (never entered by these models).
    StepFailed = 4,
    /// `fmi2CancelStep` was called (never entered).
    StepCanceled = 5,
    /// After `fmi2Terminate`.
    Terminated = 6,
    /// A function returned `fmi2Error`; only inspection, state restore, reset and free.
    Error = 7,
    /// A function returned `fmi2Fatal`; only free.
    Fatal = 8,
}

impl State {
    /// Every state, in code order.
    pub const ALL: [State; 9] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// Decode a serialized state.
    pub fn from_u8(x: u8) -> Option<State> {
        State::ALL.into_iter().find(|s| *s as u8 == x)
    }

    const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    /// The state's name in the FMI standard.
    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask(u16);

const fn mask(states: &[State]) -> Mask {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    Mask(m)
}

/// Every state but `states`: the standard lists the few functions legal almost everywhere
/// by what they exclude.
const fn all_but(states: &[State]) -> Mask {
    Mask(mask(&State::ALL).0 & !mask(states).0)
}

use State::*;

impl Mask {
    /// Whether `state` is in the set.
    #[inline]
    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit() != 0
    }

    /// The states of the set, for messages.
    pub fn states(self) -> impl Iterator<Item = State> {
        State::ALL.into_iter().filter(move |s| self.contains(*s))
    }

    /// `fmi2SetDebugLogging`.
    pub const SET_DEBUG_LOGGING: Mask = all_but(&[Fatal]);
    /// `fmi2SetupExperiment`.
    pub const SETUP_EXPERIMENT: Mask = mask(&[Instantiated]);
    /// `fmi2EnterInitializationMode`.
    pub const ENTER_INITIALIZATION_MODE: Mask = mask(&[Instantiated]);
    /// `fmi2ExitInitializationMode`.
    pub const EXIT_INITIALIZATION_MODE: Mask = mask(&[InitializationMode]);
    /// `fmi2Terminate`.
    pub const TERMINATE: Mask = mask(&[StepComplete, StepFailed]);
    /// `fmi2Reset`, and the FMU-state functions.
    pub const RESET: Mask = all_but(&[StepInProgress, Fatal]);
    /// `fmi2Get{Real,Integer,Boolean,String}` and `fmi2GetDirectionalDerivative`.
    pub const GET: Mask = mask(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    /// `fmi2SetReal` (and, for co-simulation, the other setters).
    pub const SET: Mask = mask(&[Instantiated, InitializationMode, StepComplete]);
    /// The FMU-state functions.
    pub const FMU_STATE: Mask = Mask::RESET;
    /// `fmi2SetRealInputDerivatives`.
    pub const SET_REAL_INPUT_DERIVATIVES: Mask =
        mask(&[Instantiated, InitializationMode, StepComplete]);
    /// `fmi2GetRealOutputDerivatives`.
    pub const GET_REAL_OUTPUT_DERIVATIVES: Mask =
        mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    /// `fmi2DoStep`.
    pub const DO_STEP: Mask = mask(&[StepComplete]);
    /// `fmi2CancelStep`.
    pub const CANCEL_STEP: Mask = mask(&[StepInProgress]);
    /// `fmi2Get*Status`.
    pub const GET_STATUS: Mask = mask(&[StepComplete, StepInProgress, StepFailed, Terminated]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_match_the_standard_table() {
        assert!(Mask::DO_STEP.contains(StepComplete));
        assert!(!Mask::DO_STEP.contains(Instantiated));
        assert!(!Mask::GET.contains(Instantiated));
        assert!(Mask::SET.contains(Instantiated));
        assert!(!Mask::SET.contains(Terminated));
        assert!(Mask::RESET.contains(Error));
        assert!(!Mask::RESET.contains(Fatal));
        assert_eq!(
            Mask::SETUP_EXPERIMENT.states().collect::<Vec<_>>(),
            vec![Instantiated]
        );
        // FMI 2.0.4 table 4.2.4: fmi2SetDebugLogging everywhere but Fatal; fmi2Reset also
        // not while a step is in progress.
        assert_eq!(Mask::SET_DEBUG_LOGGING.states().count(), 8);
        assert!(!Mask::SET_DEBUG_LOGGING.contains(Fatal));
        assert_eq!(
            Mask::RESET.states().collect::<Vec<_>>(),
            vec![
                Instantiated,
                InitializationMode,
                StepComplete,
                StepFailed,
                StepCanceled,
                Terminated,
                Error
            ]
        );
        for s in 0..=8 {
            assert_eq!(State::from_u8(s).map(|x| x as u8), Some(s));
        }
        assert_eq!(State::from_u8(9), None);
    }
}
