//! Raw calls.
