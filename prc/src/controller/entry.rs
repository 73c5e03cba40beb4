//! The one design entry point from a transfer-function model: [`Controller::design_for`],
//! and [`Controller::design_for_plant`] for any p outputs × m inputs with m ≥ p.

use nalgebra::DMatrix;

use super::{Controller, ControllerConfig, DesignError};
use crate::constraints::Limits;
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
        Self::design_discrete(&dm, &dm.bm, config, reference)
    }

    /// The design for a model with p outputs and m ≥ p inputs. A square model is
    /// [`Controller::design_for`] with no input map. A wide model (m > p) is controlled
    /// through p combinations of its inputs, u = E v with E = G(1)ᵀ (G(1) G(1)ᵀ)⁻¹ (the
    /// least-norm steady-state input, so G(1) E = I): the controller is designed for the
    /// square plant (Am, Bm E, Cm), its moves and µ̂ are v-sized, and the caller applies
    /// u = E v (and reports E µ̂). Limits on the inputs of a wide model are refused
    /// (they would bind combinations, not inputs); output limits work as for a square
    /// one. A tall model (p > m) is refused: m inputs cannot make p outputs follow p
    /// independent references.
    pub fn design_for_plant(
        model: &TfModel,
        config: &ControllerConfig,
        reference: Reference<'_>,
    ) -> Result<(Controller, Option<DMatrix<f64>>), DesignError> {
        let (p, m) = (model.n_outputs(), model.n_inputs());
        if p > m {
            return Err(DesignError::Dimensions(format!(
                "the model has {p} outputs but only {m} inputs: a tall plant cannot follow {p} independent references (needs at least as many inputs as outputs)"
            )));
        }
        if p == m {
            return Self::design_for(model, config, reference).map(|c| (c, None));
        }
        config.validate()?;
        let l = &config.limits;
        let named = |v: &[f64], what: &str| {
            v.iter()
                .position(|x| x.is_finite())
                .map(|j| format!("{what}{}", j + 1))
        };
        if let Some(name) = named(&l.u_min, "u")
            .map(|n| n + "_min")
            .or(named(&l.u_max, "u").map(|n| n + "_max"))
            .or(named(&l.du_max, "du").map(|n| n + "_max"))
        {
            return Err(DesignError::Dimensions(format!(
                "{name}: input limits are not supported for a wide plant ({p} outputs, {m} inputs): the controller moves {p} combinations of the inputs"
            )));
        }
        let ss = ccf16(model).map_err(|e| DesignError::Model(e.to_string()))?;
        let dm = DiscreteModel::new(&ss, config.ts)?;
        let g = dm.dc_gain().map_err(|e| {
            DesignError::Model(format!(
                "a wide plant is controlled through its DC gain, which is not defined: {e}"
            ))
        })?;
        let ggt = &g * g.transpose();
        let inv = ggt.try_inverse().ok_or_else(|| {
            DesignError::Model(
                "a wide plant needs a DC gain G(1) of full row rank (G(1) G(1)^T is singular)"
                    .into(),
            )
        })?;
        let e = g.transpose() * inv;
        let bm = &dm.bm * &e;
        let square = ControllerConfig {
            limits: Limits {
                u_min: vec![],
                u_max: vec![],
                du_max: vec![],
                ..l.clone()
            },
            ..config.clone()
        };
        Self::design_discrete(&dm, &bm, &square, reference).map(|c| (c, Some(e)))
    }

    /// The design on the sampled model `dm` with input matrix `bm` (Bm, or Bm E).
    fn design_discrete(
        dm: &DiscreteModel,
        bm: &DMatrix<f64>,
        config: &ControllerConfig,
        reference: Reference<'_>,
    ) -> Result<Controller, DesignError> {
        let mut blocks = Vec::with_capacity(dm.blocks.len());
        let mut offset = 0;
        for b in &dm.blocks {
            blocks.push((offset, b.ad.nrows()));
            offset += b.ad.nrows();
        }
        let (am, cm) = (&dm.am, &dm.cm);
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
