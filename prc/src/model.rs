//! Transfer-function model data (SPEC §2), read from TOML.
