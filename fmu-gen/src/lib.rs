//! What the PrcController and ArmPlant FMU crates share, so that one binary serves the
//! shipped 2×2 arm and any plant `prc-fmu generate` writes an FMU pair for:
//!
//! - [`table`]: a variable table as a function of the channel counts, with channels 1–2
//!   at the value references of the shipped tables and channels ≥ 3 in a block above
//!   every other variable (so the arm is literally the case p = m = 2);
//! - [`manifest`]: `resources/generated.toml`, which says that an FMU was generated, for
//!   which model (and reference) and under which modelIdentifier;
//! - [`reference`]: the one-period reference file (`time,<one column per output>`);
//! - [`Chosen`]: the table a library serves, chosen once from its resources.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod manifest;
pub mod reference;
pub mod table;

use std::sync::OnceLock;

use fmi2_slave::ModelInfo;

/// The description a library serves: the shipped one unless [`Chosen::choose`] set a
/// generated one first (at `fmi2Instantiate`, before any other use). One library serves
/// one table: a host that extracts two different generated FMUs gets two copies of the
/// binary (their file names are their modelIdentifiers), so a second, different choice
/// in one process is refused rather than silently mixed.
pub struct Chosen(OnceLock<(&'static str, &'static ModelInfo)>);

impl Chosen {
    /// Nothing chosen yet.
    pub const fn new() -> Self {
        Chosen(OnceLock::new())
    }

    /// The chosen description, or `shipped()` (kept from then on) if none was chosen.
    /// Inlined: the export layer calls it on every FMI call (its instance check).
    #[inline]
    pub fn get(&self, shipped: fn() -> &'static ModelInfo) -> &'static ModelInfo {
        self.0.get_or_init(|| ("", shipped())).1
    }

    /// Serve the table `build()` makes from now on; `key` identifies what it is built
    /// from (the empty key is the shipped table), so a second instance of the same FMU
    /// neither rebuilds nor leaks a second table. `Err` if this library already serves a
    /// table of another key, or `build` fails.
    pub fn choose(
        &self,
        key: &str,
        build: impl FnOnce() -> Result<&'static ModelInfo, String>,
    ) -> Result<(), String> {
        if self.0.get().is_none() {
            let info = build()?;
            // A race with another thread's first instantiation: whichever won is checked
            // below like any earlier choice.
            let _ = self.0.set((keep_str(key.to_string()), info));
        }
        let (current, info) = self.0.get().expect("set above");
        if *current == key {
            Ok(())
        } else {
            Err(format!(
                "this library already serves {} (modelIdentifier {}) and cannot serve the FMU of these resources too: load each FMU from its own extracted copy",
                info.model_name, info.model_identifier
            ))
        }
    }
}

impl Default for Chosen {
    fn default() -> Self {
        Self::new()
    }
}

/// Run-time parts of a variable table (built once per library and kept for its life, as
/// the shipped tables are), freed when the library is unloaded.
pub use fmi2_slave::kept::{keep, keep_str, keep_vec};
