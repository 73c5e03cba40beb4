//! The C logger.
