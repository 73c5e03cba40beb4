//! FMU state on the packaged binaries and on generated pairs: get/set and
//! serialize/deserialize at random points of a constrained closed loop reproduce the
//! continuation bit for bit, in the same and in other instances (square plants,
//! [`Pair::SQUARE`]: the loop runs with input limits, which a wide plant refuses), and a
//! state of another layout version is refused naming the versions (every [`Pair`]).

use std::ptr;

use fmu_conformance::*;

const H: f64 = 0.05;
const STEPS: usize = 600;

/// Plant with gain mismatch and noise (a generator in the state; any dead time
/// destabilizes this loop, the delay line is covered open loop below), controller with
/// the given amplitude limits (`u<j>_min`, `u<j>_max` per input j).
fn setup<'a>(
    plant: &'a Fmu,
    ctrl: &'a Fmu,
    limits: Option<&[f64]>,
) -> (Instance<'a>, Instance<'a>) {
    let p = plant.new_instance("plant");
    let c = ctrl.new_instance("ctrl");
    configure(&p, &c, limits);
    p.init(0.0, None).unwrap();
    c.init(0.0, None).unwrap();
    (p, c)
}

fn configure(p: &Instance<'_>, c: &Instance<'_>, limits: Option<&[f64]>) {
    p.set_r("noise_std", 0.02);
    p.set_r("gain1", 1.05);
    for (j, lim) in limits.unwrap_or_default().chunks(2).enumerate() {
        c.set_r(&format!("u{}_min", j + 1), lim[0]);
        c.set_r(&format!("u{}_max", j + 1), lim[1]);
    }
}

/// Amplitude limits at 60 % of the unconstrained excursion of each u around its
/// midpoint: `[u1_min, u1_max, u2_min, …]` (at 80 % the fast channels of the 3×3 plant
/// leave the bound after the first transient and the QP hardly runs).
fn limits(plant: &Fmu, ctrl: &Fmu) -> Vec<f64> {
    let (p, c) = setup(plant, ctrl, None);
    let trace = closed_loop(&p, &c, 0.0, STEPS, H).unwrap();
    let (ny, nu) = (plant.channels("y"), plant.channels("u"));
    let mut out = vec![0.0; 2 * nu];
    for j in 0..nu {
        let u: Vec<f64> = trace
            .chunks(loop_signals(plant))
            .map(|s| s[ny + j])
            .collect();
        let (lo, hi) = u
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let (mid, half) = ((hi + lo) / 2.0, (hi - lo) / 2.0);
        assert!(half > 1e-3, "u{} hardly moves", j + 1);
        out[2 * j] = mid - 0.6 * half;
        out[2 * j + 1] = mid + 0.6 * half;
    }
    out
}

/// Serialize `state` of `inst`, deserialize it into `into`; the new state.
fn transfer(inst: &Instance<'_>, state: fmi2FMUstate, into: &Instance<'_>) -> fmi2FMUstate {
    let bytes = inst.serialize(state).unwrap();
    let (s, out) = into.deserialize(&bytes);
    assert_eq!(s, OK, "{}", into.dump());
    out
}

#[test]
fn get_set_and_serialize_at_random_points_reproduce_the_continuation() {
    for pair in Pair::SQUARE {
        random_points_reproduce_the_continuation(pair);
    }
}

fn random_points_reproduce_the_continuation(pair: Pair) {
    let (plant, ctrl) = pair.load();
    let lim = limits(&plant, &ctrl);
    let lim = Some(lim.as_slice());
    let sig = loop_signals(&plant);
    let (p, c) = setup(&plant, &ctrl, lim);
    let reference = closed_loop(&p, &c, 0.0, STEPS, H).unwrap();
    drop((p, c));

    // The QP is active in this run.
    let (p, c) = setup(&plant, &ctrl, lim);
    let qp = ctrl.md.vr("qp_status");
    let mut solved = 0;
    for k in 0..STEPS {
        closed_loop(&p, &c, k as f64 * H, 1, H).unwrap();
        if c.get_integer(&[qp]).1[0] == 1 {
            solved += 1;
        }
    }
    assert!(
        solved > STEPS / 20,
        "{}: the limits bind ({solved} of {STEPS} moves solved the QP)",
        pair.name()
    );
    drop((p, c));

    let mut rng = SplitMix(20240611);
    for round in 0..6 {
        let k = 1 + rng.below(STEPS as u64 - 50) as usize;
        let t = k as f64 * H;
        let tail = bits(&reference[k * sig..]);
        let (p, c) = setup(&plant, &ctrl, lim);
        closed_loop(&p, &c, 0.0, k, H).unwrap();
        let mut sp = p.new_state();
        let mut sc = c.new_state();
        let first = bits(&closed_loop(&p, &c, t, STEPS - k, H).unwrap());
        assert!(
            first == tail,
            "{pair:?} round {round}: a run with a state taken differs"
        );

        // Restore in place and run again.
        assert_eq!(p.set_state(sp), OK);
        assert_eq!(c.set_state(sc), OK);
        let again = bits(&closed_loop(&p, &c, t, STEPS - k, H).unwrap());
        assert!(
            again == tail,
            "{pair:?} round {round} (k = {k}): set FMU state, continuation differs"
        );

        // Serialize, deserialize in the same instances.
        let mut dp = transfer(&p, sp, &p);
        let mut dc = transfer(&c, sc, &c);
        assert_eq!(p.set_state(dp), OK);
        assert_eq!(c.set_state(dc), OK);
        let ser = bits(&closed_loop(&p, &c, t, STEPS - k, H).unwrap());
        assert!(
            ser == tail,
            "{pair:?} round {round} (k = {k}): deserialized state, continuation differs"
        );

        // Into other, freshly instantiated instances (default parameters: the state
        // brings its own), both in memory and serialized.
        let (p2, c2) = (plant.new_instance("p2"), ctrl.new_instance("c2"));
        assert_eq!(p2.set_state(sp), OK, "{}", p2.dump());
        assert_eq!(c2.set_state(sc), OK, "{}", c2.dump());
        let other = bits(&closed_loop(&p2, &c2, t, STEPS - k, H).unwrap());
        assert!(
            other == tail,
            "{pair:?} round {round}: state set into another instance differs"
        );
        let (p3, c3) = (plant.new_instance("p3"), ctrl.new_instance("c3"));
        let mut ep = transfer(&p, sp, &p3);
        let mut ec = transfer(&c, sc, &c3);
        assert_eq!(p3.set_state(ep), OK);
        assert_eq!(c3.set_state(ec), OK);
        let other = bits(&closed_loop(&p3, &c3, t, STEPS - k, H).unwrap());
        assert!(
            other == tail,
            "{pair:?} round {round}: deserialized into another instance differs"
        );

        for (inst, s) in [
            (&p, &mut sp),
            (&c, &mut sc),
            (&p, &mut dp),
            (&c, &mut dc),
            (&p3, &mut ep),
            (&c3, &mut ec),
        ] {
            assert_eq!(inst.free_state(s), OK);
            assert!(s.is_null());
        }
    }
}

/// FNV-1a 64, the checksum of the serialized envelope.
fn fnv1a64(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Offsets of the layout version and the model's state version in serialized bytes.
fn version_offsets(b: &[u8]) -> (usize, usize) {
    let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&b[..8], b"PRCFMU2\0");
    let layout = 8;
    let id = layout + 4;
    let guid = id + 4 + u32_at(id);
    let version = guid + 4 + u32_at(guid);
    (layout, version)
}

fn patch(bytes: &[u8], at: usize, value: u32) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at..at + 4].copy_from_slice(&value.to_le_bytes());
    let n = b.len() - 8;
    let sum = fnv1a64(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
    b
}

#[test]
fn states_of_another_layout_version_are_refused_naming_the_versions() {
    for pair in Pair::ALL {
        let (plant, ctrl) = pair.load();
        for fmu in [&plant, &ctrl] {
            state_versions_are_checked(fmu);
        }
    }
}

fn state_versions_are_checked(fmu: &Fmu) {
    let w = fmu.id();
    {
        let inst = fmu.new_instance("v");
        inst.init(0.0, None).unwrap();
        assert_eq!(inst.step(0.0, H), OK);
        let mut s = inst.new_state();
        let bytes = inst.serialize(s).unwrap();
        assert_eq!(inst.free_state(&mut s), OK);
        let (layout_at, version_at) = version_offsets(&bytes);
        let read = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let (layout, version) = (read(layout_at), read(version_at));

        // Unpatched, with a recomputed checksum: accepted (the patch itself is sound).
        let (st, mut ok) = inst.deserialize(&patch(&bytes, version_at, version));
        assert_eq!(st, OK, "{}", inst.dump());
        assert_eq!(inst.free_state(&mut ok), OK);

        // A build with another model payload layout (STATE_VERSION + 1).
        let (st, none) = inst.deserialize(&patch(&bytes, version_at, version + 1));
        assert_eq!(st, ERR);
        assert!(none.is_null());
        let want = format!(
            "FMU state has {w} state layout version {}; this build reads version {version}",
            version + 1
        );
        assert!(
            inst.logged(&want),
            "{w}: wanted '{want}' in {}",
            inst.dump()
        );

        // A build with another layer layout.
        let (st, _) = inst.deserialize(&patch(&bytes, layout_at, layout + 1));
        assert_eq!(st, ERR);
        let want = format!(
            "FMU state envelope has layout version {}; this build reads version {layout}",
            layout + 1
        );
        assert!(
            inst.logged(&want),
            "{w}: wanted '{want}' in {}",
            inst.dump()
        );

        // The instance is unharmed.
        assert_eq!(inst.step(H, H), OK, "{}", inst.dump());
        let p: fmi2FMUstate = ptr::null_mut();
        assert_eq!(inst.set_state(p), ERR);
    }
}

/// Written for the arm-sized plant (two inputs and outputs, `u1_sat`).
#[test]
fn plant_with_dead_time_and_mixed_steps_continues_bit_for_bit() {
    for pair in Pair::ARM_SIZED {
        dead_time_continues_bit_for_bit(&pair.load().0);
    }
}

fn dead_time_continues_bit_for_bit(plant: &Fmu) {
    let md = &plant.md;
    let inputs = [md.vr("u1"), md.vr("u2"), md.vr("d1")];
    let outputs = [md.vr("y1"), md.vr("y2")];
    let hs = [0.05, 0.02, 0.05, 0.03, 0.1];
    let run = |p: &Instance<'_>, from: usize, to: usize| -> Vec<u64> {
        let mut out = Vec::new();
        let mut t: f64 = hs.iter().cycle().take(from).sum();
        for k in from..to {
            let x = k as f64;
            assert_eq!(
                p.set_real(&inputs, &[(0.3 * x).sin(), (0.11 * x).cos(), 0.01 * x]),
                OK
            );
            let h = hs[k % hs.len()];
            assert_eq!(p.step(t, h), OK, "{}", p.dump());
            t += h;
            out.extend(bits(&p.get_real(&outputs).1));
        }
        out
    };
    let fresh = || {
        let p = plant.new_instance("dt");
        p.set_r("dead_time", 0.13);
        p.set_r("noise_std", 0.05);
        // A scaled model and a saturation that binds (|u1| reaches 1).
        p.set_r("freq_scale", 1.1);
        p.set_r("u1_sat", 0.9);
        p.init(0.0, None).unwrap();
        p
    };
    let n = 400;
    let reference = run(&fresh(), 0, n);
    let mut rng = SplitMix(7);
    for _ in 0..5 {
        let k = 1 + rng.below(n as u64 - 10) as usize;
        let p = fresh();
        run(&p, 0, k);
        let mut s = p.new_state();
        let bytes = p.serialize(s).unwrap();
        let tail = &reference[2 * k..];
        assert!(
            run(&p, k, n) == tail,
            "k = {k}: continuation with a state taken"
        );
        assert_eq!(p.set_state(s), OK);
        assert!(run(&p, k, n) == tail, "k = {k}: after fmi2SetFMUstate");
        let q = plant.new_instance("other");
        let (st, mut d) = q.deserialize(&bytes);
        assert_eq!(st, OK, "{}", q.dump());
        assert_eq!(q.set_state(d), OK);
        assert!(
            run(&q, k, n) == tail,
            "k = {k}: deserialized into another instance"
        );
        assert_eq!(q.free_state(&mut d), OK);
        assert_eq!(p.free_state(&mut s), OK);
    }
}
