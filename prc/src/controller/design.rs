//! The design at initialization: validation, internal model, augmented model, observer
//! (filter DARE), MPC gain, the QP set-up and the start ([`Controller::design`],
//! [`Controller::design_with_blocks`]).

use super::*;

impl Controller {
    /// Designs the controller for the discrete model (Am, Bm, Cm) (square: m inputs,
    /// m outputs) and the reference r(0) at the start. Detects the block-diagonal
    /// structure of Am for the fast observer step. See [`Controller::design_with_blocks`].
    pub fn design(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        Self::design_with_blocks(config, am, bm, cm, None, r0)
    }

    /// Does all design work: validation, internal model (eq. 4, 5, 24), augmented model
    /// (eq. 5), filter DARE and Kob (eq. 6, 19), MPC gain (eqs. 14–18), the QP set-up
    /// (sec. 3.1) and the start: with `start_at_rest`, u* = Gm(1)⁻¹ r(0),
    /// Gm(1) = Cm (I − Am)⁻¹ Bm, ẑ(0) = [0; ξ*] with Cd ξ* = −u*, u(−1) = u*; otherwise
    /// ẑ(0) = 0, u(−1) = 0. Then u(0) is computed from ẑ(0) (constrained if limits, with the
    /// reference preview held at r(0)).
    ///
    /// With `design_delay` = d > 0 everything from the augmented model on is designed on
    /// the model with d samples of input delay ([`crate::delay`]); the at-rest start then
    /// also has the (error-coordinate) delay states at zero.
    ///
    /// `blocks` optionally gives the block-diagonal structure of Am as (offset, size); it is
    /// checked (entries outside must be exactly zero). `None` detects it.
    ///
    /// `start_periodic` needs the reference over a whole period: it is refused here, use
    /// [`Controller::design_with_reference`].
    pub fn design_with_blocks(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        blocks: Option<&[(usize, usize)]>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        if config.start_periodic {
            return Err(ConfigError::invalid(
                "start_periodic",
                true,
                "false when only r(0) is known (the periodic start needs the reference over one period: Controller::design_with_reference)",
            )
            .into());
        }
        Self::design_core(config, am, bm, cm, blocks, r0)
    }

    /// [`Controller::design_with_blocks`] without the `start_periodic` check.
    pub(super) fn design_core(
        config: ControllerConfig,
        am: &DMatrix<f64>,
        bm: &DMatrix<f64>,
        cm: &DMatrix<f64>,
        blocks: Option<&[(usize, usize)]>,
        r0: &[f64],
    ) -> Result<Self, DesignError> {
        config.validate()?;
        let n = am.nrows();
        let m = bm.ncols();
        if am.ncols() != n || bm.nrows() != n || cm.ncols() != n || n == 0 || m == 0 {
            return Err(DesignError::Dimensions(format!(
                "Am {:?}, Bm {:?}, Cm {:?}",
                am.shape(),
                bm.shape(),
                cm.shape()
            )));
        }
        if cm.nrows() != m {
            return Err(DesignError::Dimensions(format!(
                "the plant must be square (m inputs = m outputs), got {m} inputs and {} outputs",
                cm.nrows()
            )));
        }
        if r0.len() != m {
            return Err(DesignError::Dimensions(format!(
                "r(0) has {} values, expected {m}",
                r0.len()
            )));
        }
        for (what, mat) in [("Am", am), ("Bm", bm), ("Cm", cm)] {
            if mat.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::NonFinite(what));
            }
        }
        if r0.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::NonFinite("r(0)"));
        }
        config.limits.validate(m, m)?;
        let blocks = match blocks {
            Some(b) => {
                check_blocks(am, b)?;
                b.to_vec()
            }
            None => detect_blocks(am),
        };
        let period_samples = config
            .period_samples()
            .expect("validated period has a whole number of samples");

        let n_plant = n;
        let delay = config.design_delay;
        // The design model: the plant model, or with the delay chain (crate::delay).
        let delayed = (delay > 0).then(|| crate::delay::with_input_delay(am, bm, cm, delay));
        let (amd, bmd, cmd) = match &delayed {
            Some((a, b, c)) => (a, b, c),
            None => (am, bm, cm),
        };
        let n = amd.nrows();
        let im = InternalModel::new(config.form, config.harmonics, period_samples, m)?;
        let aug = AugmentedModel::new(amd, bmd, cmd, &im)?;
        let opts = DareOptions::default();
        let obs = match config.observer {
            ObserverForm::Full => design_observer(&aug, &im, config.weighting, config.rob, &opts)?,
            ObserverForm::Reduced => crate::reduced_observer::predictor_form(
                &aug,
                &im,
                config.weighting,
                config.rob,
                &opts,
            )?,
        };
        let mpc = Mpc::new(amd, bmd, cmd, config.np, config.nc, config.rc, config.basis)?;
        let constrained = ConstrainedMpc::new(&mpc, &im, &config.limits)?;

        let ad = match im.form {
            InternalModelForm::Companion => {
                AdStructure::Companion((0..im.gamma()).map(|j| im.ad[(0, j * m)]).collect())
            }
            InternalModelForm::Modal => AdStructure::Modal(
                (1..=im.harmonics)
                    .map(|k| {
                        let a = (2 * k - 1) * m;
                        (im.ad[(a, a)], im.ad[(a + m, a)])
                    })
                    .collect(),
            ),
        };

        let nz = aug.nz();
        let mut z = DVector::zeros(nz);
        let mut u_prev = DVector::zeros(m);
        let mut u_star = vec![0.0; m];
        if config.start_at_rest {
            let eye = DMatrix::<f64>::identity(n_plant, n_plant);
            let x_dc = (eye - am)
                .lu()
                .solve(bm)
                .ok_or(DesignError::SingularDcGain)?;
            let g1 = cm * x_dc;
            let us = g1
                .lu()
                .solve(&DVector::from_column_slice(r0))
                .ok_or(DesignError::SingularDcGain)?;
            if us.iter().any(|v| !v.is_finite()) {
                return Err(DesignError::SingularDcGain);
            }
            u_star.copy_from_slice(us.as_slice());
            z.rows_mut(n, im.dim())
                .copy_from(&im.at_rest_state(&u_star));
            u_prev.copy_from_slice(&u_star);
        }

        let np = config.np;
        let mut ctrl = Self {
            config,
            n,
            n_plant,
            delay,
            m,
            period_samples,
            im,
            aug,
            obs,
            mpc,
            constrained,
            am_packed: pack_blocks(am, &blocks),
            blocks,
            am: am.clone(),
            bm: bm.clone(),
            cm: cm.clone(),
            delayed,
            ad,
            u_star,
            periodic: None,
            sample: 0,
            z,
            u: DVector::zeros(m),
            u_prev,
            mu: DVector::zeros(m),
            qp_status: QpStatus::Unconstrained,
            z_next: DVector::zeros(nz),
            innov: DVector::zeros(m),
            v: DVector::zeros(m),
            u_tilde: vec![0.0; m],
            preview: vec![0.0; np * m],
        };
        ctrl.fill_preview_hold(r0);
        ctrl.compute_move();
        Ok(ctrl)
    }
}
