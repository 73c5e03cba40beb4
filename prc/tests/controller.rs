//! Controller: configuration checks, timing (docs/interface.md §4), at-rest start, the structured
//! observer step against the dense eq. 19, state snapshots.

// Channel loops index several arrays at once; iterators would hide the math.
#![allow(clippy::needless_range_loop)]

mod common;

use common::Rng;
use nalgebra::DMatrix;
use prc::closed_loop::DiscretePlant;
use prc::constraints::{Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig, DesignError, StepError};
use prc::internal_model::InternalModelForm;
use prc::observer::ObserverWeighting;

const R0: [f64; 2] = [-40.019487185716294, 95.07413519068092];

#[test]
fn default_is_table_1() {
    let c = ControllerConfig::default();
    assert_eq!(c.ts, 0.05);
    assert_eq!((c.np, c.nc), (20, 6));
    assert_eq!((c.rc, c.rob), (0.1, 1e4));
    assert_eq!((c.period, c.harmonics), (20.0, 2));
    assert_eq!(c.form, InternalModelForm::Companion);
    assert_eq!(c.weighting, ObserverWeighting::Identity);
    assert!(!c.limits.any(2, 2));
    assert!(c.start_at_rest);
    assert!(c.validate().is_ok());
    assert_eq!(c.period_samples(), Some(400));
}

#[test]
fn validation_names_parameter_and_range() {
    let d = ControllerConfig::default;
    let cases: Vec<(ControllerConfig, &str)> = vec![
        (ControllerConfig { ts: 0.0, ..d() }, "Ts"),
        (
            ControllerConfig {
                ts: f64::NAN,
                ..d()
            },
            "Ts",
        ),
        (
            ControllerConfig {
                ts: f64::INFINITY,
                ..d()
            },
            "Ts",
        ),
        (
            ControllerConfig {
                np: 0,
                nc: 0,
                ..d()
            },
            "Np",
        ),
        (ControllerConfig { nc: 0, ..d() }, "Nc"),
        (ControllerConfig { nc: 21, ..d() }, "Nc"),
        (ControllerConfig { rc: 0.0, ..d() }, "rc"),
        (
            ControllerConfig {
                rc: f64::NAN,
                ..d()
            },
            "rc",
        ),
        (ControllerConfig { rob: -1.0, ..d() }, "rob"),
        (
            ControllerConfig {
                rob: f64::NAN,
                ..d()
            },
            "rob",
        ),
        (
            ControllerConfig {
                period: 20.01,
                ..d()
            },
            "period",
        ),
        (ControllerConfig { period: 0.1, ..d() }, "period"),
        (
            ControllerConfig {
                period: f64::NAN,
                ..d()
            },
            "period",
        ),
        (
            ControllerConfig {
                harmonics: 0,
                ..d()
            },
            "harmonics",
        ),
        (
            ControllerConfig {
                harmonics: 200,
                ..d()
            },
            "harmonics",
        ),
        (
            ControllerConfig {
                weighting: ObserverWeighting::Harmonic { exponent: 1.0 },
                ..d()
            },
            "observer_weighting",
        ),
        (
            ControllerConfig {
                weighting: ObserverWeighting::Harmonic { exponent: f64::NAN },
                ..ControllerConfig::modal(2)
            },
            "weight_exponent",
        ),
        (
            ControllerConfig {
                limits: Limits {
                    u_max: vec![1.0, f64::NAN],
                    ..Limits::none()
                },
                ..d()
            },
            "u2_max",
        ),
        (
            ControllerConfig {
                limits: Limits {
                    du_max: vec![-1.0, 1.0],
                    ..Limits::none()
                },
                ..d()
            },
            "du1_max",
        ),
    ];
    for (cfg, name) in cases {
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.name, name, "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("`{name}`")) && msg.contains("must be"),
            "{msg}"
        );
    }
    // Integer codes of the FMU parameters.
    use prc::params::{form_from_code, weighting_from_code};
    assert_eq!(form_from_code(1), Ok(InternalModelForm::Modal));
    assert_eq!(form_from_code(2).unwrap_err().name, "internal_model");
    assert_eq!(
        weighting_from_code(0, f64::NAN),
        Ok(ObserverWeighting::Identity)
    );
    assert_eq!(
        weighting_from_code(-1, 1.0).unwrap_err().name,
        "observer_weighting"
    );
    assert_eq!(
        weighting_from_code(1, f64::INFINITY).unwrap_err().name,
        "weight_exponent"
    );
    // Edge cases that are valid.
    assert!(ControllerConfig { nc: 20, ..d() }.validate().is_ok());
    assert!(
        ControllerConfig {
            harmonics: 199,
            ..d()
        }
        .validate()
        .is_ok()
    );
    assert!(
        ControllerConfig {
            period: 20.0 * (1.0 + 1e-12),
            ..d()
        }
        .validate()
        .is_ok()
    );
    // 0.15/0.05 = 2.9999999999999996 is 3 samples: the period is accepted, but K = 1
    // needs 2K+1 < N.
    let err = ControllerConfig {
        period: 0.15,
        harmonics: 1,
        ..d()
    }
    .validate()
    .unwrap_err();
    assert_eq!(err.name, "harmonics");
    assert!(
        ControllerConfig {
            period: 0.2,
            harmonics: 1,
            ..d()
        }
        .validate()
        .is_ok()
    );
    // The message states the range.
    let err = ControllerConfig {
        harmonics: 200,
        ..d()
    }
    .validate()
    .unwrap_err();
    assert!(err.allowed.contains("1..=199"), "{err}");
}

#[test]
fn design_rejects_bad_models() {
    let tp = common::random_plant(7, 0.05);
    let cfg = ControllerConfig::default;
    let e = Controller::design(cfg(), &tp.am, &tp.bm, &tp.cm, &[0.0]).unwrap_err();
    assert!(matches!(e, DesignError::Dimensions(_)));
    let cm3 = DMatrix::zeros(3, tp.am.nrows());
    assert!(Controller::design(cfg(), &tp.am, &tp.bm, &cm3, &[0.0; 2]).is_err());
    let mut bad = tp.am.clone();
    bad[(0, 0)] = f64::NAN;
    assert!(matches!(
        Controller::design(cfg(), &bad, &tp.bm, &tp.cm, &[0.0; 2]),
        Err(DesignError::NonFinite("Am"))
    ));
    // Wrong block structure is refused, the right one accepted.
    assert!(matches!(
        Controller::design_with_blocks(
            cfg(),
            &tp.am,
            &tp.bm,
            &tp.cm,
            Some(&[(0, 1), (1, 5)]),
            &[0.0; 2]
        ),
        Err(DesignError::Blocks(_))
    ));
    assert!(
        Controller::design_with_blocks(cfg(), &tp.am, &tp.bm, &tp.cm, Some(&tp.blocks), &[0.0; 2])
            .is_ok()
    );
}

#[test]
fn detects_block_structure() {
    let arm = common::arm(0.05);
    let c =
        Controller::design(ControllerConfig::default(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
    assert_eq!(c.blocks(), &[(0, 12), (12, 10), (22, 10), (32, 12)]);
    assert_eq!(arm.blocks, c.blocks());
    let tp = common::random_plant(7, 0.05);
    let c = Controller::design(
        ControllerConfig::default(),
        &tp.am,
        &tp.bm,
        &tp.cm,
        &[0.0; 2],
    )
    .unwrap();
    assert_eq!(c.blocks(), &[(0, 2), (2, 1), (3, 1), (4, 2)]);
    // A dense Am is one block.
    let am = DMatrix::from_element(3, 3, 0.1);
    let bm = DMatrix::from_element(3, 1, 1.0);
    let cm = DMatrix::from_element(1, 3, 1.0);
    let c = Controller::design(
        ControllerConfig {
            limits: Limits::none(),
            ..ControllerConfig::default()
        },
        &am,
        &bm,
        &cm,
        &[0.0],
    )
    .unwrap();
    assert_eq!(c.blocks(), &[(0, 3)]);
}

/// The structured observer step equals the dense eq. 19 to 1e-12 relative.
#[test]
fn fast_observer_step_equals_dense_formula() {
    let arm = common::arm(0.05);
    let rnd = common::random_plant(7, 0.05);
    for (plant, scale) in [(&arm, 50.0), (&rnd, 1.0)] {
        for cfg in [
            ControllerConfig::default(),
            ControllerConfig::modal(2),
            ControllerConfig::robust(),
        ] {
            let mut c = Controller::design(cfg.clone(), &plant.am, &plant.bm, &plant.cm, &[0.0; 2])
                .unwrap();
            let worst = common::worst_observer_step_error(&mut c, scale);
            assert!(
                worst < 1e-12,
                "{:?} K={}: relative {worst:e}",
                cfg.form,
                cfg.harmonics
            );
        }
    }
}

#[test]
fn timing_and_move_law() {
    // u(k) is available before the first step and depends on ẑ(k) only; step(y(k), r(k))
    // uses the held u(k) for ẑ(k+1) and then outputs u(k+1) = −K x̂m − µ̂.
    let tp = common::random_plant(7, 0.05);
    let mut c = Controller::design(
        ControllerConfig {
            start_at_rest: false,
            ..ControllerConfig::default()
        },
        &tp.am,
        &tp.bm,
        &tp.cm,
        &[0.3, -0.2],
    )
    .unwrap();
    assert_eq!(c.sample(), 0);
    assert_eq!(c.u(), &[0.0, 0.0]);
    assert_eq!(c.u_prev(), &[0.0, 0.0]);
    assert!(c.z_hat().iter().all(|&v| v == 0.0));
    let mut rng = Rng(1);
    for k in 0..20u64 {
        let y = [rng.next(), rng.next()];
        let r = [rng.next(), rng.next()];
        let u_k = c.u().to_vec();
        let dense = c.observer_update_dense(&y, &r);
        let res = c.step(&y, &r).unwrap();
        assert_eq!(res.qp_status, QpStatus::Unconstrained);
        assert_eq!(c.sample(), k + 1);
        assert_eq!(c.u_prev(), u_k.as_slice());
        let z = nalgebra::DVector::from_column_slice(c.z_hat());
        assert!((&z - &dense).amax() <= 1e-12 * dense.amax().max(1.0));
        let n = tp.am.nrows();
        let mu = &c.internal_model().cd * z.rows(n, c.internal_model().dim());
        let ut = -(c.mpc_gain() * z.rows(0, n));
        for i in 0..2 {
            assert!((c.mu()[i] - mu[i]).abs() < 1e-14);
            assert!((c.u()[i] - (ut[i] - mu[i])).abs() < 1e-12);
        }
    }
}

#[test]
fn at_rest_start_is_an_equilibrium() {
    let arm = common::arm(0.05);
    let plant = DiscretePlant::new(arm.am.clone(), arm.bm.clone(), arm.cm.clone());
    for cfg in [
        ControllerConfig::default(),
        ControllerConfig::modal(2),
        ControllerConfig::robust(),
    ] {
        let mut c = Controller::design(cfg.clone(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
        // u* = Gm(1)⁻¹ r(0); the nominal arm has Gm(1) = I to rounding, so u* = r(0).
        for i in 0..2 {
            assert!((c.u_star()[i] - R0[i]).abs() < 1e-12);
            assert!(
                (c.u()[i] - c.u_star()[i]).abs() < 1e-9,
                "u(0) = {:?}",
                c.u()
            );
            assert_eq!(c.u_prev()[i], c.u_star()[i]);
            assert!((c.mu()[i] + c.u_star()[i]).abs() < 1e-12);
        }
        common::assert_stays_at_rest(&mut c, &plant, &R0, 200, 1e-9, &format!("{:?}", cfg.form));
    }
    // Without the at-rest start: ẑ(0) = 0, u(−1) = 0, u(0) = 0.
    let c = Controller::design(
        ControllerConfig {
            start_at_rest: false,
            ..ControllerConfig::default()
        },
        &arm.am,
        &arm.bm,
        &arm.cm,
        &R0,
    )
    .unwrap();
    assert!(c.z_hat().iter().all(|&v| v == 0.0));
    assert_eq!(c.u(), &[0.0, 0.0]);
    assert_eq!(c.u_prev(), &[0.0, 0.0]);
}

#[test]
fn snapshot_restore_reproduces_the_run() {
    let arm = common::arm(0.05);
    let cfg = ControllerConfig {
        limits: Limits {
            du_max: vec![2.0, 2.0],
            ..Limits::none()
        },
        ..ControllerConfig::default()
    };
    let mut c = Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
    let mut rng = Rng(4);
    let inputs: Vec<[f64; 4]> = (0..80)
        .map(|_| {
            [
                R0[0] + 3.0 * rng.next(),
                R0[1] + 3.0 * rng.next(),
                R0[0],
                R0[1],
            ]
        })
        .collect();
    for v in &inputs[..40] {
        c.step(&v[..2], &v[2..]).unwrap();
    }
    let snap = c.state();
    let run = |c: &mut Controller| -> Vec<(Vec<f64>, QpStatus)> {
        inputs[40..]
            .iter()
            .map(|v| {
                let s = c.step(&v[..2], &v[2..]).unwrap();
                (c.u().to_vec(), s.qp_status)
            })
            .collect()
    };
    let mut copy = c.clone();
    let first = run(&mut c);
    assert!(first.iter().any(|(_, s)| *s == QpStatus::Solved));
    // A clone (fresh Clarabel solver inside) continues to the same bits as the original,
    // whose solver has a history of solves behind it.
    assert_eq!(run(&mut copy), first, "clone continues bit-identically");
    c.restore(&snap).unwrap();
    assert_eq!(c.state(), snap);
    let second = run(&mut c);
    assert_eq!(first, second, "bit-identical replay");
    // Serializable plain data.
    let text = toml::to_string(&snap).unwrap();
    let back: prc::controller::ControllerState = toml::from_str(&text).unwrap();
    assert_eq!(back, snap);
    // A snapshot of another design is refused.
    let mut other =
        Controller::design(ControllerConfig::modal(3), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
    assert!(matches!(
        other.restore(&snap),
        Err(StepError::Dimensions { what: "z_hat", .. })
    ));
}

#[test]
fn bad_step_input_is_refused_without_state_change() {
    let tp = common::random_plant(7, 0.05);
    let mut c = Controller::design(
        ControllerConfig::default(),
        &tp.am,
        &tp.bm,
        &tp.cm,
        &[0.1, 0.2],
    )
    .unwrap();
    c.step(&[0.1, 0.3], &[0.1, 0.2]).unwrap();
    let before = c.state();
    assert!(matches!(
        c.step(&[f64::NAN, 0.0], &[0.0, 0.0]),
        Err(StepError::NonFinite {
            what: "y",
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        c.step(&[0.0, 0.0], &[0.0, f64::INFINITY]),
        Err(StepError::NonFinite {
            what: "r",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        c.step(&[0.0], &[0.0, 0.0]),
        Err(StepError::Dimensions { what: "y", .. })
    ));
    assert!(
        c.step_with_preview(&[0.0; 2], &[0.0; 2], &[0.0; 3])
            .is_err()
    );
    assert_eq!(c.state(), before);
}

#[test]
fn design_figures_of_the_arm() {
    // Table 1 on the arm (ccf16 + ZOH): the observer DARE converges in a handful of
    // doubling steps; the robust design (K = 40, harmonic weighting, 206 states) too.
    let arm = common::arm(0.05);
    let c =
        Controller::design(ControllerConfig::default(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
    assert_eq!(c.ao().nrows(), 54);
    assert!(c.dare_iterations() <= 15 && c.dare_residual() <= 1e-8);
    let c = Controller::design(ControllerConfig::robust(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
    assert_eq!(c.ao().nrows(), 206);
    assert!(c.dare_iterations() <= 25 && c.dare_residual() <= 1e-8);
    assert_eq!(c.observer().q.rows(0, 44).amax(), 0.0);
}
