//! The internal model of the periodic signal: D(z⁻¹) for K harmonics (paper eq. 4, 24;
//! docs/interface.md §3), as a state-space pair (Ad, Cd) with µ = Cd ξ, ξ(k+1) = Ad ξ(k).
//!
//! D(z⁻¹) = (1 − z⁻¹) · Π_{k=1..K} (1 − 2cos(2πk/N) z⁻¹ + z⁻²) has its roots at
//! z = 1 and z = e^{±i 2πk/N}: a constant plus K harmonics of a period of N samples.
//! Two realizations are offered:
//! - [`InternalModelForm::Companion`] is the paper's eq. 5 (block companion of D). Its
//!   coefficients d_j grow like binomials and its roots cluster near z = 1, so the
//!   rounding of the d_j already moves the roots off the unit circle beyond K ≈ 3.
//! - [`InternalModelForm::Modal`] stacks a constant and K rotations, whose eigenvalues
//!   are exactly cos ω ± i sin ω for any K.
#![warn(missing_docs)]

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Which realization of D(z⁻¹) is used for (Ad, Cd).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InternalModelForm {
    /// Block companion form of eq. 5: ξ = [µ(k); …; µ(k−γ+1)], Cd = [I 0 … 0].
    #[default]
    Companion,
    /// Modal form: ξ = [c0; c1; s1; …; cK; sK], Ad = blockdiag(1, R(ω1), …, R(ωK)) ⊗ I_m.
    Modal,
}

/// Why an internal model cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InternalModelError {
    /// K = 0 would be a pure integrator, which docs/interface.md does not allow (K ≥ 1).
    #[error("harmonics = {0}: at least one harmonic is required (harmonics >= 1)")]
    NoHarmonics(usize),
    /// The period must hold at least 3 samples.
    #[error("period of {0} samples: at least 3 samples per period are required")]
    PeriodTooShort(usize),
    /// 2K + 1 < N keeps every harmonic strictly below the Nyquist frequency.
    #[error(
        "harmonics = {harmonics} with a period of {period_samples} samples: 2*harmonics+1 must be < {period_samples} (Nyquist)"
    )]
    AboveNyquist {
        /// K
        harmonics: usize,
        /// N
        period_samples: usize,
    },
    /// m = 0 channels.
    #[error("the internal model needs at least one channel (m >= 1)")]
    NoChannels,
}

/// The internal model (Ad, Cd) of D(z⁻¹) for `m` channels (eq. 4, 5, 24).
#[derive(Debug, Clone, PartialEq)]
pub struct InternalModel {
    /// Realization used for `ad` and `cd`.
    pub form: InternalModelForm,
    /// K, the number of harmonics.
    pub harmonics: usize,
    /// N, samples per period.
    pub period_samples: usize,
    /// m, the number of channels (plant inputs).
    pub m: usize,
    /// Ad, (γ·m) × (γ·m) with γ = 2K + 1.
    pub ad: DMatrix<f64>,
    /// Cd, m × (γ·m): µ = Cd ξ.
    pub cd: DMatrix<f64>,
}

/// Coefficients [1, d1, …, dγ] of D(z⁻¹) = 1 + d1 z⁻¹ + … + dγ z⁻γ (eq. 4) for K harmonics
/// of a period of N samples (eq. 24), computed by multiplying out the factors in order
/// (1 − z⁻¹) first, then k = 1..K.
pub fn d_coefficients(harmonics: usize, period_samples: usize) -> Vec<f64> {
    let mut d = vec![1.0, -1.0];
    for k in 1..=harmonics {
        let c = -2.0 * harmonic_frequency(k, period_samples).cos();
        let mut next = vec![0.0; d.len() + 2];
        for (i, &di) in d.iter().enumerate() {
            next[i] += di;
            next[i + 1] += c * di;
            next[i + 2] += di;
        }
        d = next;
    }
    d
}

/// ω_k = 2πk/N, the k-th harmonic in radians per sample.
pub fn harmonic_frequency(k: usize, period_samples: usize) -> f64 {
    2.0 * std::f64::consts::PI * k as f64 / period_samples as f64
}

impl InternalModel {
    /// Builds (Ad, Cd) for K = `harmonics` harmonics of an N = `period_samples` period on
    /// `m` channels (eq. 5 for the companion form). Requires K ≥ 1, N ≥ 3, 2K + 1 < N.
    pub fn new(
        form: InternalModelForm,
        harmonics: usize,
        period_samples: usize,
        m: usize,
    ) -> Result<Self, InternalModelError> {
        if m == 0 {
            return Err(InternalModelError::NoChannels);
        }
        if harmonics == 0 {
            return Err(InternalModelError::NoHarmonics(harmonics));
        }
        if period_samples < 3 {
            return Err(InternalModelError::PeriodTooShort(period_samples));
        }
        if 2 * harmonics + 1 >= period_samples {
            return Err(InternalModelError::AboveNyquist {
                harmonics,
                period_samples,
            });
        }
        let gamma = 2 * harmonics + 1;
        let dim = gamma * m;
        let mut ad = DMatrix::zeros(dim, dim);
        let mut cd = DMatrix::zeros(m, dim);
        match form {
            InternalModelForm::Companion => {
                let d = d_coefficients(harmonics, period_samples);
                // First block row: µ(k+1) = −d1 µ(k) − … − dγ µ(k−γ+1).
                for j in 0..gamma {
                    for i in 0..m {
                        ad[(i, j * m + i)] = -d[j + 1];
                    }
                }
                // Block subdiagonal: shift the delay line.
                for b in 1..gamma {
                    for i in 0..m {
                        ad[(b * m + i, (b - 1) * m + i)] = 1.0;
                    }
                }
                for i in 0..m {
                    cd[(i, i)] = 1.0;
                }
            }
            InternalModelForm::Modal => {
                // Scalar pattern S = blockdiag(1, R(ω1), …, R(ωK)); Ad = S ⊗ I_m, i.e. entry
                // (a, b) of S scales the m×m identity block (a, b).
                let mut s = DMatrix::zeros(gamma, gamma);
                s[(0, 0)] = 1.0;
                for k in 1..=harmonics {
                    let (sn, cs) = harmonic_frequency(k, period_samples).sin_cos();
                    let a = 2 * k - 1;
                    s[(a, a)] = cs;
                    s[(a, a + 1)] = -sn;
                    s[(a + 1, a)] = sn;
                    s[(a + 1, a + 1)] = cs;
                }
                for a in 0..gamma {
                    for b in 0..gamma {
                        if s[(a, b)] != 0.0 {
                            for i in 0..m {
                                ad[(a * m + i, b * m + i)] = s[(a, b)];
                            }
                        }
                    }
                }
                // µ = c0 + c1 + … + cK: the cosine components are the harmonics' values.
                for block in std::iter::once(0).chain((1..=harmonics).map(|k| 2 * k - 1)) {
                    for i in 0..m {
                        cd[(i, block * m + i)] = 1.0;
                    }
                }
            }
        }
        Ok(Self {
            form,
            harmonics,
            period_samples,
            m,
            ad,
            cd,
        })
    }

    /// γ = 2K + 1, the degree of D(z⁻¹) (eq. 4).
    pub fn gamma(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// Dimension γ·m of ξ.
    pub fn dim(&self) -> usize {
        self.gamma() * self.m
    }

    /// The map from ξ(k) to the predicted disturbance µ(k + i) = Cd·Adⁱ·ξ(k) over `moves`
    /// moves, stacked: block row i is Cd·Adⁱ (moves·m × γ·m). The constrained move limits
    /// u = ũ − µ on every move, so it needs µ ahead.
    pub fn disturbance_prediction(&self, moves: usize) -> DMatrix<f64> {
        let (m, dim) = (self.cd.nrows(), self.dim());
        let mut map = DMatrix::zeros(moves * m, dim);
        let mut cd_ad = self.cd.clone();
        for i in 0..moves {
            map.view_mut((i * m, 0), (m, dim)).copy_from(&cd_ad);
            cd_ad = &cd_ad * &self.ad;
        }
        map
    }

    /// ξ* of the at-rest start (TRAJECTORY.md "Initial condition"): Cd ξ* = −u* and
    /// Ad ξ* = ξ*, so the estimated disturbance is a constant −u* that the MPC
    /// compensates exactly with u = ũ − µ̂ = u*. Companion: every block is −u*; modal:
    /// c0 = −u*, all harmonic components zero.
    pub fn at_rest_state(&self, u_star: &[f64]) -> DVector<f64> {
        assert_eq!(u_star.len(), self.m, "u* must have m entries");
        let mut xi = DVector::zeros(self.dim());
        let blocks = match self.form {
            InternalModelForm::Companion => self.gamma(),
            InternalModelForm::Modal => 1,
        };
        for b in 0..blocks {
            for i in 0..self.m {
                xi[b * self.m + i] = -u_star[i];
            }
        }
        xi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    fn eig_abs(a: &DMatrix<f64>) -> Vec<f64> {
        let mut v: Vec<f64> = a.complex_eigenvalues().iter().map(|z| z.norm()).collect();
        v.sort_by(f64::total_cmp);
        v
    }

    #[test]
    fn the_predicted_disturbance_repeats_every_period() {
        // Every mode of D(z⁻¹) is a harmonic of the period N, so Adᴺ = I and the predicted
        // µ(k + i) = Cd Adⁱ ξ(k) is N-periodic in i; the first block is Cd itself.
        let (n, m) = (10, 2);
        for form in [InternalModelForm::Companion, InternalModelForm::Modal] {
            let im = InternalModel::new(form, 2, n, m).unwrap();
            let map = im.disturbance_prediction(n + 3);
            assert_eq!(map.shape(), ((n + 3) * m, im.dim()));
            assert_eq!(map.rows(0, m), im.cd.rows(0, m));
            for i in 0..3 {
                let d = (map.rows(i * m, m) - map.rows((i + n) * m, m)).abs().max();
                assert!(
                    d < 1e-9,
                    "{form:?}: block {i} and {} differ by {d:e}",
                    i + n
                );
            }
        }
    }

    #[test]
    fn d_coefficients_of_paper_eq_24() {
        // K = 1: (1 − z⁻¹)(1 − 2c z⁻¹ + z⁻²) = 1 − (1+2c) z⁻¹ + (1+2c) z⁻² − z⁻³.
        let c = (2.0 * std::f64::consts::PI / 400.0).cos();
        let d = d_coefficients(1, 400);
        let expect = [1.0, -(1.0 + 2.0 * c), 1.0 + 2.0 * c, -1.0];
        for (a, b) in d.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{d:?}");
        }
        // D(1) = 0 for any K (the constant mode), and the degree is 2K + 1.
        let d = d_coefficients(2, 400);
        assert_eq!(d.len(), 6);
        assert!(d.iter().sum::<f64>().abs() < 1e-12);
    }

    #[test]
    fn companion_structure_eq_5() {
        let im = InternalModel::new(InternalModelForm::Companion, 2, 400, 2).unwrap();
        let d = d_coefficients(2, 400);
        assert_eq!(im.ad.shape(), (10, 10));
        for j in 0..5 {
            assert_eq!(im.ad[(0, 2 * j)], -d[j + 1]);
            assert_eq!(im.ad[(1, 2 * j + 1)], -d[j + 1]);
            assert_eq!(im.ad[(0, 2 * j + 1)], 0.0);
        }
        assert_eq!(im.ad[(2, 0)], 1.0);
        assert_eq!(im.ad[(3, 1)], 1.0);
        assert_eq!(im.ad[(9, 7)], 1.0);
        assert_eq!(im.cd.columns(0, 2), DMatrix::<f64>::identity(2, 2));
        assert_eq!(im.cd.columns(2, 8).abs().sum(), 0.0);
    }

    #[test]
    fn modal_kronecker_order() {
        let im = InternalModel::new(InternalModelForm::Modal, 2, 400, 2).unwrap();
        let w1 = 2.0 * std::f64::consts::PI / 400.0;
        // State order [c0(1), c0(2), c1(1), c1(2), s1(1), s1(2), …].
        assert_eq!(im.ad[(0, 0)], 1.0);
        assert_eq!(im.ad[(1, 1)], 1.0);
        assert_eq!(im.ad[(2, 2)], w1.cos());
        assert_eq!(im.ad[(2, 4)], -w1.sin());
        assert_eq!(im.ad[(4, 2)], w1.sin());
        assert_eq!(im.ad[(3, 5)], -w1.sin());
        assert_eq!(im.ad[(2, 3)], 0.0);
        let cd_row0: Vec<f64> = im.cd.row(0).iter().copied().collect();
        assert_eq!(cd_row0, [1., 0., 1., 0., 0., 0., 1., 0., 0., 0.]);
    }

    #[test]
    fn at_rest_state_is_a_fixed_point() {
        let u = [0.3, -1.7];
        for form in [InternalModelForm::Companion, InternalModelForm::Modal] {
            let im = InternalModel::new(form, 3, 400, 2).unwrap();
            let xi = im.at_rest_state(&u);
            assert!((&im.ad * &xi - &xi).amax() < 1e-12, "{form:?}");
            let mu = &im.cd * &xi;
            assert!((mu[0] + u[0]).abs() < 1e-15 && (mu[1] + u[1]).abs() < 1e-15);
        }
    }

    /// Double-double value hi + lo (error-free transformations), so that a polynomial with
    /// clustered roots can be evaluated below the f64 rounding noise.
    #[derive(Clone, Copy)]
    struct Dd(f64, f64);

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd(s, (a - (s - bb)) + (b - bb))
    }

    impl Dd {
        fn add(self, o: Dd) -> Dd {
            let s = two_sum(self.0, o.0);
            let lo = s.1 + self.1 + o.1;
            let h = s.0 + lo;
            Dd(h, lo - (h - s.0))
        }
        fn mul_f(self, x: f64) -> Dd {
            let p = self.0 * x;
            let e = self.0.mul_add(x, -p);
            let lo = e + self.1 * x;
            let h = p + lo;
            Dd(h, lo - (h - p))
        }
        fn neg(self) -> Dd {
            Dd(-self.0, -self.1)
        }
    }

    /// Newton-refines `z` as a root of zᵞ + a1 zᵞ⁻¹ + … + aγ, with a_j read from the first
    /// row of a block-companion Ad (a_j = −Ad[0, (j−1)·m]); det(zI − Ad) = p(z)^m. The value
    /// p(z) is evaluated by a double-double Horner scheme, so the limit is the exact root of
    /// the stored coefficients, not the rounding noise of f64 Horner (≈ 1e-8 at N = 400).
    fn refine_companion_root(ad: &DMatrix<f64>, m: usize, z: Complex<f64>) -> Complex<f64> {
        let gamma = ad.ncols() / m;
        let coeffs: Vec<f64> = std::iter::once(1.0)
            .chain((0..gamma).map(|j| -ad[(0, j * m)]))
            .collect();
        let mut x = z;
        for _ in 0..30 {
            let (mut pr, mut pi) = (Dd(0.0, 0.0), Dd(0.0, 0.0));
            let mut dp = Complex::new(0.0, 0.0);
            for &a in &coeffs {
                dp = dp * x + Complex::new(pr.0, pi.0);
                let re = pr.mul_f(x.re).add(pi.mul_f(x.im).neg());
                let im = pr.mul_f(x.im).add(pi.mul_f(x.re));
                pr = re.add(Dd(a, 0.0));
                pi = im;
            }
            if dp.norm() == 0.0 {
                break;
            }
            x -= Complex::new(pr.0 + pr.1, pi.0 + pi.1) / dp;
        }
        x
    }

    #[test]
    fn same_eigenvalues_for_k2() {
        // Paper case N = 400, K = 2. The companion roots cluster within 0.03 rad of z = 1,
        // where |D'(λ)| ≈ 2e-7: the QR eigenvalue solver's backward error alone moves them by
        // ~5e-9. The exact eigenvalues of the stored companion Ad (the roots of its
        // characteristic polynomial, Newton-refined from the QR estimates) agree with the
        // modal eigenvalues to 1e-9; the raw QR estimates to 1e-7.
        for m in [1, 2] {
            let c = InternalModel::new(InternalModelForm::Companion, 2, 400, m).unwrap();
            let md = InternalModel::new(InternalModelForm::Modal, 2, 400, m).unwrap();
            let mut ec: Vec<_> = c.ad.complex_eigenvalues().iter().copied().collect();
            let em: Vec<_> = md.ad.complex_eigenvalues().iter().copied().collect();
            assert_eq!(ec.len(), em.len());
            // Match each modal eigenvalue with its nearest remaining companion eigenvalue.
            let (mut worst_qr, mut worst_exact): (f64, f64) = (0.0, 0.0);
            for z in &em {
                let (idx, dist) = ec
                    .iter()
                    .enumerate()
                    .map(|(i, w)| (i, (w - z).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                worst_qr = worst_qr.max(dist);
                let exact = refine_companion_root(&c.ad, m, ec[idx]);
                worst_exact = worst_exact.max((exact - z).norm());
                ec.swap_remove(idx);
            }
            assert!(
                worst_exact < 1e-9,
                "m = {m}: exact roots differ by {worst_exact:e}"
            );
            assert!(
                worst_qr < 1e-7,
                "m = {m}: QR eigenvalues differ by {worst_qr:e}"
            );
        }
        // Well-separated roots (N = 20): the plain QR eigenvalues agree to 1e-9 as well.
        let c = InternalModel::new(InternalModelForm::Companion, 2, 20, 2).unwrap();
        let md = InternalModel::new(InternalModelForm::Modal, 2, 20, 2).unwrap();
        for z in md.ad.complex_eigenvalues().iter() {
            let d =
                c.ad.complex_eigenvalues()
                    .iter()
                    .map(|w| (w - z).norm())
                    .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "N = 20: {d:e}");
        }
    }

    #[test]
    fn modal_stays_on_unit_circle_companion_does_not_k10() {
        let md = InternalModel::new(InternalModelForm::Modal, 10, 400, 2).unwrap();
        let modal = eig_abs(&md.ad);
        let modal_dev = modal.iter().map(|a| (a - 1.0).abs()).fold(0.0, f64::max);
        assert!(modal_dev < 1e-12, "modal |λ| deviates by {modal_dev:e}");
        // Ad of the modal form is orthogonal to rounding: AdᵀAd = I.
        let gram = md.ad.transpose() * &md.ad;
        assert!((gram - DMatrix::<f64>::identity(42, 42)).amax() < 1e-15);

        let c = InternalModel::new(InternalModelForm::Companion, 10, 400, 1).unwrap();
        let comp = eig_abs(&c.ad);
        let comp_max = comp.last().unwrap() - 1.0;
        let comp_min = 1.0 - comp.first().unwrap();
        // The 21 roots of the rounded D spread far off the unit circle: some outside
        // (unstable internal model), some inside (no longer a pure oscillator).
        assert!(comp_max > 1e-4, "companion max |λ| − 1 = {comp_max:e}");
        assert!(comp_min > 1e-4, "companion 1 − min |λ| = {comp_min:e}");
    }

    #[test]
    fn rejects_bad_sizes() {
        use InternalModelForm::*;
        assert!(matches!(
            InternalModel::new(Modal, 0, 400, 2),
            Err(InternalModelError::NoHarmonics(0))
        ));
        assert!(InternalModel::new(Modal, 1, 2, 2).is_err());
        assert!(InternalModel::new(Modal, 2, 5, 2).is_err());
        assert!(InternalModel::new(Modal, 2, 6, 2).is_ok());
        assert!(InternalModel::new(Modal, 2, 6, 0).is_err());
    }
}
