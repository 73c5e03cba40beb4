//! Leak-check driver for `tests/valgrind.sh`: instantiate → full closed-loop run → free of
//! both packaged FMUs, plus the paths that allocate on the side (FMU states, serialized
//! states, reset, refused calls that log, an instance freed in state Error). Exits
//! non-zero if any call misbehaves; valgrind reports the leaks.

// The raw calls are in the fmu_conformance library; this driver needs none.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use fmu_conformance::*;

const H: f64 = 0.05;

/// The loaded libraries, kept to the end of the process if asked (see below).
static KEEP: std::sync::Mutex<Vec<Fmu>> = std::sync::Mutex::new(Vec::new());

fn run() -> Result<(), String> {
    let plant = Fmu::load(Which::Plant);
    let ctrl = Fmu::load(Which::Controller);
    let unpacked = Unpacked::new(Which::Controller);
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(400);

    // A full run with logging on (the events are formatted and delivered), the
    // controller from its unpacked resources, constrained so the QP runs.
    let p = plant.instantiate_with("plant", None, true).ok_or("plant")?;
    let c = ctrl
        .instantiate_with("ctrl", Some(&unpacked.resources_uri()), true)
        .ok_or("controller")?;
    p.set_r("noise_std", 0.01);
    c.set_r("du1_max", 0.05);
    c.set_r("du2_max", 0.05);
    p.init(0.0, Some(1e6))?;
    c.init(0.0, Some(1e6))?;
    closed_loop(&p, &c, 0.0, steps / 2, H)?;

    // FMU states: get, overwrite, serialize, deserialize, restore, free.
    let t = (steps / 2) as f64 * H;
    for inst in [&p, &c] {
        let mut s = inst.new_state();
        if inst.get_state(&mut s) != OK {
            return Err("overwriting an FMU state".into());
        }
        let bytes = inst.serialize(s).map_err(|e| format!("serialize {e:?}"))?;
        let (st, mut d) = inst.deserialize(&bytes);
        if st != OK || inst.set_state(d) != OK || inst.set_state(s) != OK {
            return Err(format!("state round trip: {}", inst.dump()));
        }
        let _ = inst.deserialize(&bytes[..bytes.len() / 2]);
        inst.free_state(&mut s);
        inst.free_state(&mut d);
    }
    closed_loop(&p, &c, t, steps - steps / 2, H)?;

    // Refused calls (messages formatted and logged), strings.
    let _ = p.step(0.0, -1.0);
    let _ = c.set_real(&[9999], &[1.0]);
    let _ = c.get_string(&[ctrl.md.vr("model_file")]);
    let _ = c.set("Np", Value::Integer(3));
    if p.terminate() != OK || c.terminate() != OK {
        return Err("terminate".into());
    }

    // Reset and a second, short run; then free.
    if p.reset() != OK || c.reset() != OK {
        return Err("reset".into());
    }
    p.init(0.0, None)?;
    c.init(0.0, None)?;
    closed_loop(&p, &c, 0.0, 20, H)?;
    p.free();
    c.free();

    // Freed in state Error, and with a state left for another instance to free.
    let bad = ctrl.new_instance("bad");
    bad.set_r("rob", 0.0);
    let _ = bad.init(0.0, None);
    let mut orphan = bad.new_state();
    bad.free();
    let keeper = ctrl.new_instance("keeper");
    keeper.free_state(&mut orphan);
    keeper.free();
    if std::env::var_os("FMU_LEAKCHECK_KEEP_LOADED").is_some() {
        // No dlclose: valgrind can name the FMU's functions in its stack traces, and
        // what a static of the library still points to shows as reachable.
        KEEP.lock().unwrap().extend([plant, ctrl]);
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => {
            println!("fmu-leakcheck: both FMUs instantiated, run, reset, freed");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu-leakcheck: {e}");
            ExitCode::FAILURE
        }
    }
}
