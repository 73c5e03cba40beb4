//! The modelDescription.xml reader.
