//! Leak-check driver for `tests/valgrind.sh`: instantiate → full closed-loop run → free of
//! both packaged FMUs, plus the paths that allocate on the side (FMU states, serialized
//! states, reset, refused calls that log, an instance freed in state Error). Exits
//! non-zero if any call misbehaves; valgrind reports the leaks.
//!
//! Usage: `fmu-leakcheck [STEPS [PLANT.fmu CONTROLLER.fmu]]`: the packaged binaries, or
//! a plant/controller pair of FMU archives (e.g. written by `prc-fmu generate`), each
//! unpacked and instantiated with its own resources.

// The raw calls are in the fmu_conformance library; this driver needs none.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use fmu_conformance::*;

const H: f64 = 0.05;

/// The loaded libraries, kept to the end of the process if asked (see below).
static KEEP: std::sync::Mutex<Vec<Fmu>> = std::sync::Mutex::new(Vec::new());

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let steps: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(400);
    let (plant, ctrl) = match &args[..] {
        [_, p, c] => (
            Fmu::from_archive(Which::Plant, p.as_ref()),
            Fmu::from_archive(Which::Controller, c.as_ref()),
        ),
        [] | [_] => (Fmu::load(Which::Plant), Fmu::load(Which::Controller)),
        _ => return Err("usage: fmu-leakcheck [STEPS [PLANT.fmu CONTROLLER.fmu]]".into()),
    };
    // The shipped controller reads its model file from the packaged resources; an
    // archive's FMUs get their own at every instantiation.
    let unpacked = plant.is_shipped().then(|| Unpacked::new(Which::Controller));
    let ctrl_resources = unpacked.as_ref().map(Unpacked::resources_uri);

    // A full run with logging on (the events are formatted and delivered), the
    // controller from its unpacked resources, constrained so the QP runs.
    let p = plant.instantiate_with("plant", None, true).ok_or("plant")?;
    let c = ctrl
        .instantiate_with("ctrl", ctrl_resources.as_deref(), true)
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
            println!("fmu-leakcheck: plant and controller instantiated, run, reset, freed");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu-leakcheck: {e}");
            ExitCode::FAILURE
        }
    }
}
