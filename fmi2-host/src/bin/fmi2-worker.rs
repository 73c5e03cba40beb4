//! `fmi2-worker`: serves one FMU instance for an isolating master over stdin/stdout
//! (see `fmi2_host::isolated`). Not meant to be run by hand.

// The FFI is in fmi2_host::isolated::worker; this entry point needs none.
#![forbid(unsafe_code)]

fn main() {
    std::process::exit(fmi2_host::isolated::worker::serve());
}
