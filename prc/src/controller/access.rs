//! Read access to the design (matrices, gains, figures) of a [`Controller`].

use super::{Controller, ControllerConfig, PeriodicStart};
use crate::augmented::AugmentedModel;
use crate::constraints::ConstrainedMpc;
use crate::internal_model::InternalModel;
use crate::mpc::Mpc;
use crate::observer::ObserverDesign;
use nalgebra::{DMatrix, DVectorView};

impl Controller {
    /// The configuration designed for.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// N, samples per period.
    pub fn period_samples(&self) -> usize {
        self.period_samples
    }

    /// n, states of the design model (the plant model's plus design_delay·m delay states:
    /// x̂m = ẑ[..n]); m, inputs (= outputs).
    pub fn dims(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// The internal model (Ad, Cd).
    pub fn internal_model(&self) -> &InternalModel {
        &self.im
    }

    /// The augmented model (Ao, Bo, Co) of eq. 5.
    pub fn augmented(&self) -> &AugmentedModel {
        &self.aug
    }

    /// Ao.
    pub fn ao(&self) -> &DMatrix<f64> {
        &self.aug.ao
    }

    /// Bo.
    pub fn bo(&self) -> &DMatrix<f64> {
        &self.aug.bo
    }

    /// Co.
    pub fn co(&self) -> &DMatrix<f64> {
        &self.aug.co
    }

    /// Kob.
    pub fn kob(&self) -> &DMatrix<f64> {
        &self.obs.kob
    }

    /// The observer design (Kob, P, Q, R, DARE figures).
    pub fn observer(&self) -> &ObserverDesign {
        &self.obs
    }

    /// Doubling steps of the observer DARE.
    pub fn dare_iterations(&self) -> usize {
        self.obs.dare_iterations
    }

    /// Relative residual of the observer DARE.
    pub fn dare_residual(&self) -> f64 {
        self.obs.dare_residual
    }

    /// The predictive controller (Fx, Φ, H, gains).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// K, ũ = −K x̂m.
    pub fn mpc_gain(&self) -> &DMatrix<f64> {
        &self.mpc.gain
    }

    /// The unconstrained control law u = −Kz ẑ with Kz = [K, Cd].
    pub fn state_feedback(&self) -> DMatrix<f64> {
        let mut kz = DMatrix::zeros(self.m, self.aug.nz());
        kz.view_mut((0, 0), (self.m, self.n))
            .copy_from(&self.mpc.gain);
        kz.view_mut((0, self.n), (self.m, self.im.dim()))
            .copy_from(&self.im.cd);
        kz
    }

    /// The constrained-move solver, if limits are active.
    pub fn constraints(&self) -> Option<&ConstrainedMpc> {
        self.constrained.as_ref()
    }

    /// The diagonal blocks (offset, size) of Am used by the observer step.
    pub fn blocks(&self) -> &[(usize, usize)] {
        &self.blocks
    }

    /// Am, Bm, Cm of the plant model as given (without a delay chain).
    pub fn model(&self) -> (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) {
        (&self.am, &self.bm, &self.cm)
    }

    /// (Am', Bm', Cm') of the design model: the plant model with the `design_delay` chain
    /// ([`crate::delay`]), or the plant model itself without delay.
    pub fn design_model(&self) -> (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) {
        match &self.delayed {
            Some((a, b, c)) => (a, b, c),
            None => self.model(),
        }
    }

    /// Figures of the periodic start (`start_periodic`), if it was used.
    pub fn periodic_start(&self) -> Option<&PeriodicStart> {
        self.periodic.as_ref()
    }

    /// x̂m(k) as a view.
    pub fn xm_hat(&self) -> DVectorView<'_, f64> {
        self.z.rows(0, self.n)
    }
}
