//! The augmented model of eq. 5 that the full-order observer is designed on:
//! z = [xm; ξ], the plant state plus the internal-model state of the input disturbance µ.
//!
//! z(k+1) = Ao z(k) + Bo u(k), y(k) = Co z(k), with
//! Ao = [[Am, Bm·Cd], [0, Ad]], Bo = [Bm; 0], Co = [Cm, 0].
//! (The paper writes B̄m = [Bm 0] for the companion ξ; Bm·Cd is the same matrix and also
//! holds for the modal form, where µ = Cd ξ is not the first block of ξ.)
#![warn(missing_docs)]

use crate::internal_model::InternalModel;
use nalgebra::DMatrix;
use thiserror::Error;

/// Inconsistent plant / internal-model dimensions.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AugmentedError {
    /// Am must be n × n, Bm n × m, Cm p × n, and the internal model must have m channels.
    #[error(
        "dimension mismatch: Am {am:?}, Bm {bm:?}, Cm {cm:?}, internal model for {im_m} channels"
    )]
    Dimensions {
        /// shape of Am
        am: (usize, usize),
        /// shape of Bm
        bm: (usize, usize),
        /// shape of Cm
        cm: (usize, usize),
        /// channels of the internal model
        im_m: usize,
    },
}

/// (Ao, Bo, Co) of eq. 5.
#[derive(Debug, Clone, PartialEq)]
pub struct AugmentedModel {
    /// n, plant states.
    pub n: usize,
    /// m, plant inputs (= internal-model channels).
    pub m: usize,
    /// p, plant outputs.
    pub p: usize,
    /// Ao = [[Am, Bm·Cd], [0, Ad]] (eq. 5).
    pub ao: DMatrix<f64>,
    /// Bo = [Bm; 0] (eq. 5).
    pub bo: DMatrix<f64>,
    /// Co = [Cm, 0] (eq. 5).
    pub co: DMatrix<f64>,
}

impl AugmentedModel {
    /// Builds eq. 5 from the plant (Am, Bm, Cm) and the internal model (Ad, Cd).
    pub fn new(
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        im: &InternalModel,
    ) -> Result<Self, AugmentedError> {
        let n = am.nrows();
        let m = bm.ncols();
        let p = cm.nrows();
        if am.ncols() != n || bm.nrows() != n || cm.ncols() != n || im.m != m {
            return Err(AugmentedError::Dimensions {
                am: am.shape(),
                bm: bm.shape(),
                cm: cm.shape(),
                im_m: im.m,
            });
        }
        let nd = im.dim();
        let nz = n + nd;
        let mut ao = DMatrix::zeros(nz, nz);
        ao.view_mut((0, 0), (n, n)).copy_from(am);
        ao.view_mut((0, n), (n, nd)).copy_from(&(bm * &im.cd));
        ao.view_mut((n, n), (nd, nd)).copy_from(&im.ad);
        let mut bo = DMatrix::zeros(nz, m);
        bo.view_mut((0, 0), (n, m)).copy_from(bm);
        let mut co = DMatrix::zeros(p, nz);
        co.view_mut((0, 0), (p, n)).copy_from(cm);
        Ok(Self {
            n,
            m,
            p,
            ao,
            bo,
            co,
        })
    }

    /// Dimension n + γ·m of z.
    pub fn nz(&self) -> usize {
        self.ao.nrows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::internal_model::InternalModelForm;

    #[test]
    fn blocks_of_eq_5() {
        let am = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.0, 0.8]);
        let bm = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let cm = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let im = InternalModel::new(InternalModelForm::Modal, 1, 10, 1).unwrap();
        let aug = AugmentedModel::new(&am, &bm, &cm, &im).unwrap();
        assert_eq!(aug.nz(), 5);
        assert_eq!(aug.ao.view((0, 0), (2, 2)), am);
        // Bm·Cd with Cd = [1 1 0]: µ enters where u does.
        assert_eq!(aug.ao[(1, 2)], 1.0);
        assert_eq!(aug.ao[(1, 3)], 1.0);
        assert_eq!(aug.ao[(1, 4)], 0.0);
        assert_eq!(aug.ao.view((2, 2), (3, 3)), im.ad);
        assert_eq!(aug.ao.view((2, 0), (3, 2)).abs().sum(), 0.0);
        assert_eq!(aug.bo.column(0).as_slice(), &[0.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(
            aug.co.row(0).iter().copied().collect::<Vec<_>>(),
            [1.0, 0.0, 0.0, 0.0, 0.0]
        );
        let im2 = InternalModel::new(InternalModelForm::Modal, 1, 10, 2).unwrap();
        assert!(AugmentedModel::new(&am, &bm, &cm, &im2).is_err());
    }
}
