//! The loaded FMU library.
