//! The one design entry point from a transfer-function model: [`Controller::design_for`].

use super::{Controller, ControllerConfig, DesignError};
use crate::discretize::DiscreteModel;
use crate::model::TfModel;
use crate::realization::ccf16;

/// What is known of the reference at design time.
#[derive(Clone, Copy)]
pub enum Reference<'a> {
    /// Only r(0) (an external reference): the at-rest start uses it; `start_periodic` is
    /// refused.
    Initial(&'a [f64]),
    /// r(k) for every k (the built-in trajectory): `reference(k, r)` writes r(k); the
    /// periodic start reads one period of it.
    Known(&'a dyn Fn(u64, &mut [f64])),
}

impl Controller {
    /// The whole design from the transfer-function model (docs/interface.md §2–§4): validation of
    /// `config` (errors name the parameter), the ccf16 realization, the exact ZOH at Ts
    /// with the block structure of Am, the delay chain of `design_delay`, then
    /// [`Controller::design_with_blocks`] (`Reference::Initial`) or
    /// [`Controller::design_with_reference`] (`Reference::Known`).
    pub fn design_for(
        model: &TfModel,
        config: &ControllerConfig,
        reference: Reference<'_>,
    ) -> Result<Controller, DesignError> {
        config.validate()?;
        let ss = ccf16(model).map_err(|e| DesignError::Model(e.to_string()))?;
        let dm = DiscreteModel::new(&ss, config.ts)?;
        let mut blocks = Vec::with_capacity(dm.blocks.len());
        let mut offset = 0;
        for b in &dm.blocks {
            blocks.push((offset, b.ad.nrows()));
            offset += b.ad.nrows();
        }
        let (am, bm, cm) = (&dm.am, &dm.bm, &dm.cm);
        match reference {
            Reference::Initial(r0) => {
                Self::design_with_blocks(config.clone(), am, bm, cm, Some(&blocks), r0)
            }
            Reference::Known(r) => {
                Self::design_with_reference(config.clone(), am, bm, cm, Some(&blocks), r)
            }
        }
    }
}
