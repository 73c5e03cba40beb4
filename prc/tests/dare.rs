//! Observer DARE on augmented test systems (random 6-state plant, the arm): residuals,
//! iteration counts, agreement with a brute-force Riccati recursion, refusal of
//! numerically hopeless problems.

mod common;

use nalgebra::DMatrix;
use prc::augmented::AugmentedModel;
use prc::dare::{DareError, DareOptions, riccati_rhs, solve_dare, solve_filter_dare};
use prc::internal_model::{InternalModel, InternalModelForm};
use prc::observer::{ObserverError, ObserverWeighting, design_observer};

fn augmented(
    tp: &common::TestPlant,
    form: InternalModelForm,
    k: usize,
) -> (AugmentedModel, InternalModel) {
    let im = InternalModel::new(form, k, 400, 2).unwrap();
    (
        AugmentedModel::new(&tp.am, &tp.bm, &tp.cm, &im).unwrap(),
        im,
    )
}

#[test]
fn residual_on_augmented_systems() {
    let rnd = common::random_plant(7, 0.05);
    let arm = common::arm(0.05);
    for (name, tp) in [("random", &rnd), ("arm", &arm)] {
        for (form, k, w) in [
            (InternalModelForm::Companion, 2, ObserverWeighting::Identity),
            (InternalModelForm::Modal, 2, ObserverWeighting::Identity),
            (
                InternalModelForm::Modal,
                10,
                ObserverWeighting::Harmonic { exponent: 1.0 },
            ),
        ] {
            for rob in [1e3, 1e4, 1e5] {
                let (aug, im) = augmented(tp, form, k);
                let d = design_observer(&aug, &im, w, rob, &DareOptions::default()).unwrap();
                assert!(
                    d.dare_residual <= 1e-8,
                    "{name} {form:?} K={k} rob={rob}: {:e}",
                    d.dare_residual
                );
                // Independent residual of the filter form as docs/interface.md writes it.
                let p = &d.p;
                let s = &aug.co * p * aug.co.transpose() + &d.r;
                let apc = &aug.ao * p * aug.co.transpose();
                let rhs = &aug.ao * p * aug.ao.transpose()
                    - &apc * s.clone().lu().solve(&apc.transpose()).unwrap()
                    + &d.q;
                let rel = (p - rhs).norm() / p.norm();
                assert!(rel <= 1e-8, "{name} {form:?}: independent residual {rel:e}");
                // Kob = Ao P Coᵀ (Co P Coᵀ + R)⁻¹.
                let kob = &apc * s.lu().try_inverse().unwrap();
                assert!((&kob - &d.kob).norm() <= 1e-9 * kob.norm());
            }
        }
    }
}

#[test]
fn agrees_with_brute_force_recursion() {
    // The Riccati difference equation P ← RHS(P) converges linearly (rate ρ² of the
    // observer error dynamics); run it to its fixed point and compare. Modal internal
    // model: in companion coordinates (‖P‖ ≈ 1e9, ‖Ad‖ ≈ 20) the plain recursion is itself
    // numerically unstable and no reference.
    let rnd = common::random_plant(7, 0.05);
    for (k, n_period, rob) in [(2, 40, 10.0), (2, 400, 1e3)] {
        let im = InternalModel::new(InternalModelForm::Modal, k, n_period, 2).unwrap();
        let aug = AugmentedModel::new(&rnd.am, &rnd.bm, &rnd.cm, &im).unwrap();
        let nz = aug.nz();
        let q = DMatrix::identity(nz, nz);
        let r = DMatrix::identity(2, 2) * rob;
        let sol = solve_filter_dare(&aug.ao, &aug.co, &q, &r, &DareOptions::default()).unwrap();
        let (a, b) = (aug.ao.transpose(), aug.co.transpose());
        let mut p = q.clone();
        let mut steps = 0;
        loop {
            let next = riccati_rhs(&a, &b, &q, &r, &p).unwrap();
            let change = (&next - &p).norm() / next.norm();
            p = next;
            steps += 1;
            if change < 1e-16 || steps == 300_000 {
                break;
            }
        }
        let rel = (&sol.x - &p).norm() / p.norm();
        assert!(
            rel < 1e-9,
            "N={n_period}: doubling vs recursion ({steps} steps): {rel:e}"
        );
        assert!(sol.iterations < 30);
    }
}

#[test]
fn iteration_counts_and_refinement_on_the_arm() {
    let arm = common::arm(0.05);
    // Table 1: the companion problem has ‖P‖ ≈ 1e8; doubling alone stops at a residual
    // around 5e-10, one Newton correction brings it to the rounding level.
    let (aug, im) = augmented(&arm, InternalModelForm::Companion, 2);
    let nz = aug.nz();
    let r = DMatrix::identity(2, 2) * 1e4;
    let no_refine = DareOptions {
        max_refinement_steps: 0,
        ..DareOptions::default()
    };
    let raw =
        solve_filter_dare(&aug.ao, &aug.co, &DMatrix::identity(nz, nz), &r, &no_refine).unwrap();
    let sol = solve_filter_dare(
        &aug.ao,
        &aug.co,
        &DMatrix::identity(nz, nz),
        &r,
        &DareOptions::default(),
    )
    .unwrap();
    assert!(
        raw.residual > 1e-12 && raw.residual <= 1e-8,
        "{:e}",
        raw.residual
    );
    assert!(
        sol.refinement_steps >= 1 && sol.residual <= 1e-13,
        "{sol:?}"
    );
    assert!(sol.iterations <= 12);
    assert!((&sol.x - &raw.x).norm() <= 1e-6 * sol.x.norm());
    // Robust configuration: K = 40, 206 states, Q singular on the 44 plant states.
    let (aug, im40) = augmented(&arm, InternalModelForm::Modal, 40);
    let d = design_observer(
        &aug,
        &im40,
        ObserverWeighting::Harmonic { exponent: 1.0 },
        1e4,
        &DareOptions::default(),
    )
    .unwrap();
    assert_eq!(aug.nz(), 206);
    assert!(
        (15..=22).contains(&d.dare_iterations),
        "{}",
        d.dare_iterations
    );
    assert!(d.dare_residual <= 1e-12);
    let _ = im;
}

#[test]
fn hopeless_problems_are_refused_clearly() {
    // Companion K = 3 on the random plant: ‖P‖ ≈ 1e15, doubling ends at a residual of
    // ~7e-3 and Newton cannot repair it — the design must refuse, not return garbage.
    let rnd = common::random_plant(7, 0.05);
    let (aug, im) = augmented(&rnd, InternalModelForm::Companion, 3);
    let err = design_observer(
        &aug,
        &im,
        ObserverWeighting::Identity,
        1e4,
        &DareOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, ObserverError::Dare(DareError::ResidualTooLarge { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("residual"), "{err}");
    // The modal form of the same internal model is fine.
    let (aug, im) = augmented(&rnd, InternalModelForm::Modal, 3);
    assert!(
        design_observer(
            &aug,
            &im,
            ObserverWeighting::Identity,
            1e4,
            &DareOptions::default()
        )
        .is_ok()
    );
    // A non-convergent doubling reports the iteration limit.
    let tight = DareOptions {
        max_iterations: 4,
        ..DareOptions::default()
    };
    let nz = aug.nz();
    let err = solve_dare(
        &aug.ao.transpose(),
        &aug.co.transpose(),
        &DMatrix::identity(nz, nz),
        &(DMatrix::identity(2, 2) * 1e4),
    )
    .map(|_| ())
    .and_then(|_| {
        solve_filter_dare(
            &aug.ao,
            &aug.co,
            &DMatrix::identity(nz, nz),
            &(DMatrix::identity(2, 2) * 1e4),
            &tight,
        )
        .map(|_| ())
    })
    .unwrap_err();
    assert!(
        matches!(err, DareError::NotConverged { iterations: 4, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("did not converge in 4"));
}
