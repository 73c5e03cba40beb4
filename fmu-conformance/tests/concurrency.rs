//! 16 instances of each FMU (16 closed loops with distinct parameters) stepped in 8
//! threads give bit-for-bit the results of the same loops run one after another: no
//! shared mutable state between instances (noise generators, caches, solvers, loggers).
//! On the shipped pair and on generated pairs of square plants ([`Pair::SQUARE`]: some
//! loops have rate limits, which a wide plant refuses), whose libraries also choose
//! their variable table at the first instantiation.

use std::thread;

use fmu_conformance::*;

const LOOPS: usize = 16;
const THREADS: usize = 8;
const STEPS: usize = 400;
const H: f64 = 0.05;

/// Loop `i`: both instances instantiated, parameterized and initialized.
fn setup<'a>(plant: &'a Fmu, ctrl: &'a Fmu, i: usize) -> (Instance<'a>, Instance<'a>) {
    let p = plant
        .instantiate_with(&format!("plant{i}"), None, i.is_multiple_of(2))
        .expect("instantiate plant");
    let c = ctrl
        .instantiate_with(&format!("ctrl{i}"), None, i % 2 == 1)
        .expect("instantiate controller");
    let f = i as f64;
    p.set_r("gain1", 1.0 + 0.001 * f);
    p.set_r("gain2", 1.0 + 0.001 * (i % 5) as f64);
    if i.is_multiple_of(4) {
        p.set_r("noise_std", 0.01);
        assert_eq!(p.set("noise_seed", Value::Integer(i as i32 + 1)), OK);
    }
    c.set_r("rob", 10f64.powi(2 + (i % 3) as i32));
    c.set_r("rc", 0.1 * (1.0 + (i % 2) as f64));
    assert_eq!(c.set("harmonics", Value::Integer(2 + (i % 3) as i32)), OK);
    assert_eq!(
        c.set("internal_model", Value::Integer((i / 2 % 2) as i32)),
        OK
    );
    if i % 4 == 1 {
        // Rate limits: the QP (Clarabel) runs in the threads too.
        c.set_r("du1_max", 0.05);
        c.set_r("du2_max", 0.05);
    }
    p.init(0.0, None).unwrap();
    c.init(0.0, None).unwrap();
    (p, c)
}

fn sequential(plant: &Fmu, ctrl: &Fmu) -> Vec<Vec<u64>> {
    (0..LOOPS)
        .map(|i| {
            let (p, c) = setup(plant, ctrl, i);
            bits(&closed_loop(&p, &c, 0.0, STEPS, H).unwrap())
        })
        .collect()
}

#[test]
fn sixteen_loops_stepped_in_eight_threads_equal_the_sequential_run() {
    for pair in Pair::SQUARE {
        threads_equal_the_sequential_run(pair);
    }
}

fn threads_equal_the_sequential_run(pair: Pair) {
    let (plant, ctrl) = pair.load();
    let (sig, ny) = (loop_signals(&plant), plant.channels("y"));
    let reference = sequential(&plant, &ctrl);
    for (i, r) in reference.iter().enumerate() {
        assert_eq!(r.len(), STEPS * sig, "{pair:?} loop {i}");
        let y_max = r
            .chunks(sig)
            .flat_map(|s| &s[..ny])
            .map(|&y| f64::from_bits(y).abs())
            .fold(0.0, f64::max);
        assert!(
            y_max < 200.0,
            "{pair:?} loop {i} is a sane closed loop (max |y| = {y_max})"
        );
    }
    assert!(
        reference.windows(2).all(|w| w[0] != w[1]),
        "the loops have distinct parameters, so distinct results"
    );

    // (a) Instances created here, then stepped in 8 threads, each thread interleaving
    // its two loops one step at a time.
    let mut loops: Vec<(Instance<'_>, Instance<'_>)> =
        (0..LOOPS).map(|i| setup(&plant, &ctrl, i)).collect();
    let mut results: Vec<Vec<u64>> = vec![Vec::new(); LOOPS];
    thread::scope(|s| {
        let per = LOOPS / THREADS;
        for (chunk, out) in loops.chunks_mut(per).zip(results.chunks_mut(per)) {
            s.spawn(move || {
                let mut traces = vec![Vec::new(); chunk.len()];
                for k in 0..STEPS {
                    for (j, (p, c)) in chunk.iter().enumerate() {
                        let t = k as f64 * H;
                        traces[j].extend(bits(&closed_loop(p, c, t, 1, H).unwrap()));
                    }
                }
                for (o, t) in out.iter_mut().zip(traces) {
                    *o = t;
                }
            });
        }
    });
    for i in 0..LOOPS {
        assert!(
            results[i] == reference[i],
            "{pair:?} loop {i} stepped in a thread differs from the sequential run"
        );
    }
    drop(loops);

    // (b) Instantiated, run and freed inside the threads, all at once.
    let results: Vec<(usize, Vec<u64>)> = thread::scope(|s| {
        let handles: Vec<_> = (0..THREADS)
            .map(|tid| {
                let (plant, ctrl) = (&plant, &ctrl);
                s.spawn(move || {
                    (tid..LOOPS)
                        .step_by(THREADS)
                        .map(|i| {
                            let (p, c) = setup(plant, ctrl, i);
                            let trace = bits(&closed_loop(&p, &c, 0.0, STEPS, H).unwrap());
                            p.free();
                            c.free();
                            (i, trace)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(results.len(), LOOPS);
    for (i, trace) in results {
        assert!(
            trace == reference[i],
            "{pair:?} loop {i} created in a thread differs from the sequential run"
        );
    }
}
