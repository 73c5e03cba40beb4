//! Tests of the parameter table and its maps.

use super::*;

#[test]
fn ids_match_the_table() {
    use id::*;
    for (i, name) in [
        (TS, "Ts"),
        (INTERNAL_MODEL, "internal_model"),
        (START_AT_REST, "start_at_rest"),
        (U1_MIN, "u1_min"),
        (DU2_MAX, "du2_max"),
        (Y2_MAX, "y2_max"),
        (CONSTRAIN_ALL_MOVES, "constrain_all_moves"),
        (LAGUERRE_N, "laguerre_n"),
        (DESIGN_DELAY, "design_delay"),
        (OBSERVER, "observer"),
    ] {
        assert_eq!(PARAMS[i].name, name);
        assert_eq!(index(name), Some(i));
    }
}

#[test]
fn defaults_are_table1_and_round_trip() {
    // The defaults are Table 1 with explicit "no limit" entries (±inf per channel).
    let d = ParamSet::default().to_config().unwrap();
    assert_eq!(d.limits.u_max, vec![f64::INFINITY; 2]);
    assert_eq!(
        ControllerConfig {
            limits: Limits::none(),
            ..d
        },
        ControllerConfig::default()
    );
    for c in [
        ControllerConfig::default(),
        ControllerConfig::robust(),
        ControllerConfig {
            observer: ObserverForm::Reduced,
            basis: InputBasis::Laguerre { a: 0.5, terms: 3 },
            limits: Limits {
                du_max: vec![2.0, 3.0],
                ..Limits::none()
            },
            ..ControllerConfig::modal(5)
        },
    ] {
        let back = ParamSet::from_config(&c).to_config().unwrap();
        if !c.limits.du_max.is_empty() {
            assert_eq!(back.limits.du_max, c.limits.du_max);
        }
        assert_eq!(
            ControllerConfig {
                limits: c.limits.clone(),
                ..back
            },
            c
        );
    }
    assert!(ParamSet::default().changed().is_empty());
}

#[test]
fn limit_params_of_2x2_are_those_of_the_table_and_grow_by_channel() {
    // The 2×2 list is the table's limit block in its order, with its descriptions.
    let two = limit_params(2, 2);
    let table: Vec<&Param> = PARAMS[id::U1_MIN..=id::Y2_MAX].iter().collect();
    assert_eq!(two.len(), table.len());
    for (l, p) in two.iter().zip(&table) {
        assert_eq!(l.name, p.name);
        assert_eq!(l.kind.description(l.channel), p.description);
        assert_eq!(Value::Real(l.kind.default_value()), p.default);
    }
    // 2 outputs × 3 inputs: three u pairs, three rates, two y pairs.
    let names: Vec<String> = limit_params(2, 3).into_iter().map(|l| l.name).collect();
    assert_eq!(
        names,
        [
            "u1_min", "u1_max", "u2_min", "u2_max", "u3_min", "u3_max", "du1_max", "du2_max",
            "du3_max", "y1_min", "y1_max", "y2_min", "y2_max"
        ]
    );
    // Read back by name: a limit given on u3 only.
    let l = channel_limits(2, 3, false, |n| {
        if n == "u3_max" {
            4.0
        } else if n.ends_with("_min") {
            -NO_LIMIT
        } else {
            NO_LIMIT
        }
    });
    assert_eq!(l.u_max, [f64::INFINITY, f64::INFINITY, 4.0]);
    assert_eq!(l.y_min, [f64::NEG_INFINITY; 2]);
    assert_eq!(l.du_max.len(), 3);
}

#[test]
fn set_checks_type_range_and_codes() {
    let mut s = ParamSet::default();
    assert_eq!(s.set_str("harmonics", "40"), Ok(true));
    assert_eq!(s.set_str("nope", "1"), Ok(false));
    assert_eq!(s.set_str("Np", "1.5").unwrap_err().name, "Np");
    assert_eq!(s.set_str("Np", "0").unwrap_err().name, "Np");
    assert_eq!(
        s.set_str("start_at_rest", "maybe").unwrap_err().name,
        "start_at_rest"
    );
    assert_eq!(s.set(id::RC, Value::Integer(1)).unwrap_err().name, "rc");
    assert_eq!(observer_from_code(2).unwrap_err().name, "observer");
    assert_eq!(form_from_code(2).unwrap_err().name, "internal_model");
    assert_eq!(
        weighting_from_code(1, f64::NAN).unwrap_err().name,
        "weight_exponent"
    );
    assert_eq!(basis_from_code(0, 0.5).unwrap_err().name, "laguerre_a");
    s.set_str("observer", "1").unwrap();
    assert_eq!(s.to_config().unwrap().observer, ObserverForm::Reduced);
    assert_eq!(s.changed().len(), 2);
}
