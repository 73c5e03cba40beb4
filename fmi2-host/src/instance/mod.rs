//! The safe instance API.
