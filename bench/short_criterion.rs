//! The criterion settings the per-step benchmarks of `prc`, `fmu-controller` and
//! `fmu-plant` share, included by each with
//! `#[macro_use] #[path = "…/bench/short_criterion.rs"] mod short_criterion;`
//! (a file, not a crate: the benches of three crates use it and it needs nothing but
//! criterion, which each has as a dev-dependency).

/// `criterion_main!` of `targets` with a short configuration: 0.5 s warm-up, 3 s of
/// measurement, 50 samples. The per-step figures (tens of ns to a few µs) are stable well
/// within that, and the defaults would make each bench take minutes on a shared machine.
macro_rules! short_criterion_main {
    ($($target:path),+ $(,)?) => {
        criterion::criterion_group! {
            name = benches;
            config = criterion::Criterion::default()
                .warm_up_time(std::time::Duration::from_millis(500))
                .measurement_time(std::time::Duration::from_secs(3))
                .sample_size(50);
            targets = $($target),+
        }
        criterion::criterion_main!(benches);
    };
}
