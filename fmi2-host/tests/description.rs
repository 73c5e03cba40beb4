//! The reader on realistic files: two in the style of the Modelica Reference-FMUs
//! (Feedthrough with all five types and an enumeration type; BouncingBall with units,
//! display units, derivatives and dependenciesKind) and the two committed FMUs' files.

use std::path::Path;

use fmi2_host::description::{
    BaseUnit, DependencyKind, ModelDescription, NamingConvention, TypeKind, Unknown, VariableKind,
};
use fmi2_host::{Causality, Initial, VarType, Variability};

const FEEDTHROUGH: &str = include_str!("data/Feedthrough.xml");
const BOUNCING_BALL: &str = include_str!("data/BouncingBall.xml");

fn repo_file(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../modelDescription")
        .join(name)
}

#[test]
fn feedthrough_header_interfaces_and_types() {
    let md = ModelDescription::parse(FEEDTHROUGH).expect("valid");
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "Feedthrough");
    assert_eq!(md.guid, "{37B954F1-CC86-4D8F-B97F-C7C36F6670D2}");
    assert_eq!(md.author.as_deref(), Some("Reference FMUs authors"));
    assert_eq!(md.version.as_deref(), Some("0.0.30"));
    assert_eq!(md.license.as_deref(), Some("BSD-2-Clause"));
    assert_eq!(md.copyright.as_deref(), Some("Copyright (c) 2024"));
    assert_eq!(
        md.generation_date_and_time.as_deref(),
        Some("2024-01-01T00:00:00Z")
    );
    assert_eq!(md.variable_naming_convention, NamingConvention::Structured);
    let cs = md.co_simulation.as_ref().expect("CoSimulation");
    assert_eq!(cs.model_identifier, "Feedthrough");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state, "xs:boolean 1 is true");
    assert!(!cs.can_interpolate_inputs, "default false");
    assert_eq!(cs.source_files, ["all.c", "model.c"]);
    let me = md.model_exchange.as_ref().expect("ModelExchange");
    assert!(me.can_serialize_fmu_state);
    assert_eq!(me.source_files, ["all.c"]);
    assert_eq!(md.log_categories.len(), 2);
    assert_eq!(md.log_categories[0].name, "logEvents");
    let de = md.default_experiment.expect("DefaultExperiment");
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(2.0), None)
    );

    assert_eq!(md.type_definitions.len(), 1);
    let TypeKind::Enumeration { items, .. } = &md.type_definitions[0].kind else {
        panic!("Option is an enumeration");
    };
    assert_eq!(items.len(), 2);
    assert_eq!((items[1].name.as_str(), items[1].value), ("Option 2", 2));
    assert!(md.warnings.is_empty(), "{:?}", md.warnings);
}

#[test]
fn feedthrough_variables_of_all_five_types() {
    let md = ModelDescription::parse(FEEDTHROUGH).expect("valid");
    assert_eq!(md.model_variables.len(), 14);
    let types: Vec<VarType> = md.model_variables.iter().map(|v| v.ty()).collect();
    for t in VarType::ALL {
        assert!(types.contains(&t), "{t} present");
    }
    let time = md.variable("time").expect("time");
    assert_eq!(time.causality, Causality::Independent);
    assert_eq!((time.initial, time.initial_effective), (None, None));

    let p = md.variable("Float64_tunable_parameter").expect("p");
    assert_eq!(p.variability, Variability::Tunable);
    assert_eq!(p.initial, None);
    assert_eq!(p.initial_effective, Some(Initial::Exact), "default of (A)");

    let u = md.variable("Float64_continuous_input").expect("u");
    assert_eq!(u.variability, Variability::Continuous, "default");
    assert_eq!(u.can_handle_multiple_set_per_time_instant, Some(false));
    assert_eq!(u.start_text().as_deref(), Some("0.0"));

    let s = md.variable("String_parameter").expect("s");
    assert_eq!(s.start_text().as_deref(), Some("Set me!"));
    assert_eq!(
        md.variable("Boolean_input").and_then(|v| v.start_text()),
        Some("false".to_string())
    );
    let e = md.variable("Enumeration_input").expect("e");
    assert!(
        matches!(&e.kind, VariableKind::Enumeration { declared_type, start: Some(1), .. } if declared_type == "Option")
    );
    assert_eq!((e.min(), e.max()), (Some(1.0), Some(2.0)), "from the items");
    assert_eq!(e.declared.as_ref().map(|t| t.name.as_str()), Some("Option"));

    assert_eq!(md.variable_index("Int32_output"), Some(8));
    assert_eq!(md.variable_index("nope"), None);
    let line = FEEDTHROUGH
        .lines()
        .position(|l| l.contains("name=\"Int32_output\""))
        .expect("in file")
        + 1;
    assert_eq!(
        md.variable("Int32_output").map(|v| v.line),
        Some(line as u32)
    );
}

#[test]
fn feedthrough_structure_and_feedthrough() {
    let md = ModelDescription::parse(FEEDTHROUGH).expect("valid");
    let outs = &md.model_structure.outputs;
    assert_eq!(outs.len(), 5);
    assert_eq!(
        outs[0],
        Unknown {
            index: 5,
            dependencies: Some(vec![4]),
            dependencies_kind: Some(vec![DependencyKind::Dependent]),
        }
    );
    assert_eq!(md.model_structure.initial_unknowns.len(), 5);
    assert!(md.model_structure.derivatives.is_empty());
    assert_eq!(
        md.output_feedthrough(),
        vec![
            (4, vec![3]),
            (6, vec![5]),
            (8, vec![7]),
            (10, vec![9]),
            (13, vec![12])
        ]
    );
}

#[test]
fn bouncing_ball_units_types_and_resolution() {
    let md = ModelDescription::parse(BOUNCING_BALL).expect("valid");
    assert_eq!(md.number_of_event_indicators, 1);
    assert!(
        md.model_exchange
            .as_ref()
            .is_some_and(|m| m.completed_integrator_step_not_needed)
    );
    assert_eq!(md.variable_naming_convention, NamingConvention::Flat);
    let de = md.default_experiment.expect("DefaultExperiment");
    assert_eq!((de.step_size, de.tolerance), (Some(0.01), Some(1e-6)));

    assert_eq!(md.unit_definitions.len(), 5);
    let ms2 = &md.unit_definitions[2];
    assert_eq!(ms2.name, "m/s2");
    assert_eq!(
        ms2.base_unit,
        Some(BaseUnit {
            kg: 0,
            m: 1,
            s: -2,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0
        })
    );
    let kelvin = &md.unit_definitions[3];
    assert_eq!(kelvin.display_units.len(), 1);
    assert_eq!(kelvin.display_units[0].name, "degC");
    assert_eq!(
        (
            kelvin.display_units[0].factor,
            kelvin.display_units[0].offset
        ),
        (1.0, -273.15)
    );
    assert_eq!(
        md.unit_definitions[4].display_units[0].factor,
        57.29577951308232
    );

    let h = md.variable("h").expect("h");
    assert_eq!(h.unit(), Some("m"), "from declaredType Position");
    assert_eq!(h.quantity(), Some("Position"));
    let g = md.variable("g").expect("g");
    assert_eq!((g.unit(), g.nominal()), (Some("m/s2"), Some(9.81)));
    assert_eq!(g.start_real(), Some(-9.81));
    let t = md.variable("T").expect("T");
    assert_eq!((t.unit(), t.display_unit()), (Some("K"), Some("degC")));
    assert_eq!(
        (t.nominal(), t.min(), t.max()),
        (Some(300.0), Some(0.0), None)
    );
    let e = md.variable("e").expect("e");
    assert_eq!((e.min(), e.max(), e.unit()), (Some(0.5), Some(1.0), None));
    let v_min = md.variable("v_min").expect("v_min");
    assert_eq!(v_min.causality, Causality::Local);
    assert_eq!(v_min.initial_effective, Some(Initial::Exact));
    assert!(matches!(
        md.variable("v").map(|v| &v.kind),
        Some(VariableKind::Real { reinit: true, .. })
    ));
    assert_eq!(md.variable("der(v)").and_then(|v| v.derivative()), Some(4));
    assert!(md.warnings.is_empty(), "{:?}", md.warnings);
}

#[test]
fn bouncing_ball_structure() {
    let md = ModelDescription::parse(BOUNCING_BALL).expect("valid");
    let s = &md.model_structure;
    assert_eq!(s.outputs.len(), 2);
    assert_eq!(s.outputs[0].dependencies, None, "absent: depends on all");
    assert_eq!(s.derivatives[1].dependencies, Some(vec![]), "empty list");
    assert_eq!(
        s.initial_unknowns[1].dependencies_kind,
        Some(vec![DependencyKind::Fixed])
    );
    // No inputs: an absent dependencies list means every input, which is none.
    assert_eq!(md.output_feedthrough(), vec![(1, vec![]), (3, vec![])]);
}

#[test]
fn arm_plant_file() {
    let md = ModelDescription::from_file(&repo_file("ArmPlant.xml")).expect("valid");
    assert_eq!(md.model_name, "ArmPlant");
    // Counted independently of the reader: the elements in the text.
    let text = std::fs::read_to_string(repo_file("ArmPlant.xml")).unwrap();
    assert_eq!(
        md.model_variables.len(),
        text.matches("<ScalarVariable").count()
    );
    assert_eq!(md.variables_with(Causality::Input).count(), 4);
    assert_eq!(md.model_structure.outputs.len(), 2);
    for u in &md.model_structure.outputs {
        assert_eq!(u.dependencies, Some(vec![]), "the plant has no feedthrough");
    }
    assert!(
        md.output_feedthrough()
            .iter()
            .all(|(_, ins)| ins.is_empty())
    );
    let cs = md.co_simulation.as_ref().expect("CS");
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert_eq!(md.variable("y1").and_then(|v| v.unit()), Some("deg"));
    assert_eq!(
        md.variable("y1_start").and_then(|v| v.start_text()),
        Some("-40.019487185716294".to_string())
    );
    assert_eq!(md.unit_definitions[0].base_unit.map(|b| b.rad), Some(1));
    assert!(md.warnings.is_empty(), "{:?}", md.warnings);
}

#[test]
fn prc_controller_file() {
    let md = ModelDescription::from_file(&repo_file("PrcController.xml")).expect("valid");
    assert_eq!(md.model_name, "PredictiveRepetitiveController");
    assert_eq!(
        md.co_simulation
            .as_ref()
            .map(|c| c.model_identifier.as_str()),
        Some("PrcController")
    );
    let text = std::fs::read_to_string(repo_file("PrcController.xml")).unwrap();
    assert_eq!(
        md.model_variables.len(),
        text.matches("<ScalarVariable").count()
    );
    assert_eq!(md.model_structure.outputs.len(), 7);
    assert!(
        md.model_structure
            .outputs
            .iter()
            .all(|u| u.dependencies == Some(vec![]))
    );
    assert_eq!(md.model_structure.initial_unknowns.len(), 10);
    assert!(
        md.variable("qp_status")
            .is_some_and(|v| v.causality == Causality::Output)
    );
    assert!(md.warnings.is_empty(), "{:?}", md.warnings);
}

#[test]
fn from_file_names_a_missing_file() {
    let e = ModelDescription::from_file(Path::new("/nonexistent/modelDescription.xml"))
        .expect_err("missing");
    assert!(
        e.to_string().contains("/nonexistent/modelDescription.xml"),
        "{e}"
    );
}

#[test]
fn from_file_refuses_non_utf8_with_its_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("md.xml");
    let mut bytes = FEEDTHROUGH.as_bytes()[..200].to_vec();
    bytes.extend_from_slice(b"\xff\xfe");
    std::fs::write(&p, &bytes).expect("write");
    let e = ModelDescription::from_file(&p).expect_err("not UTF-8");
    assert!(e.message.contains("not UTF-8"), "{e}");
    let line = FEEDTHROUGH[..200].matches('\n').count() as u32 + 1;
    assert_eq!(e.line, Some(line));
}
