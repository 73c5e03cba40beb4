//! The optional FMI 2.0 functions these FMUs do not provide (their capability flags in
//! modelDescription.xml say so): each is `fmi2Error` with a message naming the flag.

use super::{fail, with_instance};
use crate::Model;
use crate::ffi::*;
use crate::fsm::Mask;

/// The one body of every unsupported function: the state check as for any call, then
/// `fmi2Error` with "`fname`: not supported by <model>`why`".
///
/// # Safety
/// `c` as for every function.
unsafe fn unsupported<M: Model>(
    c: fmi2Component,
    fname: &str,
    mask: Mask,
    why: &str,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, fname, mask, |inst| {
            fail(
                &inst.logger,
                format!(
                    "{fname}: not supported by {}{why}",
                    M::info().model_identifier
                ),
            )
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            Mask::GET,
            " (providesDirectionalDerivative=\"false\")",
        )
    }
}

/// `fmi2SetRealInputDerivatives`: not provided (`canInterpolateInputs="false"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            Mask::SET_REAL_INPUT_DERIVATIVES,
            ": inputs are held constant over a step (canInterpolateInputs=\"false\")",
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        unsupported::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            Mask::GET_REAL_OUTPUT_DERIVATIVES,
            " (maxOutputDerivativeOrder=\"0\")",
        )
    }
}
