//! Running the runs of a sweep on local threads: each run builds its own [`System`] and
//! calls `cosim::master::run`, which opens its own FMUs (unpacked into a private folder,
//! loaded, instantiated), so runs share nothing. Workers take the next run index from a
//! shared counter; results are put back in run order, so the table does not depend on
//! the number of jobs or the order of completion.
//!
//! A run that fails (load error, an FMU error in `Outcome::failure`, a panic) is a result
//! with its message; the sweep goes on. `timeout_s`: a watchdog raises the run's interrupt
//! flag at the limit, so the master stops it at the next step boundary (the design at
//! initialization cannot be cut short); the run is recorded as failed (`timed out`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, mpsc};
use std::time::{Duration, Instant};

use cosim::master::{self, RunOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::metrics::{self, Metrics};
use super::spec::Sweep;

/// The result of one run.
#[derive(Clone, Debug, Default)]
pub struct RunResult {
    /// Run index.
    pub run: usize,
    /// Metrics (None when the run did not complete or the system has no report).
    pub metrics: Option<Metrics>,
    /// Diverged (also for a run that failed, from what it recorded).
    pub diverged: bool,
    /// Why it failed, on one line.
    pub error: Option<String>,
    /// Wall time of the whole run (system, FMUs, stepping, metrics).
    pub wall: Duration,
    /// Unpacking, loading, instantiating the FMUs.
    pub load: Duration,
    /// Parameters and initialization (the controller's design).
    pub init: Duration,
    /// The stepping loop.
    pub step: Duration,
    /// The metrics.
    pub metrics_time: Duration,
}

fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Runs run `run` of `sweep`; with `save` also writes its recording to `save/run-<run>.csv`.
pub fn run_one(sweep: &Sweep, run: usize, save: Option<&Path>) -> RunResult {
    let t0 = Instant::now();
    let mut res = RunResult {
        run,
        ..RunResult::default()
    };
    let body = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_inner(sweep, run, save, &mut res)
    }));
    match body {
        Ok(Ok(())) => {}
        Ok(Err(e)) => res.error = Some(one_line(&format!("{e:#}"))),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "?".into());
            res.error = Some(one_line(&format!("panic: {msg}")));
        }
    }
    res.wall = t0.elapsed();
    if let Some(limit) = sweep.timeout_s
        && res.wall.as_secs_f64() > limit
        && res.error.is_none()
    {
        res.error = Some(format!(
            "timed out: the run took {:.3} s (timeout_s = {limit})",
            res.wall.as_secs_f64()
        ));
    }
    res
}

fn run_inner(
    sweep: &Sweep,
    run: usize,
    save: Option<&Path>,
    res: &mut RunResult,
) -> anyhow::Result<()> {
    let sys = sweep.system_for(run);
    // The watchdog: raises the interrupt flag when the limit passes, ends with the run.
    let flag = Arc::new(AtomicBool::new(false));
    let (done, watch) = mpsc::channel::<()>();
    if let Some(limit) = sweep.timeout_s {
        let f = Arc::clone(&flag);
        std::thread::spawn(move || {
            if let Err(mpsc::RecvTimeoutError::Timeout) =
                watch.recv_timeout(Duration::from_secs_f64(limit))
            {
                f.store(true, Ordering::Relaxed);
            }
        });
    }
    let out = master::run(
        &sys,
        &RunOptions {
            fmu_logging: false,
            progress: false,
            interrupt: Some(Arc::clone(&flag)),
            ..RunOptions::default()
        },
    );
    drop(done);
    let out = out?;
    if let (Some(t), Some(limit)) = (out.interrupted, sweep.timeout_s) {
        anyhow::bail!("timed out: stopped at t = {t} after timeout_s = {limit} s");
    }
    res.load = out.timings.load;
    res.init = out.timings.init;
    res.step = out.timings.run;
    if let Some(dir) = save {
        cosim::output::write_csv(&out.recording, &dir.join(format!("run-{run}.csv")))?;
    }
    let t = Instant::now();
    let period = match (&sys.report, out.period) {
        (None, _) => None,
        (Some(_), Some(p)) if p > 0.0 && p.is_finite() => Some(p),
        (Some(_), _) if out.failure.is_some() => None,
        (Some(_), _) => anyhow::bail!("the report period is not a positive number"),
    };
    if let Some(p) = period {
        let m = metrics::compute(&sys, &out.recording, p, sweep.divergence);
        res.diverged = m.diverged;
        if out.failure.is_none() {
            res.metrics = Some(m);
        }
    }
    res.metrics_time = t.elapsed();
    if let Some(f) = out.failure {
        anyhow::bail!("{f:#}");
    }
    Ok(())
}

/// How to run a set of runs.
#[derive(Clone, Debug, Default)]
pub struct Exec {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Show the progress bar (on a terminal).
    pub progress: bool,
    /// Write each run's recording into this folder.
    pub save: Option<PathBuf>,
}

/// Runs `runs` (run indices) of `sweep` on `exec.jobs` threads; results in the order of
/// `runs`.
pub fn run_all(sweep: &Sweep, runs: &[usize], exec: &Exec) -> Vec<RunResult> {
    let jobs = exec.jobs.clamp(1, runs.len().max(1));
    let next = AtomicUsize::new(0);
    let started: Mutex<Vec<Option<(usize, Instant)>>> = Mutex::new(vec![None; jobs]);
    let (tx, rx) = mpsc::channel::<(usize, RunResult)>();
    let bar = if exec.progress {
        ProgressBar::with_draw_target(Some(runs.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} runs, {msg} [{elapsed_precise}, ~{eta} left]",
        )
        .expect("valid template"),
    );
    bar.set_message("0 failed");
    let mut out: Vec<Option<RunResult>> = vec![None; runs.len()];
    std::thread::scope(|s| {
        for w in 0..jobs {
            let (tx, next, started) = (tx.clone(), &next, &started);
            s.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= runs.len() {
                        break;
                    }
                    started.lock().expect("not poisoned")[w] = Some((runs[i], Instant::now()));
                    let r = run_one(sweep, runs[i], exec.save.as_deref());
                    started.lock().expect("not poisoned")[w] = None;
                    if tx.send((i, r)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let (mut done, mut failed, mut diverged) = (0usize, 0usize, 0usize);
        while done < runs.len() {
            match rx.recv_timeout(Duration::from_millis(500)) {
                Ok((i, r)) => {
                    done += 1;
                    failed += usize::from(r.error.is_some());
                    diverged += usize::from(r.diverged);
                    out[i] = Some(r);
                    bar.inc(1);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            let mut msg = format!("{failed} failed, {diverged} diverged");
            if let Some(limit) = sweep.timeout_s {
                let late: Vec<String> = started
                    .lock()
                    .expect("not poisoned")
                    .iter()
                    .flatten()
                    .filter(|(_, t)| t.elapsed().as_secs_f64() > limit)
                    .map(|(r, _)| r.to_string())
                    .collect();
                if !late.is_empty() {
                    msg += &format!(", past timeout_s: run {}", late.join(", "));
                }
            }
            bar.set_message(msg);
        }
    });
    bar.finish_and_clear();
    out.into_iter()
        .zip(runs)
        .map(|(r, &run)| {
            r.unwrap_or_else(|| RunResult {
                run,
                error: Some("the worker thread stopped".into()),
                ..RunResult::default()
            })
        })
        .collect()
}
