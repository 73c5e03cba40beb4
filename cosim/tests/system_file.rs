//! Every system-file problem the master reports, with the line it names and its message.
//! The FMUs' model descriptions come from the committed modelDescription/ArmPlant.xml
//! (and variants of it), so no FMU needs to be built.

use std::path::Path;

use cosim::model::ModelInfo;
use cosim::system::{self, Node, Overrides, Source, System, SystemError};

mod common;
use common::{ARM, COUNTER};

fn xml_for(file: &str) -> Option<String> {
    Some(match file {
        "ArmPlant.fmu" => ARM.to_owned(),
        // Cannot vary its step; DefaultExperiment stepSize 0.05.
        "Fixed.fmu" => ARM.replace(
            "canHandleVariableCommunicationStepSize=\"true\"",
            "canHandleVariableCommunicationStepSize=\"false\"",
        ),
        // y1 depends directly on u1 (index 1), y2 on every input (attribute absent).
        "Feed.fmu" => ARM
            .replace(
                "<Unknown index=\"5\" dependencies=\"\"/>",
                "<Unknown index=\"5\" dependencies=\"1\"/>",
            )
            .replace(
                "<Unknown index=\"6\" dependencies=\"\"/>",
                "<Unknown index=\"6\"/>",
            ),
        "Counter.fmu" => COUNTER.to_owned(),
        "Broken.fmu" => "<notxml".to_owned(),
        _ => return None,
    })
}

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Case {
        let dir = tempfile::tempdir().unwrap();
        for f in [
            "ArmPlant.fmu",
            "Fixed.fmu",
            "Feed.fmu",
            "Counter.fmu",
            "Broken.fmu",
        ] {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        std::fs::write(
            dir.path().join("drive.csv"),
            "time,u1,u2\n0,0.1,0\n1,0.1,0\n1,0.2,0\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("bad.csv"), "time,u1\n0,1\n-1,2\n").unwrap();
        Case { dir }
    }

    fn load(&self, toml: &str, ov: &Overrides) -> Result<System, SystemError> {
        let src = Source {
            name: "sys.toml".into(),
            text: toml,
            base_dir: self.dir.path().to_path_buf(),
        };
        let load = |p: &Path| -> anyhow::Result<ModelInfo> {
            let name = p.file_name().unwrap().to_string_lossy();
            ModelInfo::from_xml(&xml_for(&name).unwrap())
        };
        system::load(&src, ov, &load)
    }

    fn ok(&self, toml: &str) -> System {
        match self.load(toml, &Overrides::default()) {
            Ok(s) => s,
            Err(e) => panic!("unexpected error:\n{e}"),
        }
    }

    fn err(&self, toml: &str) -> String {
        self.err_with(toml, &Overrides::default())
    }

    fn err_with(&self, toml: &str, ov: &Overrides) -> String {
        match self.load(toml, ov) {
            Ok(_) => panic!("expected an error for:\n{toml}"),
            Err(e) => e.to_string(),
        }
    }
}

/// `msg` has a problem at `sys.toml:<line>:` that contains every piece of `parts`.
#[track_caller]
fn has(msg: &str, line: usize, parts: &[&str]) {
    let prefix = format!("sys.toml:{line}:");
    let found = msg
        .split("\n  ")
        .any(|p| p.contains(&prefix) && parts.iter().all(|x| p.contains(x)));
    assert!(found, "no problem at line {line} with {parts:?} in:\n{msg}");
}

const PLANT: &str = r#"
[[components]]
name = "ArmPlant"
fmu = "ArmPlant.fmu"
"#;

#[test]
fn a_valid_plant_system() {
    let c = Case::new();
    let s = c.ok(&format!(
        "stop = 10.0\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\"]\n{PLANT}\n[[signals]]\nname = \"drive\"\nfile = \"drive.csv\"\n"
    ));
    assert_eq!(s.n_steps, 200);
    assert_eq!(s.name, "sys");
    // Without `record`: every output.
    let names: Vec<String> = s.record.iter().map(|n| s.node_name(*n)).collect();
    assert_eq!(names, ["ArmPlant.y1", "ArmPlant.y2"]);
    assert_eq!(s.schedule.levels.len(), 1);
    assert!(matches!(s.connections[0].from, Node::Signal { .. }));
}

#[test]
fn toml_syntax_and_unknown_keys() {
    let c = Case::new();
    let m = c.err("stop = 10.0\nstep = = 0.05\n");
    has(&m, 2, &["sys.toml:2:"]);
    let m = c.err(&format!("stop = 10.0\nstep = 0.05\nstpo = 3\n{PLANT}"));
    has(&m, 3, &["unknown field `stpo`"]);
    let m = c.err(&format!(
        "stop = 10.0\nstep = 0.05\n{PLANT}parameter = {{ gain1 = 2.0 }}\n"
    ));
    has(&m, 7, &["unknown field `parameter`"]);
}

#[test]
fn unknown_fmu() {
    let c = Case::new();
    let m = c.err("stop = 1.0\nstep = 0.05\n[[components]]\nname = \"P\"\nfmu = \"Nope.fmu\"\n");
    has(&m, 5, &["component \"P\"", "Nope.fmu not found"]);
    let m = c.err("stop = 1.0\nstep = 0.05\n[[components]]\nname = \"P\"\nfmu = \"Broken.fmu\"\n");
    has(
        &m,
        5,
        &["cannot use", "Broken.fmu", "invalid modelDescription.xml"],
    );
}

#[test]
fn unknown_component_and_variable() {
    let c = Case::new();
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\nconnections = [\n  \"Plant.y1 -> ArmPlant.u1\",\n  \"ArmPlant.y3 -> ArmPlant.u1\",\n]\nrecord = [\"ArmPlant.q\"]\n{PLANT}"
    ));
    has(
        &m,
        4,
        &["no component or signal named \"Plant\"", "known: ArmPlant"],
    );
    has(
        &m,
        5,
        &["ArmPlant has no variable \"y3\"", "outputs: y1, y2"],
    );
    has(&m, 7, &["ArmPlant has no variable \"q\""]);
    assert!(m.contains("has 3 problems"), "{m}");
}

#[test]
fn type_and_causality_mismatch() {
    let c = Case::new();
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\nconnections = [\n  \"C.n -> ArmPlant.u1\",\n  \"ArmPlant.u1 -> C.x\",\n  \"ArmPlant.y1 -> C.n\",\n  \"ArmPlant.y1 -> C.z\",\n]\n{PLANT}\n[[components]]\nname = \"C\"\nfmu = \"Counter.fmu\"\n"
    ));
    has(
        &m,
        4,
        &[
            "cannot connect C.n (Integer) to ArmPlant.u1 (Real)",
            "types differ",
        ],
    );
    has(
        &m,
        5,
        &[
            "ArmPlant.u1 is an input",
            "must start at an output",
            "outputs of ArmPlant: y1, y2",
        ],
    );
    has(
        &m,
        6,
        &[
            "C.n is a discrete output",
            "must end at an input or a tunable parameter",
            "those of C: x, k",
        ],
    );
    has(
        &m,
        7,
        &["C.z is a continuous local", "must end at an input"],
    );
}

#[test]
fn input_connected_twice() {
    let c = Case::new();
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\nconnections = [\n  \"ArmPlant.y1 -> ArmPlant.u1\",\n  \"ArmPlant.y2 -> ArmPlant.u1\",\n]\n{PLANT}"
    ));
    has(
        &m,
        5,
        &[
            "input ArmPlant.u1 is connected twice",
            "already driven by ArmPlant.y1 (line 4)",
        ],
    );
}

#[test]
fn steps_the_fmus_cannot_take() {
    let c = Case::new();
    let fixed = "[[components]]\nname = \"F\"\nfmu = \"Fixed.fmu\"\n";
    let m = c.err(&format!("stop = 1.2\nstep = 0.03\n{fixed}"));
    has(
        &m,
        2,
        &[
            "F cannot take the communication step 0.03 s",
            "canHandleVariableCommunicationStepSize=\"false\"",
            "stepSize=\"0.05\"",
        ],
    );
    // A whole multiple of the default step is fine.
    c.ok(&format!("stop = 1.0\nstep = 0.1\n{fixed}"));
    // ... and the check can be switched off for FMUs whose step is a parameter.
    c.ok(&format!(
        "stop = 1.2\nstep = 0.03\n{fixed}check_step = false\n"
    ));
    // --step names the option.
    let m = c.err_with(
        &format!("stop = 1.2\nstep = 0.05\n{fixed}"),
        &Overrides {
            step: Some(0.03),
            ..Overrides::default()
        },
    );
    assert!(
        m.contains("--step 0.03: F cannot take the communication step 0.03 s"),
        "{m}"
    );
    // Not a whole number of steps: a shorter last step for an FMU that takes variable
    // steps, ending exactly at the stop time ...
    let s = c.ok(&format!("stop = 1.0\nstep = 0.3\n{PLANT}"));
    assert_eq!(s.n_steps, 4);
    assert_eq!(s.time(3), 3.0 * 0.3);
    assert_eq!(s.time(4), 1.0);
    assert_eq!(s.step_len(2), 0.3);
    assert!((s.step_len(3) - 0.1).abs() < 1e-15, "{}", s.step_len(3));
    // ... refused for one that cannot.
    let m = c.err(&format!("stop = 1.05\nstep = 0.1\n{fixed}"));
    has(
        &m,
        2,
        &[
            "stop − start = 1.05 s is not a whole number of steps of 0.1 s",
            "F cannot take the shorter last step",
            "canHandleVariableCommunicationStepSize=\"false\"",
        ],
    );
    let m = c.err(&format!("stop = 1.0\nstep = -0.1\n{PLANT}"));
    has(&m, 2, &["step = -0.1 must be finite and > 0"]);
    let m = c.err(&format!("start = 2.0\nstop = 1.0\nstep = 0.1\n{PLANT}"));
    has(&m, 2, &["stop = 1 must be finite and after start = 2"]);
    let m = c.err(&format!("step = 0.1\n{PLANT}"));
    assert!(m.contains("`stop = <seconds>` is missing"), "{m}");
}

#[test]
fn parameters() {
    let c = Case::new();
    let s = c.ok(&format!(
        "stop = 1.0\nstep = 0.05\n{PLANT}parameters = {{ gain1 = 2, dead_time = 0.01, noise_seed = 7 }}\n"
    ));
    assert_eq!(s.components[0].parameters.len(), 3);
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\n{PLANT}parameters = {{ gain = 2.0 }}\n[[components]]\nname = \"C\"\nfmu = \"Counter.fmu\"\nparameters = {{ on = 1, n = 3 }}\n"
    ));
    has(
        &m,
        7,
        &["ArmPlant has no variable \"gain\"", "parameters: y1_start"],
    );
    has(&m, 11, &["C.on is a Boolean, got an integer"]);
    has(
        &m,
        11,
        &["C.n is an output: only parameters and inputs can be given values"],
    );
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\n{PLANT}parameters = {{ gain1 = \"big\", noise_seed = 2.5 }}\n"
    ));
    has(&m, 7, &["ArmPlant.gain1 is a Real, got a string"]);
    has(&m, 7, &["ArmPlant.noise_seed is an Integer, got a float"]);
}

#[test]
fn command_line_overrides() {
    let c = Case::new();
    let toml = format!("stop = 1.0\nstep = 0.05\n{PLANT}parameters = {{ gain1 = 2.0 }}\n");
    let s = c
        .load(
            &toml,
            &Overrides {
                stop: Some(3.0),
                step: Some(0.1),
                set: vec!["ArmPlant.gain1=0.5".into(), "ArmPlant.noise_seed=3".into()],
            },
        )
        .unwrap();
    assert_eq!((s.stop, s.step, s.n_steps), (3.0, 0.1, 30));
    let p = &s.components[0].parameters;
    assert!(p.contains(&(8, cosim::system::Value::Real(0.5))), "{p:?}");
    assert!(p.contains(&(12, cosim::system::Value::Integer(3))), "{p:?}");
    let m = c.err_with(
        &toml,
        &Overrides {
            set: vec![
                "ArmPlant.gain9=1".into(),
                "Plant.gain1=1".into(),
                "ArmPlant.y1=1".into(),
                "gain1".into(),
            ],
            ..Overrides::default()
        },
    );
    assert!(
        m.contains("--set ArmPlant.gain9=1: ArmPlant has no variable \"gain9\""),
        "{m}"
    );
    assert!(
        m.contains("--set Plant.gain1=1: no component named \"Plant\""),
        "{m}"
    );
    assert!(
        m.contains("--set ArmPlant.y1=1: ArmPlant.y1 is an output"),
        "{m}"
    );
    assert!(
        m.contains("--set gain1: expected Component.variable=value"),
        "{m}"
    );
    let m = c.err_with(
        &toml,
        &Overrides {
            stop: Some(-1.0),
            ..Overrides::default()
        },
    );
    assert!(
        m.contains("--stop-time -1: stop = -1 must be finite"),
        "{m}"
    );
}

#[test]
fn signals() {
    let c = Case::new();
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\nconnections = [\n  \"drive.u3 -> ArmPlant.u1\",\n  \"ArmPlant.y1 -> drive.u1\",\n]\n{PLANT}\n[[signals]]\nname = \"drive\"\nfile = \"drive.csv\"\n[[signals]]\nname = \"bad\"\nfile = \"bad.csv\"\n[[signals]]\nname = \"gone\"\nfile = \"gone.csv\"\n"
    ));
    has(
        &m,
        4,
        &[
            "signal \"drive\" has no column \"u3\"",
            "columns of",
            "u1, u2",
        ],
    );
    has(&m, 5, &["signal \"drive\" has no inputs"]);
    has(&m, 17, &["signal \"bad\"", "line 3", "must not decrease"]);
    has(&m, 20, &["signal \"gone\"", "cannot read signal file"]);
    // Names are unique across components and signals.
    let m = c.err(&format!(
        "stop = 1.0\nstep = 0.05\n{PLANT}\n[[signals]]\nname = \"ArmPlant\"\nfile = \"drive.csv\"\n"
    ));
    has(&m, 9, &["two components or signals named \"ArmPlant\""]);
}

#[test]
fn feedthrough_orders_the_exchange() {
    let c = Case::new();
    // drive -> A.u1 -(feedthrough)-> A.y1 -> B.u1 -(feedthrough)-> B.y1 -> C.u1
    let s = c.ok(
        "stop = 1.0\nstep = 0.05\nconnections = [\"B.y1 -> C.u1\", \"A.y1 -> B.u1\", \"drive.u1 -> A.u1\"]\n\
         [[components]]\nname = \"A\"\nfmu = \"Feed.fmu\"\n\
         [[components]]\nname = \"B\"\nfmu = \"Feed.fmu\"\n\
         [[components]]\nname = \"C\"\nfmu = \"ArmPlant.fmu\"\n\
         [[signals]]\nname = \"drive\"\nfile = \"drive.csv\"\n",
    );
    let lv: Vec<Vec<String>> = s
        .schedule
        .levels
        .iter()
        .map(|l| l.gets.iter().map(|n| s.node_name(*n)).collect())
        .collect();
    assert_eq!(lv, [vec!["drive.u1"], vec!["A.y1"], vec!["B.y1"]]);
    // Each level sets the inputs its outputs drive.
    let sets: Vec<Vec<usize>> = s.schedule.levels.iter().map(|l| l.sets.clone()).collect();
    assert_eq!(sets, [vec![2], vec![1], vec![0]]);
    // y2 of Feed has no dependencies attribute: it depends on every input.
    let s = c.ok(
        "stop = 1.0\nstep = 0.05\nconnections = [\"A.y2 -> B.d1\", \"B.y1 -> A.u2\"]\n\
         [[components]]\nname = \"A\"\nfmu = \"Feed.fmu\"\n\
         [[components]]\nname = \"B\"\nfmu = \"ArmPlant.fmu\"\n",
    );
    assert_eq!(s.schedule.levels.len(), 2);
}

#[test]
fn algebraic_loops() {
    let c = Case::new();
    let m = c.err(
        "stop = 1.0\nstep = 0.05\nconnections = [\n  \"A.y1 -> B.u1\",\n  \"B.y1 -> A.u1\",\n]\n\
         [[components]]\nname = \"A\"\nfmu = \"Feed.fmu\"\n\
         [[components]]\nname = \"B\"\nfmu = \"Feed.fmu\"\n",
    );
    assert!(m.contains("algebraic loop: "), "{m}");
    assert!(
        m.contains("A.y1 -> B.u1") && m.contains("B.y1 -> A.u1"),
        "{m}"
    );
    assert!(m.contains("direct feedthrough"), "{m}");
    assert!(
        m.contains("sys.toml:4:") || m.contains("sys.toml:5:"),
        "{m}"
    );
    // A self-loop through one FMU.
    let m = c.err(
        "stop = 1.0\nstep = 0.05\nconnections = [\"A.y1 -> A.u1\"]\n\
         [[components]]\nname = \"A\"\nfmu = \"Feed.fmu\"\n",
    );
    has(&m, 3, &["algebraic loop: A.y1 -> A.u1"]);
    // The same wiring without feedthrough is fine (Jacobi, one level).
    let s = c.ok(
        "stop = 1.0\nstep = 0.05\nconnections = [\"A.y1 -> B.u1\", \"B.y1 -> A.u1\"]\n\
         [[components]]\nname = \"A\"\nfmu = \"ArmPlant.fmu\"\n\
         [[components]]\nname = \"B\"\nfmu = \"ArmPlant.fmu\"\n",
    );
    assert_eq!(s.schedule.levels.len(), 1);
}

#[test]
fn report_section() {
    let c = Case::new();
    let s = c.ok(&format!(
        "stop = 40.0\nstep = 0.05\nrecord = [\"ArmPlant.y1\"]\n{PLANT}\n[report]\ntracking = [{{ output = \"ArmPlant.y1\", reference = \"ArmPlant.y2\", label = \"j1\" }}]\ncontrols = [\"ArmPlant.u1\"]\nperiod = \"ArmPlant.dead_time\"\nplot = \"all\"\n"
    ));
    let r = s.report.as_ref().unwrap();
    assert!(r.plot_all);
    // What the report needs is recorded.
    let names: Vec<String> = s.record.iter().map(|n| s.node_name(*n)).collect();
    assert_eq!(names, ["ArmPlant.y1", "ArmPlant.y2", "ArmPlant.u1"]);
    let m = c.err(&format!(
        "stop = 40.0\nstep = 0.05\n{PLANT}\n[report]\ntracking = [{{ output = \"ArmPlant.noise_seed\", reference = \"ArmPlant.y2\" }}]\nplot = \"some\"\nperiod = -3.0\n"
    ));
    has(&m, 9, &["ArmPlant.noise_seed is not a Real"]);
    has(
        &m,
        10,
        &["plot = \"some\": expected \"last-period\" or \"all\""],
    );
    has(&m, 11, &["period = -3 must be finite and > 0"]);
}

#[test]
fn default_system_file_parses_against_the_plant() {
    // The embedded default needs PrcController.fmu; here its only problem must be that
    // the controller FMU is missing (everything about the plant checks out).
    let c = Case::new();
    let m = c.err(&include_str!("../../systems/arm_prc.toml").replace("../target/fmu/", ""));
    assert!(m.contains("has 1 problem:"), "{m}");
    assert!(m.contains("PrcController.fmu not found"), "{m}");
}
