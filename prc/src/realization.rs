//! The `ccf16` state-space realization (SPEC §2).
