//! Opening FMU archives and unpacked FMU folders.
