//! The per-sample loop: the observer update (eq. 19) on the block structure, the move
//! (eq. 18 or the QP of sec. 3.1), and the state a host saves and restores. No allocation
//! here (except inside Clarabel when a QP is solved).

use super::*;

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), StepError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StepError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), StepError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(StepError::Dimensions {
            what,
            expected,
            got: v.len(),
        })
    }
}

/// `acc[i] += a[i] * x` over the common length (one column of a matrix-vector product,
/// in the order and rounding of nalgebra's `gemv` with α = β = 1).
#[inline(always)]
fn axpy(acc: &mut [f64], a: &[f64], x: f64) {
    for (t, &ai) in acc.iter_mut().zip(a) {
        *t += ai * x;
    }
}

impl Controller {
    pub(super) fn fill_preview_hold(&mut self, r: &[f64]) {
        let m = self.m;
        for chunk in self.preview.chunks_exact_mut(m) {
            chunk.copy_from_slice(r);
        }
    }

    /// u(k) = ũ(k) − µ̂(k) from the current ẑ(k), u(k−1) and the reference preview.
    ///
    /// Hand-written loops over the contiguous column-major data, in exactly the order of
    /// operations of the `nalgebra` products they replace (`gemv` accumulates column by
    /// column), so the results are bit-identical to them.
    #[inline(always)]
    pub(super) fn compute_move(&mut self) -> StepResult {
        let (n, m) = (self.n, self.m);
        let nd = self.im.dim();
        let z = self.z.as_slice();
        let (xm, xi) = (&z[..n], &z[n..n + nd]);
        // µ̂ = Cd ξ̂: c0 (companion: µ(k)) plus, modal, the cosine part of every harmonic.
        let mu = self.mu.as_mut_slice();
        mu.copy_from_slice(&xi[..m]);
        if let AdStructure::Modal(_) = self.ad {
            for k in 1..=self.im.harmonics {
                let a = (2 * k - 1) * m;
                for (mi, &c) in mu.iter_mut().zip(&xi[a..a + m]) {
                    *mi += c;
                }
            }
        }
        let mut result = StepResult::default();
        match self.constrained.as_mut() {
            None => {
                // ũ = −K x̂m (eq. 18, first block row), as gemv(−1, K, x̂m, 0).
                let mut cols = self.mpc.gain.as_slice().chunks_exact(m).zip(xm);
                let ut = &mut self.u_tilde[..m];
                if let Some((k0, &x0)) = cols.next() {
                    for (t, &kij) in ut.iter_mut().zip(k0) {
                        *t = -kij * x0;
                    }
                }
                if let [t0, t1] = ut {
                    // Accumulated in locals (registers), not through `ut`: the compiler
                    // cannot tell the slices apart and would store both every column.
                    let (mut a0, mut a1) = (*t0, *t1);
                    for (kj, &xj) in cols {
                        a0 -= kj[0] * xj;
                        a1 -= kj[1] * xj;
                    }
                    (*t0, *t1) = (a0, a1);
                } else {
                    for (kj, &xj) in cols {
                        for (t, &kij) in ut.iter_mut().zip(kj) {
                            *t -= kij * xj;
                        }
                    }
                }
            }
            Some(c) => {
                let report = c.first_move(
                    xm,
                    xi,
                    self.u_prev.as_slice(),
                    &self.preview,
                    &mut self.u_tilde,
                );
                result.qp_status = report.status;
                result.qp_iterations = report.iterations;
            }
        }
        for i in 0..m {
            self.u[i] = self.u_tilde[i] - self.mu[i];
        }
        self.qp_status = result.qp_status;
        result
    }

    /// ẑ(k+1) = Ao ẑ(k) + Bo u(k) + Kob e, e = y − r − Co ẑ(k) (eq. 19), exploiting the
    /// structure: block-diagonal Am, Bm·Cd ξ̂ = Bm µ̂, companion shift or modal rotations
    /// for Ad, and one dense nz × m product for Kob·e.
    ///
    /// Every entry is accumulated in the order of the `nalgebra` formulation
    /// (per block `gemv(1, A_b, x̂_b, 0)`, then `gemv(1, Bm, u + µ̂, 1)`, the Ad part, then
    /// `gemv(1, Kob, e, 1)`, with `e` from `gemv(−1, Cm, x̂m, 1)`), so the result is
    /// bit-identical to it; the loops run over contiguous slices, each Am block with its
    /// rows of Bm is one register-blocked kernel (`blockmv`), and Kob·e is added to every
    /// row at the end, so that only the end waits for the innovation's dependent chain.
    ///
    /// With a delay chain ([`crate::delay`], d = design_delay > 0) the plant blocks are
    /// driven by the oldest chain element ŵd instead of u + µ̂, the chain shifts
    /// (ŵ1 ← u + µ̂, ŵi ← ŵ(i−1)), and Kob·e is added to the chain rows as to all others.
    #[inline(always)]
    fn observer_update(&mut self, y: &[f64], r: &[f64]) {
        let (n, m) = (self.n, self.m);
        let (np, d) = (self.n_plant, self.delay);
        let nd = self.im.dim();
        let nz = n + nd;
        let z = self.z.as_slice();
        let (xm, xi) = (&z[..n], &z[n..nz]);
        // Innovation e = (y − r) − Cm x̂m.
        let e = self.innov.as_mut_slice();
        for i in 0..m {
            e[i] = y[i] - r[i];
        }
        let cols = self.cm.as_slice().chunks_exact(m).zip(&xm[..np]);
        if let [e0, e1] = e {
            // In locals, as in `compute_move`.
            let (mut a0, mut a1) = (*e0, *e1);
            for (cj, &xj) in cols {
                a0 -= cj[0] * xj;
                a1 -= cj[1] * xj;
            }
            (*e0, *e1) = (a0, a1);
        } else {
            for (cj, &xj) in cols {
                for (ei, &cij) in e.iter_mut().zip(cj) {
                    *ei -= cij * xj;
                }
            }
        }
        // v = u + µ̂ (µ̂ = Cd ξ̂ was computed with u(k)).
        let v = self.v.as_mut_slice();
        for ((vi, &ui), &mi) in v.iter_mut().zip(self.u.iter()).zip(self.mu.iter()) {
            *vi = ui + mi;
        }
        let zn = self.z_next.as_mut_slice();
        // What drives the plant blocks: u + µ̂, or the oldest chain element ŵd.
        let w: &[f64] = if d == 0 { v } else { &xm[np + (d - 1) * m..n] };
        // x̂m(k+1) = Am x̂m + Bm w + (Kob e)[..np], Am block by block.
        let (bm, kob) = (self.bm.as_slice(), self.obs.kob.as_slice());
        let mut a = self.am_packed.as_slice();
        for &(off, size) in &self.blocks {
            let (blk, rest) = a.split_at(size * size);
            a = rest;
            let extra = [Cols {
                data: &bm[off..],
                ld: np,
                w,
            }];
            block_mv(&mut zn[off..off + size], blk, &xm[off..off + size], &extra);
        }
        // The delay chain shifts: ŵ1(k+1) = u + µ̂, ŵi(k+1) = ŵ(i−1)(k).
        if d > 0 {
            zn[np..np + m].copy_from_slice(v);
            zn[np + m..n].copy_from_slice(&xm[np..n - m]);
        }
        // ξ̂(k+1) = Ad ξ̂.
        {
            let xn = &mut zn[n..nz];
            match &self.ad {
                AdStructure::Companion(row) => {
                    for i in 0..m {
                        let mut acc = 0.0;
                        for (j, &c) in row.iter().enumerate() {
                            acc += c * xi[j * m + i];
                        }
                        xn[i] = acc;
                    }
                    xn[m..nd].copy_from_slice(&xi[..nd - m]);
                }
                AdStructure::Modal(rot) => {
                    xn[..m].copy_from_slice(&xi[..m]);
                    for (k, &(c, s)) in rot.iter().enumerate() {
                        let a = (2 * k + 1) * m;
                        for i in 0..m {
                            let (ck, sk) = (xi[a + i], xi[a + m + i]);
                            xn[a + i] = c * ck - s * sk;
                            xn[a + m + i] = s * ck + c * sk;
                        }
                    }
                }
            }
        }
        // + Kob e on every row, last (as gemv(1, Kob, e, 1) adds it): only here does the
        // update wait for the innovation's chain of 2·np dependent subtractions, which
        // thus runs beside the block products above instead of before them.
        for (kc, &ec) in kob.chunks_exact(nz).zip(e.iter()) {
            axpy(&mut zn[..nz], &kc[..nz], ec);
        }
        std::mem::swap(&mut self.z, &mut self.z_next);
    }

    /// One sample with the reference preview held at r(k) (see
    /// [`Controller::step_with_preview`]).
    pub fn step(&mut self, y: &[f64], r: &[f64]) -> Result<StepResult, StepError> {
        check_len("y", y, self.m)?;
        check_len("r", r, self.m)?;
        check_finite("y", y)?;
        check_finite("r", r)?;
        // Only output limits read the preview.
        if self
            .constrained
            .as_ref()
            .is_some_and(|c| c.has_output_limits())
        {
            self.fill_preview_hold(r);
        }
        Ok(self.step_unchecked(y, r))
    }

    /// One sample: uses y(k), r(k) and the held u(k) to compute ẑ(k+1) (eq. 19), advances
    /// k, and computes u(k+1). `preview` = r(k+2), …, r(k+1+Np) stacked (Np·m values), the
    /// reference over the horizon of the new move; only output limits read it.
    /// Allocation-free (except inside Clarabel when a QP is solved). Invalid input leaves
    /// the state unchanged.
    pub fn step_with_preview(
        &mut self,
        y: &[f64],
        r: &[f64],
        preview: &[f64],
    ) -> Result<StepResult, StepError> {
        check_len("y", y, self.m)?;
        check_len("r", r, self.m)?;
        check_len("preview", preview, self.config.np * self.m)?;
        check_finite("y", y)?;
        check_finite("r", r)?;
        check_finite("preview", preview)?;
        self.preview.copy_from_slice(preview);
        Ok(self.step_unchecked(y, r))
    }

    pub(super) fn step_unchecked(&mut self, y: &[f64], r: &[f64]) -> StepResult {
        crate::simd::wide(
            #[inline(always)]
            || {
                self.observer_update(y, r);
                self.sample += 1;
                self.u_prev.copy_from(&self.u);
                self.compute_move()
            },
        )
    }

    /// Recomputes u(k) from the current ẑ(k) and u(k−1) with a reference preview
    /// r(k+1), …, r(k+Np) (only output limits use it), e.g. at start when the future
    /// reference is known.
    pub fn recompute_move_with_preview(
        &mut self,
        preview: &[f64],
    ) -> Result<StepResult, StepError> {
        check_len("preview", preview, self.config.np * self.m)?;
        check_finite("preview", preview)?;
        self.preview.copy_from_slice(preview);
        Ok(self.compute_move())
    }

    /// The dense eq. 19 update Ao ẑ + Bo u + Kob (y − r − Co ẑ) of the current state, for
    /// checking the structured step.
    pub fn observer_update_dense(&self, y: &[f64], r: &[f64]) -> DVector<f64> {
        let e = DVector::from_iterator(self.m, y.iter().zip(r).map(|(a, b)| a - b));
        crate::observer::predict_dense(&self.aug, &self.obs.kob, &self.z, &self.u, &e)
    }

    /// u(k), the output at the current sample.
    pub fn u(&self) -> &[f64] {
        self.u.as_slice()
    }

    /// µ̂(k) = Cd ξ̂(k).
    pub fn mu(&self) -> &[f64] {
        self.mu.as_slice()
    }

    /// ẑ(k) = [x̂m; ξ̂].
    pub fn z_hat(&self) -> &[f64] {
        self.z.as_slice()
    }

    /// k.
    pub fn sample(&self) -> u64 {
        self.sample
    }

    /// u(k−1).
    pub fn u_prev(&self) -> &[f64] {
        self.u_prev.as_slice()
    }

    /// Status of the move u(k).
    pub fn qp_status(&self) -> QpStatus {
        self.qp_status
    }

    /// The at-rest input u* (zero when `start_at_rest` is false).
    pub fn u_star(&self) -> &[f64] {
        &self.u_star
    }

    /// Snapshot of the run-time state.
    pub fn state(&self) -> ControllerState {
        ControllerState {
            sample: self.sample,
            z_hat: self.z.as_slice().to_vec(),
            u: self.u.as_slice().to_vec(),
            u_prev: self.u_prev.as_slice().to_vec(),
            mu: self.mu.as_slice().to_vec(),
            qp_status: self.qp_status,
        }
    }

    /// Restores a snapshot taken from a controller with the same design.
    pub fn restore(&mut self, s: &ControllerState) -> Result<(), StepError> {
        check_len("z_hat", &s.z_hat, self.z.len())?;
        check_len("u", &s.u, self.m)?;
        check_len("u_prev", &s.u_prev, self.m)?;
        check_len("mu", &s.mu, self.m)?;
        check_finite("z_hat", &s.z_hat)?;
        check_finite("u", &s.u)?;
        check_finite("u_prev", &s.u_prev)?;
        check_finite("mu", &s.mu)?;
        self.sample = s.sample;
        self.z.copy_from_slice(&s.z_hat);
        self.u.copy_from_slice(&s.u);
        self.u_prev.copy_from_slice(&s.u_prev);
        self.mu.copy_from_slice(&s.mu);
        self.qp_status = s.qp_status;
        Ok(())
    }
}
